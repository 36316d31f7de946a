//! The TDOA calibrations from the command line (CONVENTIONS "tdoa.csv", "Solved poses" —
//! `cable_offset_m`, top-level `points` — and "Exit codes"): a site simulated as CSV files,
//! calibrated with `--tdoa`, the JSON contract, the solved CSV, `--save`, and bad input that
//! exits 2 with file:line:column and writes nothing.
#![allow(clippy::unwrap_used)]

mod common;

use common::TempDir;
use common::cli::{boresight, text};

fn hall(dir: &TempDir, extra: &[&str]) -> String {
    let csv = dir.path_arg("hall");
    let mut args = vec!["simulate", "hall", "--walk", "12", "--csv-dir", &csv];
    args.extend_from_slice(extra);
    let o = boresight(&args);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    csv
}

#[test]
fn a_hybrid_calibration_from_csv_files_writes_the_conventions_json_and_csv() {
    let dir = TempDir::new("a_hybrid_calibration_fro");
    let csv = hall(&dir, &[]);
    let f = |name: &str| format!("{csv}/{name}");
    let (points, sensors, aoa, tdoa) = (
        f("points.csv"),
        f("sensors.csv"),
        f("aoa.csv"),
        f("tdoa.csv"),
    );
    assert!(
        std::fs::read_to_string(&points)
            .unwrap()
            .contains("W01,,,,")
    );
    let out = f("solved.csv");
    let o = boresight(&[
        "calibrate",
        "--points",
        &points,
        "--sensors",
        &sensors,
        "--aoa",
        &aoa,
        "--tdoa",
        &tdoa,
        "--json",
        "--out",
        &out,
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["adjustment"]["kind"], "hybrid");
    let sensors_json = v["sensors"].as_array().unwrap();
    assert_eq!(sensors_json.len(), 6);
    let truth = std::fs::read_to_string(f("truth.csv")).unwrap();
    for (s, line) in sensors_json.iter().zip(truth.lines().skip(1)) {
        let t: Vec<f64> = line
            .split(',')
            .skip(1)
            .map(|x| x.parse().unwrap())
            .collect();
        assert_eq!(s["status"], "ok");
        for k in ["x", "y", "z", "yaw_deg", "pitch_deg", "roll_deg"] {
            assert!(s["pose"][k].is_f64() && s["sigma"][k].is_f64(), "{k}");
        }
        let (x, c) = (
            s["pose"]["x"].as_f64().unwrap(),
            s["cable_offset_m"].as_f64().unwrap(),
        );
        assert!((x - t[0]).abs() < 0.2, "{} x {x} vs {}", s["id"], t[0]);
        assert!((c - t[6]).abs() < 0.2, "{} cable {c} vs {}", s["id"], t[6]);
    }
    // The reference sensor holds its offset: no σ; the others have one.
    assert!(sensors_json[0]["sigma"]["cable_offset_m"].is_null());
    assert!(sensors_json[1]["sigma"]["cable_offset_m"].is_f64());
    let pts = v["points"].as_array().unwrap();
    assert_eq!(pts.len(), 12);
    for p in pts {
        assert!(p["id"].as_str().unwrap().starts_with('W'));
        for k in ["x", "y", "z"] {
            assert!(p[k].is_f64() && p["sigma"][k].is_f64());
        }
    }
    let solved = std::fs::read_to_string(&out).unwrap();
    assert!(solved.starts_with("sensor,x,y,z,yaw,pitch,roll,cable_offset,fixed,status,"));
    assert_eq!(solved.lines().count(), 7);
    assert!(solved.lines().nth(1).unwrap().contains(",cable_offset,ok,"));
}

#[test]
fn tdoa_alone_and_save_keep_the_offsets_and_the_walk_in_the_project() {
    let dir = TempDir::new("tdoa_alone_and_save_keep");
    let csv = hall(&dir, &["--aoa-samples", "0"]);
    let f = |name: &str| format!("{csv}/{name}");
    assert!(
        !std::path::Path::new(&f("aoa.csv")).exists(),
        "no AOA file for a TDOA-only site"
    );
    let project = f("site.ron");
    let o = boresight(&[
        "import",
        "--points",
        &f("points.csv"),
        "--sensors",
        &f("sensors.csv"),
        "--tdoa",
        &f("tdoa.csv"),
        "--out",
        &project,
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("TDOA samples in"));
    let o = boresight(&["calibrate", &project, "--save"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let table = text(&o.stdout);
    assert!(table.contains("site adjustment 'tdoa'"), "{table}");
    assert!(table.contains("angles in brackets were not estimated"));
    let saved = boresight::io::load_project(std::path::Path::new(&project)).unwrap();
    assert!(
        saved
            .sensors
            .iter()
            .all(|s| s.solved.as_ref().unwrap().cable_offset_m.is_some())
    );
    let w = saved.points.iter().find(|p| p.id == "W01").unwrap();
    assert!(
        !w.surveyed && w.point_in_world.norm() > 1.0,
        "estimate stored"
    );
}

#[test]
fn bad_tdoa_input_exits_2_names_the_place_and_writes_nothing() {
    let dir = TempDir::new("bad_tdoa_input_exits_2_n");
    let csv = hall(&dir, &[]);
    let f = |name: &str| format!("{csv}/{name}");
    let bad = f("bad.csv");
    std::fs::write(
        &bad,
        "point,sensor,reference,tdoa_m\nP1,S2,S1,0.5\nP1,S3,S3,0.1\n",
    )
    .unwrap();
    let out = f("out.csv");
    let o = boresight(&[
        "calibrate",
        "--points",
        &f("points.csv"),
        "--sensors",
        &f("sensors.csv"),
        "--tdoa",
        &bad,
        "--out",
        &out,
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("bad.csv:3:7: sensor 'S3' is its own reference"),
        "{}",
        text(&o.stderr)
    );
    assert!(!std::path::Path::new(&out).exists());
    std::fs::write(&bad, "point,sensor,reference,tdoa_m\nP1,S2,S9,0.5\n").unwrap();
    let o = boresight(&[
        "calibrate",
        "--points",
        &f("points.csv"),
        "--sensors",
        &f("sensors.csv"),
        "--tdoa",
        &bad,
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("bad.csv:2:7: unknown sensor 'S9'"),
        "{}",
        text(&o.stderr)
    );
    std::fs::write(&bad, "point,sensor,reference,tdoa_m\nP1,S2,S1,nan\n").unwrap();
    let o = boresight(&[
        "calibrate",
        "--points",
        &f("points.csv"),
        "--sensors",
        &f("sensors.csv"),
        "--tdoa",
        &bad,
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("bad.csv:2:10:"),
        "{}",
        text(&o.stderr)
    );
    // A TDOA calibration of a site with no TDOA: exit 2, the reason.
    let o = boresight(&[
        "calibrate",
        "--points",
        &f("points.csv"),
        "--sensors",
        &f("sensors.csv"),
        "--aoa",
        &f("aoa.csv"),
        "--adjust",
        "tdoa",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("needs TDOA samples"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn a_gauge_nothing_fixes_exits_1_with_what_is_undetermined() {
    let dir = TempDir::new("a_gauge_nothing_fixes_ex");
    let csv = hall(&dir, &["--aoa-samples", "0", "--surveyed", "0"]);
    let f = |name: &str| format!("{csv}/{name}");
    let o = boresight(&[
        "calibrate",
        "--points",
        &f("points.csv"),
        "--sensors",
        &f("sensors.csv"),
        "--tdoa",
        &f("tdoa.csv"),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    let all = text(&o.stdout) + &text(&o.stderr);
    assert!(all.contains("ill_conditioned"), "{all}");
    assert!(all.contains("not determined"), "{all}");
}

/// `export` writes the poses `calibrate` shows: the site adjustment's for a project with TDOA
/// (the same bytes as `calibrate --out`), not the per-sensor solve's.
#[test]
fn export_writes_the_adjustments_poses() {
    let dir = TempDir::new("export_writes_the_adjust");
    let project = dir.path_arg("hall.ron");
    let o = boresight(&["simulate", "hall", "--walk", "12", "--out", &project]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let (calibrated, exported) = (dir.path_arg("calibrated.csv"), dir.path_arg("exported.csv"));
    let o = boresight(&["calibrate", &project, "--out", &calibrated]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let o = boresight(&["export", &project, "--format", "csv", "--out", &exported]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let (a, b) = (
        std::fs::read_to_string(&calibrated).unwrap(),
        std::fs::read_to_string(&exported).unwrap(),
    );
    assert_eq!(a, b);
    // The adjustment's CSV carries the estimated cable offsets (the per-sensor one has none).
    let s2 = b.lines().find(|l| l.starts_with("S2,")).unwrap();
    assert!(!s2.split(',').nth(7).unwrap().is_empty(), "{s2}");
    let o = boresight(&["export", &project, "--format", "json"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["points"].as_array().is_some_and(|p| p.len() == 12), "{v}");
    assert!(v["sensors"][1]["cable_offset_m"].is_number());
}
