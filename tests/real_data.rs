//! Real BLE 5.1 AoA measurements (Girolami et al. 2023, doi:10.5281/zenodo.7759557, converted to
//! CONVENTIONS.md in `../shared/data/ble-aoa-girolami`): samples reach points through
//! `visits.csv`, the anchor positions are known (`fixed = x y z`) and only the orientations are
//! calibrated. Real indoor noise must not break anything, and the report must show that the
//! residuals are far above the sample spread (multipath), not hide it.
#![allow(clippy::unwrap_used)] // test helpers fail loudly

use std::path::PathBuf;

use boresight::io::{SitePaths, import_site, solved_json_value};
use boresight::model::FixedParams;
use boresight::solve::{SiteCalibration, SiteData, Status};

fn data_dir() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/ble-aoa-girolami");
    assert!(
        dir.is_dir(),
        "the real data set is expected at {}",
        dir.display()
    );
    dir
}

fn run_names() -> Vec<String> {
    let mut names = Vec::new();
    for uc in 1..=2 {
        for run in 1..=4 {
            names.push(format!("uc{uc}-run{run}"));
        }
    }
    names
}

#[test]
fn every_run_imports_and_calibrates_with_fixed_positions() {
    let dir = data_dir();
    for name in run_names() {
        let paths = SitePaths {
            points: dir.join(format!("{name}-points.csv")),
            sensors: dir.join("sensors-nominal.csv"),
            aoa: dir.join(format!("{name}-aoa.csv")),
            visits: Some(dir.join(format!("{name}-visits.csv"))),
        };
        let imported = import_site(&paths, &name).unwrap_or_else(|e| panic!("{name}: {e}"));
        // The extra RSSI/channel columns are reported, and most samples lie between waypoints.
        assert!(
            imported
                .warnings
                .iter()
                .any(|w| w.message.contains("unknown column 'rssi_1st_pol'"))
        );
        assert!(
            imported
                .warnings
                .iter()
                .any(|w| w.message.contains("fall in no visit"))
        );
        let mut project = imported.project;
        assert_eq!(project.sensors.len(), 4);
        assert!(
            project.samples.len() >= 4 * 8,
            "{name}: {} pairs",
            project.samples.len()
        );
        for s in &mut project.sensors {
            s.fixed = FixedParams::POSITION;
        }
        let data = SiteData::aggregate(&project);
        let cal = SiteCalibration::from_data(&project, &data);
        for (sensor, c) in project.sensors.iter().zip(&cal.sensors) {
            let r = &c.report;
            assert!(
                r.status() == Status::Ok,
                "{name} {}: {:?}",
                sensor.id,
                r.termination
            );
            assert_eq!(
                r.pose.position_m, sensor.rough_pose.position_m,
                "positions stay fixed"
            );
            assert!(r.pose.is_finite() && r.rms_rad().is_finite());
            let sigma = r.sigma();
            assert!(
                sigma[..3].iter().all(|s| *s == 0.0)
                    && sigma[3..].iter().all(|s| s.is_finite() && *s > 0.0)
            );
            // Multipath: the residuals are many times what the sample spread explains, and the
            // report says so.
            let ratio = r.residual_to_sample_noise().unwrap();
            assert!(
                ratio > 3.0,
                "{name} {}: residual/sample noise {ratio}",
                sensor.id
            );
            // With every point at one height roll is poorly determined: its σ is degrees, not
            // hundredths.
            assert!(
                sigma[5].to_degrees() > 1.0,
                "{name} {}: σ_roll {}°",
                sensor.id,
                sigma[5].to_degrees()
            );
        }
        // Every pose, σ and RMS in the JSON report is a number (a NaN would show as null).
        let json = solved_json_value(&project, &cal, Some(&data));
        for s in json["sensors"].as_array().unwrap() {
            for key in ["x", "y", "z", "yaw_deg", "pitch_deg", "roll_deg"] {
                assert!(
                    s["pose"][key].is_f64() && s["sigma"][key].is_f64(),
                    "{name}: {key}"
                );
            }
            assert!(s["rms_deg"].is_f64() && s["condition_number"].is_f64());
        }
    }
}
