//! The sensors table: rough pose as drag values, solved pose ± 1 σ, status, RMS residual.
//! Only the visible rows are laid out, so a 200-sensor site costs what 15 rows cost.

use egui::{DragValue, RichText};

use super::ViewCtx;
use crate::app::style;
use crate::app::{AppCommand, Selection};
use crate::geometry::PoseParam;
use crate::session::{Edit, MergeKey};

/// View state: none beyond egui's own scroll state.
#[derive(Debug, Default)]
pub struct SensorsTable;

const ROW_H: f32 = 22.0;
const W_STATUS: f32 = 118.0;
const W_ID: f32 = 56.0;
const W_LABEL: f32 = 74.0;
const W_ROUGH: f32 = 60.0;
const W_SOLVED: f32 = 94.0;
const W_RMS: f32 = 54.0;
const GAP: f32 = 4.0;

/// `(parameter, header, unit, drag speed)` of the six pose columns.
pub const PARAMS: [(PoseParam, &str, &str, f64); 6] = [
    (PoseParam::X, "x", "m", 0.01),
    (PoseParam::Y, "y", "m", 0.01),
    (PoseParam::Z, "z", "m", 0.01),
    (PoseParam::Yaw, "yaw", "°", 0.5),
    (PoseParam::Pitch, "pitch", "°", 0.5),
    (PoseParam::Roll, "roll", "°", 0.5),
];

/// The display value of a pose parameter (m or degrees).
pub fn display_value(param: PoseParam, value: f64) -> f64 {
    if param.is_angle() {
        value.to_degrees()
    } else {
        value
    }
}

/// A pose parameter from its display value.
pub fn from_display(param: PoseParam, value: f64) -> f64 {
    if param.is_angle() {
        value.to_radians()
    } else {
        value
    }
}

fn cell(ui: &mut egui::Ui, width: f32, text: impl Into<egui::WidgetText>) {
    ui.add_sized([width, ROW_H], egui::Label::new(text).truncate());
}

impl SensorsTable {
    /// Draws the table.
    pub fn ui(&mut self, ui: &mut egui::Ui, v: &mut ViewCtx<'_>) {
        ui.horizontal(|ui| {
            if ui.button("Add sensor").clicked() {
                v.commands.push(AppCommand::AddSensor);
            }
            let selected = v
                .selection
                .sensor()
                .and_then(|id| v.doc.project().sensor_index(id));
            if ui
                .add_enabled(selected.is_some(), egui::Button::new("Duplicate sensor"))
                .clicked()
                && let Some(i) = selected
            {
                v.commands.push(AppCommand::DuplicateSensor(i));
            }
            if ui
                .add_enabled(selected.is_some(), egui::Button::new("Delete sensor"))
                .clicked()
                && let Some(i) = selected
            {
                v.commands.push(AppCommand::DeleteSensor(i));
            }
            ui.weak("Drag a value or double-click to type it; Ctrl+Z undoes.");
        });
        let n = v.doc.project().sensors.len();
        egui::ScrollArea::horizontal()
            .id_salt("sensors-h")
            .show(ui, |ui| {
                ui.spacing_mut().item_spacing.x = GAP;
                ui.horizontal(|ui| {
                    ui.add_space(W_STATUS + W_ID + W_LABEL + 3.0 * GAP);
                    cell(
                        ui,
                        6.0 * W_ROUGH + 5.0 * GAP,
                        RichText::new("rough pose (as entered, drag to edit)").weak(),
                    );
                    cell(
                        ui,
                        6.0 * W_SOLVED + 5.0 * GAP,
                        RichText::new("solved pose ± 1σ").weak(),
                    );
                });
                ui.horizontal(|ui| {
                    cell(ui, W_STATUS, RichText::new("status").strong());
                    cell(ui, W_ID, RichText::new("id").strong());
                    cell(ui, W_LABEL, RichText::new("label").strong());
                    for (_, name, unit, _) in PARAMS {
                        cell(
                            ui,
                            W_ROUGH,
                            RichText::new(format!("{name} ({unit})")).strong(),
                        );
                    }
                    for (_, name, unit, _) in PARAMS {
                        cell(
                            ui,
                            W_SOLVED,
                            RichText::new(format!("{name} ±σ ({unit})")).strong(),
                        );
                    }
                    cell(ui, W_RMS, RichText::new("RMS (°)").strong());
                });
                ui.separator();
                egui::ScrollArea::vertical()
                    .id_salt("sensors-v")
                    .auto_shrink([false, false])
                    .show_rows(ui, ROW_H, n, |ui, rows| {
                        for i in rows {
                            self.row(ui, v, i);
                        }
                    });
            });
    }

    fn row(&mut self, ui: &mut egui::Ui, v: &mut ViewCtx<'_>, i: usize) {
        let Some(sensor) = v.doc.project().sensors.get(i) else {
            return;
        };
        let report = v.doc.report(i);
        let selected = v.selection.sensor() == Some(sensor.id.as_str());
        ui.horizontal(|ui| {
            let (badge, color) = match report {
                // The CONVENTIONS word; the panel and the tooltip say why.
                Some(r) => (
                    r.status().name().to_owned(),
                    style::status_color(r.status()),
                ),
                None => ("solving…".to_owned(), ui.visuals().weak_text_color()),
            };
            let r = ui
                .add_sized(
                    [W_STATUS, ROW_H],
                    egui::Button::selectable(selected, RichText::new(badge).color(color))
                        .truncate(),
                )
                .on_hover_text(match report {
                    Some(r) => format!("{}: {}", sensor.id, r.termination.explain()),
                    None => format!("{}: solving", sensor.id),
                });
            let id = ui.add_sized(
                [W_ID, ROW_H],
                egui::Button::selectable(selected, sensor.id.as_str()),
            );
            if r.clicked() || id.clicked() {
                v.commands
                    .push(AppCommand::Select(Selection::Sensor(sensor.id.clone())));
            }
            cell(ui, W_LABEL, sensor.label.as_deref().unwrap_or(""));
            let pose = sensor.rough_pose.to_array();
            for (k, (param, name, unit, speed)) in PARAMS.iter().enumerate() {
                let mut value = display_value(*param, pose[k]);
                let fixed = sensor.fixed.contains(*param);
                let mut drag = DragValue::new(&mut value).speed(*speed);
                if *param == PoseParam::Pitch {
                    // CONVENTIONS: pitch lies in [-90°, 90°].
                    drag = drag.range(-90.0..=90.0).clamp_existing_to_range(false);
                }
                let drag = drag.fixed_decimals(if param.is_angle() { 1 } else { 2 });
                let tip = format!(
                    "{} rough {name} ({unit}){}",
                    sensor.id,
                    if fixed {
                        ", fixed: held at this value"
                    } else {
                        ""
                    }
                );
                let resp = ui.add_sized([W_ROUGH, ROW_H], drag).on_hover_text(tip);
                if resp.changed() && value.is_finite() {
                    let mut a = pose;
                    a[k] = from_display(*param, value);
                    let mut s = sensor.clone();
                    s.rough_pose = crate::geometry::Pose::from_array(a);
                    v.commands.push(AppCommand::Edit {
                        edit: Edit::SetSensor {
                            index: i,
                            sensor: Box::new(s),
                        },
                        label: format!("edit {} {name}", sensor.id),
                        merge: Some(MergeKey(format!("sensor {} {name}", sensor.id))),
                    });
                }
            }
            let ok = report.filter(|r| r.status() == crate::solve::Status::Ok);
            for (k, (param, _, _, _)) in PARAMS.iter().enumerate() {
                let text = match ok {
                    Some(r) => {
                        let value = display_value(*param, r.pose.to_array()[k]);
                        let sigma = display_value(*param, r.sigma()[k]);
                        let d = if param.is_angle() { 2 } else { 3 };
                        if sensor.fixed.contains(*param) {
                            format!("{value:.d$} fixed")
                        } else {
                            format!("{value:.d$} ±{sigma:.d$}")
                        }
                    }
                    None => "—".into(),
                };
                cell(ui, W_SOLVED, text);
            }
            let rms = report
                .filter(|r| !r.used_points.is_empty())
                .map(|r| format!("{:.2}", r.rms_rad().to_degrees()))
                .unwrap_or_default();
            cell(ui, W_RMS, rms);
        });
    }
}
