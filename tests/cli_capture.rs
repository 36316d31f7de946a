//! `boresight capture` (CONVENTIONS "Vendor logs", "Exit codes"): records the tag at one
//! point from a live source into a project and saves it; the recorded samples are the log's,
//! mapped to the Boresight convention. Bad input exits 2 and writes nothing.
#![allow(clippy::unwrap_used)]

mod common;

use std::fmt::Write as _;

use boresight::io::{boresight_to_ublox, load_project, save_project};
use boresight::model::SampleSeries;
use boresight::sim::example_project;
use common::TempDir;
use common::cli::{boresight, text};

/// The example without its samples at `point` saved in `dir`, and a u-blox `+UUDF` log of
/// them (10 ms apart, whole degrees as the anchors print them).
fn project_and_log(dir: &TempDir, point: &str) -> (String, String, Vec<SampleSeries>) {
    let mut project = example_project().unwrap();
    let (taken, kept): (Vec<_>, Vec<_>) = project.samples.drain(..).partition(|s| s.point == point);
    project.samples = kept;
    let path = dir.path("site.ron");
    save_project(&path, &project).unwrap();
    let mut log = String::new();
    let longest = taken.iter().map(SampleSeries::len).max().unwrap();
    let mut t_ms = 1000;
    for k in 0..longest {
        for s in taken.iter().filter(|s| k < s.len()) {
            let (az, el) = boresight_to_ublox(s.azimuth_rad()[k], s.elevation_rad()[k]);
            writeln!(
                log,
                "+UUDF:CCF9578E0D8A,-42,{:.0},{:.0},-43,37,\"{}\",\"\",{t_ms},{k}",
                az.clamp(-90.0, 90.0),
                el.clamp(-90.0, 90.0),
                s.sensor
            )
            .unwrap();
            t_ms += 10;
        }
    }
    let log_path = dir.file_arg("anchors.log", &log);
    (path.display().to_string(), log_path, taken)
}

#[test]
fn capture_records_a_replayed_ublox_log_at_the_point_and_saves_it() {
    let dir = TempDir::new("cli-capture-replay");
    let project = example_project().unwrap();
    let point = project.points[6].id.clone();
    let (site, log, taken) = project_and_log(&dir, &point);
    let out = dir.path_arg("recorded.ron");
    let source = format!("replay:{log}@100");
    let o = boresight(&[
        "capture",
        &site,
        "--source",
        &source,
        "--at-point",
        &point,
        "--seconds",
        "60",
        "--out",
        &out,
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let stdout = text(&o.stdout);
    let expected: usize = taken.iter().map(SampleSeries::len).sum();
    assert!(
        stdout.contains(&format!("{expected} samples recorded at {point}")),
        "{stdout}"
    );
    let recorded = load_project(std::path::Path::new(&out)).unwrap();
    for s in &taken {
        let got = recorded
            .samples
            .iter()
            .find(|x| x.point == point && x.sensor == s.sensor)
            .unwrap();
        assert_eq!(got.len(), s.len(), "{}", s.sensor);
        // Whole degrees: within half a degree of the original angles.
        for (a, b) in got.azimuth_rad().iter().zip(s.azimuth_rad()) {
            assert!((a - b).abs() <= 0.5_f64.to_radians() + 1e-12, "{a} vs {b}");
        }
        // The anchors' clock became the samples' times.
        assert_eq!(got.time_s().len(), got.len());
    }
    // The project file named on the command line is unchanged (--out was given).
    let original = load_project(std::path::Path::new(&site)).unwrap();
    assert!(original.samples.iter().all(|s| s.point != point));
    // The recorded project calibrates.
    let o = boresight(&["calibrate", &out]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
}

#[test]
fn capture_refuses_bad_input_and_writes_nothing() {
    let dir = TempDir::new("cli-capture-bad");
    let project = example_project().unwrap();
    let point = project.points[0].id.clone();
    let (site, log, _) = project_and_log(&dir, &point);
    let before = std::fs::read(&site).unwrap();
    let source = format!("replay:{log}");
    for (args, needle) in [
        (
            vec![
                "--source",
                "ftp://x",
                "--at-point",
                &point,
                "--seconds",
                "1",
            ],
            "capture source 'ftp://x'",
        ),
        (
            vec![
                "--source",
                &source,
                "--at-point",
                "nowhere",
                "--seconds",
                "1",
            ],
            "no point 'nowhere'",
        ),
        (
            vec!["--source", &source, "--at-point", &point, "--seconds=-3"],
            "--seconds -3",
        ),
    ] {
        let mut all = vec!["capture", site.as_str()];
        all.extend(args.iter().copied());
        let o = boresight(&all);
        assert_eq!(o.status.code(), Some(2), "{all:?}: {}", text(&o.stderr));
        assert!(text(&o.stderr).contains(needle), "{}", text(&o.stderr));
        assert_eq!(std::fs::read(&site).unwrap(), before);
    }
    // A log of sensors the project does not have records nothing: exit 1, nothing saved.
    let stranger = dir.file_arg(
        "stranger.log",
        "+UUDF:CCF9578E0D8A,-42,10,5,-43,37,\"NOT-HERE\",\"\",100,1\n",
    );
    let source = format!("replay:{stranger}@100");
    let o = boresight(&[
        "capture",
        &site,
        "--source",
        &source,
        "--at-point",
        &point,
        "--seconds",
        "5",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    assert!(text(&o.stdout).contains("NOT-HERE: 0 samples recorded (not in the project"));
    assert_eq!(std::fs::read(&site).unwrap(), before);
}
