//! `boresight evaluate`: positioning accuracy per calibration method (CONVENTIONS "Accuracy
//! reports").

use std::path::PathBuf;

use serde_json::{Value, json};

use crate::io::{IoError, name_pose_sets, read_pose_set};
use crate::locate::{EvalOptions, Evaluation, Granularity, Holdout, Terms, evaluate};
use crate::model::Project;
use crate::solve::SiteData;

fn finite(v: f64) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}

/// The `window_s` of a granularity in the JSON: `null` per sample, the window in seconds, or
/// `"dwell"`.
pub fn window_json(g: Granularity) -> Value {
    match g {
        Granularity::Sample => Value::Null,
        Granularity::Window(w) => json!(w),
        Granularity::Dwell => json!("dwell"),
    }
}

/// Adds `"terms"` to a method or fix row of a project with TDOA (without, the rows are as they
/// were before TDOA, byte for byte).
fn with_terms(mut row: Value, e: &Evaluation, terms: Terms) -> Value {
    if e.with_tdoa
        && let Value::Object(map) = &mut row
    {
        map.insert("terms".to_owned(), json!(terms.name()));
    }
    row
}

/// The CONVENTIONS JSON of an evaluation. With TDOA every method row and fix has `"terms"`
/// (`"aoa"`, `"tdoa"` or `"aoa+tdoa"`: what the fixes were made from); the comparisons and the
/// recommendation are those of the `aoa` rows.
pub fn evaluation_json(e: &Evaluation) -> Value {
    let q = |a: &[f64; 3]| json!({"p50": finite(a[0]), "p90": finite(a[1]), "p95": finite(a[2])});
    json!({
        "holdout": match e.holdout {
            Holdout::TestPoints => "test_points",
            Holdout::LeaveOneOut => "leave_one_out",
        },
        "granularities": e.granularities.iter().map(|g| window_json(*g)).collect::<Vec<_>>(),
        "without_times": e.without_times.iter().map(|g| window_json(*g)).collect::<Vec<_>>(),
        "methods": e.methods.iter().map(|m| with_terms(json!({
            "name": m.name,
            "window_s": window_json(m.granularity),
            "fixes": m.fixes,
            "failed": m.failed,
            "xy_m": q(&m.xy_m),
            "xyz_m": q(&m.xyz_m),
            // The largest error; null when a fix failed (or there were none).
            "xy_max_m": finite(m.xy_max_m),
            "xyz_max_m": finite(m.xyz_max_m),
        }), e, m.terms)).collect::<Vec<_>>(),
        "not_evaluated": e.not_evaluated.map(|r| r.explain()),
        "not_held_out": e.not_held_out,
        "versus_manual": e.comparisons().iter().map(|c| json!({
            "name": c.name,
            "window_s": window_json(c.granularity),
            "verdict": c.verdict.name(),
            "places": c.points,
            "difference_95_m": {
                "p50": [finite(c.difference_interval_m[0][0]), finite(c.difference_interval_m[0][1])],
                "p90": [finite(c.difference_interval_m[1][0]), finite(c.difference_interval_m[1][1])],
            },
            "xyz_m": {"p50": finite(c.xyz_m[0]), "p90": finite(c.xyz_m[1])},
            "manual_xyz_m": {"p50": finite(c.reference_xyz_m[0]), "p90": finite(c.reference_xyz_m[1])},
        })).collect::<Vec<_>>(),
        "recommended": e.recommended().map(|m| m.name.clone()),
        "recommended_window_s": window_json(e.primary()),
        "fixes": e.fixes.iter().map(|f| with_terms(json!({
            "method": f.method,
            "window_s": window_json(f.granularity),
            "point": f.point,
            "time": f.time_s,
            "true": [f.truth.x, f.truth.y, f.truth.z],
            "estimate": f.estimate.map(|x| json!([x.x, x.y, x.z])),
            "sensors_used": f.sensors_used,
        }), e, f.terms)).collect::<Vec<_>>(),
    })
}

/// Runs the evaluation of `project` with the extra pose files at `granularities` (none: the
/// default ones).
pub fn run(
    project: &Project,
    poses: &[PathBuf],
    known_z_m: Option<f64>,
    granularities: &[Granularity],
) -> Result<Evaluation, IoError> {
    let mut extra = poses
        .iter()
        .map(|p| read_pose_set(p, project))
        .collect::<Result<Vec<_>, _>>()?;
    name_pose_sets(&mut extra);
    let data = SiteData::aggregate(project);
    let mut options = EvalOptions::default();
    options.fix.known_z_m = known_z_m;
    if !granularities.is_empty() {
        options.granularities = granularities.to_vec();
    }
    Ok(evaluate(project, &data, &extra, &options))
}
