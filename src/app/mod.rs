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

mod allocator;
mod auto_init;
mod boresight_app;
mod command;
mod dialogs;
mod file_activity;
mod file_jobs;
mod files;
mod frame_log;
mod live_capture;
mod path_prompt;
mod plot_cache;
mod recent;
mod recovery;
mod selection;
mod settings;
pub mod shortcuts;
mod style;
mod views;

use std::path::PathBuf;

pub use boresight_app::{AppOptions, BoresightApp};
pub use command::AppCommand;
pub use dialogs::{ImportDialog, Modal, Pending};
pub use file_activity::{FileActivity, JobKind};
pub use files::{ExportFormat, ImportKind, ImportMode, ImportPreview};
pub use frame_log::{FrameLog, FrameTime};
pub use live_capture::{CaptureCommand, LiveCapture};
pub use path_prompt::{PathPrompt, PathPurpose};
pub use plot_cache::PlotCache;
pub use recent::RecentFiles;
pub use recovery::Recovery;
pub use selection::Selection;
pub use settings::AppSettings;
pub use shortcuts::UiCommand;
pub use views::{HelpWindows, SensorSort, SiteProjection, TableTab};

use crate::io::load_project;
use crate::session::Document;

/// Project files up to this size are read before the window opens (a fraction of a second);
/// larger ones on the file worker with the window showing that it is opening.
const READ_BEFORE_WINDOW_BYTES: u64 = 4 << 20;

/// The app id: the settings folder's name (`~/.local/share/boresight` on Linux) and the
/// window's class on Linux desktops.
pub const APP_ID: &str = "boresight";

/// The smallest window the layout is made for (px): every panel, header and plot fits.
pub const MIN_WINDOW_SIZE: [f32; 2] = [1024.0, 600.0];

/// Runs the app: on `path`, or on the embedded example; `frame_log`: write the frame times
/// there at exit ([`FrameLog`]). Returns the process exit code (2 if the project cannot be
/// read or no window can be opened).
pub fn run(
    path: Option<PathBuf>,
    frame_log: Option<PathBuf>,
    capture: Option<crate::capture::CaptureSource>,
) -> u8 {
    // A small project file is read here, before any window, so a bad one is reported on the
    // terminal (exit 2) at once. A large one (a site of millions of samples takes seconds) is
    // read on the app's file worker once the window is up, which says that it is opening; a
    // file that is not there at all is said at once, without a window.
    let (document, open) = match &path {
        Some(p) => {
            let size = match std::fs::metadata(p) {
                Ok(m) if m.is_file() => m.len(),
                _ => {
                    eprintln!("boresight: {}: no such file", p.display());
                    return 2;
                }
            };
            if size <= READ_BEFORE_WINDOW_BYTES {
                match load_project(p) {
                    Ok(project) => (Document::new(project, Some(p.clone())), None),
                    Err(e) => {
                        eprintln!("boresight: {e}");
                        return 2;
                    }
                }
            } else {
                let name = p
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default();
                let placeholder = crate::model::Project {
                    name,
                    ..Default::default()
                };
                (Document::new(placeholder, None), Some(p.clone()))
            }
        }
        None => match crate::sim::example_project() {
            Ok(project) => (Document::new(project, None), None),
            Err(e) => {
                eprintln!("boresight: the embedded example does not load: {e}");
                return 2;
            }
        },
    };
    // The settings (recent files, view choices, window size, panel sizes) are eframe's
    // storage of app id "boresight", or the file $BORESIGHT_SETTINGS (docs/file-formats.md,
    // "Settings of the app").
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_app_id(APP_ID)
            .with_inner_size([1366.0, 768.0])
            .with_min_inner_size(MIN_WINDOW_SIZE)
            .with_drag_and_drop(true)
            .with_title("Boresight"),
        persistence_path: std::env::var_os("BORESIGHT_SETTINGS")
            .filter(|v| !v.is_empty())
            .map(PathBuf::from),
        ..Default::default()
    };
    let app_options = AppOptions {
        frame_log,
        capture,
        ..AppOptions::from_env()
    };
    let result = eframe::run_native(
        "Boresight",
        options,
        Box::new(move |cc| {
            let mut app = BoresightApp::new(&cc.egui_ctx, document, app_options);
            app.restore_settings(cc.storage);
            if let Some(p) = open {
                app.open_path(&cc.egui_ctx, &p);
            }
            Ok(Box::new(app))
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
