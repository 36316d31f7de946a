//! `import_site_to_file` (the command line's `import` of a new site) writes the project file
//! while `aoa.csv` is read when the series come grouped, and otherwise once it has been read.
//! Either way the file is byte for byte what `import_site_with` then `save_project` write;
//! a failed import writes nothing and leaves no temporary behind.
#![allow(clippy::unwrap_used)] // test helpers fail loudly

mod common;

use std::fmt::Write as _;
use std::path::Path;

use boresight::io::{
    Imported, SitePaths, VendorOptions, import_site_to_file_tuned, import_site_with, save_project,
    write_site_csv,
};
use boresight::model::{FixedParams, Project, Role};
use boresight::sim::large_site;
use common::TempDir;

/// Small blocks, so that a small file spans many of them.
const BLOCK: usize = 4096;

fn paths(dir: &Path) -> SitePaths {
    SitePaths {
        points: dir.join("points.csv"),
        sensors: dir.join("sensors.csv"),
        aoa: dir.join("aoa.csv"),
        visits: None,
    }
}

/// The same as the command line's `--fix` and `--role`.
fn prepare(project: &mut Project) {
    for s in &mut project.sensors {
        s.fixed = s.fixed.union(FixedParams::POSITION);
    }
    for p in &mut project.points {
        p.role = Role::Calibration;
    }
}

/// The ordinary way: import, prepare, save. The file's bytes.
fn ordinary(dir: &TempDir, name: &str) -> (Vec<u8>, Imported) {
    let mut imported = import_site_with(&paths(&dir.0), name, &VendorOptions::default()).unwrap();
    prepare(&mut imported.project);
    let out = dir.0.join("ordinary.ron");
    save_project(&out, &imported.project).unwrap();
    (std::fs::read(&out).unwrap(), imported)
}

/// The streamed way; the file's bytes and, when it was written as the CSV was read, how many
/// series the writer had before the reading ended.
fn streamed(dir: &TempDir, name: &str, block: usize) -> (Vec<u8>, Imported, Option<usize>) {
    let out = dir.0.join("streamed.ron");
    let (imported, early) = import_site_to_file_tuned(
        &paths(&dir.0),
        name,
        &VendorOptions::default(),
        prepare,
        &out,
        block,
    )
    .unwrap();
    (std::fs::read(&out).unwrap(), imported, early)
}

/// Imports `dir`'s site both ways with small blocks and checks that the files are the same
/// and no temporary was left; both imports and how many series went early.
fn compare(dir: &TempDir) -> (Imported, Imported, Option<usize>) {
    let (expected, ordinary_import) = ordinary(dir, "site");
    let (bytes, imported, early) = streamed(dir, "site", BLOCK);
    assert!(
        bytes == expected,
        "the streamed file differs from the ordinary save"
    );
    assert_no_temporaries(dir);
    (ordinary_import, imported, early)
}

/// Only the expected files are in the directory (no temporary left behind).
fn assert_no_temporaries(dir: &TempDir) {
    for entry in std::fs::read_dir(&dir.0).unwrap() {
        let name = entry.unwrap().file_name().into_string().unwrap();
        assert!(!name.ends_with(".tmp"), "a temporary was left: {name}");
    }
}

/// A site whose `aoa.csv` is rewritten by `lines` (header included) from the site's samples,
/// given as (sensor, point, azimuth_deg, elevation_deg) in file order.
fn site_with_lines(
    name: &str,
    order: impl Fn(&Project) -> Vec<(String, String, f64, f64)>,
) -> TempDir {
    let dir = TempDir::new(name);
    let project = large_site(6, 5, 40, 7);
    write_site_csv(&project, &dir.0).unwrap();
    let mut text = String::from("sensor,point,azimuth,elevation\n");
    for (s, p, az, el) in order(&project) {
        writeln!(text, "{s},{p},{az},{el}").unwrap();
    }
    std::fs::write(dir.0.join("aoa.csv"), text).unwrap();
    dir
}

/// Every sample of the project, series after series.
fn grouped(project: &Project) -> Vec<(String, String, f64, f64)> {
    project
        .samples
        .iter()
        .flat_map(|s| {
            s.azimuth_rad()
                .iter()
                .zip(s.elevation_rad())
                .map(|(az, el)| {
                    (
                        s.sensor.clone(),
                        s.point.clone(),
                        az.to_degrees(),
                        el.to_degrees(),
                    )
                })
        })
        .collect()
}

#[test]
fn a_grouped_file_is_written_while_it_is_read_and_is_the_ordinary_file() {
    // The file `boresight simulate` writes: series after series, over many blocks.
    let dir = site_with_lines("streamed-grouped", grouped);
    let (expected, ordinary_import) = ordinary(&dir, "site");
    let (bytes, imported, early) = streamed(&dir, "site", BLOCK);
    let series = imported.project.samples.len();
    let early = early.expect("a grouped file is written as it is read");
    assert!(
        early > series / 2,
        "{early} of {series} series were written before the reading ended"
    );
    assert!(
        bytes == expected,
        "the streamed file differs from the ordinary save"
    );
    assert_eq!(imported.project, ordinary_import.project);
    assert_eq!(imported.warnings, ordinary_import.warnings);
    // Whole-file blocks: nothing to hand over early, the series go at the end; same file.
    let (bytes, _, early) = streamed(&dir, "site", 64 << 20);
    assert_eq!(early, Some(0));
    assert!(bytes == expected);
    assert_no_temporaries(&dir);
}

#[test]
fn a_file_grouped_by_point_with_sensors_interleaved_is_streamed_too() {
    // A recording: at each point every sensor hears the tag in turn.
    let dir = site_with_lines("streamed-by-point", |project| {
        let mut lines = Vec::new();
        for point in &project.points {
            let at: Vec<_> = project
                .samples
                .iter()
                .filter(|s| s.point == point.id)
                .collect();
            let longest = at.iter().map(|s| s.len()).max().unwrap_or(0);
            for k in 0..longest {
                for s in &at {
                    if k < s.len() {
                        lines.push((
                            s.sensor.clone(),
                            s.point.clone(),
                            s.azimuth_rad()[k].to_degrees(),
                            s.elevation_rad()[k].to_degrees(),
                        ));
                    }
                }
            }
        }
        lines
    });
    let (_, imported, early) = compare(&dir);
    // A point's series complete together, once a block has passed after its visit.
    let series = imported.project.samples.len();
    assert!(early.unwrap() > series / 2, "{early:?} of {series}");
}

#[test]
fn a_series_that_comes_back_later_falls_back_to_the_ordinary_save() {
    // The first series' last samples come again at the very end: the guess that it was
    // complete was wrong, and the file must still be the ordinary one.
    let dir = site_with_lines("streamed-revisit", |project| {
        let mut lines = grouped(project);
        let first = project.samples[0].len();
        let back: Vec<_> = lines.drain(first - 5..first).collect();
        lines.extend(back);
        lines
    });
    let (ordinary_import, imported, early) = compare(&dir);
    assert_eq!(early, None, "the early write must have been abandoned");
    assert_eq!(imported.project, ordinary_import.project);
}

#[test]
fn a_file_the_fast_path_gives_up_on_late_is_read_exactly_and_saved_the_ordinary_way() {
    // A quoted field near the end: the fast path stops there and the exact reader reads the
    // whole file; series handed over before do not count.
    let dir = site_with_lines("streamed-anomaly", grouped);
    let aoa = dir.0.join("aoa.csv");
    let text = std::fs::read_to_string(&aoa).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let near_end = lines.len() - 3;
    let fields: Vec<String> = lines[near_end].split(',').map(str::to_string).collect();
    lines[near_end] = format!(
        "\"{}\",{},{},{}",
        fields[0], fields[1], fields[2], fields[3]
    );
    std::fs::write(&aoa, lines.join("\n") + "\n").unwrap();
    let (_, _, early) = compare(&dir);
    assert_eq!(early, None);
}

#[test]
fn a_failed_import_writes_nothing_and_leaves_the_old_file() {
    let dir = site_with_lines("streamed-failure", |project| {
        let mut lines = grouped(project);
        // An unknown sensor far into the file, after many series were handed over.
        let late = lines.len() - 10;
        lines[late].0 = "NOPE".into();
        lines
    });
    let out = dir.0.join("streamed.ron");
    std::fs::write(&out, "the old file").unwrap();
    let err = import_site_to_file_tuned(
        &paths(&dir.0),
        "site",
        &VendorOptions::default(),
        prepare,
        &out,
        BLOCK,
    )
    .unwrap_err();
    let ordinary_err =
        import_site_with(&paths(&dir.0), "site", &VendorOptions::default()).unwrap_err();
    assert_eq!(err.to_string(), ordinary_err.to_string());
    assert!(err.to_string().contains("NOPE"), "{err}");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "the old file");
    assert_no_temporaries(&dir);
}
