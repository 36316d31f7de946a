//! The sensors table: rough pose as drag values, solved pose ± 1 σ, status, RMS residual.
//! Only the visible rows are laid out, so a 200-sensor site costs what 15 rows cost.

use egui::RichText;

use super::ViewCtx;
use super::frozen_columns::FrozenColumns;
use super::number_cell::{CellEdit, NumberCell};
use crate::app::style;
use crate::app::{AppCommand, Selection};
use crate::geometry::PoseParam;
use crate::session::{Edit, MergeKey};

/// How the rows are ordered.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SensorSort {
    /// As in the project.
    #[default]
    Project,
    /// Untrustworthy first, then by id.
    Status,
    /// By id.
    Id,
    /// Largest RMS residual first (unsolved last).
    Rms,
}

/// View state: sorting, filtering and the sideways scroll of the pose columns.
#[derive(Debug, Default)]
pub struct SensorsTable {
    /// Row order.
    pub sort: SensorSort,
    /// Show only sensors whose pose must not be used.
    pub only_untrustworthy: bool,
    /// Show only sensors whose id or label contains this (case-insensitive).
    pub find: String,
    columns: FrozenColumns,
}

const ROW_H: f32 = 22.0;
const W_STATUS: f32 = 118.0;
const W_ID: f32 = 56.0;
const W_LABEL: f32 = 74.0;
const W_ROUGH: f32 = 60.0;
const W_SOLVED: f32 = 94.0;
const W_RMS: f32 = 64.0;
const W_CABLE: f32 = 104.0;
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

const FROZEN_W: f32 = W_STATUS + W_ID + 2.0 * GAP;
const SCROLLED_W: f32 = W_LABEL + 6.0 * W_ROUGH + 6.0 * W_SOLVED + W_RMS + 14.0 * GAP;

/// The width of the scrolled columns: with the cable offset column when the project has TDOA.
fn scrolled_w(v: &ViewCtx<'_>) -> f32 {
    if v.doc.project().tdoa.is_empty() {
        SCROLLED_W
    } else {
        SCROLLED_W + W_CABLE + GAP
    }
}

/// The status shown for sensor `i`: the site adjustment's when it ran.
fn status_of(v: &ViewCtx<'_>, i: usize) -> Option<crate::solve::Status> {
    v.doc.shown_pose(i).map(|(_, s)| s)
}

/// The cable offset cell: the solved value ± σ (mm) when the site adjustment ran, else the
/// value given.
fn cable_text(v: &ViewCtx<'_>, i: usize) -> (String, String) {
    if let Some(s) = v.doc.site_sensor(i)
        && let Some(c) = s.cable_offset_m
    {
        return match s.sigma_cable_offset_m {
            Some(e) => (
                format!("{:.1} ±{:.1}", c * 1000.0, e * 1000.0),
                "Cable offset solved by the site adjustment ± 1σ (mm of range)".into(),
            ),
            None => (
                format!("{:.1} held", c * 1000.0),
                "Cable offset held (fixed, or the reference of the offsets) (mm of range)".into(),
            ),
        };
    }
    match v
        .doc
        .project()
        .sensors
        .get(i)
        .and_then(|s| s.cable_offset_m)
    {
        Some(c) => (
            format!("{:.1} given", c * 1000.0),
            "Cable offset as given (not solved yet) (mm of range)".into(),
        ),
        None => ("—".into(), "No cable offset given; not solved yet".into()),
    }
}

/// Whether `sensor` passes the filter.
fn shown(table: &SensorsTable, v: &ViewCtx<'_>, i: usize) -> bool {
    let Some(sensor) = v.doc.project().sensors.get(i) else {
        return false;
    };
    if table.only_untrustworthy && status_of(v, i).is_none_or(|s| s == crate::solve::Status::Ok) {
        return false;
    }
    let find = table.find.trim().to_lowercase();
    find.is_empty()
        || sensor.id.to_lowercase().contains(&find)
        || sensor
            .label
            .as_deref()
            .is_some_and(|l| l.to_lowercase().contains(&find))
}

/// A sortable column header; true when clicked.
fn sort_header(
    ui: &mut egui::Ui,
    width: f32,
    title: &str,
    sort: SensorSort,
    current: SensorSort,
) -> bool {
    let on = current == sort;
    ui.add_sized(
        [width, ROW_H],
        // The sorted column is highlighted.
        egui::Button::selectable(on, RichText::new(title).strong()).truncate(),
    )
    .on_hover_text(format!(
        "Sort by {title} (click again for the project's order)"
    ))
    .clicked()
}

impl SensorsTable {
    /// The project indices of the rows, in display order, after filtering.
    pub fn rows(&self, v: &ViewCtx<'_>) -> Vec<usize> {
        let p = v.doc.project();
        let mut rows: Vec<usize> = (0..p.sensors.len())
            .filter(|&i| shown(self, v, i))
            .collect();
        let rms = |i: usize| {
            v.doc
                .report(i)
                .filter(|r| !r.used_points.is_empty())
                .map_or(f64::NEG_INFINITY, |r| r.rms_rad())
        };
        match self.sort {
            SensorSort::Project => {}
            SensorSort::Id => rows.sort_by(|&a, &b| p.sensors[a].id.cmp(&p.sensors[b].id)),
            SensorSort::Status => rows.sort_by_key(|&i| {
                let ok = status_of(v, i) == Some(crate::solve::Status::Ok);
                (ok, p.sensors[i].id.clone())
            }),
            SensorSort::Rms => rows.sort_by(|&a, &b| rms(b).total_cmp(&rms(a))),
        }
        rows
    }

    /// Draws the table.
    pub fn ui(&mut self, ui: &mut egui::Ui, v: &mut ViewCtx<'_>) {
        ui.horizontal_wrapped(|ui| {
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
            ui.separator();
            let l = ui.label("Find");
            ui.add(
                egui::TextEdit::singleline(&mut self.find)
                    .desired_width(90.0)
                    .hint_text("id or label"),
            )
            .labelled_by(l.id);
            ui.checkbox(&mut self.only_untrustworthy, "only NOT OK")
                .on_hover_text("Show only the sensors whose pose must not be used");
            ui.weak("Drag a value, or click it and type (Enter sets, Esc cancels)");
        });
        let rows = self.rows(v);
        let total = v.doc.project().sensors.len();
        if rows.len() != total {
            ui.weak(format!("{} of {total} sensors shown", rows.len()));
        }
        ui.spacing_mut().item_spacing.x = GAP;
        let columns = self.columns.clone();
        let scrolled = scrolled_w(v);
        let tdoa = !v.doc.project().tdoa.is_empty();
        let current = self.sort;
        let clicked = std::cell::Cell::new(None);
        let header = |ui: &mut egui::Ui, width: f32, title: &str, sort: SensorSort| {
            if sort_header(ui, width, title, sort, current) {
                clicked.set(Some(sort));
            }
        };
        columns.row(
            ui,
            FROZEN_W,
            scrolled,
            ROW_H,
            |ui| {
                header(ui, W_STATUS, "status", SensorSort::Status);
                header(ui, W_ID, "id", SensorSort::Id);
            },
            |ui| {
                cell(ui, W_LABEL, RichText::new("label").strong());
                if tdoa {
                    ui.add_sized(
                        [W_CABLE, ROW_H],
                        egui::Label::new(RichText::new("cable offset (mm)").strong()).truncate(),
                    )
                    .on_hover_text(
                        "The sensor's timing-cable delay as metres of range (shown in mm): \
                         solved ± 1σ by the site adjustment, else as given",
                    );
                }
                for (_, name, unit, _) in PARAMS {
                    ui.add_sized(
                        [W_ROUGH, ROW_H],
                        egui::Label::new(RichText::new(format!("{name} ({unit})")).strong())
                            .truncate(),
                    )
                    .on_hover_text(format!(
                        "Rough {name} ({unit}), as entered: drag it, or click and type"
                    ));
                }
                for (_, name, unit, _) in PARAMS {
                    ui.add_sized(
                        [W_SOLVED, ROW_H],
                        egui::Label::new(RichText::new(format!("{name} ±σ ({unit})")).strong())
                            .truncate(),
                    )
                    .on_hover_text(format!("Solved {name} ({unit}) ± 1σ"));
                }
                header(ui, W_RMS, "RMS (°)", SensorSort::Rms);
            },
        );
        if let Some(sort) = clicked.get() {
            self.sort = if sort == current {
                SensorSort::Project
            } else {
                sort
            };
        }
        ui.separator();
        self.columns
            .body(ui, "sensors-h", FROZEN_W, scrolled, |ui, columns| {
                egui::ScrollArea::vertical()
                    .id_salt("sensors-v")
                    .auto_shrink([false, false])
                    .show_rows(ui, ROW_H, rows.len(), |ui, range| {
                        for &i in &rows[range] {
                            Self::row(ui, v, columns, i, (scrolled, tdoa));
                        }
                    });
            });
    }

    fn row(
        ui: &mut egui::Ui,
        v: &mut ViewCtx<'_>,
        columns: &FrozenColumns,
        i: usize,
        (scrolled, tdoa): (f32, bool),
    ) {
        let Some(sensor) = v.doc.project().sensors.get(i) else {
            return;
        };
        let report = v.doc.report(i);
        let site = v.doc.site_sensor(i);
        let cable = tdoa.then(|| cable_text(v, i));
        let selected = v.selection.sensor() == Some(sensor.id.as_str());
        let commands = &mut *v.commands;
        let select = std::cell::Cell::new(false);
        columns.row(
            ui,
            FROZEN_W,
            scrolled,
            ROW_H,
            |ui| {
                let (badge, color) = match (site, report) {
                    // In words; the tooltip gives the CONVENTIONS word and why.
                    (Some(s), _) => (s.status.words().to_owned(), style::status_color(s.status)),
                    (None, Some(r)) => (
                        r.status().words().to_owned(),
                        style::status_color(r.status()),
                    ),
                    (None, None) => ("solving…".to_owned(), ui.visuals().weak_text_color()),
                };
                let r = ui
                    .add_sized(
                        [W_STATUS, ROW_H],
                        egui::Button::selectable(selected, RichText::new(badge).color(color))
                            .truncate(),
                    )
                    .on_hover_text(match (site, report) {
                        (Some(s), _) => format!(
                            "{}: {} (status {}, site adjustment){}",
                            sensor.id,
                            s.status.words(),
                            s.status.name(),
                            s.reason
                                .as_deref()
                                .map(|r| format!(": {r}"))
                                .unwrap_or_default()
                        ),
                        (None, Some(r)) => format!(
                            "{}: {} (status {}): {}",
                            sensor.id,
                            r.status().words(),
                            r.status().name(),
                            r.termination.explain()
                        ),
                        (None, None) => format!("{}: solving", sensor.id),
                    });
                let id = ui.add_sized(
                    [W_ID, ROW_H],
                    egui::Button::selectable(selected, sensor.id.as_str()).truncate(),
                );
                select.set(r.clicked() || id.clicked());
            },
            |ui| {
                cell(ui, W_LABEL, sensor.label.as_deref().unwrap_or(""));
                if let Some((text, tip)) = &cable {
                    ui.add_sized([W_CABLE, ROW_H], egui::Label::new(text.as_str()).truncate())
                        .on_hover_text(tip.as_str());
                }
                let pose = sensor.rough_pose.to_array();
                // Unknown parts (empty cells: found automatically) show "auto"; a drag starts
                // from the solved value, and a value typed or dragged makes the part known,
                // its other cells taking the solved values (placeholders without a solve).
                let solved = report
                    .filter(|r| r.status() == crate::solve::Status::Ok)
                    .map(|r| r.pose.wrapped().to_array());
                let known = |param: PoseParam| {
                    if param.is_angle() {
                        sensor.rough_known.orientation
                    } else {
                        sensor.rough_known.position
                    }
                };
                for (k, (param, name, unit, speed)) in PARAMS.iter().enumerate() {
                    let unknown = !known(*param);
                    let shown = if unknown {
                        solved.map_or(pose[k], |a| a[k])
                    } else {
                        pose[k]
                    };
                    let value = display_value(*param, shown);
                    let fixed = sensor.fixed.contains(*param);
                    let label = format!("{} rough {name} ({unit})", sensor.id);
                    let mut number =
                        NumberCell::new(value, if param.is_angle() { 1 } else { 2 }, &label)
                            .speed(*speed)
                            .size(egui::vec2(W_ROUGH, ROW_H))
                            .unknown(unknown);
                    if *param == PoseParam::Pitch {
                        // CONVENTIONS: pitch lies in [-90°, 90°].
                        number = number.range(-90.0..=90.0);
                    }
                    let (resp, edit) = number.show(ui);
                    if fixed {
                        resp.on_hover_text("fixed: held at this value by the solver");
                    } else if unknown {
                        resp.on_hover_text(
                            "not given: found by the automatic initialisation; type or drag a \
                             value to give it",
                        );
                    }
                    let (new_value, merge) = match edit {
                        CellEdit::None => continue,
                        CellEdit::Invalid(why) => {
                            commands.push(AppCommand::Notify(format!("Not changed: {why}")));
                            continue;
                        }
                        CellEdit::Dragged(x) => (x, true),
                        CellEdit::Typed(x) => (x, false),
                    };
                    let mut a = pose;
                    let mut s = sensor.clone();
                    if unknown {
                        let group = if param.is_angle() { 3..6 } else { 0..3 };
                        if let Some(solved) = solved {
                            a[group.clone()].copy_from_slice(&solved[group]);
                        }
                        if param.is_angle() {
                            s.rough_known.orientation = true;
                        } else {
                            s.rough_known.position = true;
                        }
                    }
                    a[k] = from_display(*param, new_value);
                    s.rough_pose = crate::geometry::Pose::from_array(a);
                    commands.push(AppCommand::Edit {
                        edit: Edit::SetSensor {
                            index: i,
                            sensor: Box::new(s),
                        },
                        label: format!("edit {} {name}", sensor.id),
                        merge: merge.then(|| MergeKey(format!("sensor {} {name}", sensor.id))),
                    });
                }
                let ok = report.filter(|r| r.status() == crate::solve::Status::Ok);
                for (k, (param, _, _, _)) in PARAMS.iter().enumerate() {
                    let d = if param.is_angle() { 2 } else { 3 };
                    let text = match (site, ok) {
                        (Some(s), _) if s.status == crate::solve::Status::Ok => {
                            let value = display_value(*param, s.pose.wrapped().to_array()[k]);
                            match s.sigma[k] {
                                Some(e) => format!("{value:.d$} ±{:.d$}", display_value(*param, e)),
                                None if param.is_angle() && !s.orientation_estimated => {
                                    format!("{value:.d$} given")
                                }
                                None => format!("{value:.d$} fixed"),
                            }
                        }
                        (Some(_), _) => "—".into(),
                        (None, Some(r)) => {
                            let value = display_value(*param, r.pose.to_array()[k]);
                            let sigma = display_value(*param, r.sigma()[k]);
                            if sensor.fixed.contains(*param) {
                                format!("{value:.d$} fixed")
                            } else {
                                format!("{value:.d$} ±{sigma:.d$}")
                            }
                        }
                        (None, None) => "—".into(),
                    };
                    cell(ui, W_SOLVED, text);
                }
                let rms = match site {
                    Some(s) => s
                        .rms_aoa_rad
                        .map(|r| format!("{:.2}", r.to_degrees()))
                        .unwrap_or_default(),
                    None => report
                        .filter(|r| !r.used_points.is_empty())
                        .map(|r| format!("{:.2}", r.rms_rad().to_degrees()))
                        .unwrap_or_default(),
                };
                cell(ui, W_RMS, rms);
            },
        );
        if select.get() {
            commands.push(AppCommand::Select(Selection::Sensor(sensor.id.clone())));
        }
    }
}
