//! The human-readable table of `boresight calibrate`.

use crate::model::Project;
use crate::solve::{SiteCalibration, Status};

/// One line per sensor: status, pose, 1-σ and RMS; then the reasons for untrustworthy ones.
pub fn calibration_table(project: &Project, cal: &SiteCalibration) -> String {
    let mut out = format!(
        "{} — method {}, aggregator {}\n",
        project.name,
        project.settings.method.name(),
        project.settings.aggregation.aggregator.name()
    );
    out.push_str(&format!(
        "{:<10} {:<15} {:>4} {:>4} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>7}\n",
        "sensor", "status", "pts", "iter", "x m", "y m", "z m", "yaw°", "pitch°", "roll°", "σx mm", "σy mm", "σz mm",
        "σyaw°", "σpit°", "σrol°", "rms°"
    ));
    for (sensor, c) in project.sensors.iter().zip(&cal.sensors) {
        let r = &c.report;
        let p = r.pose;
        // σ that cannot be known (no residual degrees of freedom, no sample spread) shows as "?".
        let s = r.sigma();
        let sig = |v: f64, prec: usize| {
            if v.is_finite() {
                format!("{v:.prec$}")
            } else {
                "?".into()
            }
        };
        out.push_str(&format!(
            "{:<10} {:<15} {:>4} {:>4} {:>8.3} {:>8.3} {:>8.3} {:>8.2} {:>8.2} {:>8.2} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>7.3}\n",
            sensor.id,
            r.status().name(),
            r.used_points.len(),
            r.iterations,
            p.position_m.x,
            p.position_m.y,
            p.position_m.z,
            p.yaw_rad.to_degrees(),
            p.pitch_rad.to_degrees(),
            p.roll_rad.to_degrees(),
            sig(s[0] * 1000.0, 1),
            sig(s[1] * 1000.0, 1),
            sig(s[2] * 1000.0, 1),
            sig(s[3].to_degrees(), 3),
            sig(s[4].to_degrees(), 3),
            sig(s[5].to_degrees(), 3),
            r.rms_rad().to_degrees(),
        ));
    }
    for c in &cal.sensors {
        let r = &c.report;
        if r.status() != Status::Ok {
            out.push_str(&format!(
                "{}: {} — {}\n",
                c.sensor,
                r.status(),
                r.termination.explain()
            ));
        }
        if let Some(i) = &r.initialisation {
            let verdict = if i.used {
                "initialised: automatic"
            } else {
                "initialised: rough"
            };
            out.push_str(&format!("{}: {verdict} — {}\n", c.sensor, i.summary()));
        }
        if !r.rejected_points.is_empty() {
            let list: Vec<String> = r
                .rejected_points
                .iter()
                .map(|p| format!("{} ({})", p.point, p.reason.name()))
                .collect();
            out.push_str(&format!(
                "{}: points left out: {}\n",
                c.sensor,
                list.join(", ")
            ));
        }
        if let Some(ratio) = r.residual_to_sample_noise()
            && ratio > 3.0
        {
            out.push_str(&format!(
                    "{}: residuals are {ratio:.1}x the sample noise: errors are systematic (multipath, survey, mounting), not random\n",
                    c.sensor
                ));
        }
    }
    out
}

/// One line per sensor whose samples were corrected (or whose map failed): the map, and how
/// many samples lay outside its mesh (their correction is held at the mesh's edge).
pub fn correction_lines(data: &crate::solve::SiteData) -> String {
    use crate::solve::CorrectionUse;
    let mut out = String::new();
    for d in &data.sensors {
        match &d.correction {
            CorrectionUse::None => {}
            CorrectionUse::Mesh {
                map,
                samples,
                extrapolated,
                extrapolated_points,
            } => {
                out.push_str(&format!(
                    "{}: corrected with map '{map}': {samples} samples",
                    d.sensor
                ));
                if *extrapolated > 0 {
                    let points: Vec<String> = extrapolated_points
                        .iter()
                        .map(|(p, n)| format!("{p} ({n})"))
                        .collect();
                    out.push_str(&format!(
                        ", {extrapolated} outside the mesh (correction held at its edge): {}",
                        points.join(", ")
                    ));
                }
                out.push('\n');
            }
            CorrectionUse::Failed { map, message } => out.push_str(&format!(
                "{}: map '{map}' NOT applied ({message}); raw angles used\n",
                d.sensor
            )),
        }
    }
    out
}

/// The table of a site adjustment: sensors with cable offsets, estimated points, the phases
/// and the notes.
pub fn adjustment_table(project: &Project, a: &crate::calibrate::SiteAdjustment) -> String {
    let opt = |v: Option<f64>, scale: f64, prec: usize| {
        v.filter(|x| x.is_finite())
            .map_or_else(|| "-".to_string(), |x| format!("{:.prec$}", x * scale))
    };
    let deg = 180.0 / std::f64::consts::PI;
    let mut out = format!(
        "{} — site adjustment '{}' (AOA and TDOA through one least-squares core)\n",
        project.name,
        a.kind.name()
    );
    out.push_str(&format!(
        "{:<10} {:<15} {:>4} {:>5} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>9} {:>6} {:>6} {:>6} {:>6} {:>7} {:>7} {:>8}\n",
        "sensor", "status", "aoa", "tdoa", "x m", "y m", "z m", "yaw°", "pitch°", "roll°", "cable m", "σx mm", "σy mm",
        "σz mm", "σyaw°", "σcab mm", "rms°", "rms mm"
    ));
    for s in &a.sensors {
        let p = s.pose;
        let angle = |v: f64| {
            if s.orientation_estimated {
                format!("{:.2}", v.to_degrees())
            } else {
                format!("({:.1})", v.to_degrees())
            }
        };
        out.push_str(&format!(
            "{:<10} {:<15} {:>4} {:>5} {:>8.3} {:>8.3} {:>8.3} {:>8} {:>8} {:>8} {:>9} {:>6} {:>6} {:>6} {:>6} {:>7} {:>7} {:>8}\n",
            s.id,
            s.status.name(),
            s.aoa_terms,
            s.tdoa_terms,
            p.position_m.x,
            p.position_m.y,
            p.position_m.z,
            angle(p.yaw_rad),
            angle(p.pitch_rad),
            angle(p.roll_rad),
            opt(s.cable_offset_m, 1.0, 3),
            opt(s.sigma[0], 1000.0, 1),
            opt(s.sigma[1], 1000.0, 1),
            opt(s.sigma[2], 1000.0, 1),
            opt(s.sigma[3], deg, 3),
            opt(s.sigma_cable_offset_m, 1000.0, 1),
            opt(s.rms_aoa_rad, deg, 3),
            opt(s.rms_tdoa_m, 1000.0, 1),
        ));
    }
    if a.sensors.iter().any(|s| !s.orientation_estimated) {
        out.push_str("(angles in brackets were not estimated: they are as given)\n");
    }
    if !a.points.is_empty() {
        out.push_str(&format!(
            "{} estimated point(s):\n{:<10} {:>8} {:>8} {:>8} {:>6} {:>6} {:>6}\n",
            a.points.len(),
            "point",
            "x m",
            "y m",
            "z m",
            "σx mm",
            "σy mm",
            "σz mm"
        ));
        for p in &a.points {
            out.push_str(&format!(
                "{:<10} {:>8.3} {:>8.3} {:>8.3} {:>6} {:>6} {:>6}\n",
                p.id,
                p.position_m.x,
                p.position_m.y,
                p.position_m.z,
                opt(p.sigma_m[0], 1000.0, 1),
                opt(p.sigma_m[1], 1000.0, 1),
                opt(p.sigma_m[2], 1000.0, 1),
            ));
        }
    }
    for ph in &a.phases {
        let r = &ph.report.lsq;
        out.push_str(&format!(
            "phase {:<12} {} after {} iterations, {} AOA + {} TDOA terms, rank {}/{}, condition {:.3e}\n",
            ph.name,
            r.termination.name(),
            r.iterations,
            ph.input.aoa.len(),
            ph.input.tdoa.len(),
            r.analysis.rank,
            r.analysis.parameter_count,
            r.analysis.condition_number
        ));
        for u in &ph.report.undetermined {
            out.push_str(&format!("  not determined: {}\n", u.message));
        }
    }
    for n in &a.notes {
        out.push_str(&format!("note: {n}\n"));
    }
    out
}
