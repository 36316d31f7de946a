//! A file job's progress row: a bar with the fraction when the total is known (a spinner
//! otherwise), what is being done to which file, and — where the job can be cancelled and no
//! other window owns it — a Cancel button.
//!
//! The spinner here animates at the app's busy repaint (every 50 ms while the worker has work)
//! instead of asking for a repaint every frame as `egui::Spinner` does: a save of a large site
//! does not make the window draw at full rate.

use egui::{Pos2, Shape, Stroke, emath::lerp, vec2};

use crate::app::{AppCommand, FileActivity};

/// Shows `a`; `cancel`: with a Cancel button.
pub fn row(ui: &mut egui::Ui, a: &FileActivity, commands: &mut Vec<AppCommand>, cancel: bool) {
    ui.horizontal(|ui| {
        let text = match (a.fraction, a.progress) {
            (Some(f), (done, total)) => format!(
                "{}: {:.0} % of {}",
                a.what,
                f * 100.0,
                megabytes(total.max(done))
            ),
            (None, _) => format!("{}…", a.what),
        };
        match a.fraction {
            Some(f) => {
                ui.add(
                    egui::ProgressBar::new(f)
                        .desired_width(120.0)
                        .text(format!("{:.0} %", f * 100.0)),
                );
            }
            None => spinner(ui),
        }
        ui.label(text);
        if a.queued > 0 {
            ui.weak(format!("({} more queued)", a.queued));
        }
        if a.cancelling {
            ui.weak("cancelling");
        } else if cancel
            && a.kind.cancellable()
            && ui
                .button("Cancel")
                .on_hover_text(format!("Stop: {} stays as it was", a.file))
                .clicked()
        {
            commands.push(AppCommand::CancelFileJob(a.id));
        }
    });
}

fn megabytes(bytes: u64) -> String {
    if bytes >= 1 << 20 {
        format!("{:.1} MB", bytes as f64 / f64::from(1 << 20))
    } else {
        format!("{:.0} kB", (bytes as f64 / 1024.0).ceil())
    }
}

/// A spinner that does not force repaints (the app repaints every 50 ms while busy).
pub fn spinner(ui: &mut egui::Ui) {
    let size = ui.spacing().interact_size.y;
    let (rect, response) = ui.allocate_exact_size(vec2(size, size), egui::Sense::hover());
    response.widget_info(|| egui::WidgetInfo::new(egui::Role::ProgressIndicator));
    if !ui.is_rect_visible(rect) {
        return;
    }
    let color = ui.visuals().strong_text_color();
    let radius = rect.height() * 0.5 - 2.0;
    let time = ui.input(|i| i.time);
    let start = time * std::f64::consts::TAU;
    let end = start + 240f64.to_radians() * time.sin();
    let n = 16;
    let points: Vec<Pos2> = (0..n)
        .map(|i| {
            let angle = lerp(start..=end, f64::from(i) / f64::from(n));
            let (sin, cos) = angle.sin_cos();
            rect.center() + radius * vec2(cos as f32, sin as f32)
        })
        .collect();
    ui.painter()
        .add(Shape::line(points, Stroke::new(2.5, color)));
}
