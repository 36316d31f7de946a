//! The project's calibrations as configurations of the site adjustment (issue 12): pseudorange
//! self-calibration (thesis 5.1), cable offsets at known points (Ubisense), the hybrid
//! two-phase calibration (thesis ch. 6) and the joint AOA adjustment with a walked tag, on the
//! simulated 6-sensor hall (CONVENTIONS frames, angles and TDOA model).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use boresight::adjust::{SiteAdjustment, adjust_site, resolve};
use boresight::model::{Adjustment, Project, Status};
use boresight::sim::{HallConfig, HallTruth, hall_site};
use boresight::solve::{SiteCalibration, SiteData};

fn run(project: &Project) -> SiteAdjustment {
    let data = SiteData::aggregate(project);
    let per_sensor = SiteCalibration::from_data(project, &data);
    adjust_site(project, &data, &per_sensor).unwrap().unwrap()
}

fn position_errors(a: &SiteAdjustment, truth: &HallTruth) -> Vec<f64> {
    a.sensors
        .iter()
        .zip(&truth.poses)
        .map(|(s, t)| (s.pose.position_m - t.position_m).norm())
        .collect()
}

#[test]
fn debug_print() {
    let (mut project, truth) = hall_site(&HallConfig::default());
    for kind in [
        Adjustment::Tdoa,
        Adjustment::Hybrid,
        Adjustment::Joint,
        Adjustment::CableOffsets,
    ] {
        project.settings.adjustment = kind;
        if kind == Adjustment::CableOffsets {
            for (s, t) in project.sensors.iter_mut().zip(&truth.poses) {
                s.rough_pose.position_m = t.position_m;
            }
        }
        let a = run(&project);
        eprintln!(
            "{kind:?} phases {:?}",
            a.phases
                .iter()
                .map(|p| (p.name, p.report.lsq.termination, p.report.lsq.iterations))
                .collect::<Vec<_>>()
        );
        eprintln!("  pos err {:?}", position_errors(&a, &truth));
        eprintln!(
            "  status {:?}",
            a.sensors
                .iter()
                .map(|s| (s.status, s.reason.clone()))
                .collect::<Vec<_>>()
        );
        eprintln!(
            "  cable err {:?}",
            a.sensors
                .iter()
                .zip(&truth.cable_offsets_m)
                .map(|(s, c)| s.cable_offset_m.unwrap() - c)
                .collect::<Vec<_>>()
        );
        eprintln!(
            "  yaw err deg {:?}",
            a.sensors
                .iter()
                .zip(&truth.poses)
                .map(|(s, t)| (s.pose.yaw_rad - t.yaw_rad).to_degrees())
                .collect::<Vec<_>>()
        );
        eprintln!(
            "  sigma {:?}",
            a.sensors.iter().map(|s| s.sigma[0]).collect::<Vec<_>>()
        );
        eprintln!("  notes {:?} points {}", a.notes, a.points.len());
    }
    let _ = resolve(&project);
    let _ = Status::Ok;
}
