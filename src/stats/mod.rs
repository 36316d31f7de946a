//! Statistics every part of Boresight summarises numbers with: one definition of each, named by
//! what it computes.
//!
//! * [`quantile`] — the `q`-quantile by **linear interpolation between order statistics**
//!   (Hyndman–Fan type 7, numpy's default): with the values sorted `x₀ ≤ … ≤ x_{n−1}` and
//!   `h = q (n − 1)`, it is `x_⌊h⌋ + (h − ⌊h⌋)(x_⌈h⌉ − x_⌊h⌋)`. Infinite values are allowed (a
//!   failed fix counts as an error larger than any other, CONVENTIONS): when either order
//!   statistic it interpolates between is infinite, that infinity is the answer — never the NaN
//!   of `∞ − ∞`. Found by selection, O(n). Used for the accuracy percentiles (p50/p90/p95 of
//!   the Accuracy tab, `evaluate`, the Monte Carlo tables), the bootstrap intervals of the
//!   verdict and every robust centre.
//! * [`median`] — `quantile(·, 0.5)`: the middle value, or the mean of the two middle values.
//!   The aggregator's robust centre and scale (MAD) use it.
//! * [`nearest_rank`] — the smallest value with at least a share `q` of the values at or below
//!   it (no interpolation: always one of the values). Used where the number is read as "q of
//!   the residuals are below this": the residual CDF's 90 % mark and the status bar.
//! * [`cdf_steps`] — the empirical CDF as a staircase `(value, share)`: the residual and error
//!   CDFs of the app and of the HTML report.
//! * [`Rng`] — the seeded generator (xoshiro256++) of simulations and bootstrap resamples.

mod rng;

pub use rng::Rng;

/// The `q`-quantile (`q` in [0, 1], clamped) of `values` by linear interpolation between order
/// statistics (see the module docs); reorders the slice. `None` if it is empty or holds a NaN.
pub fn quantile(values: &mut [f64], q: f64) -> Option<f64> {
    if values.is_empty() || values.iter().any(|v| v.is_nan()) {
        return None;
    }
    let h = q.clamp(0.0, 1.0) * (values.len() - 1) as f64;
    let lo = h.floor() as usize;
    let (_, a, right) = values.select_nth_unstable_by(lo, f64::total_cmp);
    let a = *a;
    if h == lo as f64 || right.is_empty() {
        return Some(a);
    }
    let b = right.iter().copied().fold(f64::INFINITY, f64::min);
    // An infinite end is the answer: interpolating towards it would give NaN (−∞ + t·∞).
    if a.is_infinite() {
        return Some(a);
    }
    if b.is_infinite() {
        return Some(b);
    }
    Some(a + (h - lo as f64) * (b - a))
}

/// The median (`quantile(values, 0.5)`): the middle value, or the mean of the two middle
/// values; reorders the slice. `None` if empty or holding a NaN.
pub fn median(values: &mut [f64]) -> Option<f64> {
    quantile(values, 0.5)
}

/// The empirical CDF of the finite `values` among `total` values (so a curve with failures
/// stops below 1) as a staircase of `(value, share)` points starting at `(0, 0)`; sorts
/// `values` in place and drops the non-finite ones.
pub fn cdf_steps(values: &mut Vec<f64>, total: usize) -> Vec<[f64; 2]> {
    values.retain(|v| v.is_finite());
    values.sort_by(f64::total_cmp);
    let n = total.max(values.len()).max(1) as f64;
    let mut out = Vec::with_capacity(2 * values.len() + 1);
    out.push([0.0, 0.0]);
    for (i, v) in values.iter().enumerate() {
        out.push([*v, i as f64 / n]);
        out.push([*v, (i + 1) as f64 / n]);
    }
    out
}

/// The smallest of `sorted` (ascending) with at least a share `q` of the values at or below it:
/// always one of the values. `None` if empty.
pub fn nearest_rank(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let k = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len()) - 1;
    Some(sorted[k])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against sorting and interpolating by hand (numpy's default method).
    #[test]
    fn quantile_interpolates_between_order_statistics() {
        let mut v = [4.0, 1.0, 3.0, 2.0];
        assert_eq!(quantile(&mut v, 0.0), Some(1.0));
        assert_eq!(quantile(&mut v, 1.0), Some(4.0));
        assert_eq!(quantile(&mut v, 0.5), Some(2.5));
        // h = 0.9 · 3 = 2.7: 3 + 0.7 · (4 − 3).
        assert!((quantile(&mut v, 0.9).unwrap() - 3.7).abs() < 1e-12);
        assert_eq!(quantile(&mut [], 0.5), None);
        assert_eq!(quantile(&mut [1.0, f64::NAN], 0.5), None);
    }

    /// A failed fix (∞) or a difference against one (−∞) never turns a quantile into NaN.
    #[test]
    fn infinite_ends_are_the_answer_never_nan() {
        let v = [f64::NEG_INFINITY, 1.0, 2.0, f64::INFINITY];
        for q in [0.0, 0.1, 0.3, 0.5, 0.7, 0.9, 1.0] {
            let x = quantile(&mut v.clone(), q).unwrap();
            assert!(!x.is_nan(), "q {q}");
        }
        assert_eq!(quantile(&mut v.clone(), 0.1), Some(f64::NEG_INFINITY));
        assert_eq!(quantile(&mut v.clone(), 0.9), Some(f64::INFINITY));
        assert_eq!(
            quantile(&mut [1.0, f64::INFINITY], 0.5),
            Some(f64::INFINITY)
        );
    }

    #[test]
    fn median_and_nearest_rank() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), Some(2.5));
        assert_eq!(median(&mut []), None);
        let sorted = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(nearest_rank(&sorted, 0.5), Some(2.0));
        assert_eq!(nearest_rank(&sorted, 0.9), Some(4.0));
        assert_eq!(nearest_rank(&[], 0.9), None);
    }
}
