//! The solver panel: method, aggregator, re-solve; the selected sensor's free parameters,
//! field of view, id and label, its status explained, and the per-sensor actions.

use egui::{DragValue, RichText};

use super::ViewCtx;
use super::sensors_table::PARAMS;
use crate::aggregate::Aggregator;
use crate::app::style;
use crate::app::{AppCommand, Selection};
use crate::session::{Edit, MergeKey};
use crate::solve::{Method, Status};

/// View state: the id and label being typed (committed on Enter or when focus leaves).
#[derive(Debug, Default)]
pub struct SolverPanel {
    editing: Option<(String, String, String)>,
}

fn reject_text(reason: &crate::solve::RejectReason) -> &'static str {
    use crate::solve::RejectReason as R;
    match reason {
        R::BehindSensor => "behind the sensor at its rough pose (check the rough yaw/pitch)",
        R::OutsideFov => "every sample is outside the field of view",
        R::NoUsableSamples => "no usable samples",
    }
}

fn method_name(m: Method) -> &'static str {
    match m {
        Method::Flexible => "Flexible (thesis 5.2)",
        Method::SinglePoint => "Single point (Ubisense)",
        Method::MultiPointMedian => "Multi-point median (Ubisense)",
    }
}

fn aggregator_name(a: Aggregator) -> &'static str {
    match a {
        Aggregator::Median => "Median filter (thesis)",
        Aggregator::Huber => "Huber M-estimate",
    }
}

const TIP_RMS: &str = "Root mean square of the angle residuals (predicted minus measured \
    direction) over the points the solve used. Compare it with the sensors' angle noise: a few \
    tenths of a degree is a good fit for UWB or BLE AoA; several degrees means a wrong point, \
    multipath or a wrong fixed value.";
const TIP_NOISE: &str = "How much larger the fit's residuals are than the scatter of the raw \
    samples predicts. About 1× means the residuals are just measurement noise (good); up to 2–3× \
    is usual indoors; far above 3× something systematic (multipath, a mis-surveyed point) \
    dominates.";
const TIP_POINTS: &str = "Surveyed points whose measurements entered the fit, and points left out \
    (behind the sensor, outside its field of view, or without usable samples; listed below). \
    More used points, spread across the field of view, give a firmer pose.";
const TIP_CONDITION: &str = "How well the points pin down the free parameters: the ratio of the \
    largest to the smallest singular value of the scaled Jacobian. Below about 100 is good; in \
    the thousands two parameters can trade off against each other (points too few, too close \
    together or all in one line), and the pose's uncertainty grows.";
const TIP_DOF: &str = "Measurements minus free parameters (two angles per used point, minus the \
    free parameters of the pose). Zero means the pose fits any data exactly and nothing checks \
    it; a few or more lets the residuals reveal a bad point.";

/// One row of the fit facts: the name and the value, both with the explanation as tooltip.
fn fact(ui: &mut egui::Ui, name: &str, value: String, tip: &str) {
    ui.label(name).on_hover_text(tip);
    ui.label(value).on_hover_text(tip);
    ui.end_row();
}

/// The iteration count as shown, and its tooltip. The cost plot shows the cost history of the
/// final pass only: when points behind the rough pose rejoined for a second pass, or for the
/// per-point baseline methods, the count covers more steps than the plot, and says so.
pub(super) fn iterations_text(r: &crate::solve::SolveReport) -> (String, String) {
    let plotted = r.cost_history.len().saturating_sub(1);
    let base = "Accepted Gauss-Newton steps.";
    match r.method {
        Method::Flexible if plotted == r.iterations => (
            r.iterations.to_string(),
            format!("{base} The cost plot shows the cost before each one and after the last."),
        ),
        Method::Flexible => (
            format!("{} ({plotted} in the final pass)", r.iterations),
            format!(
                "{base} {} in all: the solve ran a second pass once points that were behind the \
                 rough pose came in front of the solved pose. The cost plot shows that final \
                 pass, with every point ({plotted} steps).",
                r.iterations
            ),
        ),
        _ => (
            format!("{} (largest per-point solve)", r.iterations),
            format!(
                "{base} This method solves each point on its own and combines the results; the \
                 count is the largest of those solves. The cost plot shows the cost at the rough \
                 pose and at the result."
            ),
        ),
    }
}

impl SolverPanel {
    /// Draws the panel.
    pub fn ui(&mut self, ui: &mut egui::Ui, v: &mut ViewCtx<'_>) {
        ui.heading("Solver");
        let settings = v.doc.project().settings;
        let mut method = settings.method;
        egui::ComboBox::from_label("Method")
            .selected_text(method_name(method))
            .show_ui(ui, |ui| {
                for m in [
                    Method::Flexible,
                    Method::SinglePoint,
                    Method::MultiPointMedian,
                ] {
                    ui.selectable_value(&mut method, m, method_name(m));
                }
            });
        let mut aggregator = settings.aggregation.aggregator;
        egui::ComboBox::from_label("Aggregator")
            .selected_text(aggregator_name(aggregator))
            .show_ui(ui, |ui| {
                for a in [Aggregator::Huber, Aggregator::Median] {
                    ui.selectable_value(&mut aggregator, a, aggregator_name(a));
                }
            });
        if method != settings.method || aggregator != settings.aggregation.aggregator {
            let mut s = settings;
            s.method = method;
            s.aggregation.aggregator = aggregator;
            v.commands.push(AppCommand::Edit {
                edit: Edit::SetSettings(s),
                label: "change solver settings".into(),
                merge: None,
            });
        }
        ui.horizontal(|ui| {
            if ui.button("Re-solve all").clicked() {
                v.commands.push(AppCommand::ResolveAll);
            }
            if let Some((done, total)) = v.doc.live().progress() {
                ui.spinner();
                ui.label(format!("{done}/{total}"));
            }
        });
        ui.separator();
        match v.selection.clone() {
            Selection::Sensor(id) => {
                if let Some(i) = v.doc.project().sensor_index(&id) {
                    self.sensor(ui, v, i);
                }
            }
            Selection::Point(id) => {
                if let Some(i) = v.doc.project().point_index(&id) {
                    self.point(ui, v, i);
                }
            }
            Selection::None => {
                ui.label("Select a sensor or point in the tables or the site view.");
            }
        }
    }

    fn text_field(
        &mut self,
        ui: &mut egui::Ui,
        sensor_id: &str,
        field: &str,
        current: &str,
    ) -> Option<String> {
        let editing = matches!(&self.editing, Some((s, f, _)) if s == sensor_id && f == field);
        let mut text = if editing {
            self.editing
                .as_ref()
                .map(|e| e.2.clone())
                .unwrap_or_default()
        } else {
            current.to_owned()
        };
        let label = ui.label(format!("{field}:"));
        let r = ui
            .add(egui::TextEdit::singleline(&mut text).desired_width(140.0))
            .labelled_by(label.id);
        if r.changed() || r.has_focus() {
            self.editing = Some((sensor_id.to_owned(), field.to_owned(), text.clone()));
        }
        if r.lost_focus() {
            self.editing = None;
            if text != current {
                return Some(text);
            }
        }
        None
    }

    fn sensor(&mut self, ui: &mut egui::Ui, v: &mut ViewCtx<'_>, i: usize) {
        let sensor = v.doc.project().sensors[i].clone();
        let report = v.doc.report(i);
        ui.heading(format!("Sensor {}", sensor.id));
        match report {
            Some(r) => {
                let status = r.status();
                ui.label(
                    RichText::new(style::status_badge(status))
                        .color(style::status_color(status))
                        .strong(),
                );
                if status != Status::Ok {
                    ui.label(
                        RichText::new(format!(
                            "Do not use this pose: {}.",
                            r.termination.explain()
                        ))
                        .color(style::status_color(status)),
                    );
                }
                let max_condition = v.doc.project().settings.max_condition;
                egui::Grid::new("sensor-facts").num_columns(2).show(ui, |ui| {
                    let rms = if r.used_points.is_empty() {
                        "—".to_owned()
                    } else {
                        format!("{:.3}°", r.rms_rad().to_degrees())
                    };
                    fact(ui, "RMS residual", rms, TIP_RMS);
                    if let Some(ratio) = r.residual_to_sample_noise() {
                        let tip = if ratio > 3.0 {
                            format!(
                                "{TIP_NOISE}\n\nHere {ratio:.1}×: the fit is much worse than the \
                                 samples' own spread: multipath, a wrong point or a wrong fixed \
                                 value is likely."
                            )
                        } else {
                            TIP_NOISE.to_owned()
                        };
                        fact(ui, "residual / sample noise", format!("{ratio:.1}×"), &tip);
                    }
                    fact(
                        ui,
                        "points used / rejected",
                        format!("{} / {}", r.used_points.len(), r.rejected_points.len()),
                        TIP_POINTS,
                    );
                    let (text, tip) = iterations_text(r);
                    fact(ui, "iterations", text, &tip);
                    fact(
                        ui,
                        "condition number",
                        format!("{:.1}", r.condition_number),
                        &format!(
                            "{TIP_CONDITION} This project's limit is {max_condition:.0}: above it \
                             the pose is reported as degenerate."
                        ),
                    );
                    fact(ui, "degrees of freedom", r.dof.to_string(), TIP_DOF);
                });
                // Rejected points grouped by reason: one line per reason, not per point.
                let mut by_reason: Vec<(&'static str, Vec<&str>)> = Vec::new();
                for rejected in &r.rejected_points {
                    let text = reject_text(&rejected.reason);
                    match by_reason.iter_mut().find(|(t, _)| *t == text) {
                        Some((_, ids)) => ids.push(&rejected.point),
                        None => by_reason.push((text, vec![&rejected.point])),
                    }
                }
                for (text, ids) in by_reason {
                    ui.weak(format!("not used, {text}: {}", ids.join(", ")));
                }
            }
            None => {
                ui.horizontal(|ui| {
                    ui.spinner();
                    ui.label("solving…");
                });
            }
        }
        let usable = report.is_some_and(|r| r.status() == Status::Ok);
        ui.horizontal_wrapped(|ui| {
            if ui
                .add_enabled(usable, egui::Button::new("Use solved pose as rough pose"))
                .on_hover_text("Copies the solved pose into the rough pose (undoable).")
                .clicked()
            {
                v.commands.push(AppCommand::UseSolvedAsRough(i));
            }
            if ui
                .add_enabled(
                    v.doc.opened_rough_pose(&sensor.id).is_some(),
                    egui::Button::new("Reset rough pose"),
                )
                .on_hover_text("Back to the rough pose the project was opened with.")
                .clicked()
            {
                v.commands.push(AppCommand::ResetRough(i));
            }
        });
        ui.add_space(4.0);
        ui.label(RichText::new("Free parameters").strong())
            .on_hover_text(
                "Unticked parameters are held at their rough values (e.g. a surveyed position).",
            );
        ui.horizontal_wrapped(|ui| {
            for (param, name, _, _) in PARAMS {
                let mut free = !sensor.fixed.contains(param);
                if ui.checkbox(&mut free, name).changed() {
                    let mut s = sensor.clone();
                    s.fixed = if free {
                        s.fixed.without(param)
                    } else {
                        s.fixed.with(param)
                    };
                    v.commands.push(AppCommand::Edit {
                        edit: Edit::SetSensor {
                            index: i,
                            sensor: Box::new(s),
                        },
                        label: format!(
                            "{} {} {name}",
                            if free { "free" } else { "fix" },
                            sensor.id
                        ),
                        merge: None,
                    });
                }
            }
        });
        ui.label(RichText::new("Field of view (half-widths)").strong());
        let mut fov = sensor.fov;
        let mut az = fov.azimuth_rad.to_degrees();
        let mut el = fov.elevation_rad.to_degrees();
        let mut fov_changed = None;
        ui.horizontal_wrapped(|ui| {
            let l = ui.label("azimuth ±");
            if ui
                .add(
                    DragValue::new(&mut az)
                        .speed(0.5)
                        .range(1.0..=89.0)
                        .clamp_existing_to_range(false)
                        .suffix("°"),
                )
                .labelled_by(l.id)
                .changed()
            {
                fov_changed = Some("azimuth");
            }
            let l = ui.label("elevation ±");
            if ui
                .add(
                    DragValue::new(&mut el)
                        .speed(0.5)
                        .range(1.0..=89.0)
                        .clamp_existing_to_range(false)
                        .suffix("°"),
                )
                .labelled_by(l.id)
                .changed()
            {
                fov_changed = Some("elevation");
            }
        });
        fov.azimuth_rad = az.to_radians();
        fov.elevation_rad = el.to_radians();
        if let Some(which) = fov_changed {
            let mut s = sensor.clone();
            s.fov = fov;
            v.commands.push(AppCommand::Edit {
                edit: Edit::SetSensor {
                    index: i,
                    sensor: Box::new(s),
                },
                label: format!("edit {} FOV", sensor.id),
                merge: Some(MergeKey(format!("sensor {} fov {which}", sensor.id))),
            });
        }
        if ui
            .button("Apply this FOV to all sensors")
            .on_hover_text("Sets every sensor's field-of-view limits to these (one undo step).")
            .clicked()
        {
            let edits = v
                .doc
                .project()
                .sensors
                .iter()
                .enumerate()
                .filter(|(_, s)| s.fov != fov)
                .map(|(k, s)| {
                    let mut s = s.clone();
                    s.fov = fov;
                    Edit::SetSensor {
                        index: k,
                        sensor: Box::new(s),
                    }
                })
                .collect();
            v.commands.push(AppCommand::Edit {
                edit: Edit::Batch(edits),
                label: "apply FOV to all sensors".into(),
                merge: None,
            });
        }
        ui.horizontal_wrapped(|ui| {
            let l = ui.label("cable offset");
            let mut has = sensor.cable_offset_m.is_some();
            let mut c = sensor.cable_offset_m.unwrap_or(0.0);
            let r1 = ui
                .checkbox(&mut has, "known")
                .on_hover_text(format!("{} cable offset known", sensor.id));
            let r2 = ui
                .add_enabled(has, DragValue::new(&mut c).speed(0.01).suffix(" m"))
                .labelled_by(l.id);
            if r1.changed() || r2.changed() {
                let mut s = sensor.clone();
                s.cable_offset_m = has.then_some(c);
                v.commands.push(AppCommand::Edit {
                    edit: Edit::SetSensor {
                        index: i,
                        sensor: Box::new(s),
                    },
                    label: format!("edit {} cable offset", sensor.id),
                    merge: Some(MergeKey(format!("sensor {} cable", sensor.id))),
                });
            }
        });
        ui.horizontal(|ui| {
            if let Some(new_id) = self.text_field(ui, &sensor.id, "id", &sensor.id) {
                let mut s = sensor.clone();
                s.id = new_id.trim().to_owned();
                v.commands.push(AppCommand::Edit {
                    edit: Edit::SetSensor {
                        index: i,
                        sensor: Box::new(s.clone()),
                    },
                    label: format!("rename sensor {} to {}", sensor.id, s.id),
                    merge: None,
                });
            }
        });
        ui.horizontal(|ui| {
            let current = sensor.label.clone().unwrap_or_default();
            if let Some(label) = self.text_field(ui, &sensor.id, "label", &current) {
                let mut s = sensor.clone();
                s.label = Some(label.trim().to_owned()).filter(|l| !l.is_empty());
                v.commands.push(AppCommand::Edit {
                    edit: Edit::SetSensor {
                        index: i,
                        sensor: Box::new(s),
                    },
                    label: format!("label sensor {}", sensor.id),
                    merge: None,
                });
            }
        });
    }
}

impl SolverPanel {
    fn point(&mut self, ui: &mut egui::Ui, v: &mut ViewCtx<'_>, i: usize) {
        let p = &v.doc.project().points[i];
        ui.heading(format!("Point {}", p.id));
        ui.horizontal(|ui| {
            if let Some(new_id) = self.text_field(ui, &format!("point {}", p.id), "id", &p.id) {
                let mut q = p.clone();
                q.id = new_id.trim().to_owned();
                v.commands.push(AppCommand::Edit {
                    edit: Edit::SetPoint {
                        index: i,
                        point: q.clone(),
                    },
                    label: format!("rename point {} to {}", p.id, q.id),
                    merge: None,
                });
            }
        });
        ui.label(format!(
            "({:.3}, {:.3}, {:.3}) m, {}",
            p.point_in_world.x,
            p.point_in_world.y,
            p.point_in_world.z,
            super::points_table::role_name(p.role)
        ));
        ui.label(RichText::new("Seen by").strong());
        let mut any = false;
        for (k, s) in v.doc.project().sensors.iter().enumerate() {
            let Some(r) = v.doc.report(k) else { continue };
            if let Some(res) = r.residuals.iter().find(|res| &*res.point == p.id.as_str()) {
                any = true;
                let [a, e] = res.angles_rad();
                let text = format!(
                    "{}: residual az {:+.2}°, el {:+.2}°{}",
                    s.id,
                    a.to_degrees(),
                    e.to_degrees(),
                    if res.used { "" } else { " (not used)" }
                );
                if ui.link(text).clicked() {
                    v.commands
                        .push(AppCommand::Select(Selection::Sensor(s.id.clone())));
                }
            }
        }
        if !any {
            ui.weak("No sensor has usable samples at this point.");
        }
    }
}
