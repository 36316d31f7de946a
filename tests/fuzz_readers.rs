//! Fuzzing every reader: points.csv, sensors.csv, aoa.csv, visits.csv, the solved-pose CSV
//! (pose files) and the project file, fed (a) arbitrary bytes and (b) structured near-misses —
//! files built from each format's own columns, with values drawn from what breaks parsers
//! (empty, NaN, ±inf, huge, signs, commas and quotes in fields, non-ASCII, extra and missing
//! fields, comments, blank lines, duplicate ids, ids that point nowhere). Every reader must
//! return either a value or an error naming the file with a line and column — never panic,
//! never hand back a non-finite number.
//!
//! Coverage-guided fuzzing (cargo-fuzz, AFL) needs a nightly compiler or extra tools this
//! project's toolchain does not have; this harness runs on stable inside `cargo test`
//! (256 cases per reader by default). A longer run: `PROPTEST_CASES=20000 cargo test --release
//! --test fuzz_readers`.
#![allow(clippy::unwrap_used)] // test helpers fail loudly

mod common;

use std::path::{Path, PathBuf};

use boresight::io::{
    IoError, parse_project, read_aoa, read_points, read_pose_set, read_sensors, read_visits,
};
use boresight::model::Project;
use common::TempDir;
use proptest::prelude::*;

thread_local! {
    static DIR: TempDir = TempDir::new(&format!("fuzz-{:?}", std::thread::current().id()).replace(['(', ')'], ""));
}

fn write(name: &str, bytes: &[u8]) -> PathBuf {
    DIR.with(|d| {
        let p = d.path(name);
        std::fs::write(&p, bytes).unwrap();
        p
    })
}

/// An error must name the file and a place in it (or be the OS's, naming the file).
fn check_error(path: &Path, e: &IoError) {
    let text = e.to_string();
    let name = path.display().to_string();
    assert!(text.starts_with(&name), "{text}");
    if let IoError::Parse { at, .. } = e {
        assert!(at.line >= 1 && at.column >= 1, "{text}");
    }
}

fn example() -> &'static Project {
    static P: std::sync::OnceLock<Project> = std::sync::OnceLock::new();
    P.get_or_init(|| boresight::sim::example_project().unwrap())
}

fn example_text() -> &'static str {
    static T: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    T.get_or_init(|| boresight::io::project_to_string(example()).unwrap())
}

/// Values that break parsers.
fn nasty_value() -> impl Strategy<Value = String> {
    prop_oneof![
        Just(String::new()),
        Just("NaN".to_owned()),
        Just("inf".to_owned()),
        Just("-inf".to_owned()),
        Just("1e308".to_owned()),
        Just("1e999".to_owned()),
        Just("-0".to_owned()),
        Just("\"1,5\"".to_owned()),
        Just("\"unterminated".to_owned()),
        Just("°".to_owned()),
        Just("P01".to_owned()),
        Just("S1".to_owned()),
        Just("ok".to_owned()),
        Just("calibration".to_owned()),
        Just("test".to_owned()),
        Just("x y".to_owned()),
        (-1e4f64..1e4).prop_map(|v| format!("{v}")),
        (-400.0f64..400.0).prop_map(|v| format!("{v:.3}")),
        "[a-zA-Z0-9_.+-]{0,12}",
        "\\PC{0,6}",
    ]
}

/// A CSV made of `columns` (some dropped or doubled) and rows of nasty values.
fn csv_like(columns: &'static [&'static str]) -> impl Strategy<Value = String> {
    let header =
        proptest::sample::subsequence(columns.to_vec(), 0..=columns.len()).prop_flat_map(|cols| {
            let n = cols.len();
            (
                Just(cols),
                proptest::collection::vec(
                    proptest::collection::vec(nasty_value(), 0..=n + 2),
                    0..8,
                ),
                proptest::bool::ANY,
                proptest::bool::ANY,
            )
        });
    header.prop_map(|(cols, rows, comment, blank)| {
        let mut out = String::new();
        if comment {
            out.push_str("# a comment\n");
        }
        out.push_str(&cols.join(","));
        out.push('\n');
        for r in rows {
            out.push_str(&r.join(","));
            out.push('\n');
            if blank {
                out.push('\n');
            }
        }
        out
    })
}

const POINTS: &[&str] = &["point", "x", "y", "z", "sigma", "role"];
const SENSORS: &[&str] = &[
    "sensor",
    "x",
    "y",
    "z",
    "yaw",
    "pitch",
    "roll",
    "label",
    "fixed",
    "cable_offset",
];
const AOA: &[&str] = &[
    "sensor",
    "point",
    "azimuth",
    "elevation",
    "azimuth_rad",
    "elevation_rad",
    "time",
];
const VISITS: &[&str] = &["point", "start", "end"];
const POSES: &[&str] = &[
    "sensor",
    "x",
    "y",
    "z",
    "yaw",
    "pitch",
    "roll",
    "status",
    "iterations",
    "rms_deg",
];

fn run_all(bytes: &[u8]) {
    let project = example();
    let path = write("points.csv", bytes);
    match read_points(&path) {
        Ok((points, _)) => assert!(
            points
                .iter()
                .all(|p| p.point_in_world.iter().all(|v| v.is_finite()))
        ),
        Err(e) => check_error(&path, &e),
    }
    let path = write("sensors.csv", bytes);
    match read_sensors(&path) {
        Ok((sensors, _)) => {
            assert!(
                sensors
                    .iter()
                    .all(|s| s.rough_pose.to_array().iter().all(|v| v.is_finite()))
            )
        }
        Err(e) => check_error(&path, &e),
    }
    let path = write("aoa.csv", bytes);
    match read_aoa(&path, &project.sensors, &project.points, None) {
        Ok((series, _)) => assert!(series.iter().all(|s| {
            s.azimuth_rad()
                .iter()
                .chain(s.elevation_rad())
                .all(|v| v.is_finite())
        })),
        Err(e) => check_error(&path, &e),
    }
    let path = write("visits.csv", bytes);
    if let Err(e) = read_visits(&path, &project.points) {
        check_error(&path, &e);
    }
    let path = write("poses.csv", bytes);
    if let Err(e) = read_pose_set(&path, project) {
        check_error(&path, &e);
    }
    let path = write("site.ron", bytes);
    match std::str::from_utf8(bytes) {
        Ok(text) => {
            if let Err(e) = parse_project(&path, text) {
                check_error(&path, &e);
            }
        }
        Err(_) => {
            if let Err(e) = boresight::io::load_project(&path) {
                check_error(&path, &e);
            }
        }
    }
}

proptest! {
    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        run_all(&bytes);
    }

    #[test]
    fn near_miss_points(text in csv_like(POINTS)) {
        run_all(text.as_bytes());
    }

    #[test]
    fn near_miss_sensors(text in csv_like(SENSORS)) {
        run_all(text.as_bytes());
    }

    #[test]
    fn near_miss_aoa(text in csv_like(AOA)) {
        run_all(text.as_bytes());
    }

    #[test]
    fn near_miss_visits(text in csv_like(VISITS)) {
        run_all(text.as_bytes());
    }

    #[test]
    fn near_miss_pose_files(text in csv_like(POSES)) {
        run_all(text.as_bytes());
    }

    /// The example project's file with one span of it replaced by a nasty value: broken
    /// projects are errors at a place, never panics.
    #[test]
    fn mutated_project_files(at in 0.0f64..1.0, len in 0usize..40, value in nasty_value()) {
        let text = example_text();
        let start = ((text.len() as f64 * at) as usize).min(text.len());
        let start = (0..=start).rev().find(|&i| text.is_char_boundary(i)).unwrap_or(0);
        let end = (start + len).min(text.len());
        let end = (end..=text.len()).find(|&i| text.is_char_boundary(i)).unwrap_or(text.len());
        let mutated = format!("{}{}{}", &text[..start], value, &text[end..]);
        let path = write("mutated.ron", mutated.as_bytes());
        if let Err(e) = parse_project(&path, &mutated) {
            check_error(&path, &e);
        }
    }
}
