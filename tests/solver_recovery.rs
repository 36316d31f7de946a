//! The flexible calibration recovers known poses from seeded synthetic data, reports honest
//! uncertainties, and refuses degenerate problems. Frames and angles follow CONVENTIONS.md.
#![allow(clippy::unwrap_used)] // test helpers fail loudly

mod common;

use boresight::geometry::{Pose, PoseParam};
use boresight::model::FixedParams;
use boresight::sim::Rng;
use boresight::solve::{
    Degeneracy, RejectReason, Residuals, SolverSettings, Status, Termination, solve_flexible,
};
use common::{observe, perturb, points_in_view, pose_error};

/// Random poses — yaw across ±180°, pitch from −75° to +45°, roll 0, 90° or arbitrary — solved
/// from rough starts 0.3 m / 10° off: every parameter within 4 reported σ of the truth.
#[test]
fn recovers_random_poses_within_four_sigma() {
    let settings = SolverSettings::default();
    let mut rng = Rng::new(42);
    for run in 0..60 {
        let roll_deg = match run % 3 {
            0 => 0.0,
            1 => 90.0,
            _ => rng.range(-180.0, 180.0),
        };
        let yaw_deg = if run == 7 {
            179.7
        } else if run == 8 {
            -179.9
        } else {
            rng.range(-180.0, 180.0)
        };
        let pitch_deg = if run == 9 {
            -75.0
        } else {
            rng.range(-60.0, 45.0)
        };
        let truth = Pose::from_deg(
            [
                rng.range(-5.0, 5.0),
                rng.range(-5.0, 5.0),
                rng.range(1.0, 4.0),
            ],
            yaw_deg,
            pitch_deg,
            roll_deg,
        );
        let points = points_in_view(&mut rng, &truth, 15);
        let obs = observe(&mut rng, &truth, &points, 0.002);
        let rough = perturb(&mut rng, &truth, 0.3, 10.0);
        let report = solve_flexible(&rough, FixedParams::NONE, &obs, &settings);
        assert_eq!(
            report.status(),
            Status::Ok,
            "run {run}: {:?}",
            report.termination
        );
        assert!(
            report.iterations <= 10,
            "run {run}: {} iterations",
            report.iterations
        );
        let err = pose_error(&report.pose, &truth);
        let sigma = report.sigma();
        for i in 0..6 {
            assert!(
                sigma[i] > 0.0 && sigma[i].is_finite(),
                "run {run}: σ[{i}] = {}",
                sigma[i]
            );
            assert!(
                err[i].abs() < 4.0 * sigma[i],
                "run {run} param {i}: error {} vs σ {}",
                err[i],
                sigma[i]
            );
        }
        assert_eq!(report.dof, 2 * 15 - 6);
    }
}

/// The reported σ agrees with the spread of the estimates over repeated noise draws (±20 %),
/// for both residual kinds.
#[test]
fn reported_sigma_matches_monte_carlo_spread() {
    for residuals in [Residuals::Angle, Residuals::ImagePlane] {
        let settings = SolverSettings {
            residuals,
            ..SolverSettings::default()
        };
        let mut rng = Rng::new(7);
        let truth = Pose::from_deg([0.5, 0.4, 2.3], 25.0, -15.0, 2.0);
        let points = points_in_view(&mut rng, &truth, 12);
        let runs = 600;
        let mut errors = vec![[0.0; 6]; runs];
        let mut sigma_sum = [0.0; 6];
        for e in errors.iter_mut() {
            let obs = observe(&mut rng, &truth, &points, 0.005);
            let rough = perturb(&mut rng, &truth, 0.2, 5.0);
            let report = solve_flexible(&rough, FixedParams::NONE, &obs, &settings);
            assert_eq!(report.status(), Status::Ok);
            *e = pose_error(&report.pose, &truth);
            for (s, v) in sigma_sum.iter_mut().zip(report.sigma()) {
                *s += v;
            }
        }
        for i in 0..6 {
            let mean = errors.iter().map(|e| e[i]).sum::<f64>() / runs as f64;
            let spread = (errors.iter().map(|e| (e[i] - mean).powi(2)).sum::<f64>()
                / (runs - 1) as f64)
                .sqrt();
            let reported = sigma_sum[i] / runs as f64;
            let ratio = reported / spread;
            assert!(
                (0.8..1.2).contains(&ratio),
                "{residuals:?} param {i}: reported σ {reported} vs spread {spread}"
            );
        }
    }
}

/// Fixing x y z: two points determine the orientation, with one residual degree of freedom.
#[test]
fn fixed_position_solves_orientation_from_two_points() {
    let mut rng = Rng::new(3);
    let truth = Pose::from_deg([1.0, 2.0, 2.5], -120.0, -25.0, 4.0);
    let points = points_in_view(&mut rng, &truth, 2);
    let obs = observe(&mut rng, &truth, &points, 0.001);
    let mut rough = perturb(&mut rng, &truth, 0.0, 12.0);
    rough.position_m = truth.position_m;
    let report = solve_flexible(
        &rough,
        FixedParams::POSITION,
        &obs,
        &SolverSettings::default(),
    );
    assert_eq!(report.status(), Status::Ok, "{:?}", report.termination);
    assert_eq!(report.dof, 1);
    assert_eq!(report.pose.position_m, truth.position_m);
    let err = pose_error(&report.pose, &truth);
    let sigma = report.sigma();
    assert_eq!(&sigma[..3], &[0.0; 3]);
    for (i, e) in err.iter().enumerate().skip(3) {
        assert!(e.abs() < 0.01, "param {i}: {e}");
    }
    // Without the lock, two points are too few.
    let free = solve_flexible(&rough, FixedParams::NONE, &obs, &SolverSettings::default());
    assert_eq!(free.status(), Status::TooFewPoints);
    assert_eq!(
        free.termination,
        Termination::TooFewPoints { needed: 3, have: 2 }
    );
}

/// A locked angle stays exactly at its given value (Euler-angle steps) and the rest is solved.
#[test]
fn locked_roll_stays_put() {
    let mut rng = Rng::new(11);
    let truth = Pose::from_deg([3.0, -1.0, 2.2], 75.0, -18.0, 0.0);
    let points = points_in_view(&mut rng, &truth, 8);
    let obs = observe(&mut rng, &truth, &points, 0.002);
    let mut rough = perturb(&mut rng, &truth, 0.3, 10.0);
    rough.roll_rad = 0.0;
    let fixed = FixedParams::NONE.with(PoseParam::Roll);
    let report = solve_flexible(&rough, fixed, &obs, &SolverSettings::default());
    assert_eq!(report.status(), Status::Ok);
    assert_eq!(report.pose.roll_rad, 0.0);
    assert_eq!(report.sigma()[5], 0.0);
    assert_eq!(report.dof, 16 - 5);
    let err = pose_error(&report.pose, &truth);
    let sigma = report.sigma();
    for i in 0..5 {
        assert!(
            err[i].abs() < 4.0 * sigma[i],
            "param {i}: {} vs {}",
            err[i],
            sigma[i]
        );
    }
}

/// The thesis's basin: rough starts within 1 m per axis and 30° per angle converge.
#[test]
fn converges_from_thesis_sized_rough_starts() {
    let mut rng = Rng::new(99);
    let truth = Pose::from_deg([0.42, 0.33, 1.98], 26.2, -13.5, 3.4);
    let points = common::thesis_room_points();
    for _ in 0..50 {
        let obs = observe(&mut rng, &truth, &points, 0.001);
        let rough = perturb(&mut rng, &truth, 1.0, 30.0);
        let report = solve_flexible(&rough, FixedParams::NONE, &obs, &SolverSettings::default());
        assert_eq!(
            report.status(),
            Status::Ok,
            "from {rough:?}: {:?}",
            report.termination
        );
        let err = pose_error(&report.pose, &truth);
        assert!(
            err[..3].iter().all(|e| e.abs() < 0.02) && err[3..].iter().all(|e| e.abs() < 0.01),
            "{err:?}"
        );
    }
}

/// Collinear points cannot fix a free position: reported, not returned as a good pose.
#[test]
fn collinear_points_are_ill_conditioned() {
    let truth = Pose::from_deg([0.0, 0.0, 2.3], 0.0, -20.0, 0.0);
    let line: Vec<_> = (0..6)
        .map(|i| nalgebra::Vector3::new(3.0 + i as f64, -2.0 + 0.8 * i as f64, 0.91))
        .collect();
    let mut rng = Rng::new(5);
    let obs = observe(&mut rng, &truth, &line, 0.0);
    let report = solve_flexible(&truth, FixedParams::NONE, &obs, &SolverSettings::default());
    assert_eq!(report.status(), Status::IllConditioned);
    assert_eq!(
        report.termination,
        Termination::DegenerateGeometry(Degeneracy::CollinearPoints)
    );
    // Almost collinear (1 mm off the line over 5 m): the Jacobian is near-singular.
    let mut near = line.clone();
    near[2].z += 0.002;
    near[4].y += 0.001;
    let obs = observe(&mut rng, &truth, &near, 1e-4);
    let report = solve_flexible(&truth, FixedParams::NONE, &obs, &SolverSettings::default());
    assert_eq!(
        report.status(),
        Status::IllConditioned,
        "{:?}, cond {}",
        report.termination,
        report.condition_number
    );
    // With the position known, the same points determine the orientation well.
    let report = solve_flexible(
        &truth,
        FixedParams::POSITION,
        &obs,
        &SolverSettings::default(),
    );
    assert_eq!(report.status(), Status::Ok, "{:?}", report.termination);
}

/// A point behind the rough pose is left out, then re-admitted once the solved pose sees it.
/// A rough pose facing away from every point is reported, not solved.
#[test]
fn points_behind_the_sensor_are_reported() {
    let mut rng = Rng::new(21);
    let truth = Pose::from_deg([0.0, 0.0, 2.0], 0.0, -10.0, 0.0);
    let mut points = points_in_view(&mut rng, &truth, 8);
    // A point far to the left (azimuth ≈ 80°): behind a rough pose yawed 20° to the right.
    points.push(nalgebra::Vector3::new(0.5, 3.0, 1.0));
    let obs = observe(&mut rng, &truth, &points, 0.001);
    let mut rough = truth;
    rough.yaw_rad = (-20f64).to_radians();
    let report = solve_flexible(&rough, FixedParams::NONE, &obs, &SolverSettings::default());
    assert_eq!(report.status(), Status::Ok);
    assert!(
        report.used_points.iter().any(|p| &**p == "P09"),
        "{:?}",
        report.used_points
    );
    assert!(report.rejected_points.is_empty());

    let mut away = truth;
    away.yaw_rad = std::f64::consts::PI;
    let report = solve_flexible(&away, FixedParams::NONE, &obs, &SolverSettings::default());
    assert_eq!(report.status(), Status::TooFewPoints);
    assert!(matches!(
        report.termination,
        Termination::PointBehindSensor { .. }
    ));
    assert!(
        report
            .rejected_points
            .iter()
            .all(|p| p.reason == RejectReason::BehindSensor)
    );
    assert!(report.pose.is_finite());
    assert!(!report.termination.explain().is_empty());
}

/// Exact data: the pose comes back exactly and the cost goes to round-off.
#[test]
fn exact_data_gives_exact_pose() {
    let mut rng = Rng::new(8);
    let truth = Pose::from_deg([2.0, 1.0, 2.4], -60.0, -30.0, 10.0);
    let points = points_in_view(&mut rng, &truth, 6);
    let obs = observe(&mut rng, &truth, &points, 0.0);
    let rough = perturb(&mut rng, &truth, 0.5, 15.0);
    let report = solve_flexible(&rough, FixedParams::NONE, &obs, &SolverSettings::default());
    assert_eq!(report.status(), Status::Ok);
    let err = pose_error(&report.pose, &truth);
    assert!(err.iter().all(|e| e.abs() < 1e-8), "{err:?}");
    assert!(*report.cost_history.last().unwrap() < 1e-20);
}
