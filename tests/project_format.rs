//! The project file format (docs/file-formats.md "Project file"): format 2 packs the samples
//! as little-endian f64 base64 columns with a count and a CRC-32 per series; format 1 (decimal
//! degree tuples) still opens and is upgraded on save; damaged sample blocks are refused with
//! the sensor, point, column and place; nothing half-read is returned.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};

use boresight::io::{
    FORMAT_VERSION, IoError, Progress, load_project, load_project_with, parse_project,
    project_to_string, save_project, save_project_with,
};
use boresight::model::{Project, SampleSeries};
use boresight::session::{Document, Edit};
use boresight::sim::{example_project, large_site};

fn v1_fixture() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/thesis-external-v1.ron")
}

fn temp_dir() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

#[test]
fn a_version_1_file_opens_and_is_upgraded_on_save() {
    let old = load_project(&v1_fixture()).unwrap();
    let example = example_project().unwrap();
    // Version 1 wrote the shortest decimal degrees that convert back to the radians, which is
    // exact for nearly every double and 1 ulp off for the rest.
    assert_eq!(old.sensors, example.sensors);
    assert_eq!(old.points, example.points);
    assert_eq!(old.settings, example.settings);
    assert_eq!(old.samples.len(), example.samples.len());
    for (a, b) in old.samples.iter().zip(&example.samples) {
        assert_eq!(
            (&a.sensor, &a.point, a.len()),
            (&b.sensor, &b.point, b.len())
        );
        for (x, y) in a.azimuth_rad().iter().zip(b.azimuth_rad()) {
            assert!((x - y).abs() <= 1e-15, "{x} vs {y}");
        }
    }
    let dir = temp_dir();
    let path = dir.path().join("upgraded.ron");
    save_project(&path, &old).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains(&format!("format_version: {FORMAT_VERSION},")));
    assert_eq!(FORMAT_VERSION, 2);
    assert!(!text.contains("aoa_deg"), "samples still as decimal tuples");
    // Saving the upgraded project and reading it back is bit-exact.
    let back = load_project(&path).unwrap();
    assert_eq!(back, old);
    for (a, b) in back.samples.iter().zip(&old.samples) {
        let bits = |s: &SampleSeries| {
            s.azimuth_rad()
                .iter()
                .chain(s.elevation_rad())
                .map(|v| v.to_bits())
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(a), bits(b));
    }
}

#[test]
fn format_2_round_trips_bit_exact_with_times_and_awkward_names() {
    let mut p = large_site(3, 4, 50, 7);
    p.name = "Hall \"B\" \\ north\nwing — Ünïcode".into();
    p.sensors[0].label = Some("r#\"raw\"# and a quote \" and a backslash \\".into());
    // Times on one series, none on the others; an exact -0.0 and a subnormal.
    let t: Vec<f64> = (0..p.samples[0].len())
        .map(|i| 1712.0 + i as f64 / 30.0)
        .collect();
    let columns = p.samples[0].columns_mut();
    columns.time_s = t;
    columns.elevation_rad[0] = -0.0;
    columns.azimuth_rad[1] = f64::MIN_POSITIVE / 4.0;
    let text = project_to_string(&p).unwrap();
    let back = parse_project(Path::new("p.ron"), &text).unwrap();
    assert_eq!(back.name, p.name);
    // Poses are decimal degrees in the file (the shortest that converts back, within 1 ulp).
    for (a, b) in back.sensors.iter().zip(&p.sensors) {
        assert_eq!((&a.id, &a.label), (&b.id, &b.label));
        let (x, y) = (a.rough_pose.to_array(), b.rough_pose.to_array());
        assert!(
            x.iter().zip(&y).all(|(u, v)| (u - v).abs() <= 1e-15),
            "{x:?} vs {y:?}"
        );
    }
    assert_eq!(back.points, p.points);
    // Samples are bit-exact.
    assert!(back.samples == p.samples, "samples differ");
    assert_eq!(
        back.samples[0].elevation_rad()[0].to_bits(),
        (-0.0f64).to_bits()
    );
    assert_eq!(back.name, p.name);
    assert_eq!(back.sensors[0].label, p.sensors[0].label);
    // Saving again gives the same file.
    assert_eq!(project_to_string(&back).unwrap(), text);
    // What a person reads stays plain RON.
    assert!(text.contains("sensors: ["));
    assert!(text.contains("count: 50,"));
    assert!(text.contains("time_s: \""));
}

/// The example's text with one edit, and the error it gives.
fn damaged(edit: impl FnOnce(&str) -> String) -> String {
    let text = project_to_string(&example_project().unwrap()).unwrap();
    let bad = edit(&text);
    assert_ne!(bad, text, "the edit changed nothing");
    match parse_project(Path::new("site.ron"), &bad) {
        Ok(_) => panic!("damaged file accepted"),
        Err(e) => e.to_string(),
    }
}

/// Line (1-based) of the first occurrence of `pattern`.
fn line_of(text: &str, pattern: &str) -> usize {
    let at = text.find(pattern).unwrap();
    text[..at].matches('\n').count() + 1
}

#[test]
fn damaged_sample_blocks_name_the_series_and_the_place() {
    let text = project_to_string(&example_project().unwrap()).unwrap();
    let az_line = line_of(&text, "azimuth_rad: \"");
    let el_line = line_of(&text, "elevation_rad: \"");
    let crc_line = line_of(&text, "crc32:");
    // A character outside the base64 alphabet: its exact column.
    let e = damaged(|t| t.replacen("azimuth_rad: \"", "azimuth_rad: \"AB*", 1));
    let col = "            azimuth_rad: \"".len() + 3;
    assert!(
        e.starts_with(&format!(
            "site.ron:{az_line}:{col}: samples of sensor 'S1' at point 'P01': azimuth_rad: not valid base64 at character 3 ('*')"
        )),
        "{e}"
    );
    // Truncated: four base64 characters (3 bytes) gone.
    let e = damaged(|t| {
        let at = t.find("elevation_rad: \"").unwrap() + "elevation_rad: \"".len();
        format!("{}{}", &t[..at], &t[at + 4..])
    });
    assert!(
        e.starts_with(&format!("site.ron:{el_line}:"))
            && e.contains("samples of sensor 'S1' at point 'P01': elevation_rad: holds ")
            && e.contains("not a whole number of 8-byte values"),
        "{e}"
    );
    // A count that does not match.
    let e = damaged(|t| t.replacen("count: 95,", "count: 96,", 1));
    assert!(
        e.contains("sensor 'S1' at point 'P01': azimuth_rad: holds 95 values, but count says 96"),
        "{e}"
    );
    // A changed value that is still valid base64: the checksum.
    let e = damaged(|t| {
        let at = t.find("azimuth_rad: \"").unwrap() + "azimuth_rad: \"".len() + 5;
        let c = if &t[at..at + 1] == "A" { "B" } else { "A" };
        format!("{}{c}{}", &t[..at], &t[at + 1..])
    });
    assert!(
        e.contains("sensor 'S1' at point 'P01': crc32: checksum mismatch"),
        "{e}"
    );
    let line: usize = e.split(':').nth(1).unwrap().parse().unwrap();
    assert_eq!(line, crc_line, "{e}");
    assert!(e.starts_with(&format!("site.ron:{crc_line}:13:")), "{e}");
    // A file cut in the middle of a sample block: a RON error with its place.
    let e = damaged(|t| t[..t.len() / 2].to_string());
    assert!(e.starts_with("site.ron:"), "{e}");
    // Decoded values are checked like any others: a NaN sample.
    let e = damaged(|t| {
        let mut p = parse_project(Path::new("x"), t).unwrap();
        p.samples[2].columns_mut().azimuth_rad[4] = f64::NAN;
        // Bypass save's validation: write the text directly.
        project_to_string(&p).unwrap()
    });
    assert!(e.contains("value #5 is not finite"), "{e}");
}

#[test]
fn versions_outside_the_range_are_refused_by_number() {
    let text = project_to_string(&example_project().unwrap()).unwrap();
    let e = parse_project(
        Path::new("n.ron"),
        &text.replacen("format_version: 2,", "format_version: 3,", 1),
    )
    .unwrap_err();
    assert!(matches!(e, IoError::Version { found: 3, .. }), "{e}");
    assert!(e.to_string().contains("newer Boresight"), "{e}");
    let e =
        parse_project(Path::new("n.ron"), "(name: \"x\", sensors: [], points: [])").unwrap_err();
    assert!(e.to_string().contains("no 'format_version' field"), "{e}");
    // A version-2 file with version-1 samples is a clear RON error, not a half-read project.
    let v1 = std::fs::read_to_string(v1_fixture()).unwrap();
    let e = parse_project(
        Path::new("m.ron"),
        &v1.replacen("format_version: 1,", "format_version: 2,", 1),
    )
    .unwrap_err();
    assert!(e.to_string().contains("aoa_deg"), "{e}");
}

#[test]
fn progress_is_reported_and_cancel_changes_nothing() {
    let dir = temp_dir();
    let path = dir.path().join("big.ron");
    let project = large_site(20, 10, 200, 3);
    let progress = Progress::new();
    save_project_with(&path, &project, &progress).unwrap();
    let (done, total) = progress.get();
    assert!(done > 0 && total > 0, "{done}/{total}");
    let on_disk = std::fs::read(&path).unwrap();
    assert!(
        done as usize >= on_disk.len() * 9 / 10,
        "{done} of {}",
        on_disk.len()
    );

    let progress = Progress::new();
    let back = load_project_with(&path, &progress).unwrap();
    assert!(back.samples == project.samples, "samples differ");
    let (done, total) = progress.get();
    assert_eq!(done, total);
    assert_eq!(total, 2 * on_disk.len() as u64);

    // A cancelled open returns Cancelled; a cancelled save keeps the file as it was.
    let cancelled = Progress::new();
    cancelled.cancel();
    let e = load_project_with(&path, &cancelled).unwrap_err();
    assert!(matches!(e, IoError::Cancelled { .. }), "{e}");
    let mut other: Project = project.clone();
    other.name = "changed".into();
    let e = save_project_with(&path, &other, &cancelled).unwrap_err();
    assert!(matches!(e, IoError::Cancelled { .. }), "{e}");
    assert_eq!(std::fs::read(&path).unwrap(), on_disk);
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(leftovers.len(), 1, "temporary files left: {leftovers:?}");
}

#[test]
fn samples_are_stored_once_across_clones_undo_and_snapshots() {
    let project = large_site(10, 5, 100, 11);
    let copy = project.clone();
    assert!(
        copy.samples
            .iter()
            .zip(&project.samples)
            .all(|(a, b)| a.shares_samples_with(b))
    );
    // Replacing the project (an import) keeps the old one in the undo record without copying
    // its samples, and undo gives back the very same stored columns.
    let mut doc = Document::new(project.clone(), None);
    let (snapshot, _) = doc.snapshot();
    assert!(snapshot.samples[0].shares_samples_with(&project.samples[0]));
    let mut imported = project.clone();
    imported.name = "imported".into();
    imported.samples.truncate(3);
    doc.apply(Edit::ReplaceProject(Box::new(imported)), "import", None)
        .unwrap();
    assert_eq!(doc.project().samples.len(), 3);
    doc.undo().unwrap();
    assert_eq!(doc.project().samples.len(), project.samples.len());
    assert!(
        doc.project()
            .samples
            .iter()
            .zip(&project.samples)
            .all(|(a, b)| a.shares_samples_with(b))
    );
    // Changing one series copies that one only.
    let mut changed = project.clone();
    changed.samples[1].columns_mut().azimuth_rad[0] += 1e-3;
    assert!(!changed.samples[1].shares_samples_with(&project.samples[1]));
    assert!(changed.samples[0].shares_samples_with(&project.samples[0]));
}
