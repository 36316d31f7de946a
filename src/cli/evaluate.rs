//! `boresight evaluate`: positioning accuracy per calibration method (CONVENTIONS "Accuracy
//! reports").

use std::path::PathBuf;

use serde_json::{Value, json};

use crate::io::{IoError, name_pose_sets, read_pose_set};
use crate::locate::{EvalOptions, Evaluation, Holdout, evaluate};
use crate::model::Project;
use crate::solve::SiteData;

fn finite(v: f64) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}

/// The CONVENTIONS JSON of an evaluation.
pub fn evaluation_json(e: &Evaluation) -> Value {
    let q = |a: &[f64; 3]| json!({"p50": finite(a[0]), "p90": finite(a[1]), "p95": finite(a[2])});
    json!({
        "holdout": match e.holdout {
            Holdout::TestPoints => "test_points",
            Holdout::LeaveOneOut => "leave_one_out",
        },
        "methods": e.methods.iter().map(|m| json!({
            "name": m.name,
            "fixes": m.fixes,
            "failed": m.failed,
            "xy_m": q(&m.xy_m),
            "xyz_m": q(&m.xyz_m),
            // The largest error; null when a fix failed (or there were none).
            "xy_max_m": finite(m.xy_max_m),
            "xyz_max_m": finite(m.xyz_max_m),
        })).collect::<Vec<_>>(),
        "not_evaluated": e.not_evaluated.map(|r| r.explain()),
        "not_held_out": e.not_held_out,
        "versus_manual": e.comparisons().iter().map(|c| json!({
            "name": c.name,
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
        "fixes": e.fixes.iter().map(|f| json!({
            "method": f.method,
            "point": f.point,
            "time": f.time_s,
            "true": [f.truth.x, f.truth.y, f.truth.z],
            "estimate": f.estimate.map(|x| json!([x.x, x.y, x.z])),
            "sensors_used": f.sensors_used,
        })).collect::<Vec<_>>(),
    })
}

/// The table `evaluate` prints (Table 4.4 layout: percentiles of XY and 3D error).
pub fn evaluation_table(project: &Project, e: &Evaluation) -> String {
    let cm = |v: f64| {
        if v.is_finite() {
            format!("{:8.1}", 100.0 * v)
        } else {
            format!("{:>8}", "failed")
        }
    };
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
    out.push_str(&format!(
        "{:<22} {:>6} {:>6} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8}\n",
        "method",
        "fixes",
        "failed",
        "xy50 cm",
        "xy90 cm",
        "xy95 cm",
        "3d50 cm",
        "3d90 cm",
        "3d95 cm",
        "3dmax cm"
    ));
    for m in &e.methods {
        out.push_str(&format!(
            "{:<22} {:>6} {:>6} {} {} {} {} {} {} {}\n",
            m.name,
            m.fixes,
            m.failed,
            cm(m.xy_m[0]),
            cm(m.xy_m[1]),
            cm(m.xy_m[2]),
            cm(m.xyz_m[0]),
            cm(m.xyz_m[1]),
            cm(m.xyz_m[2]),
            cm(m.xyz_max_m)
        ));
    }
    for name in &e.not_held_out {
        out.push_str(&format!(
            "{name}: calibrated with every point, so not held out here: not compared\n"
        ));
    }
    for c in e.comparisons() {
        out.push_str(&format!("{}\n", c.sentence()));
    }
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
                "recommended: {} (better than the rough poses on the held-out fixes)\n",
                best.name
            )
        });
    }
    out
}

/// Runs the evaluation of `project` with the extra pose files.
pub fn run(
    project: &Project,
    poses: &[PathBuf],
    known_z_m: Option<f64>,
) -> Result<Evaluation, IoError> {
    let mut extra = poses
        .iter()
        .map(|p| read_pose_set(p, project))
        .collect::<Result<Vec<_>, _>>()?;
    name_pose_sets(&mut extra);
    let data = SiteData::aggregate(project);
    let mut options = EvalOptions::default();
    options.fix.known_z_m = known_z_m;
    Ok(evaluate(project, &data, &extra, &options))
}
