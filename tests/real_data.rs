//! Real BLE 5.1 AoA measurements (Girolami et al. 2023, doi:10.5281/zenodo.7759557, converted to
//! CONVENTIONS.md in `../shared/data/ble-aoa-girolami`): samples reach points through
//! `visits.csv`, the anchor positions are known (`fixed = x y z`) and only the orientations are
//! calibrated. Real indoor noise must not break anything, and the report must show that the
//! residuals are far above the sample spread (multipath), not hide it.
#![allow(clippy::unwrap_used)] // test helpers fail loudly

mod common;

use std::path::PathBuf;

use boresight::io::{SitePaths, import_site, solved_json_value};
use boresight::model::FixedParams;
use boresight::solve::{SiteCalibration, SiteData, Status};

fn data_dir() -> PathBuf {
    common::real_data_dir()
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

/// A use-case project as `scripts/real-data.sh` builds it: runs `cal` calibrate (positions
/// fixed), runs `test` are test points.
fn use_case_project(uc: u32, cal: [u32; 2], test: [u32; 2]) -> boresight::model::Project {
    use boresight::io::import_run;
    use boresight::model::Role;
    let dir = data_dir();
    let file = |run: u32, what: &str| dir.join(format!("uc{uc}-run{run}-{what}.csv"));
    let paths = SitePaths {
        points: file(cal[0], "points"),
        sensors: dir.join("sensors-nominal.csv"),
        aoa: file(cal[0], "aoa"),
        visits: Some(file(cal[0], "visits")),
    };
    let mut project = import_site(&paths, "use case").unwrap().project;
    for s in &mut project.sensors {
        s.fixed = FixedParams::POSITION;
    }
    let add = |p: &boresight::model::Project, run: u32, role: Option<Role>| {
        import_run(
            p,
            &file(run, "points"),
            &file(run, "aoa"),
            Some(&file(run, "visits")),
            role,
        )
        .unwrap()
        .project
    };
    project = add(&project, cal[1], None);
    for run in test {
        project = add(&project, run, Some(Role::Test));
    }
    project
}

/// Calibrate on two runs, locate the tag on the other two (both ways round, both use cases,
/// tag height known and 3D): on this multipath-dominated data no calibrated pose set is
/// significantly better than the nominal poses, and none may be presented as better; the
/// flexible calibration is no worse either, while the single-point baseline is worse in use
/// case 1.
#[test]
fn held_out_runs_decide_whether_the_calibration_is_presented_as_better() {
    use boresight::locate::{EvalOptions, Granularity, Holdout, Verdict, evaluate};
    for (uc, cal, test, places) in [
        (1, [1, 2], [3, 4], 16),
        (1, [3, 4], [1, 2], 16),
        (2, [1, 2], [3, 4], 10),
        (2, [3, 4], [1, 2], 10),
    ] {
        let project = use_case_project(uc, cal, test);
        let data = SiteData::aggregate(&project);
        for known_z_m in [Some(1.1), None] {
            let what = format!("uc{uc} runs {cal:?} → {test:?}, height {known_z_m:?}");
            let mut options = EvalOptions::default();
            options.fix.known_z_m = known_z_m;
            let e = evaluate(&project, &data, &[], &options);
            assert_eq!(e.holdout, Holdout::TestPoints, "{what}");
            // Every fix is at a test point of the held-out runs, never seen by the calibration.
            let held_out: Vec<String> = test.iter().map(|r| format!("uc{uc}-run{r}-")).collect();
            assert!(
                e.fixes
                    .iter()
                    .all(|f| held_out.iter().any(|h| f.point.starts_with(h))),
                "{what}"
            );
            // Per sample, per 1 s window and per dwell: averaging a dwell's samples removes the
            // per-sample noise, not the multipath, and no granularity tells the calibrated
            // orientations from the nominal ones.
            assert_eq!(e.granularities, Granularity::DEFAULT.to_vec(), "{what}");
            for g in Granularity::DEFAULT {
                let comparisons: Vec<_> = e.comparisons_at(g).collect();
                assert_eq!(comparisons.len(), 3, "{what} {g:?}");
                for c in &comparisons {
                    assert_eq!(
                        c.points, places,
                        "{what}: waypoints of two runs are one place each"
                    );
                    assert_ne!(c.verdict, Verdict::Better, "{what}: {}", c.sentence());
                }
                let flexible = comparisons[0];
                assert_eq!(flexible.name, "flexible");
                assert_eq!(
                    flexible.verdict,
                    Verdict::Similar,
                    "{what}: {}",
                    flexible.sentence()
                );
                // The interval says why: it holds zero for both percentiles.
                for [lo, hi] in flexible.difference_interval_m {
                    assert!(lo < 0.0 && hi > 0.0, "{what}: {}", flexible.sentence());
                }
                if uc == 1 && g == Granularity::Sample {
                    assert_eq!(comparisons[1].verdict, Verdict::Worse, "{what}");
                }
            }
            assert_eq!(e.recommended().unwrap().name, "manual", "{what}");
        }
    }
}

/// The in-situ correction on every run (positions fixed), per sensor and shared by the four
/// anchors (one antenna model): whatever the numbers, the verdict is honest — a correction is
/// used only when it is determined and predicts held-out points better, and where it is not
/// used the poses are the uncorrected ones.
#[test]
fn in_situ_correction_is_used_only_where_held_out_points_improve() {
    use boresight::model::InSitu;
    use boresight::solve::in_situ::calibrate_in_situ;
    let dir = data_dir();
    for name in run_names() {
        let paths = SitePaths {
            points: dir.join(format!("{name}-points.csv")),
            sensors: dir.join("sensors-nominal.csv"),
            aoa: dir.join(format!("{name}-aoa.csv")),
            visits: Some(dir.join(format!("{name}-visits.csv"))),
        };
        let mut project = import_site(&paths, &name).unwrap().project;
        for s in &mut project.sensors {
            s.fixed = FixedParams::POSITION;
        }
        for share in [InSitu::PerSensor, InSitu::PerAntenna] {
            project.settings.in_situ = share;
            let data = SiteData::aggregate(&project);
            let plain = SiteCalibration::from_data(&project, &data);
            let mut cal = plain.clone();
            let groups = calibrate_in_situ(&project, &data, &mut cal, 1);
            assert_eq!(groups.len(), if share == InSitu::PerSensor { 4 } else { 1 });
            for g in &groups {
                let r = g.outcome.as_ref().unwrap();
                eprintln!(
                    "{name} {} [{}]: {} condition {:.2} determined {} LOO {:?}/{:?} (median {:?}/{:?}) over {} — {}",
                    share.name(),
                    r.sensors.join(" "),
                    r.parameters_text(),
                    r.condition,
                    r.determined,
                    r.loo_with_deg(),
                    r.loo_without_deg(),
                    r.loo_with.map(|s| s.median_deg),
                    r.loo_without.map(|s| s.median_deg),
                    r.loo_predictions,
                    r.reason
                );
                assert!(r.parameters[0].is_finite() && r.condition >= 1.0 - 1e-9);
                if r.used {
                    assert!(r.determined);
                    assert!(r.loo_with_deg().unwrap() < r.loo_without_deg().unwrap());
                }
                for &i in &r.sensor_indices {
                    let (p, c) = (&plain.sensors[i].report, &cal.sensors[i].report);
                    if r.used {
                        assert_eq!(c.status(), Status::Ok);
                        assert_eq!(c.pose.position_m, p.pose.position_m, "positions stay fixed");
                    } else {
                        assert_eq!(c.pose, p.pose, "{name}: not used, the pose stays");
                    }
                }
            }
        }
    }
}

/// Windowed fixes on real data: the visits are ±0.25 s around the recorded time, so a 1 s
/// window holds a whole dwell (the same fixes), a 0.25 s window splits it in two, and a dwell
/// fix exists per held-out (point, visit). Averaging the ~17 samples of each anchor removes the
/// per-sample noise: the nominal poses' median error per dwell is below that per sample (the
/// multipath bias stays: it is metres, not centimetres).
#[test]
fn a_real_dwell_is_one_fix_and_averaging_it_lowers_the_median_error() {
    use boresight::locate::{EvalOptions, Granularity, evaluate};
    for (cal, test) in [([1, 2], [3, 4]), ([3, 4], [1, 2])] {
        let project = use_case_project(1, cal, test);
        let data = SiteData::aggregate(&project);
        let mut options = EvalOptions::default();
        options.fix.known_z_m = Some(1.1);
        options.granularities = vec![
            Granularity::Sample,
            Granularity::Window(0.25),
            Granularity::Window(1.0),
            Granularity::Dwell,
        ];
        let e = evaluate(&project, &data, &[], &options);
        let tests = project
            .points
            .iter()
            .filter(|p| p.role == boresight::model::Role::Test)
            .count();
        assert_eq!(tests, 32);
        let row = |g| e.methods_at(g).find(|m| m.name == "manual").unwrap();
        let (single, quarter, one_s, dwell) = (
            row(Granularity::Sample),
            row(Granularity::Window(0.25)),
            row(Granularity::Window(1.0)),
            row(Granularity::Dwell),
        );
        assert_eq!(dwell.fixes, tests, "one dwell per held-out waypoint visit");
        let points: std::collections::BTreeSet<&str> = e
            .fixes_of("manual", Granularity::Dwell)
            .map(|f| f.point.as_str())
            .collect();
        assert_eq!(points.len(), tests);
        assert!(
            (2 * tests - 2..=2 * tests + 2).contains(&quarter.fixes),
            "two 0.25 s windows per 0.5 s visit: {quarter:?}"
        );
        assert_eq!(
            (one_s.fixes, one_s.xyz_m),
            (dwell.fixes, dwell.xyz_m),
            "a 1 s window is the whole 0.5 s visit"
        );
        assert!(single.fixes > 15 * tests);
        assert!(
            dwell.xyz_m[0] < single.xyz_m[0],
            "runs {cal:?} -> {test:?}: dwell p50 {} vs single-sample {}",
            dwell.xyz_m[0],
            single.xyz_m[0]
        );
    }
}
