//! The site view: top-down plan (x, y) or side elevation (x, z), equal axes in metres.
//! Sensors show their rough pose as a grey ghost and their solved pose in colour (position,
//! 1 m boresight arrow, FOV wedge); points are orange (calibration) or purple (test).
//! Click selects the nearest sensor or point; dragging the selected sensor's rough position
//! moves it (one undo step per drag).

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
    dragging: Option<String>,
    /// Do not draw the Accuracy tab's fixes.
    pub hide_fixes: bool,
}

/// Labels are drawn for at most this many points (the 200-sensor site has 6 000).
const MAX_LABELS: usize = 150;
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
        ui.horizontal(|ui| {
            ui.strong("Site");
            ui.selectable_value(&mut self.projection, SiteProjection::Plan, "Plan (x, y)");
            ui.selectable_value(
                &mut self.projection,
                SiteProjection::Elevation,
                "Elevation (x, z)",
            );
            ui.weak("grey: rough · colour: solved");
            if fixes.is_some() {
                ui.checkbox(&mut self.hide_fixes, "hide fixes").on_hover_text(
                    "Arrows from the true to the located position of each fix (Accuracy tab, flexible poses)",
                );
            }
        });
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
        if let (Some(press), Some(t), Some(s)) = (press, &self.last_transform, selected_sensor) {
            let at = t.position_from_point(&pp(s.rough[view].at));
            if t.frame().contains(press) && at.distance(press) < PICK_PX {
                self.dragging = Some(s.id.clone());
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
        let response = Plot::new(("site", view))
            .data_aspect(1.0)
            .x_axis_label(x_label)
            .y_axis_label(y_label)
            .legend(style::legend(egui_plot::Corner::LeftTop))
            .width(ui.available_width())
            .height(ui.available_height())
            .allow_drag(self.dragging.is_none())
            .allow_boxed_zoom(false)
            .show(ui, |plot| {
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
                for s in &cache.sensors {
                    let selected = selected_id.sensor() == Some(s.id.as_str());
                    let rough = &s.rough[view];
                    plot.line(
                        Line::new("rough pose", PlotPoints::Borrowed(&rough.wedge))
                            .color(style::ROUGH)
                            .width(if selected { 1.5 } else { 0.8 })
                            .style(egui_plot::LineStyle::dashed_loose()),
                    );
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
                    let at = s.solved.as_ref().map_or(rough.at, |p| p[view].at);
                    let color = match s.status {
                        Some(Status::Ok) => style::SOLVED,
                        Some(_) => style::status_color(Status::NotConverged),
                        None => style::ROUGH,
                    };
                    plot.text(
                        Text::new(
                            "",
                            PlotPoint::new(at[0], at[1]),
                            egui::RichText::new(&s.id).color(color).strong(),
                        )
                        .anchor(egui::Align2::LEFT_BOTTOM),
                    );
                }
                plot.add(
                    Arrows::new(
                        "rough pose",
                        PlotPoints::Borrowed(&layer.rough_at),
                        PlotPoints::Borrowed(&layer.rough_tip),
                    )
                    .color(style::ROUGH),
                );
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
                let label_all = cache.points.len() <= MAX_LABELS;
                for p in &cache.points {
                    let selected = selected_id.point() == Some(p.id.as_str());
                    if label_all || selected {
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
        // Drag the selected sensor's rough position.
        if let (Some(id), Some(pointer)) = (&self.dragging, response.inner)
            && let Some(i) = v.doc.project().sensor_index(id)
        {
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
                consider(s.rough[view].at, Selection::Sensor(s.id.clone()));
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
