//! Windowed and per-dwell fixes (issue 11): a robust aggregate of each sensor's samples in a
//! time window or a visit, located like an epoch, next to the single-sample fixes. With known
//! noise (the example's geometry, seeded Gaussian angle noise, 35 samples per second) a 1 s
//! window's error is about 1/√35 of a single sample's; untimed samples get per-dwell but no
//! time-window fixes; every row, verdict and JSON fix says its granularity.
#![allow(clippy::unwrap_used)] // test helpers fail loudly

use boresight::geometry::Aoa;
use boresight::locate::{EvalOptions, Evaluation, Granularity, PoseSet, evaluate};
use boresight::model::{Project, SampleSeries};
use boresight::sim::{example_project, example_true_poses};
use boresight::solve::SiteData;

/// Samples per (sensor, point) pair, spread evenly over [`DWELL_S`] seconds (35 Hz).
const SAMPLES: usize = 105;
const DWELL_S: f64 = 3.0;
/// The synthetic angle noise (rad), Gaussian, no outliers.
const SIGMA_RAD: f64 = 0.02;

/// The example's sensors, points and (sensor, point) pairs, with samples made anew from the
/// true poses: `SAMPLES` per pair with Gaussian noise `SIGMA_RAD` (seeded), the k-th at
/// `100 s · point + 3 s · k / SAMPLES`; with `revisit`, the second half 30 s later (a second
/// visit).
fn timed_example(revisit: bool) -> Project {
    let mut project = example_project().unwrap();
    let poses = example_true_poses();
    let mut rng = boresight::stats::Rng::new(11);
    let points = project.points.clone();
    for s in &mut project.samples {
        let k_point = points.iter().position(|p| p.id == s.point).unwrap();
        let pose = poses.iter().find(|(id, _)| *id == s.sensor).unwrap().1;
        let at = pose.point_in_sensor(&points[k_point].point_in_world);
        let aoa = Aoa::from_point_in_sensor(&at).unwrap();
        let base = 100.0 * k_point as f64;
        let mut timed = SampleSeries::new(s.sensor.clone(), s.point.clone());
        for k in 0..SAMPLES {
            let later = if revisit && k >= SAMPLES / 2 {
                30.0
            } else {
                0.0
            };
            timed.push(
                aoa.azimuth_rad + SIGMA_RAD * rng.normal(),
                aoa.elevation_rad + SIGMA_RAD * rng.normal(),
                Some(base + later + DWELL_S * k as f64 / SAMPLES as f64),
            );
        }
        *s = timed;
    }
    project
}

/// The true poses: their errors are the angle noise alone.
fn truth() -> PoseSet {
    PoseSet {
        name: "truth".into(),
        poses: example_true_poses()
            .into_iter()
            .map(|(_, p)| Some(p))
            .collect(),
    }
}

fn row(e: &Evaluation, name: &str, g: Granularity) -> boresight::locate::MethodAccuracy {
    e.methods_at(g).find(|m| m.name == name).unwrap().clone()
}

#[test]
fn a_one_second_window_shrinks_the_noise_by_the_root_of_its_samples() {
    let project = timed_example(false);
    let data = SiteData::aggregate(&project);
    let e = evaluate(&project, &data, &[truth()], &EvalOptions::default());
    assert_eq!(e.granularities, Granularity::DEFAULT.to_vec());
    assert!(e.without_times.is_empty());
    let one_s = Granularity::Window(1.0);
    let (single, window, dwell) = (
        row(&e, "truth", Granularity::Sample),
        row(&e, "truth", one_s),
        row(&e, "truth", Granularity::Dwell),
    );
    for m in [&single, &window, &dwell] {
        eprintln!(
            "{:<8} fixes {:>4} failed {:>2} 3D p50/p90 {:.4} {:.4} m",
            m.granularity.label(),
            m.fixes,
            m.failed,
            m.xyz_m[0],
            m.xyz_m[1]
        );
    }
    // 105 samples per pair over 3 s: three 1 s windows of 35 per test point.
    let tests = 5;
    assert_eq!(dwell.fixes, tests, "one dwell per test point");
    assert_eq!(window.fixes, 3 * tests, "{window:?}");
    assert_eq!(single.fixes, SAMPLES * tests);
    assert_eq!(window.failed + dwell.failed, 0);
    // The error is linear in the angle noise, and the Huber aggregate of n samples has
    // 1.05 σ/√n: a 1 s window (35 samples) about 0.18 of a single sample's error, a dwell
    // (105) about 0.10 (its p50 is that of 5 fixes: a wider margin).
    let ratio = window.xyz_m[0] / single.xyz_m[0];
    let expected = 1.05 / 35f64.sqrt();
    assert!(
        (0.7 * expected..1.3 * expected).contains(&ratio),
        "1 s window / single-sample 3D p50 = {ratio:.3}, expected {expected:.3}"
    );
    let ratio = dwell.xyz_m[0] / single.xyz_m[0];
    let expected = 1.05 / (SAMPLES as f64).sqrt();
    assert!(
        (0.4 * expected..1.6 * expected).contains(&ratio) && dwell.xyz_m[0] < window.xyz_m[0],
        "dwell / single 3D p50 = {ratio:.3}, expected {expected:.3}"
    );
    // Every fix says its granularity, and the window fixes start at whole seconds of a visit.
    for f in e.fixes_of("truth", one_s) {
        let t = f.time_s.unwrap();
        let offset = t - 100.0 * (t / 100.0).floor();
        assert!((offset - offset.round()).abs() < 1e-9, "{t}");
    }
    assert_eq!(
        e.fixes.len(),
        5 * (single.fixes + window.fixes + dwell.fixes),
        "5 pose sets, 3 granularities"
    );
    // One verdict per calibrated method and granularity, each saying where it holds.
    for g in Granularity::DEFAULT {
        let c: Vec<_> = e.comparisons_at(g).collect();
        assert_eq!(c.len(), 4, "{g:?}: three methods and the true poses");
        assert!(c[0].sentence().contains(&g.phrase()), "{}", c[0].sentence());
    }
    // The recommendation is read per sample (the first granularity).
    assert_eq!(e.primary(), Granularity::Sample);
    assert_eq!(e.recommended().unwrap().granularity, Granularity::Sample);
}

#[test]
fn a_dwell_fix_exists_per_point_and_visit() {
    let project = timed_example(true);
    let data = SiteData::aggregate(&project);
    let options = EvalOptions {
        granularities: vec![Granularity::Dwell, Granularity::Sample],
        ..EvalOptions::default()
    };
    let e = evaluate(&project, &data, &[], &options);
    assert_eq!(e.primary(), Granularity::Dwell);
    let dwells: Vec<_> = e.fixes_of("flexible", Granularity::Dwell).collect();
    assert_eq!(dwells.len(), 2 * 5, "two visits of each test point");
    for p in ["T1", "T2", "T3", "T4", "T5"] {
        let mut times: Vec<f64> = dwells
            .iter()
            .filter(|f| f.point == p)
            .map(|f| f.time_s.unwrap())
            .collect();
        times.sort_by(f64::total_cmp);
        assert_eq!(times.len(), 2, "{p}");
        assert!(times[1] - times[0] > 29.0, "{p}: {times:?}");
    }
    // Rows come in the order asked for.
    assert_eq!(e.methods[0].granularity, Granularity::Dwell);
}

#[test]
fn untimed_samples_get_dwell_rows_but_no_time_window_rows() {
    let project = example_project().unwrap();
    let data = SiteData::aggregate(&project);
    let e = evaluate(&project, &data, &[], &EvalOptions::default());
    assert_eq!(
        e.granularities,
        vec![Granularity::Sample, Granularity::Dwell]
    );
    assert_eq!(e.without_times, vec![Granularity::Window(1.0)]);
    assert_eq!(e.methods_at(Granularity::Window(1.0)).count(), 0);
    assert_eq!(row(&e, "flexible", Granularity::Dwell).fixes, 5);
    assert!(
        e.fixes
            .iter()
            .all(|f| !matches!(f.granularity, Granularity::Window(_)))
    );
}

/// The CLI's JSON and table say the granularity of every row and fix.
#[test]
fn the_report_says_the_granularity_of_every_row() {
    let project = timed_example(false);
    // Removed when the test ends, passed or not.
    let temp = tempfile::Builder::new()
        .prefix("boresight-windows-")
        .tempdir()
        .unwrap();
    let dir = temp.path().to_path_buf();
    let site = dir.join("timed.ron");
    boresight::io::save_project(&site, &project).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_boresight"))
        .args([
            "evaluate",
            site.to_str().unwrap(),
            "--json",
            "--windows",
            "0,1",
        ])
        .args(["--windows", "dwell"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let windows: Vec<serde_json::Value> = v["methods"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["window_s"].clone())
        .collect();
    let expected: Vec<serde_json::Value> = [
        serde_json::Value::Null,
        serde_json::json!(1.0),
        serde_json::json!("dwell"),
    ]
    .into_iter()
    .flat_map(|w| std::iter::repeat_n(w, 4))
    .collect();
    assert_eq!(windows, expected);
    for f in v["fixes"].as_array().unwrap() {
        assert!(f.get("window_s").is_some(), "{f}");
    }
    assert_eq!(v["versus_manual"].as_array().unwrap().len(), 9);
    assert_eq!(v["versus_manual"][3]["window_s"], 1.0);
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_boresight"))
        .args(["evaluate", "--example", "--windows", "0,0.5,dwell"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("flexible vs manual: "), "{text}");
    assert!(
        text.contains("0.5 s windows: the samples have no times"),
        "{text}"
    );
    assert!(
        text.lines()
            .any(|l| l.starts_with("manual") && l.contains("dwell")),
        "{text}"
    );
    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_boresight"))
        .args(["evaluate", "--example", "--windows", "soon"])
        .output()
        .unwrap();
    assert!(!bad.status.success());
}
