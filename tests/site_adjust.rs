//! The project's calibrations as configurations of the site adjustment (issue 12): pseudorange
//! self-calibration (thesis 5.1), cable offsets at known points (Ubisense), the hybrid
//! two-phase calibration (thesis ch. 6) and the joint AOA adjustment with a walked tag, on the
//! simulated 6-sensor hall (CONVENTIONS frames, Euler angles and the `tdoa.csv` model; the
//! estimator-level Monte Carlo against the Cramér-Rao bound is in `tests/adjust.rs`).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use boresight::calibrate::{SiteAdjustError, SiteAdjustment, adjust_site, resolve};
use boresight::geometry::Pose;
use boresight::model::{Adjustment, Project, Status};
use boresight::sim::{HallConfig, HallTruth, hall_site};
use boresight::solve::{SiteCalibration, SiteData};

fn run(project: &Project) -> Result<Option<SiteAdjustment>, SiteAdjustError> {
    let data = SiteData::aggregate(project);
    let per_sensor = SiteCalibration::from_data(project, &data);
    adjust_site(project, &data, &per_sensor)
}

fn with(kind: Adjustment, mut project: Project) -> Project {
    project.settings.adjustment = kind;
    project
}

/// The angle between two orientations (rad).
fn rotation_error(a: &Pose, b: &Pose) -> f64 {
    let r = a.world_from_sensor_rotation().transpose() * b.world_from_sensor_rotation();
    ((r.trace() - 1.0) / 2.0).clamp(-1.0, 1.0).acos()
}

fn p95(mut v: Vec<f64>) -> f64 {
    boresight::stats::quantile(&mut v, 0.95).unwrap()
}

fn normalised_position_errors(a: &SiteAdjustment, truth: &HallTruth) -> Vec<f64> {
    a.sensors
        .iter()
        .zip(&truth.poses)
        .flat_map(|(s, t)| {
            (0..3).map(move |k| {
                (s.pose.position_m[k] - t.position_m[k]) / s.sigma[k].expect("σ determined")
            })
        })
        .collect()
}

#[test]
fn auto_picks_the_configuration_from_the_data() {
    let (hall, _) = hall_site(&HallConfig {
        walk_points: 3,
        ..HallConfig::default()
    });
    assert_eq!(resolve(&hall), Adjustment::Hybrid);
    let mut tdoa_only = hall.clone();
    tdoa_only.samples.clear();
    assert_eq!(resolve(&tdoa_only), Adjustment::Tdoa);
    let mut aoa_only = hall.clone();
    aoa_only.tdoa.clear();
    assert_eq!(resolve(&aoa_only), Adjustment::Joint);
    aoa_only.points.retain(|p| p.surveyed);
    aoa_only.samples.retain(|s| !s.point.starts_with('W'));
    assert_eq!(resolve(&aoa_only), Adjustment::PerSensor);
    assert!(run(&aoa_only).unwrap().is_none());
}

#[test]
fn the_hybrid_recovers_every_sensor_better_than_aoa_alone_at_four_points() {
    // 20 halls: the per-sensor flexible calibration sees only the 4 surveyed points; the
    // hybrid adds 40 walked (unsurveyed) positions with TDOA, and estimates them too.
    let (mut hybrid_rot, mut aoa_rot, mut hybrid_pos, mut aoa_pos) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut normalised = Vec::new();
    for seed in 1..=20 {
        let (project, truth) = hall_site(&HallConfig {
            seed,
            ..HallConfig::default()
        });
        let data = SiteData::aggregate(&project);
        let per_sensor = SiteCalibration::from_data(&project, &data);
        let a = adjust_site(&project, &data, &per_sensor).unwrap().unwrap();
        assert_eq!(a.kind, Adjustment::Hybrid);
        assert_eq!(
            a.phases.iter().map(|p| p.name).collect::<Vec<_>>(),
            ["cable_offsets_start", "tdoa", "orientation", "joint"]
        );
        assert!(
            a.all_ok(),
            "seed {seed}: {:?}",
            a.sensors.iter().map(|s| &s.reason).collect::<Vec<_>>()
        );
        for ((s, c), t) in a.sensors.iter().zip(&per_sensor.sensors).zip(&truth.poses) {
            hybrid_rot.push(rotation_error(&s.pose, t));
            hybrid_pos.push((s.pose.position_m - t.position_m).norm());
            if c.report.status() == Status::Ok {
                aoa_rot.push(rotation_error(&c.report.pose, t));
                aoa_pos.push((c.report.pose.position_m - t.position_m).norm());
            } else {
                aoa_rot.push(f64::INFINITY);
                aoa_pos.push(f64::INFINITY);
            }
        }
        // Cable offsets relative to S1 (held at its true 0).
        for (s, c) in a.sensors.iter().zip(&truth.cable_offsets_m) {
            let e = s.cable_offset_m.unwrap() - c;
            assert!(
                e.abs() < 5.0 * s.sigma_cable_offset_m.unwrap_or(1e-9).max(0.01),
                "cable {e}"
            );
        }
        normalised.extend(normalised_position_errors(&a, &truth));
    }
    let (h_rot, a_rot) = (p95(hybrid_rot), p95(aoa_rot));
    let (h_pos, a_pos) = (p95(hybrid_pos), p95(aoa_pos));
    eprintln!(
        "p95 orientation: hybrid {:.3}°, AOA alone {:.3}°; position: hybrid {:.1} mm, AOA alone {:.1} mm",
        h_rot.to_degrees(),
        a_rot.to_degrees(),
        h_pos * 1e3,
        a_pos * 1e3
    );
    assert!(h_rot < 0.7 * a_rot, "{h_rot} vs {a_rot}");
    assert!(h_pos < 0.7 * a_pos, "{h_pos} vs {a_pos}");
    // The reported σ are honest: normalised errors have unit spread (360 of them).
    let rms = (normalised.iter().map(|e| e * e).sum::<f64>() / normalised.len() as f64).sqrt();
    eprintln!("RMS normalised position error {rms:.3}");
    assert!((0.75..1.35).contains(&rms), "{rms}");
}

#[test]
fn pseudorange_calibration_alone_estimates_positions_offsets_and_the_walk() {
    // TDOA alone (thesis 5.1) in this hall: the sensors' heights span 1 m, so heights are weak
    // (σz 0.1–0.25 m) and the problem is not convex; from rough positions 0.5 m off the solve
    // ends in a minimum whose cost is consistent with the noise, horizontally within half a
    // metre. Measured over seeds 1–8 (see the closing note of issue 12).
    let mut horizontal = Vec::new();
    for seed in 1..=8 {
        let (mut project, truth) = hall_site(&HallConfig {
            aoa_samples: 0,
            seed,
            ..HallConfig::default()
        });
        project.settings.adjustment = Adjustment::Auto;
        let a = run(&project).unwrap().unwrap();
        assert_eq!(a.kind, Adjustment::Tdoa);
        assert!(a.all_ok(), "seed {seed}");
        assert_eq!(a.points.len(), 40);
        let last = &a.last().unwrap().report.lsq;
        let chi2 = last.final_cost / last.dof as f64;
        assert!((0.6..1.6).contains(&chi2), "seed {seed}: cost/dof {chi2}");
        // Orientation is not estimated from TDOA: it stays as given.
        for (s, given) in a.sensors.iter().zip(&project.sensors) {
            assert!(!s.orientation_estimated);
            assert_eq!(s.pose.yaw_rad, given.rough_pose.yaw_rad);
            assert!(s.sigma[3].is_none());
        }
        for (s, t) in a.sensors.iter().zip(&truth.poses) {
            horizontal.push((s.pose.position_m - t.position_m).xy().norm());
        }
    }
    let h = p95(horizontal);
    eprintln!("TDOA alone, p95 horizontal sensor error {:.0} mm", h * 1e3);
    assert!(h < 0.6, "{h}");
}

#[test]
fn cable_offsets_at_known_positions_beside_the_joint_result() {
    let (project, truth) = hall_site(&HallConfig {
        seed: 5,
        ..HallConfig::default()
    });
    // Ubisense's method: the sensors' surveyed positions, a tag at the surveyed points.
    let mut known = with(Adjustment::CableOffsets, project.clone());
    for (s, t) in known.sensors.iter_mut().zip(&truth.poses) {
        s.rough_pose.position_m = t.position_m;
    }
    let cable = run(&known).unwrap().unwrap();
    let joint = run(&with(Adjustment::Hybrid, project)).unwrap().unwrap();
    assert!(
        cable.points.is_empty(),
        "no point is estimated at known positions"
    );
    for ((c, j), t) in cable
        .sensors
        .iter()
        .zip(&joint.sensors)
        .zip(&truth.cable_offsets_m)
    {
        assert_eq!(
            c.pose.position_m,
            known.sensors[0..]
                .iter()
                .find(|s| s.id == c.id)
                .unwrap()
                .rough_pose
                .position_m
        );
        let (ec, ej) = (c.cable_offset_m.unwrap() - t, j.cable_offset_m.unwrap() - t);
        eprintln!(
            "{}: cable error at known points {:+.1} mm (σ {:?}), joint {:+.1} mm (σ {:?})",
            c.id,
            ec * 1e3,
            c.sigma_cable_offset_m,
            ej * 1e3,
            j.sigma_cable_offset_m
        );
        // S1 holds its offset (the gauge): no σ; every other offset is estimated.
        if c.id == "S1" {
            assert!(c.sigma_cable_offset_m.is_none() && j.sigma_cable_offset_m.is_none());
            assert_eq!((ec, ej), (0.0, 0.0));
            continue;
        }
        let (sc, sj) = (
            c.sigma_cable_offset_m.unwrap(),
            j.sigma_cable_offset_m.unwrap(),
        );
        assert!(ec.abs() < 4.0 * sc, "{ec} vs σ {sc}");
        assert!(ej.abs() < 4.0 * sj, "{ej} vs σ {sj}");
    }
}

#[test]
fn joint_aoa_adjustment_with_a_walked_tag_and_no_tdoa() {
    let (mut project, truth) = hall_site(&HallConfig {
        tdoa: None,
        seed: 7,
        ..HallConfig::default()
    });
    project.settings.adjustment = Adjustment::Auto;
    let a = run(&project).unwrap().unwrap();
    assert_eq!(a.kind, Adjustment::Joint);
    assert!(a.all_ok());
    assert!(a.sensors.iter().all(|s| s.cable_offset_m.is_none()));
    let n = normalised_position_errors(&a, &truth);
    assert!(n.iter().all(|e| e.abs() < 4.5), "{n:?}");
    assert_eq!(a.points.len(), 40);
}

#[test]
fn a_site_with_no_rough_pose_is_calibrated_from_aoa_then_tdoa() {
    let (project, truth) = hall_site(&HallConfig {
        no_rough_pose: true,
        seed: 2,
        ..HallConfig::default()
    });
    let a = run(&project).unwrap().unwrap();
    assert!(a.all_ok());
    for (s, t) in a.sensors.iter().zip(&truth.poses) {
        assert!((s.pose.position_m - t.position_m).norm() < 0.15, "{}", s.id);
        assert!(rotation_error(&s.pose, t) < 1f64.to_radians());
    }
    // TDOA alone cannot start a sensor it has no position for: an error naming it.
    let mut tdoa_only = project.clone();
    tdoa_only.samples.clear();
    let e = run(&tdoa_only).unwrap_err();
    assert!(
        matches!(&e, SiteAdjustError::NoStart { sensor, .. } if sensor == "S1"),
        "{e}"
    );
}

#[test]
fn what_nothing_fixes_is_named_and_never_a_nan() {
    // TDOA only, no surveyed point, no sensor holding its position: the site's translation
    // and rotation are free.
    let (mut project, _) = hall_site(&HallConfig {
        aoa_samples: 0,
        surveyed_points: 0,
        ..HallConfig::default()
    });
    project.settings.adjustment = Adjustment::Tdoa;
    let a = run(&project).unwrap().unwrap();
    let last = a.last().unwrap();
    assert!(!last.report.undetermined.is_empty());
    assert!(
        a.sensors.iter().all(|s| s.status == Status::IllConditioned),
        "{:?}",
        a.sensors.iter().map(|s| s.status).collect::<Vec<_>>()
    );
    assert!(
        a.sensors
            .iter()
            .all(|s| s.pose.position_m.iter().all(|v| v.is_finite()))
    );
    let messages: Vec<&str> = last
        .report
        .undetermined
        .iter()
        .map(|u| u.message.as_str())
        .collect();
    assert!(
        messages.iter().any(|m| m.contains("translation")),
        "{messages:?}"
    );
    // No TDOA at all for a TDOA calibration: a clear error.
    let mut none = project.clone();
    none.tdoa.clear();
    let e = run(&with(Adjustment::Tdoa, none)).unwrap_err();
    assert!(e.to_string().contains("needs TDOA samples"), "{e}");
}
