//! The report's page: sections in a fixed order, every table made of the command line's own
//! cells (see the module docs of [`super`]).

use std::fmt::Write as _;

use crate::locate::Evaluation;
use crate::model::{Role, Status};
use crate::text::{accuracy as text_accuracy, in_situ as text_in_situ, table as text_table};

use super::plots::{self, Series};
use super::svg::escape;
use super::{PLOTTED_SENSORS_MAX, Report};

const CSS: &str = r#"
:root { color-scheme: light; }
body { font: 14px/1.45 "DejaVu Sans", "Liberation Sans", Arial, sans-serif; color: #1a1a1a;
  background: #fff; margin: 0 auto; max-width: 1150px; padding: 16px 24px; }
h1 { font-size: 24px; margin: 4px 0; } h2 { font-size: 19px; margin: 22px 0 8px;
  border-bottom: 2px solid #3c6fb4; padding-bottom: 2px; } h3 { font-size: 16px; margin: 12px 0 4px; }
.meta { color: #444; margin: 0 0 8px; }
table { border-collapse: collapse; margin: 6px 0 10px; font-size: 12.5px; }
th, td { border: 1px solid #c8c8c8; padding: 2px 6px; text-align: right; white-space: nowrap; }
th { background: #eef2f8; } td.l, th.l { text-align: left; white-space: normal; }
tr.bad td { background: #fdecea; } tr.bad td.st { color: #a11; font-weight: bold; }
td.st { color: #176e2a; font-weight: bold; }
dl.kv { display: grid; grid-template-columns: max-content auto; gap: 2px 14px; margin: 6px 0; }
dl.kv dt { font-weight: bold; } dl.kv dd { margin: 0; }
pre { background: #f6f6f6; border: 1px solid #ddd; padding: 6px 8px; font-size: 11.5px;
  overflow-x: auto; white-space: pre; }
.scroll { overflow-x: auto; }
.legend span { display: inline-block; margin-right: 14px; font-size: 12.5px; }
.sw { display: inline-block; width: 11px; height: 11px; border-radius: 6px; margin-right: 4px;
  vertical-align: -1px; }
figure.cdf { display: inline-block; margin: 0 12px 8px 0; vertical-align: top; }
.cdf-legend { font-size: 12.5px; } .cdf-legend span { margin-right: 12px; }
i.line { display: inline-block; width: 18px; height: 0; border-top: 3px solid; margin-right: 4px;
  vertical-align: 3px; }
i.c0 { border-color: #3c6fb4; } i.c1 { border-color: #7b3fb5; } i.c2 { border-color: #d22; }
i.c3 { border-color: #1f8a3a; } i.c4 { border-color: #e08a1e; } i.c5 { border-color: #555; }
.pair { display: flex; flex-wrap: wrap; gap: 10px; align-items: flex-start; }
.sensor { border-top: 1px solid #ddd; padding-top: 4px; break-inside: avoid; }
.note { color: #555; font-size: 12.5px; }
.ok { color: #176e2a; font-weight: bold; } .notok { color: #a11; font-weight: bold; }
svg.plot { background: #fff; font-family: "DejaVu Sans", Arial, sans-serif; }
svg .grid { stroke: #e3e3e3; stroke-width: 1; }
svg .frame { fill: none; stroke: #888; stroke-width: 1; }
svg .tick { font-size: 11px; fill: #333; } svg .axis { font-size: 12px; fill: #222; }
svg .note { font-size: 11px; fill: #555; }
svg .label { font-size: 11px; fill: #1d4f91; font-weight: bold; }
svg .label-pt { font-size: 10px; fill: #8a5200; }
svg .fov { fill: none; stroke: #999; stroke-dasharray: 4 3; stroke-width: 1; }
svg .meas { fill: #222; } svg .unused { fill: none; stroke: #777; stroke-width: 1.2; }
svg .test { fill: #7b3fb5; }
svg .pred { stroke: #d22; stroke-width: 1.6; fill: none; }
svg .pred-test { stroke: #7b3fb5; stroke-width: 1.6; fill: none; }
svg .rough { stroke: #999; stroke-width: 1.2; fill: none; }
svg .vec { stroke: #d22; stroke-width: 1.2; } svg .vec-test { stroke: #7b3fb5; stroke-width: 1.2; }
svg .bar-az { fill: #3c6fb4; } svg .bar-el { fill: #e08a1e; }
svg .bar-az-test { fill: #a58bd0; } svg .bar-el-test { fill: #c9a0e0; }
svg .bar-label { font-size: 9px; fill: #444; } svg .zero { stroke: #555; stroke-width: 1; }
svg .p90 { stroke: #888; stroke-dasharray: 5 4; stroke-width: 1; }
svg polyline { fill: none; stroke-width: 2; }
svg polyline.c0 { stroke: #3c6fb4; } svg polyline.c1 { stroke: #7b3fb5; }
svg polyline.c2 { stroke: #d22; } svg polyline.c3 { stroke: #1f8a3a; }
svg polyline.c4 { stroke: #e08a1e; } svg polyline.c5 { stroke: #555; }
svg .ghost { fill: none; stroke: #999; stroke-dasharray: 3 2; stroke-width: 1.2; }
svg .ghost-arrow { fill: none; stroke: #999; stroke-dasharray: 3 2; stroke-width: 1.2; }
svg .sensor { fill: #1d4f91; } svg .sensor-bad { fill: #c62828; }
svg .sensor-arrow { stroke: #1d4f91; stroke-width: 2; fill: none; }
svg .sensor-arrow-bad { stroke: #c62828; stroke-width: 2; fill: none; }
svg .pt-cal { fill: #e08a1e; } svg .pt-test { fill: #7b3fb5; }
@media print {
  body { max-width: none; padding: 0; font-size: 11px; }
  section.page { break-before: page; } section.page:first-of-type { break-before: auto; }
  pre, .scroll { overflow: visible; white-space: pre-wrap; }
  th { background: #eee; } tr.bad td { background: #fff; }
  a { color: inherit; text-decoration: none; }
}
"#;

fn table_head(out: &mut String, columns: &[&str]) {
    out.push_str("<thead><tr>");
    for (k, c) in columns.iter().enumerate() {
        let class = if k < 2 { " class=\"l\"" } else { "" };
        let _ = write!(out, "<th{class}>{}</th>", escape(c));
    }
    out.push_str("</tr></thead>");
}

fn cells_row(out: &mut String, key_attr: &str, columns: &[&str], cells: &[String], ok: bool) {
    let _ = write!(
        out,
        r#"<tr {key_attr}="{}"{}>"#,
        escape(&cells[0]),
        if ok { "" } else { r#" class="bad""# }
    );
    for (k, (c, v)) in columns.iter().zip(cells).enumerate() {
        let class = match k {
            0 => r#" class="l""#,
            1 => r#" class="l st""#,
            _ => "",
        };
        let _ = write!(
            out,
            r#"<td data-col="{}"{class}>{}</td>"#,
            escape(c),
            escape(v)
        );
    }
    out.push_str("</tr>");
}

/// The text `calibrate` prints on stdout for this calibration.
pub fn calibrate_text(r: &Report) -> String {
    match &r.adjustment {
        Some(a) => text_table::adjustment_table(&r.project, a),
        None => {
            text_table::calibration_table(&r.project, &r.calibration)
                + &text_table::correction_lines(&r.data)
                + &text_in_situ::table(&r.in_situ)
        }
    }
}

fn provenance(out: &mut String, r: &Report) {
    let p = &r.project;
    let s = &p.settings;
    let calibration_points = p
        .points
        .iter()
        .filter(|q| q.role == Role::Calibration)
        .count();
    let test_points = p.points.len() - calibration_points;
    let unsurveyed = p.points.iter().filter(|q| !q.surveyed).count();
    let file = r.provenance.project_file.as_ref().map_or_else(
        || "none (the embedded example, or CSV files read directly)".to_owned(),
        |f| f.display().to_string(),
    );
    let resolved = crate::calibrate::resolve(p);
    let loss = match &r.adjustment {
        None => "squared (least squares on the aggregated measurements; the aggregator is the robust step)".to_owned(),
        Some(a) => {
            let phases: Vec<String> = a
                .phases
                .iter()
                .map(|ph| match ph.input.options.huber_k {
                    Some(k) => format!("{}: Huber k = {k}", ph.name),
                    None => format!("{}: squared", ph.name),
                })
                .collect();
            phases.join("; ")
        }
    };
    let maps: Vec<String> = p
        .correction_maps
        .iter()
        .map(|m| match &m.source {
            Some(src) => format!("{} (from {src})", m.name),
            None => m.name.clone(),
        })
        .collect();
    let rows: Vec<(&str, String)> = vec![
        ("Project file", file),
        ("Sensors", p.sensors.len().to_string()),
        (
            "Points",
            format!(
                "{} ({calibration_points} calibration, {test_points} test{})",
                p.points.len(),
                if unsurveyed > 0 {
                    format!(", {unsurveyed} not surveyed")
                } else {
                    String::new()
                }
            ),
        ),
        (
            "AOA samples",
            format!(
                "{} in {} (sensor, point) series",
                p.sample_count(),
                p.samples.len()
            ),
        ),
        ("TDOA samples", p.tdoa_count().to_string()),
        (
            "Where the samples came from",
            "not recorded in the project file (it keeps the samples, not the logs they were \
             imported from)"
                .to_owned(),
        ),
        (
            "Correction maps",
            if maps.is_empty() {
                "none".to_owned()
            } else {
                format!(
                    "{}{}",
                    maps.join(", "),
                    if s.apply_corrections {
                        ""
                    } else {
                        " — switched off"
                    }
                )
            },
        ),
        (
            "Calibration",
            if resolved == s.adjustment {
                resolved.name().to_owned()
            } else {
                format!("{} (setting {})", resolved.name(), s.adjustment.name())
            },
        ),
        ("Method", s.method.name().to_owned()),
        (
            "Residuals",
            match s.residuals {
                crate::model::Residuals::Angle => {
                    "angle (maximum likelihood for equal angle noise)"
                }
                crate::model::Residuals::ImagePlane => "image_plane (the thesis's eq. 5.19)",
            }
            .to_owned(),
        ),
        ("Robust loss", loss),
        (
            "Aggregation",
            format!(
                "{} (outliers beyond {} robust σ dropped, Huber k = {} σ)",
                s.aggregation.aggregator.name(),
                s.aggregation.outlier_cutoff,
                s.aggregation.huber_k
            ),
        ),
        ("In-situ correction", s.in_situ.name().to_owned()),
        (
            "Solver limits",
            format!(
                "{} iterations, steps {:e} m / {:e} rad, condition ≤ {:e}",
                s.max_iterations, s.step_tolerance_m, s.step_tolerance_rad, s.max_condition
            ),
        ),
    ];
    out.push_str(r#"<dl class="kv" id="provenance">"#);
    for (k, v) in rows {
        let _ = write!(out, "<dt>{}</dt><dd>{}</dd>", escape(k), escape(&v));
    }
    out.push_str("</dl>");
}

fn poses(out: &mut String, r: &Report) {
    out.push_str(r#"<div class="scroll"><table id="poses">"#);
    match &r.adjustment {
        None => {
            table_head(out, &text_table::CALIBRATION_COLUMNS);
            out.push_str("<tbody>");
            for (sensor, c) in r.project.sensors.iter().zip(&r.calibration.sensors) {
                let cells = text_table::calibration_cells(sensor, &c.report);
                cells_row(
                    out,
                    "data-sensor",
                    &text_table::CALIBRATION_COLUMNS,
                    &cells,
                    c.report.status() == Status::Ok,
                );
            }
        }
        Some(a) => {
            let mut columns = text_table::ADJUSTMENT_COLUMNS.to_vec();
            columns.extend(["σpit°", "σrol°"]);
            table_head(out, &columns);
            out.push_str("<tbody>");
            for s in &a.sensors {
                let mut cells = text_table::adjustment_cells(s).to_vec();
                cells.extend(text_table::adjustment_sigma_pitch_roll(s));
                cells_row(out, "data-sensor", &columns, &cells, s.status == Status::Ok);
            }
        }
    }
    out.push_str("</tbody></table></div>");
}

fn sensor_facts(out: &mut String, r: &Report) {
    out.push_str(r#"<div class="scroll"><table id="sensor-status"><thead><tr><th class="l">sensor</th><th class="l">status</th><th class="l">why</th><th class="l">held fixed</th><th class="l">rough pose</th><th class="l">started from</th><th class="l">points left out</th></tr></thead><tbody>"#);
    for (i, s) in r.project.sensors.iter().enumerate() {
        let (status, why, start, left_out) = match &r.adjustment {
            Some(a) => match a.sensors.get(i) {
                Some(x) => (
                    x.status,
                    x.reason.clone().unwrap_or_else(|| "—".into()),
                    "the site adjustment".to_owned(),
                    "—".to_owned(),
                ),
                None => (
                    Status::TooFewPoints,
                    "not adjusted".into(),
                    "—".into(),
                    "—".into(),
                ),
            },
            None => match r.calibration.sensors.get(i) {
                Some(c) => {
                    let rep = &c.report;
                    let list: Vec<String> = rep
                        .rejected_points
                        .iter()
                        .map(|p| format!("{} ({})", p.point, p.reason.name()))
                        .collect();
                    (
                        rep.status(),
                        rep.termination.explain(),
                        rep.initialised().to_owned(),
                        if list.is_empty() {
                            "none".into()
                        } else {
                            list.join(", ")
                        },
                    )
                }
                None => (
                    Status::TooFewPoints,
                    "not solved".into(),
                    "—".into(),
                    "—".into(),
                ),
            },
        };
        let fixed = s.fixed.to_string();
        let _ = write!(
            out,
            r#"<tr data-sensor="{}"{}><td class="l">{}</td><td class="l st" data-col="status">{}</td><td class="l" data-col="why">{}</td><td class="l" data-col="fixed">{}</td><td class="l">{}</td><td class="l">{}</td><td class="l">{}</td></tr>"#,
            escape(&s.id),
            if status == Status::Ok {
                ""
            } else {
                r#" class="bad""#
            },
            escape(&s.id),
            escape(status.name()),
            escape(&why),
            escape(if fixed.is_empty() { "nothing" } else { &fixed }),
            escape(&s.rough_known.to_string()),
            escape(&start),
            escape(&left_out),
        );
    }
    out.push_str("</tbody></table></div>");
}

/// Used residual magnitudes (deg) over all sensors and the test points' held-out ones (ok
/// sensors only), as the app's residual CDF gathers them.
fn residual_magnitudes(r: &Report) -> (Vec<f64>, Vec<f64>) {
    let mag = |a: [f64; 2]| a[0].hypot(a[1]).to_degrees();
    let mut all = Vec::new();
    let mut test = Vec::new();
    match &r.adjustment {
        Some(a) => {
            if let Some(ph) = a.last() {
                all = ph
                    .report
                    .aoa_residuals_rad
                    .iter()
                    .map(|x| mag(*x))
                    .collect();
            }
        }
        None => {
            for c in &r.calibration.sensors {
                all.extend(
                    c.report
                        .residuals
                        .iter()
                        .filter(|x| x.used)
                        .map(|x| mag(x.angles_rad())),
                );
            }
        }
    }
    for (i, d) in r.data.sensors.iter().enumerate() {
        if let Some((pose, Status::Ok)) = plots::shown_pose(r, i) {
            test.extend(
                d.held_out_residuals(&pose)
                    .iter()
                    .map(|x| mag(x.angles_rad())),
            );
        }
    }
    (all, test)
}

fn residual_cdf(out: &mut String, r: &Report) {
    let (mut all, mut test) = residual_magnitudes(r);
    let n_all = all.len();
    let n_test = test.len();
    let mut series = vec![Series {
        name: "calibration points, all sensors",
        class: "c0",
        steps: crate::stats::cdf_steps(&mut all, n_all),
    }];
    let p90 = |v: &[f64]| {
        crate::stats::nearest_rank(v, 0.9).map_or_else(|| "-".into(), |x| format!("{x:.3}°"))
    };
    let _ = write!(
        out,
        r#"<p id="residual-p90">90 % of the {n_all} calibration residuals are below <b>{}</b>"#,
        p90(&all)
    );
    if n_test > 0 {
        let _ = write!(
            out,
            "; of the {n_test} test points' held-out residuals, below <b>{}</b>",
            p90(&test)
        );
        series.push(Series {
            name: "test points (held out)",
            class: "c1",
            steps: crate::stats::cdf_steps(&mut test, n_test),
        });
    }
    out.push_str(".</p>");
    out.push_str(&plots::cdf_plot(
        &series,
        "|residual| (°)",
        "residual-cdf",
        560.0,
    ));
}

fn accuracy(out: &mut String, e: &Evaluation) {
    let _ = write!(
        out,
        r#"<p class="note">Positioning accuracy on {}, as <code>boresight evaluate</code> prints it (its default granularities: per sample, 1 s windows, per dwell).</p>"#,
        match e.holdout {
            crate::locate::Holdout::TestPoints => "the test points",
            crate::locate::Holdout::LeaveOneOut =>
                "each calibration point, left out of the calibration (leave-one-out)",
        }
    );
    if let Some(reason) = e.not_evaluated {
        let _ = write!(
            out,
            r#"<p id="not-evaluated" class="notok">{}</p>"#,
            escape(&reason.explain())
        );
        if e.methods.iter().all(|m| m.fixes == 0) {
            return;
        }
    }
    let mut columns: Vec<&str> = text_accuracy::ACCURACY_COLUMNS.to_vec();
    if !e.with_tdoa {
        columns.remove(1);
    }
    out.push_str(r#"<div class="scroll"><table id="accuracy">"#);
    out.push_str("<thead><tr>");
    for (k, c) in columns.iter().enumerate() {
        let class = if k == 0 { r#" class="l""# } else { "" };
        let _ = write!(out, "<th{class}>{}</th>", escape(c));
    }
    out.push_str("</tr></thead><tbody>");
    for m in &e.methods {
        let mut cells = text_accuracy::accuracy_cells(m).to_vec();
        if !e.with_tdoa {
            cells.remove(1);
        }
        let _ = write!(
            out,
            r#"<tr data-method="{}" data-window="{}">"#,
            escape(&m.name),
            escape(&m.granularity.label())
        );
        for (k, (c, v)) in columns.iter().zip(&cells).enumerate() {
            let class = if k == 0 { r#" class="l""# } else { "" };
            let _ = write!(
                out,
                r#"<td data-col="{}"{class}>{}</td>"#,
                escape(c),
                escape(v)
            );
        }
        out.push_str("</tr>");
    }
    out.push_str("</tbody></table></div>");
    let notes = text_accuracy::evaluation_notes(e);
    let _ = write!(
        out,
        r#"<h3>Verdict</h3><pre id="verdict">{}</pre>"#,
        escape(&notes)
    );
    // The CDFs of the recommendation's granularity, as the Accuracy tab draws them.
    let g = e.primary();
    let names: Vec<String> = e.methods_at(g).map(|m| m.name.clone()).collect();
    // The rough poses grey, as in the app; the calibrated sets in colours.
    let classes = ["c0", "c2", "c3", "c4", "c1"];
    let class_of = |k: usize, name: &str| {
        if name == "manual" {
            "c5"
        } else {
            classes[k % classes.len()]
        }
    };
    for (which, label, id) in [
        (0, "XY error (m)", "accuracy-cdf-xy"),
        (1, "3D error (m)", "accuracy-cdf-3d"),
    ] {
        let series: Vec<Series<'_>> = e
            .methods_at(g)
            .enumerate()
            .map(|(k, m)| {
                let mut v: Vec<f64> = e
                    .fixes_of(&m.name, g)
                    .map(|f| {
                        if which == 0 {
                            f.error_xy_m()
                        } else {
                            f.error_xyz_m()
                        }
                    })
                    .collect();
                Series {
                    name: &names[k],
                    class: class_of(k, &m.name),
                    steps: crate::stats::cdf_steps(&mut v, m.fixes),
                }
            })
            .collect();
        out.push_str(&plots::cdf_plot(&series, label, id, 540.0));
    }
    let _ = write!(
        out,
        r#"<p class="note">CDFs {} (the recommendation's granularity); a curve that stops below 1 has failed fixes.</p>"#,
        escape(&g.phrase())
    );
}

/// Sensors with per-sensor plots: all of them on a small site; else the ones not `ok`, then
/// the largest RMS residuals, up to [`PLOTTED_SENSORS_MAX`] — in project order.
fn plotted_sensors(r: &Report) -> Vec<usize> {
    let n = r.project.sensors.len();
    if n <= PLOTTED_SENSORS_MAX {
        return (0..n).collect();
    }
    let rms = |i: usize| -> f64 {
        match &r.adjustment {
            Some(a) => a.sensors.get(i).and_then(|s| s.rms_aoa_rad).unwrap_or(0.0),
            None => r
                .calibration
                .sensors
                .get(i)
                .map_or(0.0, |c| c.report.rms_rad()),
        }
    };
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| {
        let bad = |i| plots::shown_pose(r, i).is_none_or(|(_, s)| s != Status::Ok);
        bad(b)
            .cmp(&bad(a))
            .then(rms(b).total_cmp(&rms(a)))
            .then(a.cmp(&b))
    });
    order.truncate(PLOTTED_SENSORS_MAX);
    order.sort_unstable();
    order
}

fn per_sensor(out: &mut String, r: &Report) {
    let chosen = plotted_sensors(r);
    let n = r.project.sensors.len();
    if chosen.len() < n {
        let _ = write!(
            out,
            r#"<p class="note" id="plots-limited">{} of {n} sensors are plotted: the ones not ok first, then those with the largest RMS residual (every sensor is in the tables above).</p>"#,
            chosen.len()
        );
    }
    out.push_str(r#"<p class="legend"><span><i class="sw" style="background:#222"></i>measured (aggregated)</span><span><i class="sw" style="background:#d22"></i>predicted + and residual ×M</span><span><i class="sw" style="background:#999"></i>rough pose × / field of view</span><span><i class="sw" style="background:#7b3fb5"></i>test point (held out)</span><span><i class="sw" style="background:#3c6fb4"></i>azimuth residual</span><span><i class="sw" style="background:#e08a1e"></i>elevation residual</span></p>"#);
    let small = chosen.len() > 12;
    let (ip, bars) = if small {
        (300.0, 360.0)
    } else {
        (400.0, 480.0)
    };
    for i in chosen {
        let s = &r.project.sensors[i];
        let fit = plots::sensor_fit(r, i);
        let (svg, mag) = plots::image_plane(&fit, &s.id, ip);
        let status = plots::shown_pose(r, i).map_or(Status::TooFewPoints, |(_, st)| st);
        let _ = write!(
            out,
            r#"<div class="sensor" data-sensor="{}"><h3>{} <span class="{}">{}</span></h3><p class="note">residual vectors ×{mag}; {} point(s){}{}</p><div class="pair">{svg}{}</div></div>"#,
            escape(&s.id),
            escape(&s.id),
            if status == Status::Ok { "ok" } else { "notok" },
            escape(status.words()),
            fit.points.len(),
            if fit.points.len() > plots::MANY_POINTS {
                "; residuals as azimuth against elevation (one dot per point)"
            } else {
                ""
            },
            if s.label.is_some() {
                format!(" — {}", escape(s.label.as_deref().unwrap_or("")))
            } else {
                String::new()
            },
            plots::residual_bars(&fit, &s.id, bars)
        );
    }
}

/// The whole page.
pub fn render(r: &Report) -> String {
    let p = &r.project;
    let mut out = String::with_capacity(64 * 1024);
    let title = format!("Calibration report — {}", p.name);
    let _ = write!(
        out,
        r#"<!DOCTYPE html><html lang="en"><head><meta charset="utf-8"><meta name="viewport" content="width=device-width, initial-scale=1"><meta name="generator" content="{}"><title>{}</title><style>{CSS}</style></head><body>"#,
        escape(&r.provenance.generator),
        escape(&title)
    );
    let (ok, total) = match &r.adjustment {
        Some(a) => (
            a.sensors.iter().filter(|s| s.status == Status::Ok).count(),
            a.sensors.len(),
        ),
        None => (
            r.calibration
                .sensors
                .iter()
                .filter(|c| c.report.status() == Status::Ok)
                .count(),
            r.calibration.sensors.len(),
        ),
    };
    let recommended = r
        .evaluation
        .as_ref()
        .and_then(|e| e.recommended().map(|m| m.name.clone()));
    let _ = write!(
        out,
        r#"<section class="page" id="summary"><h1 id="title">{}</h1><p class="meta">Made {} by {}.</p><p id="status-summary"><span class="{}">{ok} of {total} sensors ok</span>{}</p>"#,
        escape(&title),
        escape(&r.provenance.generated_utc),
        escape(&r.provenance.generator),
        if ok == total { "ok" } else { "notok" },
        match &recommended {
            Some(m) => format!(
                "; pose set recommended by the accuracy evaluation: <b id=\"recommended\">{}</b>",
                escape(m)
            ),
            None => String::new(),
        }
    );
    out.push_str("<h2>Data and settings</h2>");
    provenance(&mut out, r);
    out.push_str("</section>");

    let (plan, arrow_m) = plots::site_plan(r, 1000.0);
    let _ = write!(
        out,
        r#"<section class="page" id="site"><h2>Site plan</h2><p class="legend"><span><i class="sw" style="background:#1d4f91"></i>sensor, solved (arrow: boresight, {arrow_m:.3} m)</span><span><i class="sw" style="background:#c62828"></i>sensor not ok</span><span><i class="sw" style="border:1px dashed #999"></i>rough pose</span><span><i class="sw" style="background:#e08a1e"></i>calibration point</span><span><i class="sw" style="background:#7b3fb5"></i>test point</span></p>{plan}</section>"#
    );

    out.push_str(r#"<section class="page" id="poses-section"><h2>Poses and their 1-σ</h2>"#);
    out.push_str(if r.adjustment.is_some() {
        r#"<p class="note">As <code>boresight calibrate</code> shows the site adjustment; angles in brackets were not estimated. σ of pitch and roll are added at the right.</p>"#
    } else {
        r#"<p class="note">As <code>boresight calibrate</code> prints them; σ from the solve's covariance, 0 for a parameter held fixed, ? where the noise cannot be known.</p>"#
    });
    poses(&mut out, r);
    out.push_str("<h3>Status, what was held fixed</h3>");
    sensor_facts(&mut out, r);
    let _ = write!(
        out,
        r#"<h3>The <code>calibrate</code> output</h3><pre id="calibrate-table">{}</pre></section>"#,
        escape(&calibrate_text(r))
    );

    out.push_str(r#"<section class="page" id="residuals"><h2>Residuals</h2>"#);
    residual_cdf(&mut out, r);
    out.push_str("</section>");

    out.push_str(r#"<section class="page" id="accuracy-section"><h2>Positioning accuracy</h2>"#);
    match &r.evaluation {
        Some(e) => accuracy(&mut out, e),
        None => {
            out.push_str(r#"<p class="note">Not evaluated (skipped when the report was made).</p>"#)
        }
    }
    out.push_str("</section>");

    out.push_str(
        r#"<section class="page" id="sensors"><h2>Per sensor: image-plane fit and residuals</h2>"#,
    );
    per_sensor(&mut out, r);
    out.push_str("</section></body></html>\n");
    out
}
