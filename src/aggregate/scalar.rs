//! The same robust aggregation for one-dimensional samples (a TDOA series): non-finite
//! samples dropped, median and `1.4826 · MAD` scale, gross outliers beyond
//! `outlier_cutoff · s` dropped, then the median or the Huber estimate with its standard
//! error (see the module docs of [`crate::aggregate`]).

use super::{AggregateSettings, Aggregator, huber_location, mad_scale, median};

/// One series aggregated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScalarAggregate {
    /// The estimate.
    pub value: f64,
    /// Samples recorded.
    pub samples_total: usize,
    /// Samples that entered the estimate.
    pub samples_used: usize,
    /// Dropped because not finite.
    pub dropped_non_finite: usize,
    /// Dropped as gross outliers.
    pub dropped_outliers: usize,
    /// Robust σ of the kept samples.
    pub spread: f64,
    /// Standard error of the estimate.
    pub std_error: f64,
}

/// Aggregates `values`; `None` when no sample is finite.
pub fn aggregate_scalar(values: &[f64], settings: &AggregateSettings) -> Option<ScalarAggregate> {
    let mut kept: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    let non_finite = values.len() - kept.len();
    if kept.is_empty() {
        return None;
    }
    let mut scratch = kept.clone();
    let centre = median(&mut scratch).unwrap_or(0.0);
    let s = mad_scale(&kept, centre, &mut scratch);
    let before = kept.len();
    if s > 0.0 {
        let cut = settings.outlier_cutoff * s;
        kept.retain(|v| (v - centre).abs() <= cut);
    }
    let outliers = before - kept.len();
    let n = kept.len() as f64;
    let (value, std_error) = match settings.aggregator {
        Aggregator::Median => {
            scratch.clone_from(&kept);
            (
                median(&mut scratch).unwrap_or(centre),
                1.2533 * s / n.sqrt(),
            )
        }
        Aggregator::Huber => huber_location(&kept, centre, s, settings.huber_k),
    };
    Some(ScalarAggregate {
        value,
        samples_total: values.len(),
        samples_used: kept.len(),
        dropped_non_finite: non_finite,
        dropped_outliers: outliers,
        spread: s,
        std_error,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_nlos_outlier_is_dropped_and_the_error_is_sigma_over_root_n() {
        let mut v: Vec<f64> = (0..200)
            .map(|i| 1.0 + 0.05 * ((i as f64 * 0.7).sin() * 1.7))
            .collect();
        v.push(4.0);
        v.push(f64::NAN);
        let a = aggregate_scalar(&v, &AggregateSettings::default()).unwrap();
        assert_eq!(
            (a.samples_total, a.dropped_non_finite, a.dropped_outliers),
            (202, 1, 1)
        );
        assert!((a.value - 1.0).abs() < 0.01, "{}", a.value);
        assert!(a.std_error > 0.0 && a.std_error < a.spread / 10.0);
        assert!(aggregate_scalar(&[f64::NAN], &AggregateSettings::default()).is_none());
    }
}
