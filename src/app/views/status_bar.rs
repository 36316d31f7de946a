//! The status bar: solve summary, the pose set the held-out fixes support, background progress,
//! last message, frame time.
//!
//! The bar wraps onto a second line in a narrow window rather than cutting its text off.

use super::ViewCtx;
use crate::app::FileActivity;
use crate::solve::Status;

/// The file job being done, and whether its Cancel button is in the status bar.
pub type FileRow<'a> = Option<(&'a FileActivity, bool)>;

/// One line at the bottom of the window (two if it does not fit); `file`: see [`FileRow`].
pub fn status_bar(
    ui: &mut egui::Ui,
    v: &mut ViewCtx<'_>,
    message: &str,
    (positioning, file): (Option<&(String, bool)>, FileRow<'_>),
    frame_ms: Option<f32>,
) {
    ui.horizontal_wrapped(|ui| {
        let n = v.doc.project().sensors.len();
        let ok = (0..n)
            .filter(|&i| v.doc.report(i).is_some_and(|r| r.status() == Status::Ok))
            .count();
        let bad = (0..n)
            .filter(|&i| v.doc.report(i).is_some_and(|r| r.status() != Status::Ok))
            .count();
        ui.label(format!("{n} sensors: {ok} ok, {bad} untrustworthy"));
        if let Some(p90) = v.cache.residuals.p90_all_deg {
            ui.separator();
            ui.label(format!("90 % of residuals < {p90:.2}°"));
        }
        if let Some((text, warn)) = positioning {
            ui.separator();
            if *warn {
                ui.colored_label(ui.visuals().warn_fg_color, text);
            } else {
                ui.label(text);
            }
        }
        if let Some((done, total)) = v.doc.live().progress() {
            ui.separator();
            ui.spinner();
            ui.label(format!("aggregating samples: {done}/{total} sensors"));
        }
        if let Some((a, cancel)) = file {
            ui.separator();
            super::file_progress::row(ui, a, v.commands, cancel);
        }
        ui.separator();
        ui.label(message);
        if let Some(ms) = frame_ms {
            ui.separator();
            ui.weak(format!("frame {ms:.1} ms"));
        }
    });
}
