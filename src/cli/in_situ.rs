//! `calibrate --correction in-situ`: the options, the table lines and the JSON keys of the
//! in-situ correction (kept apart from the rest of `calibrate` so other correction options
//! merge cleanly).

use clap::{Args, ValueEnum};
use serde_json::{Value, json};

use crate::model::{InSitu, Project};
use crate::solve::in_situ::{InSituGroup, InSituReport, calibrate_in_situ};
use crate::solve::{SiteCalibration, SiteData};

/// The in-situ correction options of `calibrate`.
#[derive(Debug, Clone, Args)]
pub struct InSituArgs {
    /// Fit a smooth (radial) angle correction from the calibration points jointly with the
    /// poses; it is used only where held-out points are predicted better with it.
    #[arg(long, value_enum, value_name = "KIND")]
    pub correction: Option<CorrectionArg>,
    /// One in-situ model per sensor, or one per antenna model (sensors naming the same
    /// correction map share one; sensors without one form one group).
    #[arg(long, value_enum, default_value = "sensor", requires = "correction")]
    pub correction_share: ShareArg,
    /// Radial coefficients of the in-situ model: 1 (k1, the default) or 2 (k1, k2).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u8).range(1..=2), requires = "correction")]
    pub correction_terms: u8,
}

/// `--correction`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CorrectionArg {
    /// A radial correction fitted at the site, jointly with the poses.
    InSitu,
}

/// `--correction-share`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ShareArg {
    /// One model per sensor.
    Sensor,
    /// One model per antenna model.
    Antenna,
}

/// Stores the in-situ setting of the options in the project (so `--save` keeps it).
pub fn configure(args: &InSituArgs, project: &mut Project) {
    if args.correction == Some(CorrectionArg::InSitu) {
        project.settings.in_situ = match args.correction_share {
            ShareArg::Sensor => InSitu::PerSensor,
            ShareArg::Antenna => InSitu::PerAntenna,
        };
    }
}

/// Runs the in-situ fit of the project's setting (nothing when off).
pub fn run(
    args: &InSituArgs,
    project: &Project,
    data: &SiteData,
    cal: &mut SiteCalibration,
) -> Vec<InSituGroup> {
    calibrate_in_situ(project, data, cal, usize::from(args.correction_terms))
}

fn finite(v: f64) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}

fn opt(v: Option<f64>) -> Value {
    v.map_or(Value::Null, finite)
}

fn report_json(r: &InSituReport, share: InSitu) -> Value {
    let mut v = json!({
        "kind": "in_situ",
        "used": r.used,
        "share": share.name(),
        "group": r.sensors,
        "condition": finite(r.condition),
        "determined": r.determined,
        "sigma_residual_deg": finite(r.sigma_residual_rad.to_degrees()),
        "points": r.points,
        "loo_predictions": r.loo_predictions,
        "loo_with_deg": opt(r.loo_with_deg()),
        "loo_without_deg": opt(r.loo_without_deg()),
        "loo_median_with_deg": opt(r.loo_with.map(|s| s.median_deg)),
        "loo_median_without_deg": opt(r.loo_without.map(|s| s.median_deg)),
        "reason": r.reason,
    });
    for ((name, k), s) in r.names.iter().zip(&r.parameters).zip(&r.sigma) {
        v[*name] = finite(*k);
        v[format!("sigma_{name}")] = finite(*s);
    }
    v
}

/// Adds the in-situ report of each sensor's group to its `"correction"` in a solved-pose JSON
/// value. A sensor outside every group keeps what it has (`none` or `mesh`). Inside one, the
/// key becomes the in-situ report (`kind: in_situ`, `used` true or false); when the samples
/// were also corrected by a mesh map, that map's object is kept under `"mesh"` if the in-situ
/// correction is used, and the in-situ report goes under `"in_situ"` of the mesh object if not.
pub fn add_json(value: &mut Value, project: &Project, groups: &[InSituGroup]) {
    let Some(sensors) = value.get_mut("sensors").and_then(Value::as_array_mut) else {
        return;
    };
    for (i, s) in sensors.iter_mut().enumerate() {
        let Some(obj) = s.as_object_mut() else {
            continue;
        };
        let Some(g) = groups.iter().find(|g| g.sensor_indices.contains(&i)) else {
            obj.entry("correction")
                .or_insert_with(|| json!({"kind": "none"}));
            continue;
        };
        let id = project.sensors.get(i).map(|s| s.id.as_str());
        let (mut in_situ, used) = match &g.outcome {
            Ok(r) if r.sensor_indices.contains(&i) => {
                (report_json(r, project.settings.in_situ), r.used)
            }
            Ok(_) => (
                json!({
                    "kind": "in_situ", "used": false,
                    "reason": format!("not fitted: sensor {} has no usable uncorrected pose", id.unwrap_or("?")),
                }),
                false,
            ),
            Err(e) => (
                json!({"kind": "in_situ", "used": false, "reason": format!("not fitted: {e}")}),
                false,
            ),
        };
        let existing = obj.remove("correction");
        let mesh = existing.filter(|c| c.get("kind").and_then(Value::as_str) == Some("mesh"));
        let c = match mesh {
            Some(m) if used => {
                in_situ["mesh"] = m;
                in_situ
            }
            Some(mut m) => {
                m["in_situ"] = in_situ;
                m
            }
            None => in_situ,
        };
        obj.insert("correction".into(), c);
    }
}

/// The solved-pose JSON text with the in-situ correction keys.
pub fn json_text(
    project: &Project,
    cal: &SiteCalibration,
    data: &SiteData,
    groups: &[InSituGroup],
) -> String {
    let mut v = crate::io::solved_json_value(project, cal, Some(data));
    add_json(&mut v, project, groups);
    serde_json::to_string_pretty(&v).unwrap_or_else(|_| "{}".into()) + "\n"
}
