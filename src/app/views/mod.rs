//! The views. Each is a small struct holding only its own view state; it reads the document
//! and the plot cache and pushes [`AppCommand`]s.
//!
//! Layout: menu bar on top, status bar at the bottom, the sensors/points tables above it, the
//! solver panel on the right, and in the middle the site view and the image plane over the
//! residual plots.

mod accuracy;
mod frozen_columns;
mod image_plane;
mod import_dialog;
mod menu;
mod modal;
mod number_cell;
mod path_window;
mod points_table;
mod residuals;
mod sensors_table;
mod site_view;
mod solver_panel;
mod status_bar;

use crate::session::Document;

use super::{AppCommand, BoresightApp, PlotCache, Selection};

pub use accuracy::AccuracyView;
pub use image_plane::ImagePlaneView;
pub use points_table::PointsTable;
pub use sensors_table::SensorsTable;
pub use site_view::SiteView;
pub use solver_panel::SolverPanel;

/// What every view reads, and where it puts its commands.
pub struct ViewCtx<'a> {
    /// The document.
    pub doc: &'a Document,
    /// Precomputed plot data.
    pub cache: &'a PlotCache,
    /// The selection.
    pub selection: &'a Selection,
    /// Commands for the app.
    pub commands: &'a mut Vec<AppCommand>,
}

/// Which table the bottom panel shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TableTab {
    /// Sensors.
    #[default]
    Sensors,
    /// Points.
    Points,
    /// Positioning accuracy per method.
    Accuracy,
}

/// View state of every panel.
#[derive(Debug, Default)]
pub struct Views {
    /// Bottom tables: which one.
    pub tab: TableTab,
    /// Site view.
    pub site: SiteView,
    /// Sensors table.
    pub sensors: SensorsTable,
    /// Points table.
    pub points: PointsTable,
    /// Solver panel.
    pub solver: SolverPanel,
    /// Image plane.
    pub image: ImagePlaneView,
    /// Accuracy tab.
    pub accuracy: AccuracyView,
}

/// Draws the whole window.
pub fn draw(app: &mut BoresightApp, ui: &mut egui::Ui) {
    let BoresightApp {
        doc,
        selection,
        cache,
        views,
        commands,
        modal,
        import,
        prompt,
        status,
        frame_ms,
        doc_generation,
        ..
    } = app;
    let generation = *doc_generation;
    let blocked = modal.is_some();
    let mut v = ViewCtx {
        doc,
        cache,
        selection,
        commands,
    };
    egui::Panel::top("menu").show(ui, |ui| menu::menu_bar(ui, &mut v));
    views.accuracy.update(ui.ctx(), &v, generation);
    let positioning = views.accuracy.summary(&v, generation);
    egui::Panel::bottom("status").show(ui, |ui| {
        status_bar::status_bar(ui, &v, status, positioning.as_ref(), *frame_ms)
    });
    let table_height = (ui.available_height() * 0.34).clamp(160.0, 420.0);
    egui::Panel::bottom("tables")
        .resizable(true)
        .default_size(table_height)
        .min_size(120.0)
        .show(ui, |ui| {
            ui.horizontal(|ui| {
                ui.selectable_value(&mut views.tab, TableTab::Sensors, "Sensors");
                ui.selectable_value(&mut views.tab, TableTab::Points, "Points");
                ui.selectable_value(&mut views.tab, TableTab::Accuracy, "Accuracy");
            });
            ui.separator();
            match views.tab {
                TableTab::Sensors => views.sensors.ui(ui, &mut v),
                TableTab::Points => views.points.ui(ui, &mut v),
                TableTab::Accuracy => views.accuracy.ui(ui, &mut v, generation),
            }
        });
    egui::Panel::right("solver")
        .resizable(true)
        .default_size(310.0)
        .min_size(250.0)
        .show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| views.solver.ui(ui, &mut v));
        });
    egui::CentralPanel::default().show(ui, |ui| {
        let full = ui.available_size();
        let top_h = (full.y * 0.62).max(160.0);
        let gap = ui.spacing().item_spacing.x;
        let half_w = ((full.x - gap) / 2.0).max(100.0);
        let column = |ui: &mut egui::Ui, size: egui::Vec2, add: &mut dyn FnMut(&mut egui::Ui)| {
            ui.allocate_ui_with_layout(size, egui::Layout::top_down(egui::Align::Min), |ui| {
                ui.set_min_size(size);
                ui.set_max_size(size);
                add(ui);
            });
        };
        ui.horizontal(|ui| {
            column(ui, egui::vec2(half_w, top_h), &mut |ui| {
                views.site.ui(ui, &mut v, views.accuracy.arrows())
            });
            column(ui, egui::vec2(half_w, top_h), &mut |ui| {
                views.image.ui(ui, &mut v)
            });
        });
        let bottom_h = ui.available_height().max(80.0);
        let third_w = ((full.x - 2.0 * gap) / 3.0).max(80.0);
        ui.horizontal(|ui| {
            column(ui, egui::vec2(third_w, bottom_h), &mut |ui| {
                residuals::per_point(ui, &mut v)
            });
            column(ui, egui::vec2(third_w, bottom_h), &mut |ui| {
                residuals::cdf(ui, &mut v)
            });
            column(ui, egui::vec2(third_w, bottom_h), &mut |ui| {
                residuals::cost_history(ui, &mut v)
            });
        });
    });
    if let Some(dialog) = import.as_mut() {
        import_dialog::window(ui.ctx(), dialog, &mut v, blocked);
    }
    if let Some(p) = prompt.as_mut() {
        path_window::show(ui.ctx(), p, &mut v);
    }
    if let Some(m) = modal.as_ref() {
        modal::show(ui.ctx(), m, &mut v);
    }
}
