//! The path prompt's window: a path field with the current directory and a file name filled
//! in, the confirm button, "Browse…" (the system dialog, where one can open) and Cancel. What
//! went wrong (no such file, cannot write, the file exists) is said in the window, so the user
//! corrects the path instead of starting over.

use super::ViewCtx;
use crate::app::AppCommand;
use crate::app::{FileActivity, PathPrompt};

/// Shows the prompt over everything; `writing`: the save or export it started, whose progress
/// it shows (its Cancel button then stops that job).
pub fn show(
    ctx: &egui::Context,
    prompt: &mut PathPrompt,
    v: &mut ViewCtx<'_>,
    writing: Option<&FileActivity>,
) {
    egui::Modal::new(egui::Id::unique("boresight-path-prompt")).show(ctx, |ui| {
        ui.set_width(560.0_f32.min(ctx.content_rect().width() - 40.0));
        ui.heading(prompt.purpose.title());
        ui.add_space(4.0);
        let l = ui.label("Path");
        let before = prompt.text.clone();
        // While the file is being written the path stays as it was confirmed.
        let r = ui
            .add_enabled(
                !prompt.busy,
                egui::TextEdit::singleline(&mut prompt.text)
                    .desired_width(f32::INFINITY)
                    .hint_text("/path/to/file"),
            )
            .labelled_by(l.id);
        if prompt.text != before {
            // Another file: "replace" was said of the old one.
            prompt.replace = false;
            prompt.error = None;
        }
        if !prompt.busy && r.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter)) {
            v.commands.push(AppCommand::PromptConfirm);
        }
        ui.weak("Type or paste a path (~/ is your home folder).");
        if let Some(e) = &prompt.error {
            ui.colored_label(ui.visuals().error_fg_color, e);
        }
        if let Some(a) = writing {
            super::file_progress::row(ui, a, v.commands, false);
        } else if prompt.busy {
            ui.horizontal(|ui| {
                super::file_progress::spinner(ui);
                ui.label("Waiting for the solve to finish…");
            });
        }
        ui.add_space(6.0);
        ui.horizontal(|ui| {
            let action = if prompt.replace {
                "Replace"
            } else {
                prompt.purpose.action()
            };
            if ui
                .add_enabled(!prompt.busy, egui::Button::new(action))
                .clicked()
            {
                v.commands.push(AppCommand::PromptConfirm);
            }
            let possible = crate::app::path_prompt::native_dialog_possible();
            if ui
                .add_enabled(
                    possible && !prompt.busy && !prompt.browsing(),
                    egui::Button::new("Browse…"),
                )
                .on_disabled_hover_text(if possible {
                    "The system file dialog is open"
                } else {
                    "No system file dialog on this desktop (no D-Bus session for the desktop \
                     portal): type the path"
                })
                .clicked()
            {
                v.commands.push(AppCommand::PromptBrowse);
            }
            let cancel = ui.button("Cancel").on_hover_text(if prompt.busy {
                "Stop writing: the file stays as it was"
            } else {
                "Close without doing anything"
            });
            if cancel.clicked() {
                v.commands.push(AppCommand::PromptCancel);
            }
            if prompt.browsing() {
                super::file_progress::spinner(ui);
            }
        });
    });
}
