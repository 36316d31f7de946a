//! The menu bar.

use super::ViewCtx;
use crate::app::{AppCommand, ExportFormat, ImportKind};

/// File, Edit and Help menus.
pub fn menu_bar(ui: &mut egui::Ui, v: &mut ViewCtx<'_>) {
    egui::MenuBar::new().ui(ui, |ui| {
        ui.menu_button("File", |ui| {
            let items = [
                ("New", AppCommand::New),
                ("Open…", AppCommand::OpenDialog),
                ("Open example", AppCommand::OpenExample),
                ("Save", AppCommand::Save),
                ("Save as…", AppCommand::SaveAsDialog),
            ];
            for (label, command) in items {
                if ui.button(label).clicked() {
                    v.commands.push(command);
                    ui.close();
                }
            }
            ui.separator();
            for kind in [ImportKind::Points, ImportKind::Sensors, ImportKind::Samples] {
                if ui.button(format!("Import {}…", kind.title())).clicked() {
                    v.commands.push(AppCommand::ImportDialog(kind));
                    ui.close();
                }
            }
            ui.separator();
            for (label, format) in [
                ("Export sensor configuration (CSV)…", ExportFormat::Csv),
                ("Export sensor configuration (JSON)…", ExportFormat::Json),
            ] {
                if ui.button(label).clicked() {
                    v.commands.push(AppCommand::ExportDialog(format));
                    ui.close();
                }
            }
            ui.separator();
            if ui.button("Quit").clicked() {
                v.commands.push(AppCommand::Quit);
                ui.close();
            }
        });
        ui.menu_button("Edit", |ui| {
            let undo = v.doc.undo_label().map(|l| format!("Undo {l}"));
            if ui
                .add_enabled(
                    undo.is_some(),
                    egui::Button::new(undo.as_deref().unwrap_or("Undo")).shortcut_text("Ctrl+Z"),
                )
                .clicked()
            {
                v.commands.push(AppCommand::Undo);
                ui.close();
            }
            let redo = v.doc.redo_label().map(|l| format!("Redo {l}"));
            if ui
                .add_enabled(
                    redo.is_some(),
                    egui::Button::new(redo.as_deref().unwrap_or("Redo"))
                        .shortcut_text("Ctrl+Shift+Z"),
                )
                .clicked()
            {
                v.commands.push(AppCommand::Redo);
                ui.close();
            }
            ui.separator();
            if ui.button("Add sensor").clicked() {
                v.commands.push(AppCommand::AddSensor);
                ui.close();
            }
            if ui.button("Add point").clicked() {
                v.commands.push(AppCommand::AddPoint);
                ui.close();
            }
            if ui.button("Re-solve all").clicked() {
                v.commands.push(AppCommand::ResolveAll);
                ui.close();
            }
        });
        // Undo/redo also as buttons, where a laptop user looks for them.
        ui.separator();
        let undo_tip = v.doc.undo_label().map(|l| format!("Undo {l} (Ctrl+Z)"));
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
            .map(|l| format!("Redo {l} (Ctrl+Shift+Z)"));
        if ui
            .add_enabled(v.doc.redo_label().is_some(), egui::Button::new("Redo"))
            .on_hover_text(redo_tip.as_deref().unwrap_or("Nothing to redo"))
            .clicked()
        {
            v.commands.push(AppCommand::Redo);
        }
        ui.separator();
        let p = v.doc.project();
        ui.label(
            egui::RichText::new(if p.name.is_empty() {
                "untitled"
            } else {
                &p.name
            })
            .strong(),
        );
        if v.doc.is_dirty() {
            ui.label("(unsaved changes)");
        }
    });
}
