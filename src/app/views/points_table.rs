//! The points table: id, position, survey sigma, role, and how many samples each point has.

use egui::{DragValue, RichText};

use super::ViewCtx;
use crate::app::{AppCommand, Selection};
use crate::model::Role;
use crate::session::{Edit, MergeKey};

/// View state: none beyond egui's own scroll state.
#[derive(Debug, Default)]
pub struct PointsTable;

const ROW_H: f32 = 22.0;
const W_ID: f32 = 90.0;
const W_NUM: f32 = 76.0;
const W_ROLE: f32 = 110.0;
const W_COUNT: f32 = 170.0;

fn cell(ui: &mut egui::Ui, width: f32, text: impl Into<egui::WidgetText>) {
    ui.add_sized([width, ROW_H], egui::Label::new(text).truncate());
}

impl PointsTable {
    /// Draws the table.
    pub fn ui(&mut self, ui: &mut egui::Ui, v: &mut ViewCtx<'_>) {
        ui.horizontal(|ui| {
            if ui.button("Add point").clicked() {
                v.commands.push(AppCommand::AddPoint);
            }
            let selected = v
                .selection
                .point()
                .and_then(|id| v.doc.project().point_index(id));
            if ui
                .add_enabled(selected.is_some(), egui::Button::new("Delete point"))
                .clicked()
                && let Some(i) = selected
            {
                v.commands.push(AppCommand::DeletePoint(i));
            }
            ui.weak("Deleting a point deletes its samples too (undo brings them back).");
        });
        let n = v.doc.project().points.len();
        egui::ScrollArea::horizontal()
            .id_salt("points-h")
            .show(ui, |ui| {
                ui.horizontal(|ui| {
                    for (w, h) in [
                        (W_ID, "id"),
                        (W_NUM, "x (m)"),
                        (W_NUM, "y (m)"),
                        (W_NUM, "z (m)"),
                        (W_NUM, "σ survey (m)"),
                        (W_ROLE, "role"),
                        (W_COUNT, "samples (sensors)"),
                    ] {
                        cell(ui, w, RichText::new(h).strong());
                    }
                });
                ui.separator();
                egui::ScrollArea::vertical()
                    .id_salt("points-v")
                    .auto_shrink([false, false])
                    .show_rows(ui, ROW_H, n, |ui, rows| {
                        for i in rows {
                            row(ui, v, i);
                        }
                    });
            });
    }
}

fn row(ui: &mut egui::Ui, v: &mut ViewCtx<'_>, i: usize) {
    let Some(point) = v.doc.project().points.get(i) else {
        return;
    };
    let selected = v.selection.point() == Some(point.id.as_str());
    ui.horizontal(|ui| {
        if ui
            .add_sized(
                [W_ID, ROW_H],
                egui::Button::selectable(selected, point.id.as_str()),
            )
            .clicked()
        {
            v.commands
                .push(AppCommand::Select(Selection::Point(point.id.clone())));
        }
        let mut edited = point.clone();
        let mut changed = None;
        for (k, axis) in ["x", "y", "z"].into_iter().enumerate() {
            let mut value = point.point_in_world[k];
            let r = ui
                .add_sized(
                    [W_NUM, ROW_H],
                    DragValue::new(&mut value).speed(0.01).fixed_decimals(3),
                )
                .on_hover_text(format!("{} {axis} (m)", point.id));
            if r.changed() && value.is_finite() {
                edited.point_in_world[k] = value;
                changed = Some(axis);
            }
        }
        let mut sigma = point.sigma_m.unwrap_or(0.0);
        let r = ui
            .add_sized(
                [W_NUM, ROW_H],
                DragValue::new(&mut sigma)
                    .speed(0.001)
                    .range(0.0..=10.0)
                    .clamp_existing_to_range(false)
                    .fixed_decimals(3),
            )
            .on_hover_text(format!("{} survey sigma (m), 0 = not given", point.id));
        if r.changed() {
            edited.sigma_m = (sigma > 0.0).then_some(sigma);
            changed = Some("sigma");
        }
        let mut role = point.role;
        ui.allocate_ui(egui::vec2(W_ROLE, ROW_H), |ui| {
            egui::ComboBox::from_id_salt(("role", i))
                .width(W_ROLE - 10.0)
                .selected_text(role_name(role))
                .show_ui(ui, |ui| {
                    ui.selectable_value(&mut role, Role::Calibration, "calibration");
                    ui.selectable_value(&mut role, Role::Test, "test");
                })
                .response
                .on_hover_text(format!("{} role", point.id));
        });
        if role != point.role {
            edited.role = role;
            changed = Some("role");
        }
        let (samples, sensors) = v.cache.point_samples.get(i).copied().unwrap_or((0, 0));
        cell(ui, W_COUNT, format!("{samples} ({sensors})"));
        if let Some(field) = changed {
            v.commands.push(AppCommand::Edit {
                edit: Edit::SetPoint {
                    index: i,
                    point: edited,
                },
                label: format!("edit point {} {field}", point.id),
                merge: Some(MergeKey(format!("point {} {field}", point.id))),
            });
        }
    });
}

/// The CONVENTIONS word of a role.
pub fn role_name(role: Role) -> &'static str {
    match role {
        Role::Calibration => "calibration",
        Role::Test => "test",
    }
}
