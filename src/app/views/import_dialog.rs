//! The import window: pick a CSV file, see what it holds and what importing it would change —
//! or the error with its file, line and column — before anything changes.

use std::path::PathBuf;

use super::ViewCtx;
use crate::app::ImportDialog;
use crate::app::{AppCommand, FileActivity, ImportKind, ImportMode};
use crate::model::Role;

/// A Browse button for the system file dialog, where a desktop portal can show one (see
/// [`crate::app::path_prompt`]; the app runs it on a thread of its own); the path fields
/// always work.
fn browse_button(ui: &mut egui::Ui, label: &str, browsing: bool) -> bool {
    let possible = crate::app::path_prompt::native_dialog_possible();
    ui.add_enabled(possible && !browsing, egui::Button::new(label))
        .on_disabled_hover_text(
            "No system file dialog on this desktop (no D-Bus session for the desktop portal): \
             type the path",
        )
        .clicked()
}

/// The Recent button: the data files imported lately (by name, the full path on hover); one
/// chosen fills the path field (true: read it).
fn recent_data_menu(ui: &mut egui::Ui, dialog: &mut ImportDialog, v: &mut ViewCtx<'_>) -> bool {
    let recent = v.recent_data;
    let mut chosen = false;
    ui.add_enabled_ui(!recent.paths().is_empty(), |ui| {
        ui.menu_button("Recent", |ui| {
            if let Some(path) = super::menu::recent_entries(ui, recent) {
                dialog.path_text = path.display().to_string();
                chosen = true;
            }
            ui.separator();
            if ui.button("Clear recent data files").clicked() {
                v.commands.push(AppCommand::ClearRecent { data: true });
                ui.close();
            }
        })
        .response
        .on_hover_text("Data files imported lately")
        .on_disabled_hover_text("No data file imported yet");
    });
    chosen
}

/// Shows the window (disabled while a modal is open); `reading`: the read of its file, whose
/// progress it shows (its Cancel button then stops the read).
pub fn window(
    ctx: &egui::Context,
    dialog: &mut ImportDialog,
    v: &mut ViewCtx<'_>,
    blocked: bool,
    reading: Option<&FileActivity>,
) {
    let mut open = true;
    egui::Window::new("Import CSV")
        .open(&mut open)
        .collapsible(false)
        .default_width(560.0)
        .show(ctx, |ui| {
            ui.add_enabled_ui(!blocked, |ui| body(ui, dialog, v, reading));
        });
    if !open {
        v.commands.push(AppCommand::CancelImport);
    }
}

fn body(
    ui: &mut egui::Ui,
    dialog: &mut ImportDialog,
    v: &mut ViewCtx<'_>,
    reading: Option<&FileActivity>,
) {
    let mut reread = false;
    ui.horizontal_wrapped(|ui| {
        ui.label("File holds:");
        for kind in ImportKind::ALL {
            reread |= ui
                .radio_value(&mut dialog.kind, kind, kind.title())
                .changed();
        }
    });
    ui.horizontal(|ui| {
        let l = ui.label("CSV file");
        let r = ui
            .add(egui::TextEdit::singleline(&mut dialog.path_text).desired_width(330.0))
            .labelled_by(l.id);
        reread |= r.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
        if browse_button(ui, "Browse…", dialog.browsing) {
            v.commands.push(AppCommand::ImportBrowse { visits: false });
        }
        reread |= recent_data_menu(ui, dialog, v);
    });
    if dialog.kind.takes_visits() {
        ui.horizontal(|ui| {
            let file = if dialog.kind == ImportKind::Tdoa {
                "tdoa.csv"
            } else {
                "aoa.csv"
            };
            let l = ui.label(format!("visits.csv (if {file} has no point column)"));
            let r = ui
                .add(egui::TextEdit::singleline(&mut dialog.visits_text).desired_width(220.0))
                .labelled_by(l.id);
            reread |= r.lost_focus();
            if browse_button(ui, "Browse visits…", dialog.browsing) {
                v.commands.push(AppCommand::ImportBrowse { visits: true });
            }
        });
    }
    let vendor_log = dialog
        .preview
        .as_ref()
        .and_then(|p| p.vendor_format)
        .filter(|_| dialog.kind == ImportKind::Samples);
    if let Some(format) = vendor_log {
        // The command line's --tag and --at-point.
        ui.weak(format!(
            "A {}: its angles are mapped to the sensor frame as docs/file-formats.md says.",
            format.name()
        ));
        ui.horizontal(|ui| {
            let l = ui.label("Tag");
            let r = ui
                .add(
                    egui::TextEdit::singleline(&mut dialog.tag_text)
                        .desired_width(150.0)
                        .hint_text("the log's only tag"),
                )
                .labelled_by(l.id)
                .on_hover_text("The tag whose angles to read (a log may hold several)");
            reread |= r.lost_focus();
            let l = ui.label("All at point");
            let r = ui
                .add(
                    egui::TextEdit::singleline(&mut dialog.at_point_text)
                        .desired_width(110.0)
                        .hint_text("by visits"),
                )
                .labelled_by(l.id)
                .on_hover_text(
                    "Every sample was recorded with the tag at this point (a Silicon Labs \
                     capture has no times, so it needs one); empty: visits.csv assigns them",
                );
            reread |= r.lost_focus();
        });
    }
    if dialog.kind == ImportKind::Points {
        ui.horizontal(|ui| {
            ui.label("Roles:");
            reread |= ui
                .radio_value(&mut dialog.role, None, "as in the file")
                .changed();
            reread |= ui
                .radio_value(&mut dialog.role, Some(Role::Calibration), "all calibration")
                .changed();
            reread |= ui
                .radio_value(&mut dialog.role, Some(Role::Test), "all test")
                .on_hover_text(
                    "A walk recorded to check the calibration: its points only evaluate \
                     positioning accuracy (Accuracy tab)",
                )
                .changed();
        });
    }
    if dialog.kind == ImportKind::Tdoa {
        ui.weak(
            "point,sensor,reference,tdoa[,time]: tdoa in seconds (or tdoa_m in metres), the \
             arrival at sensor minus the arrival at reference. Calibrates positions and cable \
             offsets (and tag positions that were not surveyed).",
        );
    }
    if dialog.kind == ImportKind::Mesh {
        ui.weak(
            "azimuth_true,elevation_true,azimuth,elevation[,sensor] in degrees, several rows \
             per node. The map is named after the file (a map of that name is replaced) and \
             used by every sensor, or by the sensors of its sensor column.",
        );
    }
    ui.horizontal(|ui| {
        if dialog.kind != ImportKind::Mesh {
            let merge = match dialog.kind {
                ImportKind::Samples | ImportKind::Tdoa => "Add to the samples there",
                _ => "Merge by id (update and add)",
            };
            reread |= ui
                .radio_value(&mut dialog.mode, ImportMode::Merge, merge)
                .changed();
            reread |= ui
                .radio_value(&mut dialog.mode, ImportMode::Replace, "Replace all")
                .changed();
        }
        if ui.button("Preview").clicked() {
            reread = true;
        }
    });
    ui.separator();
    if let Some(note) = &dialog.note {
        ui.colored_label(ui.visuals().warn_fg_color, note);
    }
    if dialog.reading {
        match reading {
            Some(a) => super::file_progress::row(ui, a, v.commands, false),
            None => {
                ui.horizontal(|ui| {
                    super::file_progress::spinner(ui);
                    ui.label(format!("Reading {}…", dialog.path_text.trim()));
                });
            }
        }
    } else if let Some(preview) = &dialog.preview {
        ui.label(egui::RichText::new(format!("{}:", preview.path.display())).strong());
        egui::ScrollArea::horizontal()
            .id_salt("import-head")
            .show(ui, |ui| {
                for line in &preview.head {
                    ui.monospace(line);
                }
            });
        ui.separator();
        match &preview.outcome {
            Ok(_) => {
                for s in &preview.summary {
                    ui.label(format!("• {s}"));
                }
            }
            Err(e) => {
                ui.colored_label(ui.visuals().error_fg_color, format!("Cannot import: {e}"));
                ui.label("Nothing has changed.");
            }
        }
        for w in &preview.warnings {
            ui.colored_label(ui.visuals().warn_fg_color, format!("warning: {w}"));
        }
    } else if dialog.note.is_none() {
        ui.weak("Choose a file, then Preview: nothing changes until you press Import.");
    }
    ui.separator();
    ui.horizontal(|ui| {
        let ok = !dialog.reading && dialog.preview.as_ref().is_some_and(|p| p.outcome.is_ok());
        if ui.add_enabled(ok, egui::Button::new("Import")).clicked() {
            v.commands.push(AppCommand::ConfirmImport);
        }
        // While the file is read, Cancel stops the read (nothing changes); else it closes.
        let stop = dialog.job.filter(|_| dialog.reading);
        let hover = if stop.is_some() {
            "Stop reading: nothing changes"
        } else {
            "Close without importing"
        };
        if ui.button("Cancel").on_hover_text(hover).clicked() {
            v.commands.push(match stop {
                Some(id) => AppCommand::CancelFileJob(id),
                None => AppCommand::CancelImport,
            });
        }
    });
    if reread && !dialog.path_text.trim().is_empty() {
        v.commands.push(AppCommand::PreviewImport {
            kind: dialog.kind,
            path: PathBuf::from(dialog.path_text.trim()),
        });
    }
}
