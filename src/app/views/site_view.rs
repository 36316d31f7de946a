//! The site view: top-down plan (x, y) or side elevation (x, z), equal axes in metres.
//! Sensors show their rough pose as a grey ghost and their solved pose in colour (position,
//! 1 m boresight arrow, FOV wedge); points are orange (calibration) or purple (test).
//! Click selects the nearest sensor or point; dragging the selected sensor's rough position
//! moves it (one undo step per drag).
//!
//! The legend is a row above the plot, so it never covers data. Labels are decluttered: a label
//! is drawn only where it does not overlap one already drawn (the selection first, then
//! sensors, then points), so zooming in shows more of them. The view fits the site when a
//! project is opened, on Fit and on double-click; otherwise it keeps the user's zoom and pan
//! (an edit never re-fits it).

use egui_plot::{
    Arrows, Line, MarkerShape, Plot, PlotPoint, PlotPoints, PlotTransform, Points, Text,
};

use super::ViewCtx;
use crate::app::style;
use crate::app::{AppCommand, Selection};
use crate::session::{Edit, MergeKey};
use crate::solve::Status;

/// Plan or side elevation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SiteProjection {
    /// Top-down: x right, y up.
    #[default]
    Plan,
    /// From the side: x right, z up.
    Elevation,
}

/// View state: projection, last transform (for hit tests before the plot is drawn), drag.
#[derive(Debug, Default)]
pub struct SiteView {
    /// Plan or elevation.
    pub projection: SiteProjection,
    last_transform: Option<PlotTransform>,
    /// The sensor being dragged, where the press was (screen) and the grab offset (sensor
    /// position − press position, plot units): the sensor moves by what the pointer moved, so a
    /// click without a drag changes nothing.
    dragging: Option<(String, egui::Pos2, [f64; 2])>,
    /// Do not draw the Accuracy tab's fixes.
    pub hide_fixes: bool,
    /// Hide the legend.
    pub hide_key: bool,
    /// Zoom state per view (plan, elevation).
    zoom: [ZoomState; 2],
    /// The project generation the zoom was fitted for.
    generation: Option<u64>,
    /// Labels drawn in the last frame: text and screen rectangle (estimated).
    labels_drawn: Vec<(String, egui::Rect)>,
}

/// Whether a view still fits its bounds to the data, or keeps the user's.
#[derive(Debug, Clone, Copy, Default)]
struct ZoomState {
    /// The bounds are the user's (or the last fit's): the plot must not re-fit them.
    locked: bool,
    /// Frames fitted since the fit was asked for.
    fit_frames: u8,
    /// Forget the plot's memory (zoom, pan) at the next frame.
    reset: bool,
}

/// Frames a fit lasts (the first frame may still have a provisional size).
const FIT_FRAMES: u8 = 2;

const PICK_PX: f32 = 14.0;

fn pp(a: [f64; 2]) -> PlotPoint {
    PlotPoint::new(a[0], a[1])
}

impl SiteView {
    /// Where a site position (plan or elevation coordinates, as drawn) was on screen in the
    /// last frame; `None` before the first frame.
    pub fn screen_position(&self, at: [f64; 2]) -> Option<egui::Pos2> {
        self.last_transform
            .as_ref()
            .map(|t| t.position_from_point(&pp(at)))
    }

    /// The plot bounds of the shown view in the last frame: (min, max).
    pub fn bounds(&self) -> Option<([f64; 2], [f64; 2])> {
        self.last_transform
            .as_ref()
            .map(|t| (t.bounds().min(), t.bounds().max()))
    }

    /// The plot's screen rectangle in the last frame.
    pub fn frame(&self) -> Option<egui::Rect> {
        self.last_transform.as_ref().map(|t| *t.frame())
    }

    /// The labels drawn in the last frame, with their (estimated) screen rectangles.
    pub fn labels_drawn(&self) -> &[(String, egui::Rect)] {
        &self.labels_drawn
    }

    /// Fits both views to the site at the next frames (Fit, or another project).
    pub fn fit(&mut self) {
        self.zoom = [ZoomState {
            reset: true,
            ..ZoomState::default()
        }; 2];
    }

    /// Re-fits when another project was opened (`generation` changed).
    pub fn sync_project(&mut self, generation: u64) {
        if self.generation != Some(generation) {
            self.generation = Some(generation);
            self.fit();
        }
    }

    /// Which view is shown: 0 plan, 1 elevation.
    pub fn view_index(&self) -> usize {
        match self.projection {
            SiteProjection::Plan => 0,
            SiteProjection::Elevation => 1,
        }
    }

    /// Draws the view.
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        v: &mut ViewCtx<'_>,
        fixes: Option<&super::accuracy::FixArrows>,
    ) {
        ui.horizontal_wrapped(|ui| {
            ui.strong("Site");
            ui.selectable_value(&mut self.projection, SiteProjection::Plan, "Plan (x, y)");
            ui.selectable_value(
                &mut self.projection,
                SiteProjection::Elevation,
                "Elevation (x, z)",
            );
            if ui
                .button("Fit")
                .on_hover_text("Zoom to the whole site (or double-click the plot)")
                .clicked()
            {
                self.fit();
            }
            if fixes.is_some() {
                ui.checkbox(&mut self.hide_fixes, "hide fixes").on_hover_text(
                    "Arrows from the true to the located position of each fix (Accuracy tab, flexible poses)",
                );
            }
            let mut show_key = !self.hide_key;
            ui.toggle_value(&mut show_key, "key")
                .on_hover_text("Show or hide the legend");
            self.hide_key = !show_key;
        });
        if !self.hide_key {
            let estimated = v.cache.layers.iter().any(|l| !l.estimated.is_empty());
            style::legend_row(
                ui,
                &legend_entries(fixes.filter(|_| !self.hide_fixes), estimated),
            );
        }
        let view = match self.projection {
            SiteProjection::Plan => 0,
            SiteProjection::Elevation => 1,
        };
        let selected_sensor = v
            .selection
            .sensor()
            .and_then(|id| v.cache.sensors.iter().find(|s| s.id == id));
        // Start a drag if the press lands on the selected sensor's rough position.
        let press = ui.input(|i| {
            if i.pointer.primary_pressed() {
                i.pointer.press_origin()
            } else {
                None
            }
        });
        if let (Some(press), Some(t), Some(s)) = (press, &self.last_transform, selected_sensor)
            && let Some(rough_at) = s.rough_at(view)
        {
            let at = t.position_from_point(&pp(rough_at));
            // Only a press on the plot itself, not on a window above it.
            let on_plot = ui.ctx().layer_id_at(press) == Some(ui.layer_id());
            if on_plot && t.frame().contains(press) && at.distance(press) < PICK_PX {
                let q = t.value_from_position(press);
                let grab = [rough_at[0] - q.x, rough_at[1] - q.y];
                self.dragging = Some((s.id.clone(), press, grab));
            }
        }
        if !ui.input(|i| i.pointer.primary_down()) {
            self.dragging = None;
        }
        let cache = v.cache;
        let layer = &cache.layers[view];
        let (x_label, y_label) = if view == 0 {
            ("x (m)", "y (m)")
        } else {
            ("x (m)", "z (m)")
        };
        let selected_id = v.selection.clone();
        let weak = ui.visuals().weak_text_color();
        let point_radius = if cache.points.len() > 500 { 1.2 } else { 3.0 };
        let zoom = &mut self.zoom[view];
        let mut plot = Plot::new(("site", view));
        if zoom.reset {
            plot = plot.reset();
            zoom.reset = false;
        }
        let fitting = !zoom.locked;
        if fitting {
            zoom.fit_frames += 1;
            zoom.locked = zoom.fit_frames >= FIT_FRAMES;
        }
        // Label sizes: one measured glyph per style (ids are short; a wide glyph keeps the
        // estimate on the safe side).
        let glyph = |style: egui::TextStyle| {
            let font = style.resolve(ui.style());
            let g = ui.painter().layout_no_wrap("W0".into(), font, weak);
            egui::vec2(g.size().x / 2.0, g.size().y)
        };
        let (sensor_glyph, point_glyph) =
            (glyph(egui::TextStyle::Body), glyph(egui::TextStyle::Small));
        let mut labels_drawn = std::mem::take(&mut self.labels_drawn);
        labels_drawn.clear();
        let mut placed_with: Option<PlotTransform> = None;
        let response = plot
            .data_aspect(1.0)
            .x_axis_label(x_label)
            .y_axis_label(y_label)
            .width(ui.available_width())
            .height(ui.available_height())
            .allow_drag(self.dragging.is_none())
            .allow_boxed_zoom(false)
            .show(ui, |plot| {
                // Keep the user's zoom: after the fit (or a double-click's re-fit) the bounds
                // stay, whatever the edits do to the data.
                if !fitting && plot.auto_bounds().any() {
                    plot.set_auto_bounds(false);
                }
                // Labels: the selection first, then sensors, then points, each only where it
                // overlaps no label placed before it.
                let transform = *plot.transform();
                placed_with = Some(transform);
                let valid = transform.bounds().is_valid();
                let mut placer = style::LabelPlacer::new(*transform.frame());
                let mut label_at = |id: &str, at: [f64; 2], glyph: egui::Vec2, anchor, force| {
                    if !valid {
                        return force;
                    }
                    let pos = transform.position_from_point(&pp(at));
                    let rect = style::label_rect(pos, id.chars().count(), glyph, anchor);
                    let placed = placer.place(rect, force);
                    if placed {
                        labels_drawn.push((id.to_owned(), rect));
                    }
                    placed
                };
                // A sensor with neither a solved nor a rough position has no place: no label.
                let sensor_at = |s: &crate::app::plot_cache::SensorShape| s.label_at(view);
                let mut sensor_label = vec![false; cache.sensors.len()];
                let mut point_label = vec![false; cache.points.len()];
                if let Some(k) = cache
                    .sensors
                    .iter()
                    .position(|s| selected_id.sensor() == Some(s.id.as_str()))
                {
                    let s = &cache.sensors[k];
                    if let Some(at) = sensor_at(s) {
                        sensor_label[k] =
                            label_at(&s.id, at, sensor_glyph, egui::Align2::LEFT_BOTTOM, true);
                    }
                }
                if let Some(k) = cache
                    .points
                    .iter()
                    .position(|p| selected_id.point() == Some(p.id.as_str()))
                {
                    let p = &cache.points[k];
                    point_label[k] =
                        label_at(&p.id, p.at[view], point_glyph, egui::Align2::LEFT_TOP, true);
                }
                for (k, s) in cache.sensors.iter().enumerate() {
                    if !sensor_label[k]
                        && let Some(at) = sensor_at(s)
                    {
                        sensor_label[k] =
                            label_at(&s.id, at, sensor_glyph, egui::Align2::LEFT_BOTTOM, false);
                    }
                }
                for (k, p) in cache.points.iter().enumerate() {
                    if !point_label[k] {
                        point_label[k] = label_at(
                            &p.id,
                            p.at[view],
                            point_glyph,
                            egui::Align2::LEFT_TOP,
                            false,
                        );
                    }
                }
                // Points first, so sensors draw over them on a dense site.
                plot.add(
                    Points::new(
                        "calibration points",
                        PlotPoints::Borrowed(&layer.calibration),
                    )
                    .color(style::CALIBRATION)
                    .shape(MarkerShape::Circle)
                    .filled(true)
                    .radius(point_radius),
                );
                plot.add(
                    Points::new("test points", PlotPoints::Borrowed(&layer.test))
                        .color(style::TEST)
                        .shape(MarkerShape::Diamond)
                        .filled(true)
                        .radius(point_radius + 0.5),
                );
                // Tag positions that were not surveyed: hollow, with their 95 % error ellipses.
                for e in &layer.ellipses {
                    plot.line(
                        Line::new("estimated tags (95 %)", PlotPoints::Borrowed(e))
                            .color(style::CALIBRATION.gamma_multiply(0.7))
                            .width(0.8),
                    );
                }
                if !layer.estimated.is_empty() {
                    plot.add(
                        Points::new(
                            "estimated tags (95 %)",
                            PlotPoints::Borrowed(&layer.estimated),
                        )
                        .color(style::CALIBRATION)
                        .shape(MarkerShape::Circle)
                        .filled(false)
                        .radius(point_radius + 1.0),
                    );
                }
                for (k, s) in cache.sensors.iter().enumerate() {
                    let selected = selected_id.sensor() == Some(s.id.as_str());
                    let rough = &s.rough[view];
                    // Only a complete rough pose has a wedge (unknown parts are placeholders).
                    if s.rough_known.is_complete() {
                        plot.line(
                            Line::new("rough pose", PlotPoints::Borrowed(&rough.wedge))
                                .color(style::ROUGH)
                                .width(if selected { 1.5 } else { 0.8 })
                                .style(egui_plot::LineStyle::dashed_loose()),
                        );
                    }
                    if let Some(solved) = &s.solved {
                        let color = if selected {
                            style::SELECTED
                        } else {
                            style::SOLVED
                        };
                        plot.line(
                            Line::new("solved pose", PlotPoints::Borrowed(&solved[view].wedge))
                                .color(color)
                                .width(if selected { 2.0 } else { 1.0 }),
                        );
                    }
                    let Some(at) = s.label_at(view) else {
                        continue;
                    };
                    let color = match s.status {
                        Some(Status::Ok) => style::SOLVED,
                        Some(_) => style::status_color(Status::NotConverged),
                        None => style::ROUGH,
                    };
                    if sensor_label[k] {
                        plot.text(
                            Text::new(
                                "",
                                PlotPoint::new(at[0], at[1]),
                                egui::RichText::new(&s.id).color(color).strong(),
                            )
                            .anchor(egui::Align2::LEFT_BOTTOM),
                        );
                    }
                }
                plot.add(
                    Arrows::new(
                        "rough pose",
                        PlotPoints::Borrowed(&layer.rough_at),
                        PlotPoints::Borrowed(&layer.rough_tip),
                    )
                    .color(style::ROUGH),
                );
                if !layer.rough_position_only.is_empty() {
                    plot.add(
                        Points::new(
                            "rough position",
                            PlotPoints::Borrowed(&layer.rough_position_only),
                        )
                        .color(style::ROUGH)
                        .shape(MarkerShape::Circle)
                        .filled(false)
                        .radius(4.0),
                    );
                }
                plot.add(
                    Arrows::new(
                        "solved pose",
                        PlotPoints::Borrowed(&layer.solved_at),
                        PlotPoints::Borrowed(&layer.solved_tip),
                    )
                    .color(style::SOLVED),
                );
                plot.add(
                    Points::new("sensors (solved)", PlotPoints::Borrowed(&layer.solved_at))
                        .color(style::SOLVED)
                        .shape(MarkerShape::Square)
                        .radius(4.0),
                );
                for (k, p) in cache.points.iter().enumerate() {
                    let selected = selected_id.point() == Some(p.id.as_str());
                    if point_label[k] {
                        let color = if selected { style::SELECTED } else { weak };
                        plot.text(
                            Text::new(
                                "",
                                pp(p.at[view]),
                                egui::RichText::new(&p.id).small().color(color),
                            )
                            .anchor(egui::Align2::LEFT_TOP),
                        );
                    }
                }
                if let Some(id) = selected_id.point()
                    && let Some(p) = cache.points.iter().find(|p| p.id == id)
                {
                    plot.add(
                        Points::new("", PlotPoints::Owned(vec![pp(p.at[view])]))
                            .color(style::SELECTED)
                            .shape(MarkerShape::Circle)
                            .radius(6.0),
                    );
                }
                if let Some(f) = fixes.filter(|_| !self.hide_fixes) {
                    let colors = [
                        egui::Color32::from_rgb(0x30, 0xa0, 0x50),
                        egui::Color32::from_rgb(0xd0, 0xb0, 0x30),
                        style::PREDICTED,
                    ];
                    let names = [
                        format!("fix error <= {:.0} cm (p50)", 100.0 * f.limits_m[0]),
                        format!("fix error <= {:.0} cm (p90)", 100.0 * f.limits_m[1]),
                        "fix error beyond p90".to_owned(),
                    ];
                    for (k, (from, to)) in f.bins[view].iter().enumerate() {
                        if !from.is_empty() {
                            plot.add(
                                Arrows::new(
                                    names[k].clone(),
                                    PlotPoints::Borrowed(from),
                                    PlotPoints::Borrowed(to),
                                )
                                .color(colors[k])
                                .tip_length(4.0),
                            );
                        }
                    }
                }
                plot.pointer_coordinate()
            });
        let transform = response.transform;
        self.last_transform = Some(transform);
        self.labels_drawn = labels_drawn;
        // Labels were placed with the last frame's transform: after a zoom or pan, place them
        // again for the new one.
        if placed_with
            .is_some_and(|t| t.bounds() != transform.bounds() || t.frame() != transform.frame())
        {
            ui.ctx().request_repaint();
        }
        // Drag the selected sensor's rough position.
        let moved = ui.input(|i| {
            i.pointer
                .interact_pos()
                .zip(self.dragging.as_ref())
                .is_some_and(|(now, (_, press, _))| now.distance(*press) > 2.0)
        });
        if let (Some((id, _, grab)), Some(pointer)) = (&self.dragging, response.inner)
            && moved
            && let Some(i) = v.doc.project().sensor_index(id)
        {
            let pointer = egui_plot::PlotPoint::new(pointer.x + grab[0], pointer.y + grab[1]);
            let sensor = &v.doc.project().sensors[i];
            let mut s = sensor.clone();
            let p = &mut s.rough_pose.position_m;
            let (a, b) = if view == 0 { (p.x, p.y) } else { (p.x, p.z) };
            if (a - pointer.x).abs() > 1e-4 || (b - pointer.y).abs() > 1e-4 {
                p.x = pointer.x;
                if view == 0 {
                    p.y = pointer.y;
                } else {
                    p.z = pointer.y;
                }
                v.commands.push(AppCommand::Edit {
                    edit: Edit::SetSensor {
                        index: i,
                        sensor: Box::new(s),
                    },
                    label: format!("move {}", sensor.id),
                    merge: Some(MergeKey(format!("sensor {} drag", sensor.id))),
                });
            }
        }
        // Hovering a fix arrow names its point, epoch and error.
        if let Some(f) = fixes.filter(|_| !self.hide_fixes)
            && let Some(hover) = response.response.hover_pos()
            && let Some(a) = f.nearest(view, PICK_PX, |tail, head| {
                let (a, b) = (
                    transform.position_from_point(&pp(tail)),
                    transform.position_from_point(&pp(head)),
                );
                let ab = b - a;
                let t = ((hover - a).dot(ab) / ab.length_sq().max(1e-6)).clamp(0.0, 1.0);
                (a + t * ab).distance(hover)
            })
        {
            response
                .response
                .clone()
                .on_hover_text_at_pointer(f.describe(a));
        }
        // Click: select the nearest sensor or point.
        if response.response.clicked()
            && let Some(click) = response.response.interact_pointer_pos()
        {
            let mut best: Option<(f32, Selection)> = None;
            let mut consider = |at: [f64; 2], sel: Selection| {
                let d = transform.position_from_point(&pp(at)).distance(click);
                if d < PICK_PX && best.as_ref().is_none_or(|(bd, _)| d < *bd) {
                    best = Some((d, sel));
                }
            };
            for s in &cache.sensors {
                if let Some(at) = s.rough_at(view) {
                    consider(at, Selection::Sensor(s.id.clone()));
                }
                if let Some(solved) = &s.solved {
                    consider(solved[view].at, Selection::Sensor(s.id.clone()));
                }
            }
            for p in &cache.points {
                consider(p.at[view], Selection::Point(p.id.clone()));
            }
            v.commands
                .push(AppCommand::Select(best.map(|(_, s)| s).unwrap_or_default()));
        }
    }
}

/// The legend row: every series with its own colour and marker (rough and solved poses
/// differ in both), and the fix bins when fixes are drawn.
fn legend_entries(
    fixes: Option<&super::accuracy::FixArrows>,
    estimated: bool,
) -> Vec<style::LegendEntry> {
    use style::{LegendEntry as E, Swatch};
    let mut out = vec![
        E::new("rough pose", style::ROUGH, Swatch::Dashed),
        E::new("solved pose", style::SOLVED, Swatch::Square),
        E::new("selected", style::SELECTED, Swatch::Line),
        E::new(
            "untrustworthy",
            style::status_color(Status::NotConverged),
            Swatch::Text,
        ),
        E::new("calibration points", style::CALIBRATION, Swatch::Dot),
        E::new("test points", style::TEST, Swatch::Diamond),
    ];
    if estimated {
        out.push(E::new(
            "estimated tags (95 %)",
            style::CALIBRATION,
            Swatch::Ring,
        ));
    }
    if let Some(f) = fixes {
        out.push(E::new(
            format!("fix <= {:.0} cm (p50)", 100.0 * f.limits_m[0]),
            egui::Color32::from_rgb(0x30, 0xa0, 0x50),
            Swatch::Arrow,
        ));
        out.push(E::new(
            format!("fix <= {:.0} cm (p90)", 100.0 * f.limits_m[1]),
            egui::Color32::from_rgb(0xd0, 0xb0, 0x30),
            Swatch::Arrow,
        ));
        out.push(E::new("fix beyond p90", style::PREDICTED, Swatch::Arrow));
    }
    out
}
