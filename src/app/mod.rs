//! The desktop app (feature `gui`): eframe/egui over [`crate::session`].
//!
//! The app owns one [`crate::session::Document`]; panels are small structs that own only their
//! view state (scroll positions, the plan/elevation switch) and turn what the user does into
//! [`AppCommand`]s, which [`BoresightApp::apply`] carries out in one place — edits go through
//! the document, so every one of them can be undone and re-solves what it touched. Plots borrow
//! geometry precomputed once per change ([`PlotCache`]), not per frame.
//!
//! File actions take paths ([`BoresightApp::open_path`], [`BoresightApp::save_to`],
//! [`BoresightApp::preview_import`], [`BoresightApp::export_to`]); the menu items only ask a
//! native dialog (rfd) for the path, so tests and scripts drive the same code without dialogs.

mod boresight_app;
mod command;
mod files;
mod plot_cache;
mod recovery;
mod selection;
pub mod shortcuts;
mod style;
mod views;

use std::path::PathBuf;

pub use boresight_app::{AppOptions, BoresightApp, ImportDialog, Modal, Pending};
pub use command::AppCommand;
pub use files::{ExportFormat, ImportKind, ImportMode, ImportPreview};
pub use plot_cache::PlotCache;
pub use recovery::Recovery;
pub use selection::Selection;
pub use shortcuts::UiCommand;
pub use views::{HelpWindows, TableTab};

use crate::io::load_project;
use crate::session::Document;

/// The smallest window the layout is made for (px): every panel, header and plot fits.
pub const MIN_WINDOW_SIZE: [f32; 2] = [1024.0, 600.0];

/// Runs the app: on `path`, or on the embedded example. Returns the process exit code (2 if
/// the project cannot be read or no window can be opened).
pub fn run(path: Option<PathBuf>) -> u8 {
    let document = match &path {
        Some(p) => match load_project(p) {
            Ok(project) => Document::new(project, Some(p.clone())),
            Err(e) => {
                eprintln!("boresight: {e}");
                return 2;
            }
        },
        None => match crate::sim::example_project() {
            Ok(project) => Document::new(project, None),
            Err(e) => {
                eprintln!("boresight: the embedded example does not load: {e}");
                return 2;
            }
        },
    };
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size([1366.0, 768.0])
            .with_min_inner_size(MIN_WINDOW_SIZE)
            .with_drag_and_drop(true)
            .with_title("Boresight"),
        ..Default::default()
    };
    let app_options = AppOptions::from_env();
    let result = eframe::run_native(
        "Boresight",
        options,
        Box::new(move |cc| {
            Ok(Box::new(BoresightApp::new(
                &cc.egui_ctx,
                document,
                app_options,
            )))
        }),
    );
    match result {
        Ok(()) => 0,
        Err(e) => {
            eprintln!(
                "boresight: cannot open a window ({e}); the command line works without one: boresight calibrate --help"
            );
            2
        }
    }
}
