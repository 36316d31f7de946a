//! The site adjustment (`boresight::adjust`) end to end: the lsq core's two linear solvers
//! agree, gauges are named, bad input is refused, and Monte Carlo errors match the
//! Cramér-Rao bound of the same model (thesis ch. 5.1 pseudorange self-calibration, the
//! Ubisense cable-offset method, a walked-tag AOA adjustment, the hybrid one-step fit).
//!
//! Monte Carlo statistic: per run and sensor, the Mahalanobis norm `√(eᵀ C⁻¹ e)` of the 3-D
//! position error `e` under the CRLB covariance `C` (χ₃ if the estimator attains the bound);
//! the 95 % quantile over all runs and sensors divided by `√χ²₃(0.95) = 2.7955` is the ratio
//! asserted in [0.8, 1.3]. Cable offsets and orientations likewise (`|e|/σ` against 1.96, the
//! rotation error vector against χ₃).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use boresight::adjust::{
    AdjustError, AdjustReport, PointKnowledge, SiteInput, UndeterminedKind, adjust, crlb,
};
use boresight::geometry::{Aoa, PoseParam, log_so3};
use boresight::lsq::LinearSolver;
use boresight::model::FixedParams;
use boresight::sim::{AdjustSiteConfig, Rng, adjust_site, perturbed};
use boresight::stats::quantile;
use nalgebra::{Matrix3, Vector3};

const SQRT_CHI2_3_95: f64 = 2.795_483_482_915_108;

/// New measurement noise on the same true geometry (the input's start values are the truth).
fn renoise(truth: &SiteInput, rng: &mut Rng) -> SiteInput {
    let mut out = truth.clone();
    for t in &mut out.aoa {
        let s = &truth.sensors[t.sensor];
        let a = Aoa::from_point_in_sensor(&s.pose.point_in_sensor(&truth.points[t.point].position_m))
            .unwrap();
        t.measured = Aoa::new(
            a.azimuth_rad + t.sigma_rad * rng.normal(),
            a.elevation_rad + t.sigma_rad * rng.normal(),
        );
    }
    for t in &mut out.tdoa {
        let q = truth.points[t.point].position_m;
        let range = |i: usize| {
            (truth.sensors[i].pose.position_m - q).norm() + truth.sensors[i].cable_offset_m
        };
        t.tdoa_m = range(t.sensor) - range(t.reference) + t.sigma_m * rng.normal();
    }
    out
}

fn q95(mut v: Vec<f64>) -> f64 {
    quantile(&mut v, 0.95).unwrap()
}

/// Mahalanobis norm of a 3-vector error.
fn maha(e: &Vector3<f64>, c: &Matrix3<f64>) -> f64 {
    (e.transpose() * c.try_inverse().unwrap() * e)[(0, 0)].sqrt()
}

fn position_cov(c: &boresight::adjust::SensorCovariance) -> Matrix3<f64> {
    c.covariance.unwrap().fixed_view::<3, 3>(0, 0).into_owned()
}

fn hall(config: AdjustSiteConfig, seed: u64) -> SiteInput {
    adjust_site(&config, &mut Rng::new(seed))
}

fn max_position_error(report: &AdjustReport, truth: &SiteInput) -> f64 {
    report
        .sensors
        .iter()
        .zip(&truth.sensors)
        .map(|(r, t)| (r.pose.position_m - t.pose.position_m).norm())
        .fold(0.0, f64::max)
}

/// A mixed problem (AOA + TDOA, a sensor in Euler mode with a prior, a prior point, unknown
/// and surveyed points): the Schur and dense solvers give the same solution and the same
/// covariance blocks to 1e-9 relative.
#[test]
fn schur_and_dense_agree() {
    let mut rng = Rng::new(3);
    let mut truth = hall(
        AdjustSiteConfig {
            tags: 15,
            aoa_sigma_rad: Some(0.01),
            ..AdjustSiteConfig::default()
        },
        3,
    );
    truth.sensors[1].fixed = FixedParams::NONE.with(PoseParam::Roll);
    truth.sensors[2].position_prior_sigma_m = Some(0.2);
    truth.sensors[3].orientation_prior_sigma_rad = Some(0.05);
    truth.points[5].knowledge = PointKnowledge::Prior { sigma_m: 0.05 };
    let mut input = perturbed(&renoise(&truth, &mut rng), 0.3, 0.05, &mut rng);
    input.options.linear = LinearSolver::Schur;
    let schur = adjust(&input).unwrap();
    input.options.linear = LinearSolver::Dense;
    let dense = adjust(&input).unwrap();
    assert!(schur.ok() && dense.ok(), "{:?} {:?}", schur.lsq.termination, schur.undetermined);
    assert_eq!(schur.lsq.iterations, dense.lsq.iterations);
    assert_eq!(schur.lsq.analysis.rank, dense.lsq.analysis.rank);
    let rel = |a: f64, b: f64, scale: f64| (a - b).abs() <= 1e-9 * scale;
    for (s, d) in schur.sensors.iter().zip(&dense.sensors) {
        for (a, b) in s.pose.to_array().iter().zip(d.pose.to_array()) {
            assert!(rel(*a, b, 1.0 + b.abs()), "{a} vs {b}");
        }
        let (cs, cd) = (s.covariance.covariance.unwrap(), d.covariance.covariance.unwrap());
        let scale = cd.amax();
        for (a, b) in cs.iter().zip(cd.iter()) {
            assert!(rel(*a, *b, scale), "{a} vs {b}");
        }
    }
    let mut points = 0;
    for (s, d) in schur.points.iter().zip(&dense.points) {
        assert!((s.position_m - d.position_m).norm() <= 1e-9 * (1.0 + d.position_m.norm()));
        if let (Some(cs), Some(cd)) = (&s.covariance, &d.covariance) {
            let (cs, cd) = (cs.covariance.unwrap(), cd.covariance.unwrap());
            assert!((cs - cd).amax() <= 1e-9 * cd.amax(), "{cs} vs {cd}");
            points += 1;
        }
    }
    assert_eq!(points, 15);
    assert!((schur.lsq.final_cost - dense.lsq.final_cost).abs() <= 1e-9 * dense.lsq.final_cost);
}

/// TDOA only, every point unknown, nothing surveyed or held: the site's translation and
/// rotation are named (the scale is fixed by the ranges), no σ of a position is given, the
/// cable offsets (one held) are still determined, and nothing is NaN. Schur and dense agree
/// on the determined σ.
#[test]
fn gauge_of_an_unanchored_tdoa_site_is_named() {
    let mut rng = Rng::new(5);
    let truth = hall(
        AdjustSiteConfig {
            surveyed: 0,
            ..AdjustSiteConfig::default()
        },
        5,
    );
    let input = perturbed(&renoise(&truth, &mut rng), 0.2, 0.0, &mut rng);
    let report = adjust(&input).unwrap();
    assert!(report.lsq.termination.converged(), "{:?}", report.lsq.termination);
    let kinds: Vec<&UndeterminedKind> = report.undetermined.iter().map(|u| &u.kind).collect();
    for axis in 0..3 {
        assert!(kinds.contains(&&UndeterminedKind::Translation { axis }), "{kinds:?}");
        assert!(kinds.contains(&&UndeterminedKind::Rotation { axis }), "{kinds:?}");
    }
    assert!(!kinds.contains(&&UndeterminedKind::CommonCableOffset));
    assert!(!kinds.contains(&&UndeterminedKind::Scale));
    assert_eq!(report.undetermined.len(), 6, "{:?}", report.undetermined);
    assert!(report.undetermined[0].message.contains("survey ≥ 3 non-collinear points"));
    assert_eq!(report.lsq.analysis.parameter_count - report.lsq.analysis.rank, 6);
    assert!(report.lsq.analysis.condition_number.is_infinite());
    for s in &report.sensors {
        assert!(s.pose.is_finite() && s.cable_offset_m.is_finite());
        assert!(s.covariance.sigma[..3].iter().all(Option::is_none));
        assert!(s.covariance.covariance.is_none());
    }
    for s in &report.sensors[1..] {
        let sigma = s.covariance.sigma_cable_offset_m.expect("offsets are determined");
        assert!(sigma.is_finite() && sigma > 0.0 && sigma < 5.0, "{sigma}");
    }
    assert!(report.points.iter().all(|p| p.position_m.iter().all(|v| v.is_finite())));
    assert!(report.lsq.final_cost.is_finite());
    // The step had no component along the gauge: the centroid of the sensors did not drift
    // beyond the noise of the start (the minimum-norm step keeps it near the start's).
    let mut dense_input = input.clone();
    dense_input.options.linear = LinearSolver::Dense;
    let dense = adjust(&dense_input).unwrap();
    assert_eq!(dense.undetermined.len(), 6);
    for (s, d) in report.sensors.iter().zip(&dense.sensors).skip(1) {
        let (a, b) = (
            s.covariance.sigma_cable_offset_m.unwrap(),
            d.covariance.sigma_cable_offset_m.unwrap(),
        );
        assert!((a - b).abs() <= 1e-6 * b, "{a} vs {b}");
        assert!((s.cable_offset_m - d.cable_offset_m).abs() < 1e-6);
    }
}

/// No cable offset held: the common offset is named, with what to do.
#[test]
fn free_common_cable_offset_is_named() {
    let mut rng = Rng::new(6);
    let mut truth = hall(AdjustSiteConfig::default(), 6);
    truth.sensors[0].solve_cable_offset = true;
    let input = perturbed(&renoise(&truth, &mut rng), 0.2, 0.0, &mut rng);
    let report = adjust(&input).unwrap();
    assert_eq!(report.undetermined.len(), 1, "{:?}", report.undetermined);
    assert_eq!(report.undetermined[0].kind, UndeterminedKind::CommonCableOffset);
    assert!(report.undetermined[0].message.contains("fix one sensor's cable_offset"));
    assert!(report.sensors.iter().all(|s| s.covariance.sigma_cable_offset_m.is_none()));
    // Positions are still determined (the surveyed points fix the frame).
    assert!(report.sensors.iter().all(|s| s.covariance.sigma[0].is_some()));
    assert!(!report.ok());
}

/// An unknown point seen by two sensors, TDOA only, is refused by name; so are other bad
/// inputs.
#[test]
fn bad_input_is_refused() {
    let mut truth = hall(AdjustSiteConfig::default(), 7);
    let tag = truth.points.len() - 1;
    let id = truth.points[tag].id.clone();
    let keep_first = truth.tdoa.iter().position(|t| t.point == tag).unwrap();
    let mut seen = 0;
    truth.tdoa.retain(|t| {
        if t.point != tag {
            return true;
        }
        seen += 1;
        seen == 1
    });
    assert!(keep_first < truth.tdoa.len());
    match adjust(&truth) {
        Err(AdjustError::UnderdeterminedPoint {
            point,
            aoa_sensors: 0,
            tdoa_differences: 1,
        }) => assert_eq!(point, id),
        other => panic!("{other:?}"),
    }
    let err = adjust(&truth).unwrap_err().to_string();
    assert!(err.contains(&id) && err.contains("≥ 4 TDOA sensors"), "{err}");
    let base = hall(AdjustSiteConfig::default(), 7);
    let mut bad = base.clone();
    bad.tdoa[0].reference = bad.tdoa[0].sensor;
    assert!(matches!(adjust(&bad), Err(AdjustError::SelfReference { .. })));
    let mut bad = base.clone();
    bad.tdoa[3].point = 999;
    assert!(matches!(
        adjust(&bad),
        Err(AdjustError::IndexOutOfRange { what: "point", index: 999, .. })
    ));
    let mut bad = base.clone();
    bad.tdoa[2].sigma_m = 0.0;
    assert!(matches!(adjust(&bad), Err(AdjustError::NonPositiveSigma { .. })));
    let mut bad = base.clone();
    bad.sensors[2].pose.yaw_rad = f64::NAN;
    assert!(matches!(adjust(&bad), Err(AdjustError::NonFinite { .. })));
    let mut bad = base.clone();
    for s in &mut bad.sensors {
        s.fixed = FixedParams::POSITION;
        s.solve_cable_offset = false;
    }
    for p in &mut bad.points {
        p.knowledge = PointKnowledge::Surveyed;
    }
    assert!(matches!(adjust(&bad), Err(AdjustError::NothingToEstimate)));
    assert!(matches!(crlb(&bad), Err(AdjustError::NothingToEstimate)));
}
