//! The human-readable table of `boresight calibrate`.

use crate::model::{Project, Sensor};
use crate::solve::{SensorCalibration, SiteCalibration, SolveReport, Status};

/// The columns of the `calibrate` table, as its header names them.
pub const CALIBRATION_COLUMNS: [&str; 17] = [
    "sensor", "status", "pts", "iter", "x m", "y m", "z m", "yaw°", "pitch°", "roll°", "σx mm",
    "σy mm", "σz mm", "σyaw°", "σpit°", "σrol°", "rms°",
];

/// The cells of one sensor's row of the `calibrate` table, unpadded: the table pads them and
/// the HTML report shows them as they are, so both show the same strings.
pub fn calibration_cells(sensor: &Sensor, r: &SolveReport) -> [String; 17] {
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
    [
        sensor.id.clone(),
        r.status().name().to_string(),
        r.used_points.len().to_string(),
        r.iterations.to_string(),
        format!("{:.3}", p.position_m.x),
        format!("{:.3}", p.position_m.y),
        format!("{:.3}", p.position_m.z),
        format!("{:.2}", p.yaw_rad.to_degrees()),
        format!("{:.2}", p.pitch_rad.to_degrees()),
        format!("{:.2}", p.roll_rad.to_degrees()),
        sig(s[0] * 1000.0, 1),
        sig(s[1] * 1000.0, 1),
        sig(s[2] * 1000.0, 1),
        sig(s[3].to_degrees(), 3),
        sig(s[4].to_degrees(), 3),
        sig(s[5].to_degrees(), 3),
        format!("{:.3}", r.rms_rad().to_degrees()),
    ]
}

fn calibration_line(c: &[String; 17]) -> String {
    padded(c, &CALIBRATION_WIDTHS)
}

/// The calibration table's columns.
#[rustfmt::skip]
const CALIBRATION_WIDTHS: [Column; 17] = {
    use Column::{L, R};
    [L(10), L(15), R(4), R(4), R(8), R(8), R(8), R(8), R(8), R(8), R(6), R(6), R(6), R(6), R(6),
     R(6), R(7)]
};

/// A column of a fixed-width table: its width in characters, the cell left- or right-aligned.
#[derive(Clone, Copy)]
enum Column {
    L(usize),
    R(usize),
}

/// A fixed-width row: each cell padded to its column (a longer cell is kept whole), one space
/// between columns, a newline at the end.
fn padded(cells: &[String], columns: &[Column]) -> String {
    let mut out = String::new();
    for (k, (cell, column)) in cells.iter().zip(columns).enumerate() {
        if k > 0 {
            out.push(' ');
        }
        match *column {
            Column::L(w) => out.push_str(&format!("{cell:<w$}")),
            Column::R(w) => out.push_str(&format!("{cell:>w$}")),
        }
    }
    out.push('\n');
    out
}

/// The notes under the table for one sensor: why it is not ok, how it was initialised, points
/// left out, systematic residuals (each line ends in a newline).
pub fn calibration_notes(c: &SensorCalibration) -> String {
    let mut out = String::new();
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
    out
}

/// One line per sensor: status, pose, 1-σ and RMS; then the reasons for untrustworthy ones.
pub fn calibration_table(project: &Project, cal: &SiteCalibration) -> String {
    let mut out = format!(
        "{} — method {}, aggregator {}\n",
        project.name,
        project.settings.method.name(),
        project.settings.aggregation.aggregator.name()
    );
    out.push_str(&calibration_line(&CALIBRATION_COLUMNS.map(String::from)));
    for (sensor, c) in project.sensors.iter().zip(&cal.sensors) {
        out.push_str(&calibration_line(&calibration_cells(sensor, &c.report)));
    }
    for c in &cal.sensors {
        out.push_str(&calibration_notes(c));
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

/// The columns of the site adjustment's table, as its header names them.
pub const ADJUSTMENT_COLUMNS: [&str; 18] = [
    "sensor", "status", "aoa", "tdoa", "x m", "y m", "z m", "yaw°", "pitch°", "roll°", "cable m",
    "σx mm", "σy mm", "σz mm", "σyaw°", "σcab mm", "rms°", "rms mm",
];

/// A value scaled and shown with `prec` decimals, or `-` when unknown.
fn opt(v: Option<f64>, scale: f64, prec: usize) -> String {
    v.filter(|x| x.is_finite())
        .map_or_else(|| "-".to_string(), |x| format!("{:.prec$}", x * scale))
}

/// The σ of pitch and roll (degrees) as the adjustment's table would show them (it prints only
/// σ yaw; the report shows all six).
pub fn adjustment_sigma_pitch_roll(s: &crate::calibrate::SensorAdjusted) -> [String; 2] {
    let deg = 180.0 / std::f64::consts::PI;
    [opt(s.sigma[4], deg, 3), opt(s.sigma[5], deg, 3)]
}

/// The cells of one sensor's row of the site adjustment's table, unpadded.
pub fn adjustment_cells(s: &crate::calibrate::SensorAdjusted) -> [String; 18] {
    let deg = 180.0 / std::f64::consts::PI;
    let p = s.pose;
    let angle = |v: f64| {
        if s.orientation_estimated {
            format!("{:.2}", v.to_degrees())
        } else {
            format!("({:.1})", v.to_degrees())
        }
    };
    [
        s.id.clone(),
        s.status.name().to_string(),
        s.aoa_terms.to_string(),
        s.tdoa_terms.to_string(),
        format!("{:.3}", p.position_m.x),
        format!("{:.3}", p.position_m.y),
        format!("{:.3}", p.position_m.z),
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
    ]
}

fn adjustment_line(c: &[String; 18]) -> String {
    padded(c, &ADJUSTMENT_WIDTHS)
}

/// The site-adjustment table's columns.
#[rustfmt::skip]
const ADJUSTMENT_WIDTHS: [Column; 18] = {
    use Column::{L, R};
    [L(10), L(15), R(4), R(5), R(8), R(8), R(8), R(8), R(8), R(8), R(9), R(6), R(6), R(6), R(6),
     R(7), R(7), R(8)]
};

/// The table of a site adjustment: sensors with cable offsets, estimated points, the phases
/// and the notes.
pub fn adjustment_table(project: &Project, a: &crate::calibrate::SiteAdjustment) -> String {
    let mut out = format!(
        "{} — site adjustment '{}' (AOA and TDOA through one least-squares core)\n",
        project.name,
        a.kind.name()
    );
    out.push_str(&adjustment_line(&ADJUSTMENT_COLUMNS.map(String::from)));
    for s in &a.sensors {
        out.push_str(&adjustment_line(&adjustment_cells(s)));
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
