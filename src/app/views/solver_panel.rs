//! The solver panel: method, aggregator, re-solve; the selected sensor's free parameters,
//! field of view, id and label, its status explained, and the per-sensor actions.

use egui::{DragValue, RichText};

use super::ViewCtx;
use super::sensors_table::PARAMS;
use crate::aggregate::Aggregator;
use crate::app::auto_init;
use crate::app::style;
use crate::app::{AppCommand, Selection};
use crate::geometry::Pose;
use crate::model::{InSitu, Sensor};
use crate::session::{Edit, MergeKey};
use crate::solve::{InitReason, Method, Status};

/// View state: the id and label being typed (committed on Enter or when focus leaves), and
/// what the last "Initialise automatically" of one sensor said.
#[derive(Debug, Default)]
pub struct SolverPanel {
    editing: Option<(String, String, String)>,
    /// (sensor id, document state, text): shown under that sensor while nothing changed.
    note: Option<(String, u64, String)>,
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

fn in_situ_name(k: InSitu) -> &'static str {
    match k {
        InSitu::Off => "Off",
        InSitu::PerSensor => "Per sensor",
        InSitu::PerAntenna => "Per antenna",
    }
}

const TIP_IN_SITU: &str = "Fit a smooth radial angle correction (k1) at the site from the \
    calibration points, jointly with the poses: one per sensor, or one shared by the sensors of \
    an antenna model (those naming the same correction map). It is used only where held-out \
    points (each left out in turn) are predicted better with it; otherwise the plain poses stand.";
const TIP_IN_SITU_LOO: &str = "Each calibration point is left out in turn, the pose (and the \
    correction) refitted without it, and the point's angles predicted: the RMS of those \
    prediction errors with the in-situ correction and without it.";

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

const TIP_CALIBRATION: &str = "Which calibration the site gets: per sensor (each pose from its \
    own AOA at surveyed points), or the site adjustment over sensors, cable offsets and tag \
    positions that were not surveyed: TDOA alone (pseudorange), cable offsets at surveyed \
    points, the hybrid (TDOA, then AOA, then both), or one joint adjustment. Auto picks from the \
    data. With an adjustment, the poses shown and exported are its poses.";

/// The site adjustment: what runs, and per phase how it ended.
fn site_adjustment(ui: &mut egui::Ui, v: &ViewCtx<'_>) {
    let doc = v.doc;
    let kind = doc.site_kind();
    let chosen = doc.project().settings.adjustment;
    let what = if chosen == crate::model::Adjustment::Auto {
        format!("auto: {}", super::adjustment_title(kind))
    } else {
        super::adjustment_title(kind).to_owned()
    };
    if kind == crate::model::Adjustment::PerSensor {
        // The usual case says nothing more (the choice's tooltip explains it).
        return;
    }
    ui.label(RichText::new(format!("{what}: {}", super::adjustment_explained(kind))).weak());
    if doc.site_adjustment_pending() {
        ui.horizontal(|ui| {
            ui.spinner();
            ui.label("solving…");
        });
        return;
    }
    if let Some(e) = doc.site_adjustment_error() {
        ui.colored_label(
            ui.visuals().error_fg_color,
            format!(
                "The {} calibration could not run: {e}",
                super::adjustment_title(kind)
            ),
        );
        ui.label("The per-sensor solutions are shown meanwhile.");
        return;
    }
    let Some(a) = doc.site_adjustment() else {
        return;
    };
    let ok = a.sensors.iter().filter(|s| s.status == Status::Ok).count();
    let estimated = a.points.iter().filter(|p| !p.surveyed).count();
    ui.label(format!(
        "{ok} of {} sensors ok; {estimated} tag positions estimated",
        a.sensors.len()
    ));
    for note in &a.notes {
        ui.label(RichText::new(format!("note: {note}")).small());
    }
    egui::CollapsingHeader::new("Adjustment phases")
        .id_salt("adjust-phases")
        .default_open(true)
        .show(ui, |ui| {
            for phase in &a.phases {
                let lsq = &phase.report.lsq;
                let an = &lsq.analysis;
                let colour = if phase.report.ok() {
                    ui.visuals().text_color()
                } else {
                    style::status_color(Status::IllConditioned)
                };
                ui.label(RichText::new(phase.name).strong().color(colour));
                ui.label(format!(
                    "{}, {} iterations; rank {}/{}; {} AOA + {} TDOA terms",
                    lsq.termination.name().replace('_', " "),
                    lsq.iterations,
                    an.rank,
                    an.parameter_count,
                    phase.input.aoa.len(),
                    phase.input.tdoa.len()
                ))
                .on_hover_text(format!(
                    "condition {:.3e}; variance factor {}",
                    an.condition_number,
                    lsq.variance_factor
                        .map_or("—".to_owned(), |f| format!("{f:.2}"))
                ));
                for u in &phase.report.undetermined {
                    ui.colored_label(
                        style::status_color(Status::IllConditioned),
                        format!("undetermined: {}", u.message.replace('≤', "<=")),
                    );
                }
            }
        });
}

/// The selected sensor as the site adjustment solved it.
fn site_sensor(ui: &mut egui::Ui, s: &crate::calibrate::SensorAdjusted) {
    ui.label(
        RichText::new(format!(
            "{} (site adjustment)",
            style::status_badge(s.status)
        ))
        .color(style::status_color(s.status))
        .strong(),
    );
    if let Some(why) = &s.reason {
        ui.label(
            RichText::new(format!("Do not use this pose: {}.", why.replace('≤', "<=")))
                .color(style::status_color(s.status)),
        );
    }
    egui::Grid::new("site-sensor-facts")
        .num_columns(2)
        .show(ui, |ui| {
            if let Some(c) = s.cable_offset_m {
                let sigma = s
                    .sigma_cable_offset_m
                    .map_or(" (held)".to_owned(), |e| format!(" ±{:.1}", e * 1000.0));
                ui.label("cable offset (mm)");
                ui.label(format!("{:.1}{sigma}", c * 1000.0));
                ui.end_row();
            }
            ui.label("AOA / TDOA terms");
            ui.label(format!("{} / {}", s.aoa_terms, s.tdoa_terms));
            ui.end_row();
            if let Some(r) = s.rms_aoa_rad {
                ui.label("RMS AOA");
                ui.label(format!("{:.3}°", r.to_degrees()));
                ui.end_row();
            }
            if let Some(r) = s.rms_tdoa_m {
                ui.label("RMS TDOA");
                ui.label(format!("{:.1} mm", r * 1000.0));
                ui.end_row();
            }
            if !s.orientation_estimated {
                ui.label("orientation");
                ui.label("as given (not estimated)");
                ui.end_row();
            }
        });
}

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
    /// What the last "Initialise automatically" of one sensor said: (sensor id, the document
    /// state it holds for, text).
    pub fn set_note(&mut self, note: Option<(String, u64, String)>) {
        self.note = note;
    }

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
        let mut apply = settings.apply_corrections;
        ui.checkbox(&mut apply, "Apply corrections").on_hover_text(
            "Correct the raw samples with each sensor's correction map before aggregating them \
             (off: the raw angles). Sensors without a map are not affected.",
        );
        let mut in_situ = settings.in_situ;
        egui::ComboBox::from_label("In-situ correction")
            .selected_text(in_situ_name(in_situ))
            .show_ui(ui, |ui| {
                for k in [InSitu::Off, InSitu::PerSensor, InSitu::PerAntenna] {
                    ui.selectable_value(&mut in_situ, k, in_situ_name(k));
                }
            })
            .response
            .on_hover_text(TIP_IN_SITU);
        let mut adjustment = settings.adjustment;
        egui::ComboBox::from_label("Calibration")
            .selected_text(super::adjustment_title(adjustment))
            .show_ui(ui, |ui| {
                for a in crate::model::Adjustment::ALL {
                    ui.selectable_value(&mut adjustment, a, super::adjustment_title(a))
                        .on_hover_text(super::adjustment_explained(a));
                }
            })
            .response
            .on_hover_text(TIP_CALIBRATION);
        if method != settings.method
            || aggregator != settings.aggregation.aggregator
            || apply != settings.apply_corrections
            || in_situ != settings.in_situ
            || adjustment != settings.adjustment
        {
            let mut s = settings;
            s.method = method;
            s.aggregation.aggregator = aggregator;
            s.apply_corrections = apply;
            s.in_situ = in_situ;
            s.adjustment = adjustment;
            let calibration_label;
            let label = if adjustment != settings.adjustment {
                calibration_label = format!("calibration: {}", super::adjustment_title(adjustment));
                calibration_label.as_str()
            } else if in_situ != settings.in_situ {
                match in_situ {
                    InSitu::Off => "switch the in-situ correction off",
                    InSitu::PerSensor => "in-situ correction per sensor",
                    InSitu::PerAntenna => "in-situ correction per antenna model",
                }
            } else if apply != settings.apply_corrections {
                if apply {
                    "switch corrections on"
                } else {
                    "switch corrections off"
                }
            } else {
                "change solver settings"
            };
            v.commands.push(AppCommand::Edit {
                edit: Edit::SetSettings(s),
                label: label.into(),
                merge: None,
            });
        }
        ui.horizontal_wrapped(|ui| {
            if ui.button("Re-solve all").clicked() {
                v.commands.push(AppCommand::ResolveAll);
            }
            if ui
                .add_enabled(
                    !v.doc.project().sensors.is_empty(),
                    egui::Button::new("Initialise all automatically"),
                )
                .on_hover_text(
                    "Finds every sensor's pose from its measurements alone (P3P and RANSAC, \
                     then the solve) and makes it the rough pose, in one undoable step. \
                     Sensors where that fails keep their rough pose.",
                )
                .clicked()
            {
                v.commands.push(AppCommand::InitialiseAll);
            }
            if let Some((done, total)) = v.initialising {
                ui.spinner();
                ui.label(format!("initialising {done}/{total}"));
            }
            if let Some((done, total)) = v.doc.live().progress() {
                ui.spinner();
                ui.label(format!("{done}/{total}"));
            } else if v.doc.live().in_situ_pending() {
                ui.spinner();
                ui.label("fitting in-situ correction");
            }
        });
        site_adjustment(ui, v);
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
        if let Some(s) = v.doc.site_sensor(i) {
            site_sensor(ui, s);
            ui.label(RichText::new("Per-sensor AOA solve (the adjustment's start):").weak());
        }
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
                initialisation(ui, v, i, &sensor, r);
            }
            None => {
                ui.horizontal(|ui| {
                    ui.spinner();
                    ui.label("solving…");
                });
            }
        }
        if let Some((id, state, text)) = &self.note
            && id == &sensor.id
            && *state == v.doc.state()
        {
            ui.label(RichText::new(text).italics());
        }
        correction_status(ui, v, i);
        in_situ_status(ui, v, i);
        let usable = report.is_some_and(|r| r.status() == Status::Ok);
        ui.horizontal_wrapped(|ui| {
            if ui
                .button("Initialise automatically")
                .on_hover_text(
                    "Finds this sensor's pose from its measurements alone (P3P and RANSAC, \
                     then the solve, whatever the rough pose) and makes it the rough pose \
                     (undoable). Needs at least 3 points; if it fails nothing changes.",
                )
                .clicked()
            {
                v.commands.push(AppCommand::InitialiseAutomatically(i));
            }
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
        if !p.surveyed {
            let estimate = v
                .doc
                .site_adjustment()
                .and_then(|a| a.points.iter().find(|q| q.id == p.id));
            match estimate {
                Some(e) => {
                    let sigma = |k: usize| {
                        e.sigma_m[k].map_or("—".to_owned(), |s| format!("{:.1}", s * 1000.0))
                    };
                    ui.label(format!(
                        "not surveyed: estimated at ({:.3}, {:.3}, {:.3}) m, σ ({}, {}, {}) mm",
                        e.position_m.x,
                        e.position_m.y,
                        e.position_m.z,
                        sigma(0),
                        sigma(1),
                        sigma(2)
                    ));
                }
                None => {
                    ui.label(
                        "not surveyed: the value above is a start; the site adjustment \
                         estimates it",
                    );
                }
            }
        }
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

/// The "Correction map" choice for sensor `i`: one of the project's maps or none (an undoable
/// [`Edit::SetSensor`]); `salt` keeps two of them (solver panel, correction view) apart.
pub(super) fn correction_choice(ui: &mut egui::Ui, v: &mut ViewCtx<'_>, i: usize, salt: &str) {
    let project = v.doc.project();
    let Some(sensor) = project.sensors.get(i) else {
        return;
    };
    let mut chosen = sensor.correction.clone();
    let names: Vec<String> = project
        .correction_maps
        .iter()
        .map(|m| m.name.clone())
        .collect();
    egui::ComboBox::new(salt, "Correction map")
        .selected_text(chosen.as_deref().unwrap_or("none"))
        .show_ui(ui, |ui| {
            ui.selectable_value(&mut chosen, None, "none");
            for n in &names {
                ui.selectable_value(&mut chosen, Some(n.clone()), n.as_str());
            }
        })
        .response
        .on_hover_text(
            "The correction map of this sensor's antenna (import one with File > Import \
             correction mesh); none: its raw angles are used",
        );
    if chosen != sensor.correction {
        let label = match &chosen {
            Some(n) => format!("use correction map {n} for {}", sensor.id),
            None => format!("no correction map for {}", sensor.id),
        };
        // One sensor's map: re-aggregates and re-solves that sensor only.
        let mut s = sensor.clone();
        s.correction = chosen;
        v.commands.push(AppCommand::Edit {
            edit: Edit::SetSensor {
                index: i,
                sensor: Box::new(s),
            },
            label,
            merge: None,
        });
    }
}

/// The sensor's correction: its map choice, and how many samples fell outside the mesh.
fn correction_status(ui: &mut egui::Ui, v: &mut ViewCtx<'_>, i: usize) {
    correction_choice(ui, v, i, "solver-correction-map");
    let project = v.doc.project();
    let Some(sensor) = project.sensors.get(i) else {
        return;
    };
    if sensor.correction.is_none() {
        return;
    }
    if !project.settings.apply_corrections {
        ui.weak("corrections are switched off: raw angles used");
        return;
    }
    match v.doc.live().data(i).map(|d| &d.correction) {
        Some(crate::solve::CorrectionUse::Mesh {
            samples,
            extrapolated,
            extrapolated_points,
            ..
        }) => {
            let text = format!("{extrapolated} of {samples} samples outside the mesh");
            let r = if *extrapolated > 0 {
                ui.colored_label(ui.visuals().warn_fg_color, text)
            } else {
                ui.label(text)
            };
            let points: Vec<String> = extrapolated_points
                .iter()
                .map(|(p, n)| format!("{p} ({n})"))
                .collect();
            r.on_hover_text(if points.is_empty() {
                "Every sample was inside the mesh: all corrections are interpolated.".to_owned()
            } else {
                format!(
                    "Outside the mesh the correction is held at its boundary's value \
                     (extrapolated). Points: {}",
                    points.join(", ")
                )
            });
        }
        Some(crate::solve::CorrectionUse::Failed { map, message }) => {
            ui.colored_label(
                ui.visuals().error_fg_color,
                format!("map '{map}' cannot be used ({message}): raw angles used"),
            );
        }
        _ => {}
    }
}

/// The selected sensor's in-situ correction: parameters ± σ, condition, the held-out errors
/// with and without it and whether it is used (the pose shown is the one chosen).
fn in_situ_status(ui: &mut egui::Ui, v: &mut ViewCtx<'_>, i: usize) {
    if v.doc.project().settings.in_situ == InSitu::Off {
        return;
    }
    let live = v.doc.live();
    ui.label(
        RichText::new(format!(
            "In-situ fit of {}",
            v.doc.project().sensors.get(i).map_or("", |s| s.id.as_str())
        ))
        .strong(),
    );
    if live.in_situ_pending() {
        ui.horizontal(|ui| {
            ui.spinner();
            ui.label("fitting the in-situ correction…");
        });
        return;
    }
    let report = match live.in_situ(i).map(|g| &g.outcome) {
        None => {
            ui.weak("not fitted");
            return;
        }
        Some(Err(e)) => {
            ui.weak(format!("not fitted: {e}"));
            return;
        }
        Some(Ok(r)) if !r.sensor_indices.contains(&i) => {
            ui.weak(
                "not fitted for this sensor: its plain solve is not ok (or the method is not \
                 Flexible)",
            );
            return;
        }
        Some(Ok(r)) => r,
    };
    if report.sensors.len() > 1 {
        ui.weak(format!("shared by {}", report.sensors.join(", ")));
    }
    let deg = |d: Option<f64>| d.map_or_else(|| "—".to_owned(), |d| format!("{d:.3}°"));
    egui::Grid::new("in-situ-facts").num_columns(2).show(ui, |ui| {
        for ((name, k), s) in report
            .names
            .iter()
            .zip(&report.parameters)
            .zip(&report.sigma)
        {
            fact(
                ui,
                name,
                format!("{k:+.4} ± {s:.4}"),
                "The radial coefficient of p_c = p_m (1 + k1 r²) (image plane), with its 1-σ \
                 (the poses marginalised)",
            );
        }
        fact(
            ui,
            "in-situ condition",
            format!(
                "{:.2}{}",
                report.condition,
                if report.determined {
                    ""
                } else {
                    " (not determined)"
                }
            ),
            "1: the poses absorb nothing of the correction; large: the poses and the correction \
             trade off (points too few or not spread over the field of view)",
        );
        fact(
            ui,
            "held-out error with",
            deg(report.loo_with_deg()),
            TIP_IN_SITU_LOO,
        );
        fact(
            ui,
            "held-out error without",
            deg(report.loo_without_deg()),
            TIP_IN_SITU_LOO,
        );
        fact(
            ui,
            "held-out predictions",
            report.loo_predictions.to_string(),
            TIP_IN_SITU_LOO,
        );
    });
    let reason = report.reason.replace('≤', "<=");
    if report.used {
        ui.label(RichText::new("used").strong())
            .on_hover_text("The pose shown is the corrected solve.");
        ui.weak(reason);
    } else {
        let text = if reason.starts_with("fitted but not used") {
            reason
        } else {
            format!("fitted but not used: {reason}")
        };
        ui.colored_label(ui.visuals().warn_fg_color, text)
            .on_hover_text("The pose shown is the plain (uncorrected) solve.");
    }
}

fn reason_text(reason: InitReason) -> &'static str {
    match reason {
        InitReason::NoRoughPose => "no rough pose was given",
        InitReason::RoughPoseFailed => "the solve from the rough pose failed",
        InitReason::RoughPoseSuspect => {
            "the residuals from the rough pose were far above the noise (a wrong minimum?)"
        }
        InitReason::Requested => "asked for",
    }
}

/// What the automatic initialisation did for the sensor: how the pose shown was found, the
/// costs of both starts when the typed rough pose led somewhere worse (with the button that
/// adopts the automatic pose), and the candidate poses when they are ambiguous.
fn initialisation(
    ui: &mut egui::Ui,
    v: &mut ViewCtx<'_>,
    i: usize,
    sensor: &Sensor,
    r: &crate::solve::SolveReport,
) {
    let warn = ui.visuals().warn_fg_color;
    if !sensor.rough_known.is_complete() {
        ui.label(format!(
            "{}: the solve finds it automatically once the sensor sees 3 points",
            capitalise(&sensor.rough_known.to_string())
        ));
    }
    let Some(init) = &r.initialisation else {
        return;
    };
    let (head, color) = if init.used {
        (
            format!(
                "initialised automatically ({} hypotheses, {} of {} inliers)",
                init.hypotheses, init.inliers, init.usable
            ),
            ui.visuals().text_color(),
        )
    } else if let Some(f) = &init.failure {
        (format!("automatic initialisation failed: {f}"), warn)
    } else {
        (
            "automatic initialisation tried: the rough pose's result is as good and is kept"
                .to_owned(),
            ui.visuals().text_color(),
        )
    };
    ui.label(RichText::new(head).color(color))
        .on_hover_text(init.summary());
    ui.weak(format!(
        "why: {}{}",
        reason_text(init.reason),
        if init.rotation_only {
            "; rotation only (the position is fixed)"
        } else {
            ""
        }
    ));
    if let (Some(rough), Some(auto)) = (&init.rough, &init.automatic)
        && (init.used || auto_init::ranks_above(auto, rough))
    {
        ui.label(
            RichText::new(format!(
                "from your rough pose: cost {}, status {}; automatic: cost {}, status {}",
                cost_text(rough.cost),
                rough.status,
                cost_text(auto.cost),
                auto.status
            ))
            .color(warn),
        );
        ui.weak(format!(
            "automatic pose: {}",
            auto_init::pose_text(&auto.pose)
        ));
        if ui
            .button("Use the automatic pose as rough pose")
            .on_hover_text(
                "Makes the automatically initialised pose the rough pose (undoable), so the \
                 solve starts from it.",
            )
            .clicked()
        {
            v.commands.push(AppCommand::InitialiseAutomatically(i));
        }
    }
    if let Some((poses, costs)) = auto_init::ambiguous_poses(r) {
        ui.label(
            RichText::new(format!(
                "Ambiguous: {} poses explain the points about as well. Check which is right \
                 (e.g. where the sensor points) and use it as the rough pose:",
                poses.len()
            ))
            .color(warn),
        );
        for (k, (pose, cost)) in poses.iter().zip(costs).enumerate() {
            let pose = Pose::from_array(*pose);
            ui.horizontal_wrapped(|ui| {
                ui.label(format!(
                    "{}. {} (cost {cost:.2e})",
                    k + 1,
                    auto_init::pose_text(&pose)
                ));
                if ui
                    .small_button(format!("Use pose {}", k + 1))
                    .on_hover_text(format!(
                        "Makes candidate {} the rough pose of {} (undoable)",
                        k + 1,
                        sensor.id
                    ))
                    .clicked()
                {
                    let s = auto_init::with_automatic_rough(sensor, &pose);
                    v.commands.push(AppCommand::Edit {
                        edit: Edit::SetSensor {
                            index: i,
                            sensor: Box::new(s),
                        },
                        label: format!("use candidate pose {} of {}", k + 1, sensor.id),
                        merge: None,
                    });
                }
            });
        }
    }
}

/// A solver cost as shown ("none" where the solve never got one: every point behind).
fn cost_text(cost: f64) -> String {
    if cost.is_finite() {
        format!("{cost:.3e}")
    } else {
        "none".into()
    }
}

fn capitalise(text: &str) -> String {
    let mut c = text.chars();
    c.next()
        .map(|f| f.to_uppercase().chain(c).collect())
        .unwrap_or_default()
}
