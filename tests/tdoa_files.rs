//! TDOA in files (CONVENTIONS "tdoa.csv", "Unknown values"; docs/file-formats.md): `tdoa.csv`
//! imports into a project without changing the project on failure, the project file keeps TDOA
//! series bit for bit (packed like the AOA samples, with a checksum) and points that are not
//! surveyed, and damage names the series and its place.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use boresight::io::{import_tdoa, load_project, parse_project, project_to_string, save_project};
use boresight::sim::{HallConfig, hall_site};

#[test]
fn a_project_with_tdoa_and_unsurveyed_points_round_trips_bit_for_bit() {
    let (project, _) = hall_site(&HallConfig::default());
    assert!(project.tdoa_count() > 1000);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("hall.ron");
    save_project(&path, &project).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains("tdoa: ["), "no TDOA block");
    assert!(text.contains("surveyed: false"));
    assert!(text.contains("fixed: \"cable_offset\""));
    let back = load_project(&path).unwrap();
    // (Angles go through decimal degrees in the file, ≤ 1 ulp; points and TDOA are exact.)
    assert_eq!(back.points, project.points);
    assert_eq!(back.tdoa, project.tdoa);
    assert_eq!(back.samples, project.samples);
    for (a, b) in back.sensors.iter().zip(&project.sensors) {
        assert_eq!(
            (&a.id, a.fixed, a.cable_offset_m),
            (&b.id, b.fixed, b.cable_offset_m)
        );
    }
    for (a, b) in back.tdoa.iter().zip(&project.tdoa) {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(a.tdoa_m()), bits(b.tdoa_m()));
    }
    assert!(!back.points[10].surveyed);
}

#[test]
fn damaged_tdoa_is_refused_with_the_series_and_its_place() {
    let (project, _) = hall_site(&HallConfig {
        walk_points: 2,
        ..HallConfig::default()
    });
    let text = project_to_string(&project).unwrap();
    let at = text.find("tdoa_m: \"").unwrap() + 12;
    let mut damaged = text.clone();
    damaged.replace_range(at..at + 1, "#");
    let at_text = &damaged[at - 12..at + 20];
    let Err(e) = parse_project(std::path::Path::new("d.ron"), &damaged) else {
        panic!("damaged TDOA accepted: {at_text}");
    };
    let msg = e.to_string();
    let line = text[..at].lines().count();
    assert!(msg.starts_with(&format!("d.ron:{line}:")), "{msg}");
    assert!(
        msg.contains("TDOA of sensor '") && msg.contains("tdoa_m: not valid base64"),
        "{msg}"
    );
    // A sensor as its own reference is a semantic error naming the series.
    let t = &project.tdoa[0];
    let block = text.find("tdoa: [").unwrap();
    let mut own = text.clone();
    own.replace_range(
        block..,
        &text[block..].replacen(
            &format!("reference: \"{}\"", t.reference),
            &format!("reference: \"{}\"", t.sensor),
            1,
        ),
    );
    let Err(e) = parse_project(std::path::Path::new("d.ron"), &own) else {
        panic!("own reference accepted");
    };
    assert!(e.to_string().contains("own reference"), "{e}");
    // … placed at that series in the file.
    let series_line = text[..block
        + text[block..]
            .find(&format!("sensor: \"{}\"", t.sensor))
            .unwrap()]
        .lines()
        .count();
    assert!(
        e.to_string().starts_with(&format!("d.ron:{series_line}:")),
        "{e}"
    );
}

#[test]
fn a_failed_tdoa_import_leaves_the_project_as_it_was() {
    let (project, _) = hall_site(&HallConfig {
        walk_points: 3,
        tdoa: None,
        ..HallConfig::default()
    });
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("tdoa.csv");
    std::fs::write(
        &good,
        "point,sensor,reference,tdoa\nP1,S2,S1,1e-9\nW01,S3,S1,-2e-9\n",
    )
    .unwrap();
    let imported = import_tdoa(&project, &good, None).unwrap();
    assert_eq!(imported.project.tdoa.len(), 2);
    assert!((imported.project.tdoa[0].tdoa_m()[0] - 0.299_792_458).abs() < 1e-12);
    assert!(project.tdoa.is_empty());
    let bad = dir.path().join("bad.csv");
    std::fs::write(
        &bad,
        "point,sensor,reference,tdoa\nP1,S2,S1,1e-9\nP1,S2,S7,1e-9\n",
    )
    .unwrap();
    let e = import_tdoa(&imported.project, &bad, None).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "{}:3:7: unknown sensor 'S7' (not in the sensors file)",
            bad.display()
        )
    );
}
