//! The CSV interchange files and the RON project file (CONVENTIONS.md "Interchange files"):
//! both ways of assigning samples to points, every error naming file, line and column, round
//! trips, and atomic, lossless saves.
#![allow(clippy::unwrap_used)] // test helpers fail loudly

mod common;

use std::path::Path;

use common::TempDir;

use boresight::io::{
    SitePaths, import_site, load_project, parse_project, project_to_string, save_project,
};
use boresight::model::{FixedParams, Role};
use boresight::sim::generate_example_project;

const POINTS: &str = "# surveyed\npoint,x,y,z,sigma,role\nP01,1.0,1.0,0.91,0.005,calibration\nP02,3.0,1.0,0.91,,\nT1,2.0,2.0,0.91,0.01,test\n";
const SENSORS: &str = "sensor,x,y,z,yaw,pitch,roll,cable_offset,fixed\nS1,0.5,0.4,2.3,25,-15,0,,\nS2,0.4,4.35,2.36,-26,-19,0,,x y z\n";

fn site(dir: &TempDir, aoa: &str, visits: Option<&str>) -> SitePaths {
    SitePaths {
        points: dir.file("points.csv", POINTS),
        sensors: dir.file("sensors.csv", SENSORS),
        aoa: dir.file("aoa.csv", aoa),
        visits: visits.map(|v| dir.file("visits.csv", v)),
    }
}

#[test]
fn samples_by_point_column() {
    let dir = TempDir::new("point");
    let aoa = "sensor,point,azimuth,elevation,time\nS1,P01,12.31,-21.07,1712.25\nS1,P01,12.35,-21.1,1712.35\nS2,P02,-3.0,-10.0,\n";
    let imported = import_site(&site(&dir, aoa, None), "t").unwrap();
    let p = imported.project;
    assert_eq!(p.sensors.len(), 2);
    assert_eq!(p.sensors[1].fixed, FixedParams::POSITION);
    assert_eq!(p.points[2].role, Role::Test);
    assert_eq!(p.points[1].sigma_m, None);
    assert_eq!(p.samples.len(), 2);
    assert_eq!(
        (
            p.samples[0].sensor.as_str(),
            p.samples[0].point.as_str(),
            p.samples[0].len()
        ),
        ("S1", "P01", 2)
    );
    assert!(
        (p.samples[0].azimuth_rad()[0] - 12.31f64.to_radians()).abs() < 1e-15,
        "degrees become radians once"
    );
    assert_eq!(p.samples[0].time_s(), vec![1712.25, 1712.35]);
    assert!(p.samples[1].time_s().is_empty());
    assert!(imported.warnings.is_empty());
}

#[test]
fn samples_by_visits_and_radians() {
    let dir = TempDir::new("visits");
    let aoa = "sensor,azimuth_rad,elevation_rad,time,rssi\nS1,0.2,-0.3,10.5,-70\nS1,0.21,-0.31,11.0,-70\nS2,0.1,0.0,20.2,-60\nS2,0.1,0.0,30.0,-60\n";
    let visits = "point,start,end,kind\nP01,10.0,11.0,dwell\nP02,20.0,21.0,pass\n";
    let imported = import_site(&site(&dir, aoa, Some(visits)), "t").unwrap();
    let p = &imported.project;
    assert_eq!(p.samples.len(), 2);
    assert_eq!(
        (p.samples[0].point.as_str(), p.samples[0].len()),
        ("P01", 2)
    );
    assert_eq!(p.samples[0].azimuth_rad(), vec![0.2, 0.21]);
    assert_eq!(
        (p.samples[1].sensor.as_str(), p.samples[1].point.as_str()),
        ("S2", "P02")
    );
    let w: Vec<String> = imported.warnings.iter().map(ToString::to_string).collect();
    assert!(
        w.iter().any(|w| w.contains("unknown column 'rssi'")),
        "{w:?}"
    );
    assert!(
        w.iter()
            .any(|w| w.contains("1 of 4 samples fall in no visit")),
        "{w:?}"
    );
}

/// Each malformed file is refused with `file:line:column: message`.
#[test]
fn bad_files_name_file_line_and_column() {
    let dir = TempDir::new("bad");
    let cases: &[(&str, &str, &str)] = &[
        (
            "sensor,point,azimuth,elevation\nS1,P01,1,2\nS9,P01,1,2\n",
            "aoa.csv:3:1: unknown sensor 'S9'",
            "unknown sensor",
        ),
        (
            "sensor,point,azimuth,elevation\nS1,P07,1,2\n",
            "aoa.csv:2:4: unknown point 'P07'",
            "unknown point",
        ),
        (
            "sensor,point,azimuth,elevation\nS1,P01,NaN,2\n",
            "aoa.csv:2:8: 'azimuth': \"NaN\" is not a finite number",
            "NaN",
        ),
        (
            "sensor,point,azimuth,elevation\nS1,P01,10,95\n",
            "aoa.csv:2:11: 'elevation' = 95 is outside [-90, 90]",
            "range",
        ),
        (
            "sensor,point,azimuth,elevation\nS1,P01,1,abc\n",
            "aoa.csv:2:10: 'elevation': \"abc\" is not a number",
            "text",
        ),
        (
            "sensor,point,azimuth\nS1,P01,1\n",
            "aoa.csv:1:1: missing column 'elevation'",
            "missing column",
        ),
        ("", "aoa.csv:1:1: the file is empty", "empty"),
        (
            "sensor,azimuth,elevation\nS1,1,2\n",
            "aoa.csv:1:1: no 'point' column: give a visits file",
            "no point column",
        ),
    ];
    for (aoa, expected, what) in cases {
        let paths = site(&dir, aoa, None);
        let err = import_site(&paths, "t").unwrap_err().to_string();
        let rel = err.replace(&format!("{}/", dir.0.display()), "");
        assert!(
            rel.starts_with(expected),
            "{what}: got '{rel}', expected '{expected}'"
        );
    }
    let mut paths = site(&dir, "sensor,point,azimuth,elevation\nS1,P01,1,2\n", None);
    paths.sensors = dir.file(
        "sensors.csv",
        "sensor,x,y,z,yaw,pitch,roll\nS1,0,0,2,0,0,0\nS1,1,0,2,0,0,0\n",
    );
    let err = import_site(&paths, "t").unwrap_err().to_string();
    assert!(
        err.ends_with("sensors.csv:3:1: duplicate sensor id 'S1' (first on line 2)"),
        "{err}"
    );
    paths.sensors = dir.file(
        "sensors.csv",
        "sensor,x,y,z,yaw,pitch,roll\nS1,0,0,2,0,0,200\n",
    );
    let err = import_site(&paths, "t").unwrap_err().to_string();
    assert!(
        err.ends_with("sensors.csv:2:14: 'roll' = 200 is outside [-180, 180]"),
        "{err}"
    );
    let visits_bad = "point,start,end\nP01,10,9\n";
    let paths = site(
        &dir,
        "sensor,azimuth,elevation,time\nS1,1,2,3\n",
        Some(visits_bad),
    );
    let err = import_site(&paths, "t").unwrap_err().to_string();
    assert!(
        err.ends_with("visits.csv:2:8: 'end' = 9 is before 'start' = 10"),
        "{err}"
    );
    let missing = SitePaths {
        points: dir.0.join("nope.csv"),
        ..paths
    };
    let err = import_site(&missing, "t").unwrap_err().to_string();
    assert!(err.contains("nope.csv"), "{err}");
}

#[test]
fn project_round_trips_exactly() {
    let mut project = generate_example_project(3);
    project.sensors[0].fixed = FixedParams::POSITION;
    project.sensors[1].cable_offset_m = Some(337.1);
    let cal = boresight::solve::SiteCalibration::run(&project);
    cal.store_in(&mut project);
    let text = project_to_string(&project).unwrap();
    let back = parse_project(Path::new("x.ron"), &text).unwrap();
    // What a person entered or a log recorded comes back bit for bit ...
    assert_eq!(back.points, project.points);
    assert_eq!(back.settings, project.settings);
    assert!(back.samples == project.samples, "samples differ");
    for (a, b) in back.sensors.iter().zip(&project.sensors) {
        assert_eq!(
            (
                &a.id,
                &a.label,
                a.rough_pose,
                a.fixed,
                a.cable_offset_m,
                a.fov
            ),
            (
                &b.id,
                &b.label,
                b.rough_pose,
                b.fixed,
                b.cable_offset_m,
                b.fov
            )
        );
        // ... computed values in degrees to within one ulp of their radians,
        let (sa, sb) = (a.solved.as_ref().unwrap(), b.solved.as_ref().unwrap());
        for (x, y) in sa.pose.to_array().iter().zip(sb.pose.to_array()) {
            assert!(
                (x - y).abs() <= 2.0 * f64::EPSILON * y.abs().max(1e-300),
                "{x} vs {y}"
            );
        }
        assert_eq!(
            (sa.status, sa.method, sa.iterations),
            (sb.status, sb.method, sb.iterations)
        );
    }
    // ... and saving what was loaded gives the same file: nothing drifts.
    assert_eq!(project_to_string(&back).unwrap(), text);
    // Readable: units in field names, one sensor per block, comments allowed.
    assert!(
        text.contains("position_m: (")
            && text.contains("yaw_deg:")
            && text.contains("azimuth_rad: \"")
    );
    let commented = text.replacen("sensors: [", "// the base stations\n    sensors: [", 1);
    assert_eq!(parse_project(Path::new("x.ron"), &commented).unwrap(), back);
}

#[test]
fn bad_project_files_are_clear() {
    let text = project_to_string(&generate_example_project(1)).unwrap();
    let e = parse_project(
        Path::new("p.ron"),
        &text.replace("format_version: 2", "format_version: 3"),
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("version 3") && e.to_string().contains("newer"),
        "{e}"
    );
    let e = parse_project(Path::new("p.ron"), &text.replace("format_version: 2,", "")).unwrap_err();
    assert!(e.to_string().contains("no 'format_version'"), "{e}");
    let e = parse_project(Path::new("p.ron"), &text.replacen("yaw_deg", "yow_deg", 1))
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("p.ron:24:") && e.contains("yow_deg"), "{e}");
    let dup = text.replacen("id: \"S2\"", "id: \"S1\"", 1);
    let second = dup.match_indices("id: \"S1\"").nth(1).unwrap().0;
    let line = dup[..second].matches('\n').count() + 1;
    let e = parse_project(Path::new("p.ron"), &dup)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with(&format!("p.ron:{line}:13:")) && e.contains("sensor id 'S1' is used twice"),
        "{e}"
    );
    // Semantic errors name the entry they are about, not line 1.
    let bad = |from: &str, to: &str| {
        parse_project(Path::new("p.ron"), &text.replacen(from, to, 1))
            .unwrap_err()
            .to_string()
    };
    let e = bad("pitch_deg: -25.0", "pitch_deg: -95.0");
    assert!(e.contains("pitch") && e.starts_with("p.ron:22:"), "{e}");
    let e = bad("fixed: \"\"", "fixed: \"x q\"");
    assert!(
        e.contains("'q' is not a pose parameter") && e.starts_with("p.ron:25:"),
        "{e}"
    );
    let e = bad("huber_k_sigma: 1.345", "huber_k_sigma: 0.0");
    assert!(
        e.contains("huber_k_sigma must be a positive number") && e.starts_with("p.ron:9:"),
        "{e}"
    );
    let e = bad("fov_azimuth_deg: 65.0", "fov_azimuth_deg: 90.0");
    assert!(e.contains("(0, 90)") && e.starts_with("p.ron:22:"), "{e}");
    let e = parse_project(
        Path::new("p.ron"),
        &text.replacen("point: \"P01\"", "point: \"P99\"", 1),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("unknown point 'P99'") && !e.starts_with("p.ron:1:1"),
        "{e}"
    );
    let e = parse_project(
        Path::new("p.ron"),
        "(format_version: 2, name: \"x\", sensors: [",
    )
    .unwrap_err()
    .to_string();
    assert!(e.starts_with("p.ron:1:"), "{e}");
}

#[test]
fn saves_are_atomic_and_failed_loads_change_nothing() {
    let dir = TempDir::new("save");
    let path = dir.0.join("site.ron");
    let project = generate_example_project(2);
    save_project(&path, &project).unwrap();
    assert_eq!(load_project(&path).unwrap(), project);
    // An invalid project is refused and the file on disk stays as it was.
    let before = std::fs::read(&path).unwrap();
    let mut bad = project.clone();
    bad.points.push(bad.points[0].clone());
    assert!(save_project(&path, &bad).is_err());
    assert_eq!(std::fs::read(&path).unwrap(), before);
    // A save into a missing directory fails and leaves no temporary files behind.
    assert!(save_project(&dir.0.join("missing/site.ron"), &project).is_err());
    let names: Vec<_> = std::fs::read_dir(&dir.0)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");
}
