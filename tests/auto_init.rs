//! Automatic pose initialisation (`solve::init`): P3P, rotation from a known position, the
//! robust hypothesis search, and its errors, on seeded random geometries with bearings all
//! over the sphere (behind the sensor, beyond ±90° azimuth, near the poles).
#![allow(clippy::unwrap_used)] // test helpers fail loudly

use boresight::geometry::{Aoa, Pose, exp_so3, log_so3};
use boresight::model::FixedParams;
use boresight::sim::{Rng, thesis_scenario};
use boresight::solve::init::{
    BearingPair, InitError, InitSettings, initialise, p3p, rotation_from_known_position,
};
use boresight::solve::{Observation, SolverSettings, Status, solve_flexible};
use nalgebra::{DMatrix, Matrix3, Vector3};

fn random_unit(rng: &mut Rng) -> Vector3<f64> {
    loop {
        let v = Vector3::new(rng.normal(), rng.normal(), rng.normal());
        if v.norm() > 1e-3 {
            return v.normalize();
        }
    }
}

/// A uniformly random rotation (axis uniform, angle spread over [0, π)).
fn random_rotation(rng: &mut Rng) -> Matrix3<f64> {
    exp_so3(&(random_unit(rng) * rng.range(0.0, std::f64::consts::PI)))
}

/// A random sensor pose in a 10 m room and `n` points all around it, 1.5–10 m away, in every
/// direction of the sensor frame.
fn random_scene(rng: &mut Rng, n: usize) -> (Matrix3<f64>, Vector3<f64>, Vec<Vector3<f64>>) {
    let r = random_rotation(rng);
    let p = Vector3::new(
        rng.range(0.0, 10.0),
        rng.range(0.0, 10.0),
        rng.range(0.0, 3.0),
    );
    let points = (0..n)
        .map(|_| r * (random_unit(rng) * rng.range(1.5, 10.0)) + p)
        .collect();
    (r, p, points)
}

/// The exact bearing of `q` from `(r, p)`.
fn bearing(r: &Matrix3<f64>, p: &Vector3<f64>, q: &Vector3<f64>) -> Vector3<f64> {
    (r.transpose() * (q - p)).normalize()
}

/// `b` turned by an isotropic random angle error of `sigma` per tangent axis.
fn noisy(rng: &mut Rng, b: &Vector3<f64>, sigma: f64) -> Vector3<f64> {
    let helper = if b.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let t1 = b.cross(&helper).normalize();
    let t2 = b.cross(&t1);
    (b + (t1 * rng.normal() + t2 * rng.normal()) * sigma).normalize()
}

fn pairs_of(bearings: &[Vector3<f64>], points: &[Vector3<f64>]) -> Vec<BearingPair> {
    bearings
        .iter()
        .zip(points)
        .enumerate()
        .map(|(i, (b, q))| BearingPair::new(format!("P{i:02}"), *q, *b))
        .collect()
}

/// The rotation vector `ω` with `Exp([ω]×) = R`, accurate for small angles (nalgebra's goes
/// through `acos` of the trace, which bottoms out at √(2ε) ≈ 2 · 10⁻⁸ rad).
fn log_rotation(r: &Matrix3<f64>) -> Vector3<f64> {
    let w = 0.5
        * Vector3::new(
            r[(2, 1)] - r[(1, 2)],
            r[(0, 2)] - r[(2, 0)],
            r[(1, 0)] - r[(0, 1)],
        );
    let (s, c) = (w.norm(), 0.5 * (r.trace() - 1.0));
    let theta = s.atan2(c);
    if s < 1e-300 {
        w
    } else if theta > 3.0 {
        log_so3(r)
    } else {
        w * (theta / s)
    }
}

fn rotation_angle(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    log_rotation(&(a.transpose() * b)).norm()
}

/// The squared Mahalanobis distance of the estimate `(r_est, p_est)` from the truth under the
/// least-squares covariance `σ² (JᵀJ)⁻¹` of the bearing errors of `points` (J by central
/// differences of the tangent-plane residuals at the truth, in the solver's parametrisation
/// `p + δp`, `R Exp([δω]×)`; position omitted when `rotation_only`). For a maximum-likelihood
/// estimate this is χ² with 6 (3) degrees of freedom: 99.999 % below 33.1 (25.9).
fn mahalanobis2(
    truth: (&Matrix3<f64>, &Vector3<f64>),
    estimate: (&Matrix3<f64>, &Vector3<f64>),
    points: &[Vector3<f64>],
    sigma: f64,
    rotation_only: bool,
) -> f64 {
    let (r0, p0) = truth;
    let k0 = if rotation_only { 3 } else { 0 };
    let residuals = |d: &[f64; 6]| -> Vec<f64> {
        let p = p0 + Vector3::new(d[0], d[1], d[2]);
        let r = r0 * exp_so3(&Vector3::new(d[3], d[4], d[5]));
        let mut out = Vec::new();
        for q in points {
            let b = bearing(r0, p0, q);
            let helper = if b.x.abs() < 0.9 {
                Vector3::x()
            } else {
                Vector3::y()
            };
            let t1 = b.cross(&helper).normalize();
            let t2 = b.cross(&t1);
            let s = r.transpose() * (q - p);
            out.push(t1.dot(&s) / b.dot(&s));
            out.push(t2.dot(&s) / b.dot(&s));
        }
        out
    };
    let m = 2 * points.len();
    let k = 6 - k0;
    let mut j = DMatrix::<f64>::zeros(m, k);
    let h = 1e-6;
    for c in 0..k {
        let mut plus = [0.0; 6];
        plus[k0 + c] = h;
        let mut minus = [0.0; 6];
        minus[k0 + c] = -h;
        let (rp, rm) = (residuals(&plus), residuals(&minus));
        for row in 0..m {
            j[(row, c)] = (rp[row] - rm[row]) / (2.0 * h);
        }
    }
    let info = j.transpose() * &j / (sigma * sigma);
    let (r1, p1) = estimate;
    let dp = p1 - p0;
    let dw = log_rotation(&(r0.transpose() * r1));
    let e: Vec<f64> = [dp.x, dp.y, dp.z, dw.x, dw.y, dw.z][k0..].to_vec();
    let e = nalgebra::DVector::from_vec(e);
    (e.transpose() * info * &e)[(0, 0)]
}

/// Noise-free P3P on 600 random geometries: the true pose is among the solutions to 10⁻⁹
/// (rotation angle in rad, position in m over ~10 m), every solution reproduces all three
/// bearings to 10⁻⁹ rad with the points in front along them, and the geometries really put
/// bearings beyond ±90° azimuth and above ±60° elevation.
#[test]
fn p3p_recovers_random_poses_with_bearings_all_over_the_sphere() {
    let mut rng = Rng::new(3);
    let (mut behind, mut steep, mut checked) = (0, 0, 0);
    let (mut worst_truth, mut worst_bearing) = (0.0f64, 0.0f64);
    for trial in 0..600 {
        let (r, p, x) = random_scene(&mut rng, 3);
        // A nearly collinear triple is itself ill-posed (the rotation about its line is barely
        // observable); require a triangle whose smallest angle is ≥ 3°.
        let sin_min = (0..3)
            .map(|i| {
                let (a, b) = (x[(i + 1) % 3] - x[i], x[(i + 2) % 3] - x[i]);
                a.cross(&b).norm() / (a.norm() * b.norm())
            })
            .fold(1.0f64, f64::min);
        if sin_min < 3f64.to_radians().sin() {
            continue;
        }
        checked += 1;
        let y: [Vector3<f64>; 3] = std::array::from_fn(|i| bearing(&r, &p, &x[i]));
        for b in &y {
            let aoa = Aoa::from_point_in_sensor(b).unwrap();
            behind += usize::from(aoa.azimuth_rad.abs() > std::f64::consts::FRAC_PI_2);
            steep += usize::from(aoa.elevation_rad.abs() > 60f64.to_radians());
        }
        let sols = p3p(&y, &[x[0], x[1], x[2]]);
        assert!(
            !sols.is_empty() && sols.len() <= 4,
            "trial {trial}: {} solutions",
            sols.len()
        );
        let truth_error = sols
            .iter()
            .map(|s| rotation_angle(&s.world_from_sensor, &r).max((s.position_m - p).norm()))
            .fold(f64::INFINITY, f64::min);
        assert!(
            truth_error < 1e-9,
            "trial {trial}: truth off by {truth_error:e}"
        );
        worst_truth = worst_truth.max(truth_error);
        for s in &sols {
            let pose = s.pose();
            assert!(pose.is_finite() && pose.position_m == s.position_m);
            if pose.pitch_rad.abs() < 80f64.to_radians() {
                assert!((pose.world_from_sensor_rotation() - s.world_from_sensor).amax() < 1e-12);
            }
            for i in 0..3 {
                let seen = s.world_from_sensor.transpose() * (x[i] - s.position_m);
                assert!(
                    seen.dot(&y[i]) > 0.0,
                    "trial {trial}: a point is behind its bearing"
                );
                let angle = seen.normalize().cross(&y[i]).norm();
                worst_bearing = worst_bearing.max(angle);
                assert!(angle < 1e-9, "trial {trial}: bearing {i} off by {angle:e}");
            }
        }
    }
    eprintln!("{checked} triples: worst truth {worst_truth:e}, worst bearing {worst_bearing:e}");
    assert!(checked > 500, "{checked}");
    assert!(
        behind > 300 && steep > 100,
        "behind {behind}, steep {steep}"
    );
}

/// P3P with a sensor looking straight along ±z (pitch ±90°) and bearings exactly ±90° azimuth.
#[test]
fn p3p_handles_poles_and_right_angle_azimuths() {
    let p = Vector3::new(1.0, 2.0, 3.0);
    for pose in [
        Pose::from_deg([1.0, 2.0, 3.0], 30.0, 90.0, 0.0),
        Pose::from_deg([1.0, 2.0, 3.0], 0.0, -90.0, 45.0),
        Pose::from_deg([1.0, 2.0, 3.0], 180.0, 0.0, 180.0),
    ] {
        let r = pose.world_from_sensor_rotation();
        // Sensor-frame directions: left (+90° az), right (−90°), straight up.
        let s = [
            Vector3::new(0.0, 4.0, 0.0),
            Vector3::new(0.0, -3.0, 0.5),
            Vector3::new(0.2, 0.0, 5.0),
        ];
        let x: [Vector3<f64>; 3] = std::array::from_fn(|i| r * s[i] + p);
        let y: [Vector3<f64>; 3] = std::array::from_fn(|i| s[i].normalize());
        let sols = p3p(&y, &x);
        let best = sols
            .iter()
            .map(|c| rotation_angle(&c.world_from_sensor, &r).max((c.position_m - p).norm()))
            .fold(f64::INFINITY, f64::min);
        assert!(best < 1e-9, "{pose:?}: {best:e}");
    }
}

/// 15 points around a random sensor, 0.01 rad (0.57°) of isotropic bearing noise, defaults
/// (3.03° threshold): the best candidate is the least-squares pose — within the 99.999 %
/// χ²₆ bound of its covariance — which at these ranges (1.5–10 m) means a few cm and a
/// fraction of a degree; it uses every point and is not ambiguous.
#[test]
fn fifteen_noisy_points_give_the_pose() {
    let sigma = 0.01;
    let settings = InitSettings::default();
    let mut rng = Rng::new(15);
    let (mut worst_d2, mut worst_pos, mut worst_rot) = (0.0f64, 0.0f64, 0.0f64);
    let mut samples = (usize::MAX, 0);
    for trial in 0..100 {
        let (r, p, x) = random_scene(&mut rng, 15);
        let y: Vec<Vector3<f64>> = x
            .iter()
            .map(|q| noisy(&mut rng, &bearing(&r, &p, q), sigma))
            .collect();
        let init = initialise(&pairs_of(&y, &x), None, &settings).unwrap();
        let best = &init.best;
        assert!(!init.exhaustive && init.samples >= 1 && init.hypotheses >= 1);
        samples = (samples.0.min(init.samples), samples.1.max(init.samples));
        assert_eq!(best.inlier_count(), 15, "trial {trial}");
        assert!(
            init.ambiguity.is_none(),
            "trial {trial}: {:?}",
            init.ambiguity
        );
        let d2 = mahalanobis2(
            (&r, &p),
            (&best.world_from_sensor, &best.pose.position_m),
            &x,
            sigma,
            false,
        );
        assert!(d2 < 33.1, "trial {trial}: Mahalanobis² {d2}");
        worst_d2 = worst_d2.max(d2);
        worst_pos = worst_pos.max((best.pose.position_m - p).norm());
        worst_rot = worst_rot.max(rotation_angle(&best.world_from_sensor, &r));
        // The RMS of the inlier angle errors is the noise's (2 axes of σ, minus 6 dof of 30).
        assert!(
            best.rms_rad > 0.5 * sigma && best.rms_rad < 2.0 * sigma,
            "{}",
            best.rms_rad
        );
    }
    eprintln!(
        "worst: Mahalanobis² {worst_d2:.1}, {worst_pos:.3} m, {:.3}°; samples {samples:?}",
        worst_rot.to_degrees()
    );
    assert!(worst_pos < 0.15 && worst_rot < 1f64.to_radians());
}

/// 10 (every triple) and 20 (RANSAC) points of which 20–30 % are gross outliers (random
/// bearings): the pose is still the least-squares one of the true inliers, every true inlier is
/// found, and an outlier is only counted in when it happens to lie within the threshold at the
/// true pose too.
#[test]
fn gross_outliers_are_rejected() {
    let sigma = 0.01;
    let settings = InitSettings::default();
    let mut rng = Rng::new(77);
    for trial in 0..120 {
        let n = if trial % 2 == 0 { 10 } else { 20 };
        let outliers = if trial % 4 < 2 { n / 5 } else { (3 * n) / 10 };
        let (r, p, x) = random_scene(&mut rng, n);
        let mut y: Vec<Vector3<f64>> = x
            .iter()
            .map(|q| noisy(&mut rng, &bearing(&r, &p, q), sigma))
            .collect();
        for b in y.iter_mut().take(outliers) {
            *b = random_unit(&mut rng);
        }
        let init = initialise(&pairs_of(&y, &x), None, &settings).unwrap();
        assert_eq!(init.exhaustive, n <= 12);
        let best = &init.best;
        for i in outliers..n {
            assert!(
                best.inliers.contains(&i),
                "trial {trial}: inlier {i} missed"
            );
        }
        for &i in &best.inliers {
            if i < outliers {
                let at_truth = bearing(&r, &p, &x[i]).angle(&y[i]);
                assert!(
                    at_truth < init.threshold_rad + 0.02,
                    "trial {trial}: outlier {i} in"
                );
            }
        }
        let inlier_points: Vec<Vector3<f64>> = best.inliers.iter().map(|&i| x[i]).collect();
        let d2 = mahalanobis2(
            (&r, &p),
            (&best.world_from_sensor, &best.pose.position_m),
            &inlier_points,
            sigma,
            false,
        );
        assert!(
            d2 < 33.1,
            "trial {trial} (n {n}, {outliers} outliers): Mahalanobis² {d2}"
        );
    }
}

/// With the position known (surveyed), the rotation alone: from 2 points exactly; from noisy
/// points with 25 % outliers within the χ²₃ bound; and the plain Wahba solution agrees.
#[test]
fn rotation_only_with_known_position() {
    let sigma = 0.01;
    let settings = InitSettings::default();
    let mut rng = Rng::new(5);
    // Two exact points.
    for _ in 0..50 {
        let (r, p, x) = random_scene(&mut rng, 2);
        let y: Vec<Vector3<f64>> = x.iter().map(|q| bearing(&r, &p, q)).collect();
        let pairs = pairs_of(&y, &x);
        let init = initialise(&pairs, Some(p), &settings).unwrap();
        assert!(rotation_angle(&init.best.world_from_sensor, &r) < 1e-10);
        assert_eq!(init.best.pose.position_m, p);
        assert!(rotation_angle(&rotation_from_known_position(&pairs, &p).unwrap(), &r) < 1e-10);
    }
    for trial in 0..80 {
        let n = if trial % 2 == 0 { 8 } else { 16 };
        let outliers = n / 4;
        let (r, p, x) = random_scene(&mut rng, n);
        let mut y: Vec<Vector3<f64>> = x
            .iter()
            .map(|q| noisy(&mut rng, &bearing(&r, &p, q), sigma))
            .collect();
        for b in y.iter_mut().take(outliers) {
            *b = random_unit(&mut rng);
        }
        let init = initialise(&pairs_of(&y, &x), Some(p), &settings).unwrap();
        let best = &init.best;
        assert_eq!(best.pose.position_m, p);
        for i in outliers..n {
            assert!(
                best.inliers.contains(&i),
                "trial {trial}: inlier {i} missed"
            );
        }
        let inlier_points: Vec<Vector3<f64>> = best.inliers.iter().map(|&i| x[i]).collect();
        let d2 = mahalanobis2(
            (&r, &p),
            (&best.world_from_sensor, &p),
            &inlier_points,
            sigma,
            true,
        );
        assert!(d2 < 25.9, "trial {trial}: Mahalanobis² {d2}");
        // Wahba on the same inliers is the same least-squares rotation up to O(σ²) (chord vs
        // tangent-plane errors): 10⁻⁴ rad.
        let used: Vec<BearingPair> = best
            .inliers
            .iter()
            .map(|&i| BearingPair::new("", x[i], y[i]))
            .collect();
        let wahba = rotation_from_known_position(&used, &p).unwrap();
        let diff = rotation_angle(&wahba, &best.world_from_sensor);
        assert!(diff < 1e-4, "trial {trial}: {diff:e}");
    }
}

/// Three points have up to four exact P3P solutions, and nothing can choose between them: every
/// solution is a candidate, the truth among them, and when there are several they are
/// reported as an ambiguity.
#[test]
fn three_points_are_ambiguous() {
    let settings = InitSettings::default();
    let mut rng = Rng::new(33);
    let mut ambiguous = 0;
    for trial in 0..200 {
        let (r, p, x) = random_scene(&mut rng, 3);
        let y: Vec<Vector3<f64>> = x.iter().map(|q| bearing(&r, &p, q)).collect();
        let solutions = p3p(&[y[0], y[1], y[2]], &[x[0], x[1], x[2]]);
        let init = initialise(&pairs_of(&y, &x), None, &settings).unwrap();
        assert!(init.exhaustive && init.samples == 1 && init.hypotheses == solutions.len());
        assert_eq!(init.needed_inliers, 3);
        assert!(init.candidates.len() <= solutions.len());
        assert!(
            init.candidates
                .iter()
                .any(|c| rotation_angle(&c.world_from_sensor, &r) < 1e-8
                    && (c.pose.position_m - p).norm() < 1e-8),
            "trial {trial}: truth not among the candidates"
        );
        for c in &init.candidates {
            assert_eq!(c.inlier_count(), 3);
            assert!(c.rms_rad < 1e-8);
        }
        match &init.ambiguity {
            Some(a) => {
                ambiguous += 1;
                assert_eq!(a.rivals.len() + 1, init.candidates.len());
                assert_eq!(a.best, init.best);
            }
            None => assert_eq!(init.candidates.len(), 1, "trial {trial}"),
        }
    }
    // Two or more positive solutions are common for random triples (about a quarter of them
    // with points all around the sensor: this seed gives 56 of 200).
    eprintln!("{ambiguous} of 200 triples ambiguous");
    assert!(ambiguous > 30, "{ambiguous} of 200 ambiguous");
}

/// The thesis corner sensor from its 3-point layout (through `Observation`s): the candidates
/// are exactly the P3P solutions — here only one has all three points in front, so there is no
/// ambiguity.
#[test]
fn thesis_three_point_layout_matches_p3p() {
    let s = thesis_scenario(3);
    let obs: Vec<Observation> = s
        .points
        .iter()
        .enumerate()
        .map(|(i, q)| {
            let a = Aoa::from_point_in_sensor(&s.true_pose.point_in_sensor(q)).unwrap();
            Observation::new(format!("P{i}"), *q, a).unwrap()
        })
        .collect();
    let init = initialise(
        &BearingPair::from_observations(&obs),
        None,
        &InitSettings::default(),
    )
    .unwrap();
    let truth = s.true_pose.world_from_sensor_rotation();
    assert!(init.candidates.iter().any(|c| {
        rotation_angle(&c.world_from_sensor, &truth) < 1e-8
            && (c.pose.position_m - s.true_pose.position_m).norm() < 1e-8
    }));
    let solutions = p3p(
        &std::array::from_fn(|i| obs[i].measured.direction_in_sensor()),
        &std::array::from_fn(|i| obs[i].point_in_world),
    );
    assert_eq!(solutions.len(), 1);
    assert_eq!(init.candidates.len(), solutions.len());
    assert_eq!(init.ambiguity.is_some(), solutions.len() > 1);
}

/// The caller's path: observations of the thesis scenario (15 points, 0.01 rad) → initialise
/// → solve_flexible from the best candidate converges to the truth, with no rough pose.
#[test]
fn initial_pose_is_in_the_flexible_solvers_basin() {
    let s = thesis_scenario(15);
    let mut rng = Rng::new(8);
    let obs: Vec<Observation> = s
        .points
        .iter()
        .enumerate()
        .map(|(i, q)| {
            let t = Aoa::from_point_in_sensor(&s.true_pose.point_in_sensor(q)).unwrap();
            let a = Aoa::new(
                t.azimuth_rad + 0.01 * rng.normal(),
                t.elevation_rad + 0.01 * rng.normal(),
            );
            let mut o = Observation::new(format!("P{i:02}"), *q, a).unwrap();
            o.std_error_rad = [0.01; 2];
            o
        })
        .collect();
    let init = initialise(
        &BearingPair::from_observations(&obs),
        None,
        &InitSettings::default(),
    )
    .unwrap();
    assert_eq!(init.best.inlier_count(), 15);
    assert_eq!(init.best.inlier_points[0].as_ref(), "P00");
    let report = solve_flexible(
        &init.best.pose,
        FixedParams::NONE,
        &obs,
        &SolverSettings::default(),
    );
    assert_eq!(report.status(), Status::Ok);
    let err = (report.pose.position_m - s.true_pose.position_m).norm();
    assert!(err < 0.1, "{err}");
    // The candidate itself is already close to the solver's answer (same basin, same data).
    assert!((init.best.pose.position_m - report.pose.position_m).norm() < 0.05);
}

#[test]
fn errors() {
    let settings = InitSettings::default();
    let b = Vector3::x();
    // Too few points: 3 needed without a position, 2 with; unusable pairs do not count.
    let two = vec![
        BearingPair::new("A", Vector3::new(1.0, 0.0, 0.0), b),
        BearingPair::new("B", Vector3::new(0.0, 1.0, 0.0), Vector3::y()),
    ];
    assert_eq!(
        initialise(&two, None, &settings),
        Err(InitError::TooFewPoints { needed: 3, have: 2 })
    );
    let mut with_nan = two.clone();
    with_nan.push(BearingPair::new("C", Vector3::new(f64::NAN, 0.0, 0.0), b));
    with_nan.push(BearingPair::new(
        "D",
        Vector3::new(0.0, 0.0, 1.0),
        Vector3::zeros(),
    ));
    assert_eq!(
        initialise(&with_nan, None, &settings),
        Err(InitError::TooFewPoints { needed: 3, have: 2 })
    );
    assert_eq!(
        initialise(&two[..1], Some(Vector3::zeros()), &settings),
        Err(InitError::TooFewPoints { needed: 2, have: 1 })
    );
    // A point at the known position has no direction.
    assert_eq!(
        initialise(&two, Some(Vector3::new(1.0, 0.0, 0.0)), &settings),
        Err(InitError::TooFewPoints { needed: 2, have: 1 })
    );

    // Collinear points (from a real sensor, so the bearings are consistent).
    let pose = Pose::from_deg([0.0, 0.0, 2.0], 20.0, -10.0, 0.0);
    let r = pose.world_from_sensor_rotation();
    let line: Vec<Vector3<f64>> = (0..6)
        .map(|k| Vector3::new(2.0 + k as f64, 1.0, 0.9))
        .collect();
    let y: Vec<Vector3<f64>> = line
        .iter()
        .map(|q| bearing(&r, &pose.position_m, q))
        .collect();
    assert_eq!(
        initialise(&pairs_of(&y, &line), None, &settings),
        Err(InitError::Collinear)
    );
    // With the position known the same line fixes the rotation (it does not pass through the
    // sensor)…
    let init = initialise(&pairs_of(&y, &line), Some(pose.position_m), &settings).unwrap();
    assert!(rotation_angle(&init.best.world_from_sensor, &r) < 1e-9);
    // …but a line through the sensor does not.
    let through: Vec<Vector3<f64>> = (1..5)
        .map(|k| pose.position_m + Vector3::new(1.0, 2.0, -0.5) * k as f64)
        .collect();
    let y: Vec<Vector3<f64>> = through
        .iter()
        .map(|q| bearing(&r, &pose.position_m, q))
        .collect();
    assert_eq!(
        initialise(&pairs_of(&y, &through), Some(pose.position_m), &settings),
        Err(InitError::Collinear)
    );

    // All outliers: 15 random bearings of 15 points; no pose explains 8 of them.
    let mut rng = Rng::new(99);
    for _ in 0..10 {
        let (_, _, x) = random_scene(&mut rng, 15);
        let y: Vec<Vector3<f64>> = (0..15).map(|_| random_unit(&mut rng)).collect();
        match initialise(&pairs_of(&y, &x), None, &settings) {
            Err(InitError::NoConsensus {
                best_inliers,
                needed,
            }) => {
                assert_eq!(needed, 8);
                assert!((3..8).contains(&best_inliers), "{best_inliers}");
            }
            other => panic!("expected NoConsensus, got {other:?}"),
        }
        let known = x[0] + Vector3::new(0.3, 0.2, 0.1);
        assert!(matches!(
            initialise(&pairs_of(&y, &x), Some(known), &settings),
            Err(InitError::NoConsensus { needed: 8, .. })
        ));
    }
}

/// Garbage in never gives a NaN pose or a panic: random bearings, duplicated points, NaNs,
/// tiny and huge coordinates.
#[test]
fn never_nan_on_garbage() {
    let mut rng = Rng::new(1234);
    let settings = InitSettings::default();
    for trial in 0..300 {
        let n = 3 + trial % 10;
        let mut pairs: Vec<BearingPair> = (0..n)
            .map(|i| {
                let scale = [1e-6, 1.0, 1e6][trial % 3];
                let q = if i % 4 == 3 {
                    Vector3::new(1.0, 1.0, 1.0)
                } else {
                    Vector3::new(rng.normal(), rng.normal(), rng.normal()) * scale
                };
                BearingPair::new(format!("{i}"), q, random_unit(&mut rng))
            })
            .collect();
        if trial % 7 == 0 {
            pairs[0].bearing_in_sensor.x = f64::NAN;
        }
        let known = (trial % 2 == 0).then(|| Vector3::new(0.1, 0.2, 0.3));
        if let Ok(init) = initialise(&pairs, known, &settings) {
            for c in &init.candidates {
                assert!(c.pose.is_finite() && c.cost.is_finite() && c.rms_rad.is_finite());
                assert!(c.world_from_sensor.iter().all(|v| v.is_finite()));
            }
        }
    }
}

/// The same input and seed give the same result; another seed still finds the same pose.
#[test]
fn reproducible() {
    let mut rng = Rng::new(4);
    let (r, p, x) = random_scene(&mut rng, 25);
    let y: Vec<Vector3<f64>> = x
        .iter()
        .map(|q| noisy(&mut rng, &bearing(&r, &p, q), 0.01))
        .collect();
    let pairs = pairs_of(&y, &x);
    let settings = InitSettings::default();
    let a = initialise(&pairs, None, &settings).unwrap();
    let b = initialise(&pairs, None, &settings).unwrap();
    assert_eq!(a, b);
    let other = InitSettings {
        seed: 17,
        ..InitSettings::default()
    };
    let c = initialise(&pairs, None, &other).unwrap();
    assert!((c.best.pose.position_m - a.best.pose.position_m).norm() < 1e-6);
}
