//! The views. Each is a small struct holding only its own view state; it reads the document
//! and the plot cache and pushes [`AppCommand`]s.
//!
//! Layout: menu bar on top, status bar at the bottom, the sensors/points tables above it, the
//! solver panel on the right, and in the middle the site view and the image plane over the
//! residual plots.
//!
//! It works from 1024 × 600 up (the window's minimum): headers wrap, the status bar wraps, the
//! tables panel keeps one height whatever tab it shows (its contents scroll inside it, they
//! never resize it), the solver panel is resizable between a minimum that fits its controls and
//! 40 % of the window, and the plots share what is left.

mod accuracy;
mod capture_window;
mod correction_view;
mod file_progress;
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
pub use capture_window::CaptureWindow;
pub use correction_view::CorrectionView;
pub use image_plane::ImagePlaneView;
pub use menu::HelpWindows;
pub use points_table::PointsTable;
pub use sensors_table::{SensorSort, SensorsTable};
pub use site_view::{SiteProjection, SiteView};
pub use solver_panel::SolverPanel;

/// The Calibration choice as the solver panel names it.
pub(crate) fn adjustment_title(kind: crate::model::Adjustment) -> &'static str {
    use crate::model::Adjustment as A;
    match kind {
        A::Auto => "auto",
        A::PerSensor => "per sensor",
        A::Tdoa => "TDOA (pseudorange)",
        A::CableOffsets => "cable offsets",
        A::Hybrid => "hybrid",
        A::Joint => "joint",
    }
}

/// One line on what a (resolved) calibration does.
pub(crate) fn adjustment_explained(kind: crate::model::Adjustment) -> &'static str {
    use crate::model::Adjustment as A;
    match kind {
        A::Auto => "chosen from the data",
        A::PerSensor => "each sensor's pose from its own AOA at surveyed points",
        A::Tdoa => {
            "TDOA alone: sensor positions, cable offsets and tag positions; orientations as given"
        }
        A::CableOffsets => "cable offsets from TDOA at surveyed points; positions held",
        A::Hybrid => {
            "TDOA gives positions and cable offsets, AOA the orientations, then one joint adjustment"
        }
        A::Joint => {
            "one joint adjustment of every AOA and TDOA term: poses, offsets, tag positions"
        }
    }
}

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
    /// "Initialise all automatically" at work: (sensors computed, sensors to compute).
    pub initialising: Option<(usize, usize)>,
    /// Project files opened or saved lately (File > Open recent).
    pub recent: &'a super::RecentFiles,
    /// Data files imported lately (the import window's Recent).
    pub recent_data: &'a super::RecentFiles,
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
    /// The correction map view (in the image plane's place when shown).
    pub correction: CorrectionView,
    /// The upper right shows the correction map instead of the image plane.
    pub show_correction: bool,
    /// Accuracy tab.
    pub accuracy: AccuracyView,
    /// The Help windows.
    pub help: HelpWindows,
    /// The lower right shows the cost per step even when there are TDOA residuals.
    pub show_cost: bool,
    /// The live capture window.
    pub capture: CaptureWindow,
}

/// The solver panel's minimum width (px): narrow enough for a 1024-px window (its maximum is
/// 40 % of the window).
pub const SOLVER_PANEL_MIN_PX: f32 = 240.0;
/// The solver panel's default width (px).
pub const SOLVER_PANEL_DEFAULT_PX: f32 = 300.0;

/// Draws the whole window.
pub fn draw(app: &mut BoresightApp, ui: &mut egui::Ui) {
    let initialising = app.initialisation_progress();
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
        jobs,
        capture,
        recent,
        recent_data,
        ..
    } = app;
    let generation = *doc_generation;
    let blocked = modal.is_some();
    // The file job the user sees, shown with its Cancel in one place: the window that waits
    // for it (the opening window, the path prompt, the import window), else the status bar.
    let activity = jobs.activity();
    let shown_elsewhere = activity.as_ref().is_some_and(|a| {
        (matches!(modal, Some(super::Modal::Busy(_))) && a.kind == super::JobKind::Open)
            || prompt.as_ref().is_some_and(|p| p.job == Some(a.id))
            || import.as_ref().is_some_and(|d| d.job == Some(a.id))
    });
    let mut v = ViewCtx {
        doc,
        cache,
        selection,
        commands,
        initialising,
        recent,
        recent_data,
    };
    egui::Panel::top("menu").show(ui, |ui| menu::menu_bar(ui, &mut v, &mut views.help));
    views.accuracy.update(ui.ctx(), &v, generation);
    let positioning = views.accuracy.summary(&v, generation);
    egui::Panel::bottom("status").show(ui, |ui| {
        let file = activity.as_ref().map(|a| (a, !shown_elsewhere));
        status_bar::status_bar(ui, &mut v, status, (positioning.as_ref(), file), *frame_ms)
    });
    let window_h = ui.available_height();
    let table_height = (window_h * 0.32).clamp(150.0, 420.0);
    egui::Panel::bottom("tables")
        .resizable(true)
        .default_size(table_height)
        .size_range(120.0..=(window_h * 0.6).max(160.0))
        .show(ui, |ui| {
            ui.horizontal(|ui| {
                ui.selectable_value(&mut views.tab, TableTab::Sensors, "Sensors");
                ui.selectable_value(&mut views.tab, TableTab::Points, "Points");
                ui.selectable_value(&mut views.tab, TableTab::Accuracy, "Accuracy");
            });
            ui.separator();
            // The tab's contents get exactly the rest of the panel: a tab that needs more
            // scrolls (or is clipped), it never makes the panel taller, so the panel keeps one
            // height across the tabs.
            let rect = ui.available_rect_before_wrap();
            let mut content = ui.new_child(
                egui::UiBuilder::new()
                    .max_rect(rect)
                    .layout(egui::Layout::top_down(egui::Align::Min)),
            );
            content.shrink_clip_rect(rect);
            match views.tab {
                TableTab::Sensors => views.sensors.ui(&mut content, &mut v),
                TableTab::Points => views.points.ui(&mut content, &mut v),
                TableTab::Accuracy => {
                    egui::ScrollArea::vertical()
                        .id_salt("accuracy-scroll")
                        .auto_shrink([false, false])
                        .show(&mut content, |ui| views.accuracy.ui(ui, &mut v, generation));
                }
            }
            ui.allocate_rect(rect, egui::Sense::hover());
        });
    let window_w = ui.available_width();
    egui::Panel::right("solver")
        .resizable(true)
        .default_size(SOLVER_PANEL_DEFAULT_PX)
        .size_range(SOLVER_PANEL_MIN_PX..=(window_w * 0.4).max(SOLVER_PANEL_MIN_PX + 60.0))
        .show(ui, |ui| {
            egui::ScrollArea::vertical()
                .auto_shrink([false, false])
                .show(ui, |ui| views.solver.ui(ui, &mut v));
        });
    egui::CentralPanel::default().show(ui, |ui| {
        let full = ui.available_size();
        let gap = ui.spacing().item_spacing;
        // The upper plots get 64 %, the residual row the rest (at least enough for a header
        // and a readable plot).
        let bottom_min = 110.0_f32.min(full.y * 0.4);
        let top_h = (full.y * 0.64).min(full.y - bottom_min - gap.y).max(120.0);
        let half_w = ((full.x - gap.x) / 2.0).max(100.0);
        let column = |ui: &mut egui::Ui, size: egui::Vec2, add: &mut dyn FnMut(&mut egui::Ui)| {
            ui.allocate_ui_with_layout(size, egui::Layout::top_down(egui::Align::Min), |ui| {
                ui.set_min_size(size);
                ui.set_max_size(size);
                ui.shrink_clip_rect(egui::Rect::from_min_size(ui.max_rect().min, size));
                add(ui);
            });
        };
        views.site.sync_project(generation);
        ui.horizontal(|ui| {
            column(ui, egui::vec2(half_w, top_h), &mut |ui| {
                views.site.ui(ui, &mut v, views.accuracy.arrows())
            });
            column(ui, egui::vec2(half_w, top_h), &mut |ui| {
                if views.show_correction {
                    let mut back = false;
                    views.correction.ui(ui, &mut v, &mut back);
                    views.show_correction &= !back;
                } else {
                    views.show_correction |= views.image.ui(ui, &mut v);
                }
            });
        });
        let bottom_h = ui.available_height().max(0.0);
        let third_w = ((full.x - 2.0 * gap.x) / 3.0).max(80.0);
        ui.horizontal(|ui| {
            column(ui, egui::vec2(third_w, bottom_h), &mut |ui| {
                residuals::per_point(ui, &mut v)
            });
            column(ui, egui::vec2(third_w, bottom_h), &mut |ui| {
                residuals::cdf(ui, &mut v)
            });
            column(ui, egui::vec2(third_w, bottom_h), &mut |ui| {
                // With TDOA in the site adjustment, its residuals share this place.
                if v.cache.tdoa.is_some() {
                    ui.horizontal(|ui| {
                        ui.selectable_value(&mut views.show_cost, false, "TDOA residuals");
                        ui.selectable_value(&mut views.show_cost, true, "Cost per step");
                    });
                    if !views.show_cost {
                        residuals::tdoa(ui, &mut v);
                        return;
                    }
                }
                residuals::cost_history(ui, &mut v)
            });
        });
    });
    menu::help_windows(ui.ctx(), &mut views.help);
    if views.capture.open {
        capture_window::window(ui.ctx(), &mut views.capture, capture, &mut v);
    }
    let of = |id: Option<u64>| activity.as_ref().filter(|a| Some(a.id) == id);
    if let Some(dialog) = import.as_mut() {
        let reading = of(dialog.job);
        import_dialog::window(ui.ctx(), dialog, &mut v, blocked, reading);
    }
    if let Some(p) = prompt.as_mut() {
        let writing = of(p.job);
        path_window::show(ui.ctx(), p, &mut v, writing);
    }
    if let Some(m) = modal.as_ref() {
        let opening = activity.as_ref().filter(|a| a.kind == super::JobKind::Open);
        modal::show(ui.ctx(), m, &mut v, opening);
    }
}

/// Where the views drew things in the last frame (layout tests, scripted demos).
impl BoresightApp {
    /// The site view's plot bounds in the last frame: (min, max) in metres.
    pub fn site_view_bounds(&self) -> Option<([f64; 2], [f64; 2])> {
        self.views.site.bounds()
    }

    /// The site view's plot rectangle in the last frame.
    pub fn site_view_frame(&self) -> Option<egui::Rect> {
        self.views.site.frame()
    }

    /// The labels the site view drew in the last frame, with their screen rectangles.
    pub fn site_view_labels(&self) -> &[(String, egui::Rect)] {
        self.views.site.labels_drawn()
    }

    /// Fits the site view to the whole site (as its Fit button does).
    pub fn fit_site_view(&mut self) {
        self.views.site.fit();
    }

    /// Switches the site view between plan and elevation.
    pub fn set_site_elevation(&mut self, elevation: bool) {
        self.views.site.projection = if elevation {
            site_view::SiteProjection::Elevation
        } else {
            site_view::SiteProjection::Plan
        };
    }

    /// The image plane's plot rectangle in the last frame.
    pub fn image_plane_frame(&self) -> Option<egui::Rect> {
        self.views.image.frame()
    }

    /// Shows the correction map view (true) or the image plane (false) in the upper right.
    pub fn show_correction_view(&mut self, show: bool) {
        self.views.show_correction = show;
    }

    /// Whether the upper right shows the correction map view.
    pub fn correction_view_shown(&self) -> bool {
        self.views.show_correction
    }

    /// The correction view's plot rectangle in the last frame.
    pub fn correction_view_frame(&self) -> Option<egui::Rect> {
        self.views.correction.frame()
    }

    /// Shows the cost per step (true) or the TDOA residuals (false, when there are any) in
    /// the lower right.
    pub fn show_cost_history(&mut self, show: bool) {
        self.views.show_cost = show;
    }

    /// Which tab the bottom panel shows.
    pub fn set_table_tab(&mut self, tab: TableTab) {
        self.views.tab = tab;
    }

    /// The Help windows that are open.
    pub fn help_windows(&self) -> HelpWindows {
        self.views.help
    }
}
