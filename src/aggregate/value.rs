//! The robust aggregate of one scalar series (a TDOA range difference per window or dwell):
//! the same steps as an angle of [`super::aggregate_pair`] — non-finite values dropped, the
//! median `m` and `s = 1.4826 · MAD` ([`super::mad_scale`]), values beyond
//! `outlier_cutoff · s` from `m` dropped, then the median or the Huber M-estimate
//! ([`super::robust::robust_estimate`], the one estimator both use) with its standard error.

use super::AggregateSettings;
use super::robust::robust_estimate;
use super::{mad_scale, median};

/// One scalar series' aggregate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValueAggregate {
    /// The robust centre (the series' unit, e.g. m of range).
    pub value: f64,
    /// Values that entered the estimate.
    pub samples_used: usize,
    /// Values dropped as not finite.
    pub dropped_non_finite: usize,
    /// Values dropped as gross outliers.
    pub dropped_outliers: usize,
    /// Robust σ of the kept values (`1.4826 · MAD`, see [`mad_scale`]).
    pub spread: f64,
    /// Standard error of `value`.
    pub std_error: f64,
}

/// Aggregates `values` (module docs); `None` when none is finite.
pub fn aggregate_values(values: &[f64], settings: &AggregateSettings) -> Option<ValueAggregate> {
    let mut kept: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    let non_finite = values.len() - kept.len();
    if kept.is_empty() {
        return None;
    }
    let mut scratch = kept.clone();
    let m = median(&mut scratch).unwrap_or(0.0);
    let s = mad_scale(&kept, m, &mut scratch);
    let before = kept.len();
    if s > 0.0 {
        let cut = settings.outlier_cutoff * s;
        kept.retain(|v| (v - m).abs() <= cut);
    }
    let (value, std_error) = robust_estimate(&kept, m, s, settings, &mut scratch);
    Some(ValueAggregate {
        value,
        samples_used: kept.len(),
        dropped_non_finite: non_finite,
        dropped_outliers: before - kept.len(),
        spread: s,
        std_error,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aggregate::Aggregator;

    #[test]
    fn gross_outliers_and_nan_are_dropped_and_the_error_shrinks_with_n() {
        let v = [1.0, 1.1, 0.9, 1.05, 0.95, f64::NAN, 40.0];
        let a = aggregate_values(&v, &AggregateSettings::default()).unwrap();
        assert_eq!(
            (a.samples_used, a.dropped_non_finite, a.dropped_outliers),
            (5, 1, 1)
        );
        assert!((a.value - 1.0).abs() < 0.01, "{a:?}");
        assert!(a.std_error > 0.0 && a.std_error < a.spread);
        let median = AggregateSettings {
            aggregator: Aggregator::Median,
            ..AggregateSettings::default()
        };
        let m = aggregate_values(&v, &median).unwrap();
        assert_eq!(m.value, 1.0);
        assert!((m.std_error - 1.2533 * m.spread / 5f64.sqrt()).abs() < 1e-12);
        assert!(aggregate_values(&[f64::NAN], &median).is_none());
    }
}
