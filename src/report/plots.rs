//! The report's plots as inline SVG: the site plan, a sensor's image-plane fit and residual
//! bars, and CDFs. The numbers plotted come from the calibration as reported (the per-sensor
//! solve's residuals, or the site adjustment's last phase); nothing here estimates anything.

use crate::geometry::{Aoa, Fov, ImagePoint, Pose};
use crate::model::Status;

use super::Report;
use super::svg::Plot;

/// One point of a sensor's image-plane fit.
#[derive(Debug, Clone)]
pub struct FitPoint {
    /// Point id.
    pub id: String,
    /// The aggregated measurement on the image plane `(u, v)`.
    pub measured: [f64; 2],
    /// Predicted by the reported pose (none: the point was left out).
    pub predicted: Option<[f64; 2]>,
    /// Predicted by the rough pose.
    pub rough: Option<[f64; 2]>,
    /// Predicted − measured `[azimuth, elevation]` (rad).
    pub residual_rad: Option<[f64; 2]>,
    /// A test point (held out of the calibration).
    pub test: bool,
}

/// A sensor's fit: its points and field of view.
#[derive(Debug, Clone)]
pub struct SensorFit {
    /// The sensor's points: calibration points first, then test points.
    pub points: Vec<FitPoint>,
    /// The field of view.
    pub fov: Fov,
}

fn uv(p: &ImagePoint) -> [f64; 2] {
    [p.u, p.v]
}

/// The pose shown for sensor `i` and whether it is `ok`.
pub fn shown_pose(report: &Report, i: usize) -> Option<(Pose, Status)> {
    if let Some(a) = &report.adjustment {
        return a.sensors.get(i).map(|s| (s.pose, s.status));
    }
    report
        .calibration
        .sensors
        .get(i)
        .map(|c| (c.report.pose, c.report.status()))
}

/// The image-plane fit of sensor `i` as reported.
pub fn sensor_fit(report: &Report, i: usize) -> SensorFit {
    let project = &report.project;
    let sensor = &project.sensors[i];
    let data = report.data.sensors.iter().find(|d| d.sensor == sensor.id);
    let rough_of = |id: &str| -> Option<[f64; 2]> {
        if !sensor.rough_known.is_complete() {
            return None;
        }
        let q = data?
            .observations
            .iter()
            .chain(&data?.test_observations)
            .find(|o| &*o.point == id)?
            .point_in_world;
        ImagePoint::from_point_in_sensor(&sensor.rough_pose.point_in_sensor(&q))
            .ok()
            .map(|p| uv(&p))
    };
    let mut points = Vec::new();
    if let Some(a) = &report.adjustment {
        if let Some(phase) = a.last() {
            let input = &phase.input;
            for (t, r) in input
                .aoa
                .iter()
                .zip(&phase.report.aoa_residuals_rad)
                .filter(|(t, _)| t.sensor == i)
            {
                let Ok(m) = t.measured.to_image() else {
                    continue;
                };
                let predicted = Aoa::new(
                    t.measured.azimuth_rad + r[0],
                    t.measured.elevation_rad + r[1],
                )
                .to_image()
                .ok()
                .map(|p| uv(&p));
                let id = input
                    .points
                    .get(t.point)
                    .map(|p| p.id.clone())
                    .unwrap_or_default();
                points.push(FitPoint {
                    rough: rough_of(&id),
                    id,
                    measured: uv(&m),
                    predicted,
                    residual_rad: Some(*r),
                    test: false,
                });
            }
        }
    } else if let Some(c) = report.calibration.sensors.get(i) {
        for r in &c.report.residuals {
            points.push(FitPoint {
                id: r.point.to_string(),
                measured: uv(&r.measured_image),
                predicted: Some(uv(&r.predicted_image)),
                rough: rough_of(&r.point),
                residual_rad: Some(r.angles_rad()),
                test: false,
            });
        }
        if let Some(d) = data {
            for rejected in &c.report.rejected_points {
                if let Some(o) = d.observations.iter().find(|o| o.point == rejected.point) {
                    points.push(FitPoint {
                        id: o.point.to_string(),
                        measured: uv(&o.measured_image),
                        predicted: None,
                        rough: rough_of(&o.point),
                        residual_rad: None,
                        test: false,
                    });
                }
            }
        }
    }
    if let (Some(d), Some((pose, _))) = (data, shown_pose(report, i)) {
        for r in d.held_out_residuals(&pose) {
            points.push(FitPoint {
                id: r.point.to_string(),
                measured: uv(&r.measured_image),
                predicted: Some(uv(&r.predicted_image)),
                rough: rough_of(&r.point),
                residual_rad: Some(r.angles_rad()),
                test: true,
            });
        }
    }
    SensorFit {
        points,
        fov: sensor.fov,
    }
}

fn fov_outline(fov: &Fov) -> Vec<[f64; 2]> {
    let um = fov.azimuth_rad.tan();
    let te = fov.elevation_rad.tan();
    let n = 24;
    let mut out = Vec::with_capacity(2 * n + 3);
    for k in 0..=n {
        let u = -um + 2.0 * um * k as f64 / n as f64;
        out.push([u, (1.0 + u * u).sqrt() * te]);
    }
    for k in 0..=n {
        let u = um - 2.0 * um * k as f64 / n as f64;
        out.push([u, -(1.0 + u * u).sqrt() * te]);
    }
    out.push(out[0]);
    out
}

/// The magnification that makes the median residual vector about 5 % of the plot's width at
/// most: the largest of 1, 2, 5 × 10ᵏ (up to 10⁴) not above that.
pub fn magnification(fit: &SensorFit, span: f64) -> f64 {
    let mut lengths: Vec<f64> = fit
        .points
        .iter()
        .filter_map(|p| {
            let q = p.predicted?;
            Some((q[0] - p.measured[0]).hypot(q[1] - p.measured[1]))
        })
        .filter(|l| l.is_finite() && *l > 0.0)
        .collect();
    let Some(median) = crate::stats::median(&mut lengths) else {
        return 1.0;
    };
    let want = 0.05 * span / median;
    let mut best = 1.0;
    for k in 0..=4 {
        for m in [1.0, 2.0, 5.0] {
            let v = m * 10f64.powi(k);
            if v <= want && v <= 1e4 {
                best = v;
            }
        }
    }
    best
}

/// The image-plane fit of one sensor (the app's Image plane view on paper): measured points,
/// predicted points, residual vectors magnified, the rough pose's predictions and the field of
/// view. `u` grows to the left.
pub fn image_plane(fit: &SensorFit, id: &str, size_px: f64) -> (String, f64) {
    let outline = fov_outline(&fit.fov);
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    // Fitted to the points (measured, predicted, rough); the field of view is clipped, so a
    // small cluster of points is not lost in a wide field of view.
    let marks = fit.points.iter().flat_map(|p| {
        std::iter::once(p.measured)
            .chain(p.predicted)
            .chain(p.rough)
    });
    let marks: Vec<[f64; 2]> = if fit.points.is_empty() {
        outline.clone()
    } else {
        marks.collect()
    };
    for p in &marks {
        for k in 0..2 {
            if p[k].is_finite() {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
    }
    let pad = (0.12 * (hi[0] - lo[0]).max(hi[1] - lo[1])).max(0.02);
    let mut plot = Plot::new(
        size_px,
        0.8 * size_px,
        [lo[0] - pad, hi[0] + pad],
        [lo[1] - pad, hi[1] + pad],
    )
    .leftwards()
    .equal_scales();
    plot.axes("u = tan(azimuth), left positive", "v");
    plot.polyline(&outline, "fov");
    let mag = magnification(fit, hi[0] - lo[0]);
    // With many points the rough pose's predictions are left out and the marks made smaller:
    // the plot stays legible and small.
    let many = fit.points.len() > MANY_POINTS;
    let (dot_px, cross_px) = if many { (1.8, 2.5) } else { (3.0, 4.0) };
    for p in fit.points.iter().filter(|_| !many) {
        if let Some(r) = p.rough {
            plot.cross(r, 3.0, true, "rough");
        }
    }
    for p in &fit.points {
        let (dot, line, cross) = if p.test {
            ("test", "vec-test", "pred-test")
        } else {
            ("meas", "vec", "pred")
        };
        if let Some(q) = p.predicted {
            let end = [
                p.measured[0] + mag * (q[0] - p.measured[0]),
                p.measured[1] + mag * (q[1] - p.measured[1]),
            ];
            plot.line(p.measured, end, line);
            plot.cross(q, cross_px, false, cross);
        }
        plot.dot(
            p.measured,
            dot_px,
            if p.predicted.is_none() { "unused" } else { dot },
        );
    }
    (
        plot.finish(
            &format!("image-plane-{id}"),
            &format!("Image plane of sensor {id}"),
        ),
        mag,
    )
}

/// Above this many points a sensor's residuals are a scatter (azimuth against elevation)
/// rather than a bar per point, and its image plane has no rough-pose marks.
pub const MANY_POINTS: usize = 60;

/// Azimuth against elevation residual (degrees), one dot per point: the residual plot of a
/// sensor with many points.
pub fn residual_scatter(fit: &SensorFit, id: &str, width_px: f64) -> String {
    let pts: Vec<(&FitPoint, [f64; 2])> = fit
        .points
        .iter()
        .filter_map(|p| {
            p.residual_rad
                .map(|r| (p, [r[0].to_degrees(), r[1].to_degrees()]))
        })
        .filter(|(_, r)| r[0].is_finite() && r[1].is_finite())
        .collect();
    let max = pts
        .iter()
        .flat_map(|(_, r)| r.iter().map(|v| v.abs()))
        .fold(0.0f64, f64::max)
        .max(1e-3)
        * 1.1;
    let mut plot = Plot::new(width_px, 0.75 * width_px, [-max, max], [-max, max]).equal_scales();
    plot.axes("azimuth residual (°)", "elevation residual (°)");
    plot.line([-max, 0.0], [max, 0.0], "zero");
    plot.line([0.0, -max], [0.0, max], "zero");
    for (p, r) in &pts {
        plot.dot(*r, 1.8, if p.test { "test" } else { "meas" });
    }
    plot.finish(
        &format!("residuals-{id}"),
        &format!("Residuals of sensor {id}"),
    )
}

/// Azimuth and elevation residuals (degrees) per point, test points after the calibration
/// points ([`residual_scatter`] above [`MANY_POINTS`]).
pub fn residual_bars(fit: &SensorFit, id: &str, width_px: f64) -> String {
    if fit.points.len() > MANY_POINTS {
        return residual_scatter(fit, id, 0.75 * width_px);
    }
    let pts: Vec<(&FitPoint, [f64; 2])> = fit
        .points
        .iter()
        .filter_map(|p| {
            p.residual_rad
                .map(|r| (p, [r[0].to_degrees(), r[1].to_degrees()]))
        })
        .collect();
    let max = pts
        .iter()
        .flat_map(|(_, r)| r.iter().map(|v| v.abs()))
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max)
        .max(1e-3)
        * 1.1;
    let n = pts.len().max(1) as f64;
    let mut plot = Plot::new(width_px, 0.45 * width_px, [0.0, n], [-max, max]).without_x_ticks();
    plot.axes("point (azimuth | elevation)", "residual (°)");
    plot.line([0.0, 0.0], [n, 0.0], "zero");
    // Point names under the axis where there is room for them (9 px text: about 5.5 px a
    // character, and a gap).
    let longest = pts
        .iter()
        .map(|(p, _)| p.id.chars().count())
        .max()
        .unwrap_or(1);
    let inner = plot.inner_x_px();
    let label_px = 5.5 * longest as f64 + 6.0;
    let label_every =
        ((pts.len() as f64 * label_px / (inner[1] - inner[0])).ceil() as usize).max(1);
    for (k, (p, r)) in pts.iter().enumerate() {
        let x = k as f64;
        let (a, e) = if p.test {
            ("bar-az-test", "bar-el-test")
        } else {
            ("bar-az", "bar-el")
        };
        if r[0].is_finite() {
            plot.rect([x + 0.1, 0.0], [x + 0.5, r[0]], a);
        }
        if r[1].is_finite() {
            plot.rect([x + 0.5, 0.0], [x + 0.9, r[1]], e);
        }
        if k % label_every == 0 {
            let at = [plot.px(x + 0.5), plot.inner_y_px()[1] + 12.0];
            plot.text_px(at, "middle", "bar-label", &p.id);
        }
    }
    plot.finish(
        &format!("residuals-{id}"),
        &format!("Residuals of sensor {id}"),
    )
}

/// A long staircase (sorted by value) read at `columns + 1` evenly spaced values over
/// `[0, x_max]`: the share at or below each, drawn as steps. Sub-pixel detail is all it loses,
/// and a CDF of 100 000 fixes stays a few kilobytes.
fn resampled(steps: &[[f64; 2]], x_max: f64, columns: usize) -> Vec<[f64; 2]> {
    let mut out = Vec::with_capacity(2 * columns + 2);
    let mut previous = 0.0;
    for c in 0..=columns {
        let x = x_max * c as f64 / columns as f64;
        let k = steps.partition_point(|p| p[0] <= x);
        let share = if k == 0 { 0.0 } else { steps[k - 1][1] };
        if share != previous || c == 0 || c == columns {
            out.push([x, previous]);
            out.push([x, share]);
            previous = share;
        }
    }
    out
}

/// One CDF series: a name, a CSS class, the staircase and its 90 % value.
pub struct Series<'a> {
    /// Shown in the legend.
    pub name: &'a str,
    /// CSS class of the line.
    pub class: &'a str,
    /// [`crate::stats::cdf_steps`].
    pub steps: Vec<[f64; 2]>,
}

/// CDFs of several series with the 90 % line; the x range ends at 1.5 × the largest value at
/// 95 % of a series (as the app's accuracy plots), so one wild value does not squash them.
pub fn cdf_plot(series: &[Series<'_>], x_label: &str, id: &str, width_px: f64) -> String {
    let p95 = |s: &Series<'_>| {
        s.steps
            .iter()
            .find(|p| p[1] >= 0.95)
            .or(s.steps.last())
            .map_or(0.0, |p| p[0])
    };
    let x_max = series.iter().map(p95).fold(0.0f64, f64::max) * 1.5;
    let x_max = if x_max > 0.0 && x_max.is_finite() {
        x_max
    } else {
        1.0
    };
    let mut plot = Plot::new(width_px, 0.55 * width_px, [0.0, x_max], [0.0, 1.0]);
    plot.axes(x_label, "share of values");
    plot.line([0.0, 0.9], [x_max, 0.9], "p90");
    plot.text([x_max, 0.9], [-4.0, -4.0], "end", "note", "90 %");
    let columns = (width_px as usize).max(1);
    for s in series {
        let mut pts: Vec<[f64; 2]> = if s.steps.len() > 4 * columns {
            resampled(&s.steps, x_max, columns)
        } else {
            s.steps
                .iter()
                .take_while(|p| p[0] <= x_max)
                .copied()
                .collect()
        };
        if let Some(last) = pts.last().copied()
            && last[0] < x_max
            && s.steps.last().is_some_and(|p| p[0] > x_max)
        {
            pts.push([x_max, last[1]]);
        }
        plot.polyline(&pts, s.class);
    }
    let mut out = plot.finish(id, x_label);
    // The legend under the plot, where it cannot cover a curve.
    out.push_str(r#"<div class="legend cdf-legend">"#);
    for s in series {
        out.push_str(&format!(
            r#"<span><i class="line {}"></i>{}</span>"#,
            s.class,
            super::svg::escape(s.name)
        ));
    }
    out.push_str("</div>");
    format!(r#"<figure class="cdf">{out}</figure>"#)
}

/// The site plan (x, y): points (calibration orange, test purple), each sensor's rough pose as
/// a grey ghost and its reported pose in blue (red when not `ok`) with its boresight arrow.
/// Returns the SVG and the arrow length (m).
pub fn site_plan(report: &Report, width_px: f64) -> (String, f64) {
    let project = &report.project;
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    let mut grow = |x: f64, y: f64| {
        if x.is_finite() && y.is_finite() {
            lo = [lo[0].min(x), lo[1].min(y)];
            hi = [hi[0].max(x), hi[1].max(y)];
        }
    };
    for p in &project.points {
        grow(p.point_in_world.x, p.point_in_world.y);
    }
    for (i, s) in project.sensors.iter().enumerate() {
        if s.rough_known.position {
            grow(s.rough_pose.position_m.x, s.rough_pose.position_m.y);
        }
        if let Some((pose, _)) = shown_pose(report, i) {
            grow(pose.position_m.x, pose.position_m.y);
        }
    }
    if !lo[0].is_finite() {
        lo = [0.0, 0.0];
        hi = [1.0, 1.0];
    }
    let span = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1.0);
    let arrow_m = if span <= 30.0 { 1.0 } else { span / 30.0 };
    let pad = 0.06 * span + arrow_m;
    let mut plot = Plot::new(
        width_px,
        0.62 * width_px,
        [lo[0] - pad, hi[0] + pad],
        [lo[1] - pad, hi[1] + pad],
    )
    .equal_scales();
    plot.axes("x (m)", "y (m)");
    let few = project.sensors.len() + project.points.len() <= 80;
    let mut labels: Vec<[f64; 4]> = Vec::new();
    let mut label = |plot: &mut Plot, at: [f64; 2], class: &str, text: &str| {
        let (x, y) = (plot.px(at[0]) + 6.0, plot.py(at[1]) - 6.0);
        // Bold 11 px text: about 7.5 px a character; a little room around it.
        let w = 7.5 * text.chars().count() as f64;
        let b = [x - 2.0, y - 12.0, x + w + 2.0, y + 3.0];
        if labels
            .iter()
            .any(|o| b[0] < o[2] && o[0] < b[2] && b[1] < o[3] && o[1] < b[3])
        {
            return;
        }
        labels.push(b);
        plot.text_px([x, y], "start", class, text);
    };
    let flat = |p: &Pose| {
        let b = p.boresight_in_world();
        let n = b.x.hypot(b.y);
        if n > 1e-9 {
            [b.x / n * arrow_m, b.y / n * arrow_m]
        } else {
            [0.0, 0.0]
        }
    };
    for s in &project.sensors {
        if s.rough_known.position {
            let r = [s.rough_pose.position_m.x, s.rough_pose.position_m.y];
            plot.dot(r, 4.0, "ghost");
            if s.rough_known.orientation {
                let d = flat(&s.rough_pose);
                plot.arrow(r, [r[0] + d[0], r[1] + d[1]], 6.0, "ghost-arrow");
            }
        }
    }
    for p in &project.points {
        let at = [p.point_in_world.x, p.point_in_world.y];
        let class = if p.role == crate::model::Role::Test {
            "pt-test"
        } else {
            "pt-cal"
        };
        plot.dot(at, 3.0, class);
    }
    for (i, s) in project.sensors.iter().enumerate() {
        if let Some((pose, status)) = shown_pose(report, i) {
            let at = [pose.position_m.x, pose.position_m.y];
            let d = flat(&pose);
            let (dot, arrow) = if status == Status::Ok {
                ("sensor", "sensor-arrow")
            } else {
                ("sensor-bad", "sensor-arrow-bad")
            };
            plot.arrow(at, [at[0] + d[0], at[1] + d[1]], 7.0, arrow);
            plot.dot(at, 4.5, dot);
            label(&mut plot, at, "label", &s.id);
        }
    }
    if few {
        for p in &project.points {
            label(
                &mut plot,
                [p.point_in_world.x, p.point_in_world.y],
                "label-pt",
                &p.id,
            );
        }
    }
    (plot.finish("site-plan", "Site plan (x, y)"), arrow_m)
}
