//! Robust one-dimensional estimators on sample slices.

pub use crate::stats::median;

use super::{AggregateSettings, Aggregator};

/// Step 4 of the module docs on the kept `values` (median `centre`, robust σ `scale`): the
/// median, or the Huber M-estimate started from `centre`, and its standard error. The one
/// estimator of the angles ([`super::aggregate_pair`]) and of scalar series
/// ([`super::aggregate_values`]). `scratch` is overwritten.
pub(crate) fn robust_estimate(
    values: &[f64],
    centre: f64,
    scale: f64,
    settings: &AggregateSettings,
    scratch: &mut Vec<f64>,
) -> (f64, f64) {
    match settings.aggregator {
        Aggregator::Median => {
            scratch.clear();
            scratch.extend_from_slice(values);
            let v = median(scratch).unwrap_or(centre);
            let factor = 1.2533 / (values.len() as f64).sqrt();
            (v, factor * scale)
        }
        Aggregator::Huber => huber_location(values, centre, scale, settings.huber_k),
    }
}

/// A robust standard deviation about `centre`: `1.4826 · MAD`, or `1.2533 · mean |x − centre|`
/// when the MAD is zero (more than half the values identical). `scratch` is overwritten.
pub fn mad_scale(values: &[f64], centre: f64, scratch: &mut Vec<f64>) -> f64 {
    scratch.clear();
    scratch.extend(values.iter().map(|v| (v - centre).abs()));
    let mad = median(scratch).unwrap_or(0.0);
    if mad > 0.0 {
        return 1.4826 * mad;
    }
    if values.is_empty() {
        return 0.0;
    }
    1.2533 * scratch.iter().sum::<f64>() / values.len() as f64
}

/// The Huber M-estimate of location with fixed scale `scale` and tuning constant `k`
/// (in units of `scale`), started from `start`. Returns the estimate and its standard error.
pub fn huber_location(values: &[f64], start: f64, scale: f64, k: f64) -> (f64, f64) {
    let n = values.len() as f64;
    if values.is_empty() {
        return (start, 0.0);
    }
    if scale <= 0.0 {
        return (start, 0.0);
    }
    let c = k * scale;
    let mut mu = start;
    for _ in 0..100 {
        let (mut sw, mut swx) = (0.0, 0.0);
        for &x in values {
            let d = (x - mu).abs();
            let w = if d <= c { 1.0 } else { c / d };
            sw += w;
            swx += w * x;
        }
        let next = swx / sw;
        // 10⁻⁹ σ: a thousand times below the standard error of any practical sample count.
        let done = (next - mu).abs() <= 1e-9 * scale;
        mu = next;
        if done {
            break;
        }
    }
    let (mut psi2, mut dpsi) = (0.0, 0.0);
    for &x in values {
        let r = (x - mu) / scale;
        if r.abs() <= k {
            psi2 += r * r;
            dpsi += 1.0;
        } else {
            psi2 += k * k;
        }
    }
    let se = if dpsi > 0.0 {
        scale * (psi2 / n).sqrt() / (dpsi / n) / n.sqrt()
    } else {
        scale / n.sqrt()
    };
    (mu, se)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_odd_even() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), Some(2.5));
        assert_eq!(median(&mut []), None);
    }

    #[test]
    fn mad_falls_back_for_quantised_data() {
        let v = [1.0, 1.0, 1.0, 1.0, 2.0, 0.0];
        let mut s = Vec::new();
        let scale = mad_scale(&v, 1.0, &mut s);
        assert!((scale - 1.2533 * 2.0 / 6.0).abs() < 1e-12);
    }

    #[test]
    fn huber_equals_mean_without_outliers_and_ignores_gross_ones() {
        let v = [0.9, 1.0, 1.1, 1.0];
        let (mu, _) = huber_location(&v, 1.0, 1.0, 1.345);
        assert!((mu - 1.0).abs() < 1e-12);
        let w = [0.9, 1.0, 1.1, 1.0, 0.95, 1.05, 50.0];
        let (mu, _) = huber_location(&w, 1.0, 0.07, 1.345);
        assert!((mu - 1.0).abs() < 0.03, "{mu}");
    }
}
