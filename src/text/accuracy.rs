//! The text of `boresight evaluate`: the accuracy table (one row per calibration method and
//! granularity), its notes and the verdict summary.

use crate::locate::{Evaluation, Holdout};
use crate::model::Project;

/// The columns of the `evaluate` table (the `terms` column is printed only with TDOA).
pub const ACCURACY_COLUMNS: [&str; 12] = [
    "method", "terms", "window", "fixes", "failed", "xy50 cm", "xy90 cm", "xy95 cm", "3d50 cm",
    "3d90 cm", "3d95 cm", "3dmax cm",
];

/// An error in centimetres as the table shows it (one decimal), or `failed`.
fn cm(v: f64) -> String {
    if v.is_finite() {
        format!("{:.1}", 100.0 * v)
    } else {
        "failed".to_owned()
    }
}

/// The cells of one method row of the `evaluate` table, unpadded (see [`ACCURACY_COLUMNS`]):
/// the table pads them and the HTML report shows them as they are.
pub fn accuracy_cells(m: &crate::locate::MethodAccuracy) -> [String; 12] {
    [
        m.name.clone(),
        m.terms.name().to_owned(),
        m.granularity.label(),
        m.fixes.to_string(),
        m.failed.to_string(),
        cm(m.xy_m[0]),
        cm(m.xy_m[1]),
        cm(m.xy_m[2]),
        cm(m.xyz_m[0]),
        cm(m.xyz_m[1]),
        cm(m.xyz_m[2]),
        cm(m.xyz_max_m),
    ]
}

/// The table `evaluate` prints (Table 4.4 layout: percentiles of XY and 3D error).
pub fn evaluation_table(project: &Project, e: &Evaluation) -> String {
    let mut out = format!(
        "{} — positioning accuracy on {}\n",
        project.name,
        match e.holdout {
            Holdout::TestPoints => "the test points",
            Holdout::LeaveOneOut =>
                "each calibration point, left out of the calibration (leave-one-out)",
        }
    );
    if let Some(reason) = e.not_evaluated {
        out.push_str(&format!("{}\n", reason.explain()));
        if e.methods.iter().all(|m| m.fixes == 0) {
            return out;
        }
    }
    // The `terms` column only with TDOA (without, the table is as before TDOA).
    let terms_cell = |t: &str| {
        if e.with_tdoa {
            format!(" {t:<8}")
        } else {
            String::new()
        }
    };
    let line = |c: &[String; 12]| {
        format!(
            "{:<22}{} {:>7} {:>6} {:>6} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8}\n",
            c[0],
            terms_cell(&c[1]),
            c[2],
            c[3],
            c[4],
            c[5],
            c[6],
            c[7],
            c[8],
            c[9],
            c[10],
            c[11]
        )
    };
    out.push_str(&line(&ACCURACY_COLUMNS.map(String::from)));
    for m in &e.methods {
        out.push_str(&line(&accuracy_cells(m)));
    }
    out.push_str(&evaluation_notes(e));
    out
}

/// The lines `evaluate` prints under its table: what the `terms` mean, pose sets not held
/// out, windows without times, each verdict sentence, the verdict summary and the
/// recommendation (the HTML report shows the same text).
pub fn evaluation_notes(e: &Evaluation) -> String {
    let mut out = String::new();
    if e.with_tdoa {
        out.push_str(
            "terms: aoa = angles only, tdoa = time differences only, aoa+tdoa = both in one fix; \
             the verdicts and the recommendation are on the aoa rows\n",
        );
    }
    for name in &e.not_held_out {
        out.push_str(&format!(
            "{name}: calibrated with every point, so not held out here: not compared\n"
        ));
    }
    for g in &e.without_times {
        out.push_str(&format!(
            "{} windows: the samples have no times, so no time-window fixes (per sample and per \
             dwell only)\n",
            g.label()
        ));
    }
    for c in e.comparisons() {
        out.push_str(&format!("{}\n", c.sentence()));
    }
    out.push_str(&verdict_summary(e));
    if let Some(places) = e.too_few_places() {
        out.push_str(&format!(
            "cannot tell which poses are better: {places} held-out places, at least {} needed \
             (add test points)\n",
            crate::locate::MIN_POINTS
        ));
    } else if let Some(best) = e.recommended() {
        out.push_str(&if best.name == "manual" {
            "recommended: manual — no calibrated pose set locates the held-out fixes better \
             than the rough poses; keep them (or survey the orientations)\n"
                .to_owned()
        } else {
            format!(
                "recommended: {} (better than the rough poses on the held-out fixes {})\n",
                best.name,
                e.primary().phrase()
            )
        });
    }
    out
}

/// One line per pose set saying at which granularity which verdict holds, e.g.
/// "flexible vs manual: similar per sample, better at 1 s windows, better per dwell" (empty
/// with a single granularity: the sentences say it).
pub fn verdict_summary(e: &Evaluation) -> String {
    if e.granularities.len() < 2 {
        return String::new();
    }
    let mut names: Vec<&str> = Vec::new();
    for c in e.comparisons() {
        if !names.contains(&c.name.as_str()) {
            names.push(&c.name);
        }
    }
    let mut out = String::new();
    for n in names {
        let parts: Vec<String> = e
            .comparisons()
            .iter()
            .filter(|c| c.name == n)
            .map(|c| format!("{} {}", c.verdict.name(), c.granularity.phrase()))
            .collect();
        out.push_str(&format!("{n} vs manual: {}\n", parts.join(", ")));
    }
    out
}
