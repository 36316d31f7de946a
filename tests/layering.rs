//! The layers stay in order (geometry → model → aggregate / lsq → solve / adjust → io → capture / locate →
//! calibrate → text → report → session/sim → app/cli): the lower layers name nothing above them, so the value types both layers use
//! live in `model` and the core never needs the app.
#![allow(clippy::unwrap_used)] // test helpers fail loudly

use std::path::Path;

/// `use`/path references to `crate::<module>` in the Rust files under `dir`, outside comments.
fn references(dir: &Path, modules: &[&str]) -> Vec<String> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "rs") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        for (n, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            for m in modules {
                if code.contains(&format!("crate::{m}")) {
                    found.push(format!("{}:{}: {}", path.display(), n + 1, line.trim()));
                }
            }
        }
    }
    found
}

#[test]
fn lower_layers_name_nothing_above_them() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let above_model = [
        "aggregate",
        "solve",
        "io",
        "session",
        "sim",
        "locate",
        "app",
        "cli",
    ];
    let mut bad = references(&src.join("geometry"), &above_model);
    bad.extend(references(&src.join("model"), &above_model));
    bad.extend(references(
        &src.join("solve"),
        &["io", "session", "sim", "locate", "calibrate", "app", "cli"],
    ));
    bad.extend(references(
        &src.join("io"),
        &["session", "locate", "calibrate", "app", "cli", "capture"],
    ));
    // Live capture reads with io's vendor-log parsers and gives plain samples to the session
    // and the app above it; it never needs the solvers.
    bad.extend(references(
        &src.join("capture"),
        &[
            "session",
            "locate",
            "calibrate",
            "solve",
            "adjust",
            "sim",
            "app",
            "cli",
        ],
    ));
    // The statistics (quantiles, the seeded RNG) are `stats`, not the simulation's.
    bad.extend(references(
        &src.join("locate"),
        &["app", "cli", "session", "sim", "calibrate"],
    ));
    // A project's calibration (the site adjustment's configurations) is above the solvers and
    // positioning and below the session, the command line and the app.
    bad.extend(references(
        &src.join("calibrate"),
        &["session", "sim", "app", "cli"],
    ));
    bad.extend(references(&src.join("stats"), &above_model));
    // The least-squares core is below every user of it; the site adjustment takes plain data.
    bad.extend(references(
        &src.join("lsq"),
        &[&above_model[..], &["model", "adjust", "correction"]].concat(),
    ));
    bad.extend(references(
        &src.join("adjust"),
        &[
            "aggregate",
            "solve",
            "io",
            "session",
            "sim",
            "locate",
            "calibrate",
            "app",
            "cli",
        ],
    ));
    // The text of the command line's tables is below both the command line and the report,
    // and the report below the command line and the app (each names only what is below it).
    bad.extend(references(
        &src.join("text"),
        &["report", "session", "app", "cli"],
    ));
    bad.extend(references(&src.join("report"), &["app", "cli"]));
    assert!(bad.is_empty(), "layer violations:\n{}", bad.join("\n"));
}
