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

use boresight::adjust::{AdjustError, PointKnowledge, SiteInput, UndeterminedKind, adjust, crlb};
use boresight::geometry::{Aoa, PoseParam, log_so3};
use boresight::lsq::LinearSolver;
use boresight::model::FixedParams;
use boresight::sim::{AdjustSiteConfig, Rng, adjust_input, perturbed};
use boresight::stats::quantile;
use nalgebra::{Matrix3, Vector3};

const SQRT_CHI2_3_95: f64 = 2.795_483_482_915_108;

/// New measurement noise on the same true geometry (the input's start values are the truth).
fn renoise(truth: &SiteInput, rng: &mut Rng) -> SiteInput {
    let mut out = truth.clone();
    for t in &mut out.aoa {
        let s = &truth.sensors[t.sensor];
        let a =
            Aoa::from_point_in_sensor(&s.pose.point_in_sensor(&truth.points[t.point].position_m))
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
    adjust_input(&config, &mut Rng::new(seed))
}

/// The hall with its four surveyed points where a surveyor would put them: near the corners,
/// alternately 0.3 m and 2 m high (the measurements regenerated for them).
fn hall_surveyed_at_corners(config: AdjustSiteConfig, seed: u64) -> SiteInput {
    let mut truth = hall(config, seed);
    let corners = [
        (1.0, 1.0, 0.3),
        (19.0, 1.5, 2.0),
        (18.5, 11.0, 0.3),
        (1.5, 11.0, 2.0),
    ];
    for (p, (x, y, z)) in truth.points.iter_mut().zip(corners) {
        assert_eq!(p.knowledge, PointKnowledge::Surveyed);
        p.position_m = Vector3::new(x, y, z);
    }
    renoise(&truth, &mut Rng::new(seed + 1000))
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
    assert!(
        schur.ok() && dense.ok(),
        "{:?} {:?}",
        schur.lsq.termination,
        schur.undetermined
    );
    assert_eq!(schur.lsq.iterations, dense.lsq.iterations);
    assert_eq!(schur.lsq.analysis.rank, dense.lsq.analysis.rank);
    let rel = |a: f64, b: f64, scale: f64| (a - b).abs() <= 1e-9 * scale;
    for (s, d) in schur.sensors.iter().zip(&dense.sensors) {
        for (a, b) in s.pose.to_array().iter().zip(d.pose.to_array()) {
            assert!(rel(*a, b, 1.0 + b.abs()), "{a} vs {b}");
        }
        let (cs, cd) = (
            s.covariance.covariance.unwrap(),
            d.covariance.covariance.unwrap(),
        );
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
    assert!(
        report.lsq.termination.converged(),
        "{:?}",
        report.lsq.termination
    );
    let kinds: Vec<&UndeterminedKind> = report.undetermined.iter().map(|u| &u.kind).collect();
    for axis in 0..3 {
        assert!(
            kinds.contains(&&UndeterminedKind::Translation { axis }),
            "{kinds:?}"
        );
        assert!(
            kinds.contains(&&UndeterminedKind::Rotation { axis }),
            "{kinds:?}"
        );
    }
    assert!(!kinds.contains(&&UndeterminedKind::CommonCableOffset));
    assert!(!kinds.contains(&&UndeterminedKind::Scale));
    assert_eq!(report.undetermined.len(), 6, "{:?}", report.undetermined);
    assert!(
        report.undetermined[0]
            .message
            .contains("survey ≥ 3 non-collinear points")
    );
    assert_eq!(
        report.lsq.analysis.parameter_count - report.lsq.analysis.rank,
        6
    );
    assert!(report.lsq.analysis.condition_number.is_infinite());
    for s in &report.sensors {
        assert!(s.pose.is_finite() && s.cable_offset_m.is_finite());
        assert!(s.covariance.sigma[..3].iter().all(Option::is_none));
        assert!(s.covariance.covariance.is_none());
    }
    for s in &report.sensors[1..] {
        let sigma = s
            .covariance
            .sigma_cable_offset_m
            .expect("offsets are determined");
        assert!(sigma.is_finite() && sigma > 0.0 && sigma < 5.0, "{sigma}");
    }
    assert!(
        report
            .points
            .iter()
            .all(|p| p.position_m.iter().all(|v| v.is_finite()))
    );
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
    assert_eq!(
        report.undetermined[0].kind,
        UndeterminedKind::CommonCableOffset
    );
    assert!(
        report.undetermined[0]
            .message
            .contains("fix one sensor's cable_offset")
    );
    assert!(
        report
            .sensors
            .iter()
            .all(|s| s.covariance.sigma_cable_offset_m.is_none())
    );
    // Positions are still determined (the surveyed points fix the frame).
    assert!(
        report
            .sensors
            .iter()
            .all(|s| s.covariance.sigma[0].is_some())
    );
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
    assert!(
        err.contains(&id) && err.contains("≥ 4 TDOA sensors"),
        "{err}"
    );
    let base = hall(AdjustSiteConfig::default(), 7);
    let mut bad = base.clone();
    bad.tdoa[0].reference = bad.tdoa[0].sensor;
    assert!(matches!(
        adjust(&bad),
        Err(AdjustError::SelfReference { .. })
    ));
    let mut bad = base.clone();
    bad.tdoa[3].point = 999;
    assert!(matches!(
        adjust(&bad),
        Err(AdjustError::IndexOutOfRange {
            what: "point",
            index: 999,
            ..
        })
    ));
    let mut bad = base.clone();
    bad.tdoa[2].sigma_m = 0.0;
    assert!(matches!(
        adjust(&bad),
        Err(AdjustError::NonPositiveSigma { .. })
    ));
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

/// Normalised errors of a Monte Carlo run set.
#[derive(Default)]
struct Mc {
    /// Per run and solved sensor: Mahalanobis norm of the position error.
    position: Vec<f64>,
    /// Per run and solved offset: |e| / σ.
    offset: Vec<f64>,
    /// Per run and solved orientation: Mahalanobis norm of the Euler-angle error.
    orientation: Vec<f64>,
    /// Per run and unknown point: Mahalanobis norm of its error.
    point: Vec<f64>,
    /// Per run: RMS sensor position error (m) and RMS orientation error angle (rad).
    rms_position_m: Vec<f64>,
    rms_orientation_rad: Vec<f64>,
    /// Per converged run (also at a wrong minimum): RMS sensor position error (m).
    rms_all_m: Vec<f64>,
    /// Runs that did not converge to a correct answer.
    failed: usize,
}

impl Mc {
    fn ratio(v: &[f64], bound: f64) -> f64 {
        q95(v.to_vec()) / bound
    }
    fn mean(v: &[f64]) -> f64 {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// `runs` adjustments of `truth` with fresh noise from rough starts, compared with the CRLB.
fn monte_carlo(
    truth: &SiteInput,
    runs: usize,
    offset_m: f64,
    angle_rad: f64,
    seed: u64,
    huber_k: Option<f64>,
    outliers: Option<(f64, f64, f64)>,
) -> Mc {
    let bound = crlb(truth).unwrap();
    let mut rng = Rng::new(seed);
    let mut mc = Mc::default();
    for _ in 0..runs {
        let mut noisy = renoise(truth, &mut rng);
        if let Some((share, lo, hi)) = outliers {
            for t in &mut noisy.tdoa {
                if rng.uniform() < share {
                    t.tdoa_m += rng.range(lo, hi);
                }
            }
        }
        let mut input = perturbed(&noisy, offset_m, angle_rad, &mut rng);
        input.options.huber_k = huber_k;
        // The pseudorange hall converges linearly in its weak directions (σ of a sensor's z
        // and cable offset 0.3–0.6 m): up to ~200 Gauss-Newton steps.
        input.options.max_iterations = 400;
        let report = adjust(&input).unwrap();
        // A converged run at the right minimum: every sensor within 8 of its CRLB
        // Mahalanobis norm (χ₃ > 8 has probability 10⁻¹³).
        let wrong = report
            .sensors
            .iter()
            .zip(&truth.sensors)
            .enumerate()
            .any(|(i, (r, t))| {
                bound.sensors[i].sigma[0].is_some()
                    && maha(
                        &(r.pose.position_m - t.pose.position_m),
                        &position_cov(&bound.sensors[i]),
                    ) > 8.0
            });
        if !report.lsq.termination.converged() {
            mc.failed += 1;
            continue;
        }
        let rms = (report
            .sensors
            .iter()
            .zip(&truth.sensors)
            .map(|(r, t)| (r.pose.position_m - t.pose.position_m).norm_squared())
            .sum::<f64>()
            / truth.sensors.len() as f64)
            .sqrt();
        mc.rms_all_m.push(rms);
        if wrong {
            mc.failed += 1;
            continue;
        }
        let (mut sp, mut so, mut n) = (0.0, 0.0, 0.0);
        for (i, (r, t)) in report.sensors.iter().zip(&truth.sensors).enumerate() {
            let b = &bound.sensors[i];
            let e = r.pose.position_m - t.pose.position_m;
            sp += e.norm_squared();
            n += 1.0;
            if b.sigma[0].is_some() {
                mc.position.push(maha(&e, &position_cov(b)));
            }
            if let Some(s) = b.sigma_cable_offset_m {
                mc.offset
                    .push((r.cable_offset_m - t.cable_offset_m).abs() / s);
            }
            if b.sigma[3].is_some() {
                let c = b.covariance.unwrap().fixed_view::<3, 3>(3, 3).into_owned();
                let (a, tp) = (r.pose.to_array(), t.pose.to_array());
                let e = Vector3::new(
                    boresight::geometry::wrap_angle_rad(a[3] - tp[3]),
                    a[4] - tp[4],
                    boresight::geometry::wrap_angle_rad(a[5] - tp[5]),
                );
                mc.orientation.push(maha(&e, &c));
                let rel = t.pose.world_from_sensor_rotation().transpose()
                    * r.pose.world_from_sensor_rotation();
                so += log_so3(&rel).norm_squared();
            }
        }
        mc.rms_position_m.push((sp / n).sqrt());
        mc.rms_orientation_rad.push((so / n).sqrt());
        for (j, (r, t)) in report.points.iter().zip(&truth.points).enumerate() {
            if let Some(Some(c)) = bound
                .points
                .get(j)
                .map(|c| c.as_ref().and_then(|c| c.covariance))
            {
                mc.point.push(maha(&(r.position_m - t.position_m), &c));
            }
        }
    }
    mc
}

/// Thesis 5.1 pseudorange self-calibration: 6 sensors near the ceiling of a 20 × 12 × 4 m
/// hall, 40 unknown tag positions + 4 surveyed points, TDOA σ = 5 cm, unknown sensor
/// positions and cable offsets (S1's held), starts 0.5 m off; 120 runs. The four surveyed
/// points are near the hall's corners; even so the geometry is weak (CRLB σ of a sensor's x/y
/// 0.1–0.26 m, of a cable offset 0.2–0.45 m), and in it the estimator is not fully efficient:
/// measured (seed 21) position ratio 1.09, cable-offset ratio 1.29, no failed run. The same
/// site at σ = 1 cm (`pseudorange_is_efficient_at_small_noise`) is at the bound, so the
/// excess is the model's nonlinearity, not a wrong bound.
#[test]
fn pseudorange_self_calibration_attains_the_crlb() {
    let truth = hall_surveyed_at_corners(AdjustSiteConfig::default(), 21);
    let mc = monte_carlo(&truth, 120, 0.5, 0.0, 21, None, None);
    let pos = Mc::ratio(&mc.position, SQRT_CHI2_3_95);
    let off = Mc::ratio(&mc.offset, 1.959_964);
    eprintln!(
        "pseudorange: position ratio {pos:.3}, offset ratio {off:.3}, failed {}, rms position {:.4} m",
        mc.failed,
        Mc::mean(&mc.rms_position_m)
    );
    assert_eq!(mc.failed, 0);
    assert_eq!(mc.position.len(), 120 * 6);
    assert_eq!(mc.offset.len(), 120 * 5);
    assert!((0.8..=1.3).contains(&pos), "{pos}");
    assert!((0.8..=1.3).contains(&off), "{off}");
}

/// Convergence of the pseudorange self-calibration from rough sensor and tag positions off by
/// 0.5 / 1 / 2 / 5 m (random directions, cable offsets started at 0), 40 runs each: the share
/// converging to the right minimum (every sensor within Mahalanobis 8 of the truth).
/// Measured (seed 22): 100 %, 95 %, 87.5 %, 52.5 %; median 12.5 iterations from 0.5 m (up to
/// ~200 in the slowest runs: Gauss-Newton converges linearly along the weak directions).
#[test]
fn pseudorange_convergence_from_rough_positions() {
    let truth = hall_surveyed_at_corners(AdjustSiteConfig::default(), 21);
    let mut rates = Vec::new();
    for offset in [0.5, 1.0, 2.0, 5.0] {
        let mc = monte_carlo(&truth, 40, offset, 0.0, 22, None, None);
        rates.push(1.0 - mc.failed as f64 / 40.0);
    }
    let its = |offset: f64| {
        let mut rng = Rng::new(27);
        let mut v: Vec<f64> = (0..20)
            .map(|_| {
                let mut input = perturbed(&renoise(&truth, &mut rng), offset, 0.0, &mut rng);
                input.options.max_iterations = 400;
                adjust(&input).unwrap().lsq.iterations as f64
            })
            .collect();
        quantile(&mut v, 0.5).unwrap()
    };
    let median = its(0.5);
    eprintln!("convergence rates at 0.5/1/2/5 m: {rates:?}, median iterations at 0.5 m {median}");
    assert_eq!(rates[0], 1.0);
    assert!(
        rates[1] >= 0.85 && rates[2] >= 0.75 && rates[3] >= 0.35,
        "{rates:?}"
    );
    // Far starts fail more often (the test can tell).
    assert!(rates[3] < rates[0]);
    assert!(median <= 30.0, "{median}");
}

/// The Ubisense LE method: sensor and point positions known, only the cable offsets
/// estimated (a linear problem) from TDOA at 20 surveyed points; 200 runs.
/// Measured (seed 23): ratio 1.005.
#[test]
fn cable_offsets_at_known_points_attain_the_crlb() {
    let mut truth = hall(
        AdjustSiteConfig {
            tags: 0,
            surveyed: 20,
            ..AdjustSiteConfig::default()
        },
        23,
    );
    for s in &mut truth.sensors {
        s.fixed = FixedParams::POSITION;
    }
    let mc = monte_carlo(&truth, 200, 0.0, 0.0, 23, None, None);
    let off = Mc::ratio(&mc.offset, 1.959_964);
    let bound = crlb(&truth).unwrap();
    eprintln!(
        "cable offsets: ratio {off:.3}, failed {}, crlb σ {:?}",
        mc.failed,
        bound
            .sensors
            .iter()
            .map(|s| s.sigma_cable_offset_m)
            .collect::<Vec<_>>()
    );
    assert_eq!(mc.failed, 0);
    assert_eq!(mc.offset.len(), 200 * 5);
    assert!(mc.position.is_empty());
    assert!((0.8..=1.3).contains(&off), "{off}");
}

fn walked_tag(seed: u64, tdoa: bool) -> SiteInput {
    hall(
        AdjustSiteConfig {
            aoa_sigma_rad: Some(0.01),
            tdoa_sigma_m: tdoa.then_some(0.05),
            ..AdjustSiteConfig::default()
        },
        seed,
    )
}

/// Joint AOA adjustment with a walked tag: 40 unsurveyed tag positions, 4 surveyed points
/// for the gauge, AOA σ = 0.01 rad; all six pose parameters of every sensor free, starts
/// 0.3 m and 3° off; 100 runs.
/// Measured (seed 24): position ratio 0.997, orientation 1.039, tag positions 0.988.
#[test]
fn walked_tag_aoa_adjustment_attains_the_crlb() {
    let truth = walked_tag(24, false);
    let mc = monte_carlo(&truth, 100, 0.3, 0.05, 24, None, None);
    let pos = Mc::ratio(&mc.position, SQRT_CHI2_3_95);
    let rot = Mc::ratio(&mc.orientation, SQRT_CHI2_3_95);
    let pts = Mc::ratio(&mc.point, SQRT_CHI2_3_95);
    eprintln!(
        "walked tag: position {pos:.3}, orientation {rot:.3}, points {pts:.3}, failed {}",
        mc.failed
    );
    assert_eq!(mc.failed, 0);
    assert_eq!(mc.orientation.len(), 600);
    assert_eq!(mc.point.len(), 4000);
    for r in [pos, rot, pts] {
        assert!((0.8..=1.3).contains(&r), "{r}");
    }
}

/// The hybrid one-step fit (TDOA + AOA at the same data) determines orientations at least as
/// well as AOA alone: in the CRLB (information only adds) and in the Monte Carlo RMS
/// orientation error.
/// Measured (seed 25, 60 runs each): orientation RMS 0.663° hybrid vs 0.747° AOA-only,
/// position RMS 0.086 m vs 0.118 m.
#[test]
fn hybrid_orientation_is_no_worse_than_aoa_only() {
    let hybrid = walked_tag(25, true);
    let mut aoa_only = hybrid.clone();
    aoa_only.tdoa.clear();
    for s in &mut aoa_only.sensors {
        s.solve_cable_offset = false;
        s.cable_offset_m = 0.0;
    }
    let (bh, ba) = (crlb(&hybrid).unwrap(), crlb(&aoa_only).unwrap());
    let trace = |c: &boresight::adjust::SensorCovariance| {
        let m = c.covariance.unwrap();
        m[(3, 3)] + m[(4, 4)] + m[(5, 5)]
    };
    for (h, a) in bh.sensors.iter().zip(&ba.sensors) {
        assert!(
            trace(h) <= trace(a) * (1.0 + 1e-9),
            "{} > {}",
            trace(h),
            trace(a)
        );
    }
    let mh = monte_carlo(&hybrid, 60, 0.3, 0.05, 25, None, None);
    let ma = monte_carlo(&aoa_only, 60, 0.3, 0.05, 25, None, None);
    let (rh, ra) = (
        Mc::mean(&mh.rms_orientation_rad),
        Mc::mean(&ma.rms_orientation_rad),
    );
    let (ph, pa) = (Mc::mean(&mh.rms_position_m), Mc::mean(&ma.rms_position_m));
    eprintln!(
        "hybrid: orientation rms {:.4}° vs AOA-only {:.4}°, position {ph:.4} vs {pa:.4} m, failed {} {}",
        rh.to_degrees(),
        ra.to_degrees(),
        mh.failed,
        ma.failed
    );
    assert_eq!(mh.failed + ma.failed, 0);
    assert!(rh <= ra, "{rh} > {ra}");
}

/// 5 % NLOS outliers (+0.5–3 m on TDOA) in the hybrid walked-tag data (AOA σ 0.01 rad, TDOA
/// σ 5 cm): Huber (k = 1.5 σ) keeps the RMS sensor position error within 1.5× of the clean
/// run; plain least squares does not. (TDOA alone in the six-sensor hall has too little
/// redundancy — 2 per tag — for any robust loss to see the outliers.)
/// Measured (seed 26, 40 runs): clean 0.100 m, Huber 0.096 m, plain 0.343 m.
#[test]
fn huber_resists_nlos_outliers() {
    let truth = walked_tag(26, true);
    let clean = monte_carlo(&truth, 40, 0.3, 0.05, 26, None, None);
    let huber = monte_carlo(&truth, 40, 0.3, 0.05, 26, Some(1.5), Some((0.05, 0.5, 3.0)));
    let plain = monte_carlo(&truth, 40, 0.3, 0.05, 26, None, Some((0.05, 0.5, 3.0)));
    let (c, h, p) = (
        Mc::mean(&clean.rms_all_m),
        Mc::mean(&huber.rms_all_m),
        Mc::mean(&plain.rms_all_m),
    );
    eprintln!(
        "nlos: clean {c:.4} m, huber {h:.4} m, plain {p:.4} m, failed {} {} {}",
        clean.failed, huber.failed, plain.failed
    );
    assert_eq!(clean.rms_all_m.len(), 40);
    assert_eq!(huber.rms_all_m.len(), 40);
    assert!(h <= 1.5 * c, "{h} vs {c}");
    assert!(p > 2.0 * c, "{p} vs {c}");
}

/// The pseudorange hall at σ = 1 cm: the estimator attains the bound (ratios near 1), so the
/// excess at 5 cm is nonlinearity.
/// Measured (seed 28, 100 runs): position ratio 0.985, cable-offset ratio 1.064.
#[test]
fn pseudorange_is_efficient_at_small_noise() {
    let truth = hall_surveyed_at_corners(
        AdjustSiteConfig {
            tdoa_sigma_m: Some(0.01),
            ..AdjustSiteConfig::default()
        },
        21,
    );
    let mc = monte_carlo(&truth, 100, 0.3, 0.0, 28, None, None);
    let pos = Mc::ratio(&mc.position, SQRT_CHI2_3_95);
    let off = Mc::ratio(&mc.offset, 1.959_964);
    eprintln!(
        "pseudorange 1 cm: position ratio {pos:.3}, offset ratio {off:.3}, failed {}",
        mc.failed
    );
    assert_eq!(mc.failed, 0);
    assert!((0.85..=1.15).contains(&pos), "{pos}");
    assert!((0.85..=1.15).contains(&off), "{off}");
}

/// A sensor whose orientation is to be solved but that has no AOA terms: its rotation is
/// named as an undetermined combination of its own parameters.
#[test]
fn an_orientation_without_aoa_is_named() {
    let mut rng = Rng::new(8);
    let mut truth = hall(AdjustSiteConfig::default(), 8);
    truth.sensors[2].solve_orientation = true;
    let input = perturbed(&renoise(&truth, &mut rng), 0.1, 0.0, &mut rng);
    let report = adjust(&input).unwrap();
    assert_eq!(report.undetermined.len(), 3, "{:?}", report.undetermined);
    for u in &report.undetermined {
        let UndeterminedKind::Other { parameters } = &u.kind else {
            panic!("{u:?}");
        };
        assert!(
            parameters
                .iter()
                .all(|p| p.starts_with("sensor S3 rotation")),
            "{parameters:?}"
        );
    }
    assert!(
        report.sensors[2].covariance.sigma[3..]
            .iter()
            .all(Option::is_none)
    );
    assert!(report.sensors[2].covariance.sigma[0].is_some());
    assert!(report.sensors[1].covariance.covariance.is_some());
}
