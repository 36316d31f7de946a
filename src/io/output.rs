//! The solved-pose outputs of CONVENTIONS.md ("Solved poses"): CSV and JSON. These are a
//! contract read by other tools; the fixed keys and columns must not change.

use serde_json::{Value, json};

use super::csv_field;

use crate::model::Project;
use crate::solve::{SiteCalibration, SolveReport};

/// The solved-pose CSV: the `sensors.csv` columns, then status, iterations, rms and 1-σ.
pub fn solved_csv(project: &Project, calibration: &SiteCalibration) -> String {
    let mut out = String::from(
        "sensor,x,y,z,yaw,pitch,roll,cable_offset,fixed,status,iterations,rms_deg,sigma_x,sigma_y,sigma_z,sigma_yaw,sigma_pitch,sigma_roll\n",
    );
    for (sensor, cal) in project.sensors.iter().zip(&calibration.sensors) {
        let r = &cal.report;
        let p = r.pose;
        let s = r.sigma();
        // The sensors.csv column is seconds.
        let cable = sensor
            .cable_offset_m
            .map(|m| format!("{:e}", m / crate::model::SPEED_OF_LIGHT_M_PER_S))
            .unwrap_or_default();
        // Unknown (NaN) or unbounded σ is left empty, never printed as a number.
        let num = |v: f64, prec: usize| {
            if v.is_finite() {
                format!("{v:.prec$}")
            } else {
                String::new()
            }
        };
        out.push_str(&format!(
            "{},{:.5},{:.5},{:.5},{:.4},{:.4},{:.4},{},{},{},{},{:.4},{},{},{},{},{},{}\n",
            csv_field(&sensor.id),
            p.position_m.x,
            p.position_m.y,
            p.position_m.z,
            p.yaw_rad.to_degrees(),
            p.pitch_rad.to_degrees(),
            p.roll_rad.to_degrees(),
            cable,
            sensor.fixed,
            r.status(),
            r.iterations,
            r.rms_rad().to_degrees(),
            num(s[0], 5),
            num(s[1], 5),
            num(s[2], 5),
            num(s[3].to_degrees(), 4),
            num(s[4].to_degrees(), 4),
            num(s[5].to_degrees(), 4),
        ));
    }
    out
}

fn finite(v: f64) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}

fn pose_json(p: &crate::geometry::Pose) -> Value {
    json!({
        "x": p.position_m.x, "y": p.position_m.y, "z": p.position_m.z,
        "yaw_deg": p.yaw_rad.to_degrees(), "pitch_deg": p.pitch_rad.to_degrees(), "roll_deg": p.roll_rad.to_degrees(),
    })
}

fn report_json(
    sensor: &crate::model::Sensor,
    r: &SolveReport,
    data: Option<&crate::solve::SensorData>,
) -> Value {
    let s = r.sigma();
    let deg = [
        1.0,
        1.0,
        1.0,
        180.0 / std::f64::consts::PI,
        180.0 / std::f64::consts::PI,
        180.0 / std::f64::consts::PI,
    ];
    let covariance: Vec<Vec<Value>> = (0..6)
        .map(|i| {
            (0..6)
                .map(|j| finite(r.covariance[i][j] * deg[i] * deg[j]))
                .collect()
        })
        .collect();
    let residuals: Vec<Value> = r
        .residuals
        .iter()
        .map(|p| {
            json!({
                "point": p.point,
                "used": p.used,
                "azimuth_deg": p.azimuth_rad().to_degrees(),
                "elevation_deg": p.elevation_rad().to_degrees(),
                "image": p.image(),
                "measured": {"azimuth_deg": p.measured.azimuth_rad.to_degrees(), "elevation_deg": p.measured.elevation_rad.to_degrees()},
                "predicted": {"azimuth_deg": p.predicted().azimuth_rad.to_degrees(), "elevation_deg": p.predicted().elevation_rad.to_degrees()},
            })
        })
        .collect();
    let aggregation: Vec<Value> = data
        .map(|d| {
            d.observations
                .iter()
                .chain(&d.test_observations)
                .filter_map(|o| {
                    let a = o.aggregate?;
                    Some(json!({
                        "point": o.point,
                        "samples_total": a.samples_total,
                        "samples_used": a.samples_used,
                        "dropped_non_finite": a.dropped_non_finite,
                        "dropped_outside_fov": a.dropped_outside_fov,
                        "dropped_outliers": a.dropped_outliers,
                        "spread_deg": [a.spread_rad[0].to_degrees(), a.spread_rad[1].to_degrees()],
                        "std_error_deg": [a.std_error_rad[0].to_degrees(), a.std_error_rad[1].to_degrees()],
                    }))
                })
                .collect()
        })
        .unwrap_or_default();
    let refined = |x: &crate::solve::RefinedStart| {
        json!({
            "pose": pose_json(&x.pose),
            "status": x.status.name(),
            "used_points": x.used_points,
            "cost": finite(x.cost),
            "rms_deg": finite(x.rms_rad.to_degrees()),
        })
    };
    let initialisation = r.initialisation.as_ref().map(|i| {
        json!({
            "reason": i.reason.name(),
            "used": i.used,
            "failure": i.failure,
            "rotation_only": i.rotation_only,
            "samples": i.samples,
            "hypotheses": i.hypotheses,
            "exhaustive": i.exhaustive,
            "inliers": i.inliers,
            "usable_points": i.usable,
            "needed_inliers": i.needed_inliers,
            "threshold_deg": i.threshold_rad.to_degrees(),
            "automatic": i.automatic.as_ref().map(refined),
            "from_rough_pose": i.rough.as_ref().map(refined),
            "rivals": i.rivals.iter().map(refined).collect::<Vec<_>>(),
            "summary": i.summary(),
        })
    });
    json!({
        "id": sensor.id,
        "label": sensor.label,
        "status": r.status().name(),
        "initialised": r.initialised(),
        "initialisation": initialisation,
        "rough_pose_given": sensor.rough_known.unknown_words().is_empty(),
        "rough_pose_unknown": sensor.rough_known.unknown_words(),
        "pose": pose_json(&r.pose),
        "sigma": {
            "x": finite(s[0]), "y": finite(s[1]), "z": finite(s[2]),
            "yaw_deg": finite(s[3].to_degrees()), "pitch_deg": finite(s[4].to_degrees()), "roll_deg": finite(s[5].to_degrees()),
        },
        "iterations": r.iterations,
        "rms_deg": r.rms_rad().to_degrees(),
        "used_points": r.used_points,
        "rejected_points": r.rejected_points.iter().map(|p| json!({"point": p.point, "reason": p.reason.name()})).collect::<Vec<_>>(),
        "method": r.method.name(),
        "termination": serde_json::to_value(&r.termination).unwrap_or(Value::Null),
        "explanation": r.termination.explain(),
        "rough_pose": pose_json(&r.initial_pose),
        "fixed": r.fixed.to_string(),
        "rotation_params": serde_json::to_value(r.rotation_params).unwrap_or(Value::Null),
        "cost_history": r.cost_history,
        "singular_values": r.singular_values,
        "condition_number": finite(r.condition_number),
        "rank": r.rank,
        "dof": r.dof,
        "residual_kind": serde_json::to_value(r.residual_kind).unwrap_or(Value::Null),
        "sigma_residual": r.sigma_residual,
        "sigma_prior": r.sigma_prior,
        "residual_to_sample_noise": r.residual_to_sample_noise(),
        "covariance_m_deg": covariance,
        "residuals": residuals,
        "aggregation": aggregation,
        "correction": data.map_or_else(|| json!({"kind": "none"}), |d| correction_json(&d.correction)),
    })
}

/// The `correction` object of a sensor (CONVENTIONS "Solved poses"): which map corrected its
/// raw samples and how many lay outside the mesh.
pub(crate) fn correction_json(c: &crate::solve::CorrectionUse) -> Value {
    use crate::solve::CorrectionUse;
    match c {
        CorrectionUse::None => json!({"kind": "none"}),
        CorrectionUse::Mesh {
            map,
            samples,
            extrapolated,
            extrapolated_points,
        } => json!({
            "kind": "mesh",
            "map": map,
            "samples": samples,
            "extrapolated": extrapolated,
            "extrapolated_points": extrapolated_points
                .iter()
                .map(|(p, n)| json!({"point": p, "samples": n}))
                .collect::<Vec<_>>(),
        }),
        CorrectionUse::Failed { map, message } => {
            json!({"kind": "none", "map": map, "error": message})
        }
    }
}

/// The solved-pose JSON as a value (`{"sensors": [...]}`, keys per CONVENTIONS plus more).
pub fn solved_json_value(
    project: &Project,
    calibration: &SiteCalibration,
    data: Option<&crate::solve::SiteData>,
) -> Value {
    let sensors: Vec<Value> = project
        .sensors
        .iter()
        .zip(&calibration.sensors)
        .enumerate()
        .map(|(i, (sensor, cal))| {
            report_json(sensor, &cal.report, data.and_then(|d| d.sensors.get(i)))
        })
        .collect();
    json!({
        "project": project.name,
        "method": project.settings.method.name(),
        "aggregator": project.settings.aggregation.aggregator.name(),
        "sensors": sensors,
    })
}

/// The solved-pose JSON text, pretty-printed.
pub fn solved_json(
    project: &Project,
    calibration: &SiteCalibration,
    data: Option<&crate::solve::SiteData>,
) -> String {
    let v = solved_json_value(project, calibration, data);
    serde_json::to_string_pretty(&v).unwrap_or_else(|_| "{}".into())
}
