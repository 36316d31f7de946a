//! The embedded example (the thesis's external experiment, Table 5.3) solves from the
//! installer's rough poses, and the Ubisense baselines behave as ch. 4.2.4 describes.
#![allow(clippy::unwrap_used)] // test helpers fail loudly

mod common;

use boresight::geometry::{Pose, log_so3};
use boresight::model::FixedParams;
use boresight::sim::{Rng, example_project, example_true_poses};
use boresight::solve::{
    Method, SiteCalibration, SolverSettings, Status, solve_flexible, solve_multi_point_median,
    solve_single_point,
};
use common::{observe, pose_error};

#[test]
fn example_project_solves_to_table_5_3() {
    let project = example_project().unwrap();
    assert_eq!(project.sensors.len(), 4);
    assert_eq!(
        project
            .points
            .iter()
            .filter(|p| p.role == boresight::model::Role::Calibration)
            .count(),
        15
    );
    let cal = SiteCalibration::run(&project);
    assert!(cal.all_ok());
    for ((id, truth), (sensor, c)) in example_true_poses()
        .iter()
        .zip(project.sensors.iter().zip(&cal.sensors))
    {
        assert_eq!(id, &sensor.id);
        let r = &c.report;
        assert!(
            r.iterations <= 8,
            "{id}: {} iterations (thesis: 6–8)",
            r.iterations
        );
        // The rough pose is tens of centimetres and 10–20° off; the solution is within 4σ.
        let rough_err = pose_error(&sensor.rough_pose, truth);
        assert!(rough_err[3].abs().to_degrees() > 10.0 || rough_err[4].abs().to_degrees() > 10.0);
        let err = pose_error(&r.pose, truth);
        let sigma = r.sigma();
        for i in 0..6 {
            assert!(
                err[i].abs() < 4.0 * sigma[i],
                "{id} param {i}: {} vs σ {}",
                err[i],
                sigma[i]
            );
        }
        // 0.01 rad noise over ~100 samples: the residual σ is near the samples' standard error.
        let ratio = r.residual_to_sample_noise().unwrap();
        assert!((0.5..2.0).contains(&ratio), "{id}: {ratio}");
        // Gross outliers were dropped during aggregation.
        assert!(r.rejected_points.is_empty());
    }
}

fn rotation_error_deg(a: &Pose, b: &Pose) -> f64 {
    log_so3(&(a.world_from_sensor_rotation().transpose() * b.world_from_sensor_rotation()))
        .norm()
        .to_degrees()
}

#[test]
fn baselines_recover_yaw_and_pitch_when_the_position_is_right() {
    let truth = Pose::from_deg([0.47, 0.43, 2.25], 24.9, -15.4, 0.0);
    let points = common::thesis_room_points();
    let mut rng = Rng::new(4);
    let obs = observe(&mut rng, &truth, &points, 0.0);
    let mut rough = truth;
    rough.yaw_rad += 0.2;
    rough.pitch_rad -= 0.15;
    let settings = SolverSettings::default();
    for report in [
        solve_single_point(&rough, FixedParams::NONE, &obs, &settings),
        solve_multi_point_median(&rough, FixedParams::NONE, &obs, &settings),
    ] {
        assert_eq!(
            report.status(),
            Status::Ok,
            "{:?}: {:?}",
            report.method,
            report.termination
        );
        let err = pose_error(&report.pose, &truth);
        assert!(
            err.iter().all(|e| e.abs() < 1e-7),
            "{:?}: {err:?}",
            report.method
        );
        assert_eq!(report.pose.position_m, rough.position_m);
        assert_eq!(report.residuals.len(), 15, "all points are evaluated");
    }
    let single = solve_single_point(&rough, FixedParams::NONE, &obs, &settings);
    assert_eq!(single.method, Method::SinglePoint);
    assert_eq!(single.used_points.len(), 1);
    assert_eq!(single.residuals.iter().filter(|r| r.used).count(), 1);
}

/// The thesis's "Displaced" setting: a manual survey 10 cm off in x and y and 5 cm in z. The
/// baselines keep that error and bend the angles to it; the flexible calibration removes it.
#[test]
fn flexible_beats_baselines_on_a_displaced_survey() {
    let truth = Pose::from_deg([0.42, 0.33, 1.98], 26.2, -13.5, 3.4);
    let points = common::thesis_room_points();
    let mut rng = Rng::new(6);
    let obs = observe(&mut rng, &truth, &points, 0.001);
    let mut displaced = truth;
    displaced.position_m += nalgebra::Vector3::new(0.1, 0.1, 0.05);
    displaced.roll_rad = 0.0;
    let settings = SolverSettings::default();
    let flexible = solve_flexible(&displaced, FixedParams::NONE, &obs, &settings);
    let median = solve_multi_point_median(&displaced, FixedParams::NONE, &obs, &settings);
    assert_eq!(flexible.status(), Status::Ok);
    assert_eq!(median.status(), Status::Ok);
    let e_flex = rotation_error_deg(&flexible.pose, &truth);
    let e_median = rotation_error_deg(&median.pose, &truth);
    assert!(
        e_flex < 0.1 && e_median > 1.0,
        "flexible {e_flex}°, median {e_median}°"
    );
    assert!(flexible.rms_rad() < median.rms_rad() / 10.0);
}

/// Re-aggregating one sensor (after its samples or field of view changed) gives exactly what the
/// whole-site aggregation gave for it, and re-solving it from the cache gives the same report.
#[test]
fn one_sensor_can_be_reaggregated_and_resolved_alone() {
    let project = example_project().unwrap();
    let site = boresight::solve::SiteData::aggregate(&project);
    let full = SiteCalibration::from_data(&project, &site);
    let i = project.sensor_index("S3").unwrap();
    let alone = boresight::solve::SiteData::aggregate_sensor(&project, i).unwrap();
    assert_eq!(alone, site.sensors[i]);
    let report = boresight::solve::solve_sensor(&project.sensors[i], &alone, &project.settings);
    assert_eq!(report, full.sensors[i].report);
    assert!(boresight::solve::SiteData::aggregate_sensor(&project, 99).is_none());
}
