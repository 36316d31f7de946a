//! Robust aggregation: the median filter of the thesis and the Huber estimator, their efficiency
//! on Gaussian noise and their robustness to gross outliers.
#![allow(clippy::unwrap_used)] // test helpers fail loudly

use boresight::aggregate::{AggregateSettings, Aggregator, aggregate_pair};
use boresight::geometry::Fov;
use boresight::sim::Rng;

fn settings(aggregator: Aggregator) -> AggregateSettings {
    AggregateSettings {
        aggregator,
        ..AggregateSettings::default()
    }
}

/// Over many pairs of 100 Gaussian samples the median's variance is ≈ 1.55× the mean's and
/// Huber's ≈ 1.05×; the reported standard errors match the observed spread.
#[test]
fn efficiency_on_gaussian_noise() {
    let mut rng = Rng::new(1);
    let fov = Fov::default();
    let (n, trials, sigma) = (100, 4000, 0.01);
    let mut sq = [0.0f64; 3];
    let mut se = [0.0f64; 2];
    for _ in 0..trials {
        let az: Vec<f64> = (0..n).map(|_| 0.2 + sigma * rng.normal()).collect();
        let el: Vec<f64> = (0..n).map(|_| -0.1 + sigma * rng.normal()).collect();
        let mean = az.iter().sum::<f64>() / n as f64;
        sq[0] += (mean - 0.2).powi(2);
        for (k, agg) in [Aggregator::Median, Aggregator::Huber]
            .into_iter()
            .enumerate()
        {
            let a = aggregate_pair(&az, &el, &fov, &settings(agg)).unwrap();
            sq[k + 1] += (a.aoa.azimuth_rad - 0.2).powi(2);
            se[k] += a.std_error_rad[0].powi(2);
        }
    }
    let median_ratio = sq[1] / sq[0];
    let huber_ratio = sq[2] / sq[0];
    assert!(
        (1.4..1.7).contains(&median_ratio),
        "median/mean variance {median_ratio}"
    );
    assert!(
        (1.0..1.1).contains(&huber_ratio),
        "huber/mean variance {huber_ratio}"
    );
    for k in 0..2 {
        let reported = se[k] / trials as f64;
        let observed = sq[k + 1] / trials as f64;
        assert!(
            (0.85..1.15).contains(&(reported / observed)),
            "aggregator {k}: reported {reported} observed {observed}"
        );
    }
}

/// With 10 % gross outliers the mean moves far, the median and Huber do not, and the drops are
/// counted.
#[test]
fn gross_outliers_are_dropped_and_counted() {
    let mut rng = Rng::new(2);
    let fov = Fov::default();
    let mut az: Vec<f64> = (0..100).map(|_| 0.3 + 0.01 * rng.normal()).collect();
    let el: Vec<f64> = (0..100).map(|_| 0.05 + 0.01 * rng.normal()).collect();
    for a in az.iter_mut().take(10) {
        *a = -0.8; // a reflection 63° away
    }
    let mean = az.iter().sum::<f64>() / 100.0;
    assert!((mean - 0.3).abs() > 0.1);
    for agg in [Aggregator::Median, Aggregator::Huber] {
        let a = aggregate_pair(&az, &el, &fov, &settings(agg)).unwrap();
        assert!(
            (a.aoa.azimuth_rad - 0.3).abs() < 0.005,
            "{agg:?}: {}",
            a.aoa.azimuth_rad
        );
        assert_eq!(a.dropped_outliers, 10);
        assert_eq!(a.samples_used, 90);
        assert!((a.spread_rad[0] - 0.01).abs() < 0.003);
    }
}

/// Integer-degree (quantised) data, where the MAD is zero, still gives a finite spread.
#[test]
fn quantised_samples_have_a_finite_spread() {
    let az: Vec<f64> = [10.0, 10.0, 10.0, 10.0, 10.0, 11.0, 9.0, 10.0, 10.0, 12.0]
        .iter()
        .map(|d: &f64| d.to_radians())
        .collect();
    let el = vec![0.0; az.len()];
    let a = aggregate_pair(&az, &el, &Fov::default(), &AggregateSettings::default()).unwrap();
    assert!(a.aoa.azimuth_rad.is_finite() && a.spread_rad[0] > 0.0);
    assert!(a.spread_rad[1] == 0.0 && a.std_error_rad[1] == 0.0);
}
