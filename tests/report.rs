//! `boresight report`: the HTML report's numbers are the command line's (the same strings as
//! `calibrate` and `evaluate` print, the same values as `calibrate --out` writes), it is one
//! self-contained file, and bad input fails cleanly without writing anything.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
mod report_html;

use common::TempDir;
use common::cli::{boresight, stdout};
use report_html::{cells_of_rows, element_text, unescape};

/// A project file of the embedded example.
fn example_file(dir: &TempDir) -> String {
    let site = dir.path("site.ron").display().to_string();
    let o = boresight(&["simulate", "example", "--out", &site]);
    assert_eq!(o.status.code(), Some(0), "{o:?}");
    site
}

/// The words of a table line, as one string with single spaces.
fn words(line: &str) -> String {
    line.split_whitespace().collect::<Vec<_>>().join(" ")
}

#[test]
fn the_report_shows_the_numbers_calibrate_prints_and_writes() {
    let dir = TempDir::new("report-calibrate");
    let site = example_file(&dir);
    let solved = dir.path("solved.csv").display().to_string();
    let cal = boresight(&["calibrate", &site, "--out", &solved]);
    assert_eq!(cal.status.code(), Some(0));
    let out = dir.path("report.html");
    let o = boresight(&["report", &site, "--out", out.to_str().unwrap()]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let html = std::fs::read_to_string(&out).unwrap();

    // Self-contained: no script, no external reference.
    for bad in [
        "<script",
        "src=\"http",
        "href=\"http",
        "<link",
        "@import",
        "url(http",
    ] {
        assert!(!html.contains(bad), "the report holds {bad}");
    }
    assert!(html.contains("@media print"));

    // The `calibrate` text, verbatim.
    let printed = stdout(&cal);
    assert_eq!(unescape(&element_text(&html, "calibrate-table")), printed);

    // Each pose row: the cells are the words of `calibrate`'s row.
    let rows = cells_of_rows(&html, "poses", "data-sensor");
    assert_eq!(rows.len(), 4);
    let lines: Vec<&str> = printed.lines().skip(2).take(4).collect();
    for ((id, cells), line) in rows.iter().zip(&lines) {
        let texts: Vec<&str> = cells.iter().map(|(_, v)| v.as_str()).collect();
        assert_eq!(texts.join(" "), words(line), "row of {id}");
        assert_eq!(cells[0].1, *id);
    }

    // And they agree with `calibrate --out` to the digits shown.
    let csv = std::fs::read_to_string(&solved).unwrap();
    let mut checked = 0;
    for line in csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let (_, cells) = rows.iter().find(|(id, _)| id == f[0]).unwrap();
        let cell = |name: &str| -> f64 {
            cells
                .iter()
                .find(|(c, _)| c == name)
                .map(|(_, v)| v.parse().unwrap())
                .unwrap()
        };
        let num = |k: usize| f[k].parse::<f64>().unwrap();
        for (col, k, scale, half) in [
            ("x m", 1, 1.0, 5e-4),
            ("y m", 2, 1.0, 5e-4),
            ("z m", 3, 1.0, 5e-4),
            ("yaw°", 4, 1.0, 5e-3),
            ("pitch°", 5, 1.0, 5e-3),
            ("roll°", 6, 1.0, 5e-3),
            ("σx mm", 12, 1000.0, 0.06),
            ("σy mm", 13, 1000.0, 0.06),
            ("σz mm", 14, 1000.0, 0.06),
            ("σyaw°", 15, 1.0, 6e-4),
            ("σpit°", 16, 1.0, 6e-4),
            ("σrol°", 17, 1.0, 6e-4),
            ("rms°", 11, 1.0, 6e-4),
        ] {
            let d = (cell(col) - scale * num(k)).abs();
            assert!(
                d <= half,
                "{} {col}: report {} vs csv {}",
                f[0],
                cell(col),
                f[k]
            );
            checked += 1;
        }
        // Status and what was held fixed.
        let status = cells_of_rows(&html, "sensor-status", "data-sensor");
        let (_, s) = status.iter().find(|(id, _)| id == f[0]).unwrap();
        let get = |n: &str| s.iter().find(|(c, _)| c == n).unwrap().1.clone();
        assert_eq!(get("status"), f[9]);
        assert_eq!(get("fixed"), if f[8].is_empty() { "nothing" } else { f[8] });
    }
    assert_eq!(checked, 4 * 13);

    // Provenance: the file and the counts.
    let prov = unescape(&element_text(&html, "provenance"));
    assert!(prov.contains(&site), "{prov}");
    assert!(prov.contains("20 (15 calibration, 5 test)"), "{prov}");
    assert!(prov.contains("7986 in 80"), "{prov}");
}

#[test]
fn the_accuracy_rows_and_verdict_are_those_evaluate_prints() {
    let dir = TempDir::new("report-evaluate");
    let site = example_file(&dir);
    let ev = boresight(&["evaluate", &site]);
    assert_eq!(ev.status.code(), Some(0));
    let printed = stdout(&ev);
    let out = dir.path("report.html");
    let o = boresight(&["report", &site, "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0));
    let html = std::fs::read_to_string(&out).unwrap();
    let rows = cells_of_rows(&html, "accuracy", "data-method");
    let table: Vec<&str> = printed.lines().skip(2).take(rows.len()).collect();
    assert!(rows.len() >= 4, "{rows:?}");
    for ((_, cells), line) in rows.iter().zip(&table) {
        let texts: Vec<&str> = cells.iter().map(|(_, v)| v.as_str()).collect();
        assert_eq!(texts.join(" "), words(line));
    }
    // The flexible row has real numbers (not "failed").
    let flexible = &rows.iter().find(|(m, _)| m == "flexible").unwrap().1;
    let xy90: f64 = flexible
        .iter()
        .find(|(c, _)| c == "xy90 cm")
        .unwrap()
        .1
        .parse()
        .unwrap();
    assert!(xy90 > 0.0 && xy90 < 100.0, "{xy90}");
    // The verdict lines, verbatim, at the end of what evaluate prints.
    let verdict = unescape(&element_text(&html, "verdict"));
    assert!(verdict.contains("recommended: flexible"), "{verdict}");
    assert!(printed.ends_with(&verdict), "{printed}\n---\n{verdict}");
    assert!(html.contains(r#"<b id="recommended">flexible</b>"#));
}

#[test]
fn a_site_adjustment_is_reported_as_calibrate_shows_it() {
    let dir = TempDir::new("report-hall");
    let site = dir.path("hall.ron").display().to_string();
    assert_eq!(
        boresight(&["simulate", "hall", "--out", &site])
            .status
            .code(),
        Some(0)
    );
    let cal = boresight(&["calibrate", &site]);
    let printed = stdout(&cal);
    let out = dir.path("hall.html");
    let o = boresight(&[
        "report",
        &site,
        "--out",
        out.to_str().unwrap(),
        "--no-accuracy",
    ]);
    assert_eq!(o.status.code(), cal.status.code());
    let html = std::fs::read_to_string(&out).unwrap();
    assert_eq!(unescape(&element_text(&html, "calibrate-table")), printed);
    let rows = cells_of_rows(&html, "poses", "data-sensor");
    assert_eq!(rows.len(), 6);
    for (id, cells) in &rows {
        let line = printed
            .lines()
            .find(|l| l.split_whitespace().next() == Some(id))
            .unwrap();
        // The adjustment's columns, then σ pitch and σ roll.
        let texts: Vec<&str> = cells.iter().map(|(_, v)| v.as_str()).collect();
        assert_eq!(texts[..18].join(" "), words(line));
        assert_eq!(cells[18].0, "σpit°");
    }
    let prov = unescape(&element_text(&html, "provenance"));
    assert!(prov.contains("hybrid"), "{prov}");
    assert!(html.contains("Not evaluated"));
}

#[test]
fn the_example_and_bad_input() {
    let dir = TempDir::new("report-bad");
    // The embedded example, by name.
    let out = dir.path("example.html");
    let o = boresight(&["report", "--example", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0));
    let html = std::fs::read_to_string(&out).unwrap();
    assert!(html.contains("Calibration report — Thesis external experiment"));
    assert_eq!(cells_of_rows(&html, "poses", "data-sensor").len(), 4);

    // A missing project: exit 2, named, nothing written.
    let target = dir.path("r.html");
    let o = boresight(&["report", "missing.ron", "--out", target.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing.ron"));
    assert!(!target.exists());

    // A broken project: file:line:column, and an existing report is left as it was.
    let bad = dir.file("bad.ron", "(name: \"x\", sensors: [oops");
    std::fs::write(&target, "old").unwrap();
    let o = boresight(&[
        "report",
        bad.to_str().unwrap(),
        "--out",
        target.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(err.contains("bad.ron:1:"), "{err}");
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "old");

    // An output in a directory that does not exist.
    let nowhere = dir.path("no/such/dir/r.html");
    let o = boresight(&["report", "--example", "--out", nowhere.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!String::from_utf8_lossy(&o.stderr).is_empty());

    // No project at all.
    let o = boresight(&["report", "--out", target.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn the_core_renders_a_project_without_the_command_line() {
    let project = boresight::sim::example_project().unwrap();
    let provenance = boresight::report::Provenance {
        project_file: None,
        generated_utc: "2026-01-02 03:04 UTC".into(),
        generator: "test".into(),
    };
    let r = boresight::report::Report::compute(project, provenance, false).unwrap();
    let html = r.to_html();
    assert!(html.contains("2026-01-02 03:04 UTC"));
    for id in [
        "site-plan",
        "residual-cdf",
        "image-plane-S1",
        "residuals-S4",
    ] {
        assert!(html.contains(&format!(r#"<svg id="{id}""#)), "{id}");
    }
    // An empty project is refused with a reason.
    let e = boresight::report::Report::compute(
        boresight::model::Project::default(),
        boresight::report::Provenance::default(),
        false,
    )
    .unwrap_err();
    assert!(e.to_string().contains("no sensor"));
}

/// File → "Export report (HTML)…": the app writes the report of the poses it shows, on its
/// file worker, to the path given (the prompt's path; no native dialog).
#[cfg(feature = "gui")]
#[test]
fn the_app_exports_the_report_it_shows() {
    use boresight::app::{AppCommand, ExportFormat};
    use common::gui::{command, harness, solved};
    let dir = TempDir::new("report-app");
    let mut h = harness(
        boresight::sim::example_project().unwrap(),
        &dir.path("recovery"),
    );
    solved(&mut h);
    let out = dir.path("site-report.html");
    command(
        &mut h,
        AppCommand::Export {
            path: out.clone(),
            format: ExportFormat::Report,
        },
    );
    common::gui::files(&mut h);
    let html = std::fs::read_to_string(&out).unwrap();
    let rows = cells_of_rows(&html, "poses", "data-sensor");
    let doc = h.state().document();
    assert_eq!(rows.len(), doc.project().sensors.len());
    for (i, (id, cells)) in rows.iter().enumerate() {
        let (pose, _) = doc.shown_pose(i).unwrap();
        assert_eq!(id, &doc.project().sensors[i].id);
        let cell = |name: &str| -> f64 {
            cells
                .iter()
                .find(|(c, _)| c == name)
                .map(|(_, v)| v.parse().unwrap())
                .unwrap()
        };
        assert!((cell("x m") - pose.position_m.x).abs() <= 5e-4);
        assert!((cell("yaw°") - pose.yaw_rad.to_degrees()).abs() <= 5e-3);
    }
    // The accuracy was evaluated (on the worker) and the verdict is there.
    assert!(!cells_of_rows(&html, "accuracy", "data-method").is_empty());
    assert!(unescape(&element_text(&html, "verdict")).contains("recommended:"));
}
