//! The menu bar (File, Edit, Help) and the Help windows (About, Keyboard shortcuts).
//!
//! Menu labels and shortcut texts come from the one command table ([`UiCommand`]), so the menus,
//! the shortcuts window and the keys the app reacts to always agree.

use super::ViewCtx;
use crate::app::shortcuts::UiCommand;
use crate::app::{AppCommand, ExportFormat, ImportKind};

/// Which Help windows are open (view state).
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct HelpWindows {
    /// Help > About.
    pub about: bool,
    /// Help > Keyboard shortcuts.
    pub shortcuts: bool,
}

/// A menu button for `command`, labelled and with its shortcut from the table.
fn command_button(
    ui: &mut egui::Ui,
    v: &mut ViewCtx<'_>,
    command: UiCommand,
    label: Option<&str>,
    enabled: bool,
) {
    let mut button = egui::Button::new(label.unwrap_or(command.label()));
    if let Some(text) = command.shortcut_label(ui.ctx()) {
        button = button.shortcut_text(text);
    }
    if ui.add_enabled(enabled, button).clicked() {
        v.commands.push(command.app_command());
        ui.close();
    }
}

/// The entries of a recent-files menu: each file by name (the full path on hover), one no
/// longer there greyed with a hover saying so; the one clicked (the menu then closes).
pub(super) fn recent_entries(
    ui: &mut egui::Ui,
    recent: &crate::app::RecentFiles,
) -> Option<std::path::PathBuf> {
    let mut chosen = None;
    for (path, label) in recent.labelled() {
        let gone = recent.is_missing(path);
        let shown = path.display().to_string();
        let r = ui
            .add_enabled(!gone, egui::Button::new(label))
            .on_hover_text(&shown)
            .on_disabled_hover_text(format!("{shown} is no longer there"));
        if r.clicked() {
            chosen = Some(path.to_path_buf());
            ui.close();
        }
    }
    chosen
}

/// File > Open recent: the recent project files by name (the full path on hover), those no
/// longer there greyed, and Clear recent. Opening one asks about unsaved changes first, as
/// File > Open does.
fn recent_menu(ui: &mut egui::Ui, v: &mut ViewCtx<'_>) {
    let recent = v.recent;
    if recent.paths().is_empty() {
        ui.add_enabled(false, egui::Button::new("No recent files"));
    }
    if let Some(path) = recent_entries(ui, recent) {
        v.commands.push(AppCommand::Open(path));
    }
    ui.separator();
    if ui
        .add_enabled(
            !recent.paths().is_empty(),
            egui::Button::new("Clear recent"),
        )
        .clicked()
    {
        v.commands.push(AppCommand::ClearRecent { data: false });
        ui.close();
    }
}

/// File, Edit and Help menus.
pub fn menu_bar(ui: &mut egui::Ui, v: &mut ViewCtx<'_>, help: &mut HelpWindows) {
    egui::MenuBar::new().ui(ui, |ui| {
        ui.menu_button("File", |ui| {
            for command in [UiCommand::New, UiCommand::Open] {
                command_button(ui, v, command, None, true);
            }
            ui.menu_button("Open recent", |ui| recent_menu(ui, v));
            for command in [UiCommand::OpenExample, UiCommand::Save, UiCommand::SaveAs] {
                command_button(ui, v, command, None, true);
            }
            ui.separator();
            for kind in ImportKind::ALL {
                if ui.button(format!("Import {}…", kind.title())).clicked() {
                    v.commands.push(AppCommand::ImportDialog(kind));
                    ui.close();
                }
            }
            command_button(ui, v, UiCommand::LiveCapture, None, true);
            ui.separator();
            for (label, format) in [
                ("Export sensor configuration (CSV)…", ExportFormat::Csv),
                ("Export sensor configuration (JSON)…", ExportFormat::Json),
                (
                    "Export Silicon Labs positioning config (ok poses)…",
                    ExportFormat::Silabs,
                ),
                ("Export report (HTML)…", ExportFormat::Report),
            ] {
                if ui.button(label).clicked() {
                    v.commands.push(AppCommand::ExportDialog(format));
                    ui.close();
                }
            }
            ui.separator();
            command_button(ui, v, UiCommand::Quit, None, true);
        });
        ui.menu_button("Edit", |ui| {
            let undo = v.doc.undo_label().map(|l| format!("Undo {l}"));
            command_button(ui, v, UiCommand::Undo, undo.as_deref(), undo.is_some());
            let redo = v.doc.redo_label().map(|l| format!("Redo {l}"));
            command_button(ui, v, UiCommand::Redo, redo.as_deref(), redo.is_some());
            ui.separator();
            if ui.button("Add sensor").clicked() {
                v.commands.push(AppCommand::AddSensor);
                ui.close();
            }
            if ui.button("Add point").clicked() {
                v.commands.push(AppCommand::AddPoint);
                ui.close();
            }
            command_button(ui, v, UiCommand::ResolveAll, None, true);
            let selected = v.selection.sensor().is_some();
            command_button(ui, v, UiCommand::InitialiseSelected, None, selected);
            let any = !v.doc.project().sensors.is_empty();
            command_button(ui, v, UiCommand::InitialiseAll, None, any);
        });
        ui.menu_button("Help", |ui| {
            if ui.button("Keyboard shortcuts").clicked() {
                help.shortcuts = true;
                ui.close();
            }
            if ui.button("About Boresight").clicked() {
                help.about = true;
                ui.close();
            }
        });
        // Undo/redo also as buttons, where a laptop user looks for them.
        ui.separator();
        let ctx = ui.ctx().clone();
        let key = |c: UiCommand| c.shortcut_label(&ctx).unwrap_or_default();
        let undo_tip = v
            .doc
            .undo_label()
            .map(|l| format!("Undo {l} ({})", key(UiCommand::Undo)));
        if ui
            .add_enabled(v.doc.undo_label().is_some(), egui::Button::new("Undo"))
            .on_hover_text(undo_tip.as_deref().unwrap_or("Nothing to undo"))
            .clicked()
        {
            v.commands.push(AppCommand::Undo);
        }
        let redo_tip = v
            .doc
            .redo_label()
            .map(|l| format!("Redo {l} ({})", UiCommand::Redo.all_shortcuts_label(&ctx)));
        if ui
            .add_enabled(v.doc.redo_label().is_some(), egui::Button::new("Redo"))
            .on_hover_text(redo_tip.as_deref().unwrap_or("Nothing to redo"))
            .clicked()
        {
            v.commands.push(AppCommand::Redo);
        }
        ui.separator();
        let p = v.doc.project();
        let name = if p.name.is_empty() {
            "untitled"
        } else {
            &p.name
        };
        // A long project name must not push the bar out of a small window.
        ui.add(egui::Label::new(egui::RichText::new(name).strong()).truncate());
        if v.doc.is_dirty() {
            ui.label("(unsaved changes)");
        }
    });
}

/// The Help windows that are open.
pub fn help_windows(ctx: &egui::Context, help: &mut HelpWindows) {
    egui::Window::new("Keyboard shortcuts")
        .open(&mut help.shortcuts)
        .collapsible(false)
        .resizable(false)
        .show(ctx, |ui| {
            egui::Grid::new("shortcuts")
                .num_columns(3)
                .striped(true)
                .show(ui, |ui| {
                    for command in UiCommand::ALL {
                        if command.shortcuts().is_empty() {
                            continue;
                        }
                        ui.strong(command.all_shortcuts_label(ctx));
                        ui.label(command.label());
                        ui.weak(command.description());
                        ui.end_row();
                    }
                });
            ui.separator();
            ui.weak(
                "In the site view: drag to pan, Ctrl + scroll (or pinch) to zoom, double-click \
                 or Fit to see the whole site, click to select, drag the selected sensor to \
                 move its rough pose. Shortcuts do not act while a text field has the keyboard.",
            );
        });
    let centre = ctx.content_rect().center();
    egui::Window::new("About Boresight")
        .open(&mut help.about)
        .pivot(egui::Align2::CENTER_CENTER)
        .default_pos(centre)
        .collapsible(false)
        .resizable(false)
        .default_width(420.0)
        .show(ctx, |ui| {
            ui.heading(format!("Boresight {}", env!("CARGO_PKG_VERSION")));
            ui.label(
                "Boresight calibrates angle-of-arrival sensors (UWB, BLE AoA): from the angles \
                 the sensors measured while a tag stood at a few surveyed points, it computes \
                 each sensor's full pose — x, y, z, yaw, pitch, roll — starting from the rough \
                 poses typed in, and says how far each number can be trusted.",
            );
            ui.add_space(4.0);
            ui.label(
                "The method is the flexible calibration of T. Koskinen, \"UWB in 3D indoor \
                 positioning and base station calibration\", MSc thesis, University of Vaasa, \
                 2010 (chapter 5.2), made statistically efficient and honest about its \
                 uncertainty.",
            );
            ui.add_space(4.0);
            ui.weak("The command line does the same without a window: boresight calibrate --help");
        });
}
