//! Modal windows: messages, the unsaved-changes question, the recovery offer.

use super::ViewCtx;
use crate::app::Pending;
use crate::app::{AppCommand, FileActivity, Modal};

/// Shows `modal` over everything; `opening`: the project file being read, whose progress and
/// Cancel the opening window shows.
pub fn show(
    ctx: &egui::Context,
    modal: &Modal,
    v: &mut ViewCtx<'_>,
    opening: Option<&FileActivity>,
) {
    egui::Modal::new(egui::Id::unique("boresight-modal")).show(ctx, |ui| {
        ui.set_max_width(520.0);
        match modal {
            Modal::Message { title, text } => {
                ui.heading(title);
                ui.label(text);
                ui.add_space(8.0);
                if ui.button("OK").clicked() {
                    v.commands.push(AppCommand::DismissMessage);
                }
            }
            Modal::Unsaved(pending) => {
                let what = match pending {
                    Pending::New => "starting a new project",
                    Pending::OpenExample => "opening the example",
                    Pending::Open(_) | Pending::OpenDialog => "opening another project",
                    Pending::Quit => "closing",
                };
                ui.heading("Unsaved changes");
                ui.label(format!(
                    "{} has unsaved changes. Save them before {what}?",
                    v.doc.project().name
                ));
                ui.add_space(8.0);
                ui.horizontal(|ui| {
                    if ui.button("Save").clicked() {
                        v.commands.push(AppCommand::ConfirmSave);
                    }
                    if ui.button("Discard changes").clicked() {
                        v.commands.push(AppCommand::ConfirmDiscard);
                    }
                    if ui.button("Cancel").clicked() {
                        v.commands.push(AppCommand::ConfirmCancel);
                    }
                });
            }
            Modal::Busy(text) => match opening {
                Some(a) => {
                    ui.label(text);
                    super::file_progress::row(ui, a, v.commands, true);
                    ui.weak("Cancel leaves the open project as it is.");
                }
                None => {
                    ui.horizontal(|ui| {
                        super::file_progress::spinner(ui);
                        ui.label(text);
                    });
                }
            },
            Modal::Recovery { name, path, age } => {
                ui.heading("Recover unsaved work?");
                let file = path
                    .as_ref()
                    .map(|p| format!(" ({})", p.display()))
                    .unwrap_or_default();
                ui.label(format!(
                    "Boresight did not close cleanly. Unsaved work on {name}{file} was kept {age}."
                ));
                ui.add_space(8.0);
                ui.horizontal(|ui| {
                    if ui.button("Restore").clicked() {
                        v.commands.push(AppCommand::RestoreRecovery);
                    }
                    if ui.button("Discard").clicked() {
                        v.commands.push(AppCommand::DiscardRecovery);
                    }
                });
            }
        }
    });
}
