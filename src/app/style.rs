//! Colours and formatting shared by the views.

use egui::Color32;

use crate::solve::Status;

/// Solved poses, measured points.
pub const SOLVED: Color32 = Color32::from_rgb(0x2a, 0x9d, 0xe8);
/// Rough poses (ghost).
pub const ROUGH: Color32 = Color32::from_rgba_premultiplied(0x80, 0x80, 0x80, 0xa0);
/// Calibration points.
pub const CALIBRATION: Color32 = Color32::from_rgb(0xe8, 0x8a, 0x1a);
/// Test points.
pub const TEST: Color32 = Color32::from_rgb(0xb0, 0x5c, 0xe0);
/// Test points, second series (elevation residual bars).
pub const TEST_LIGHT: Color32 = Color32::from_rgb(0xd8, 0xa8, 0xf0);
/// Predicted points, residual vectors.
pub const PREDICTED: Color32 = Color32::from_rgb(0xe0, 0x40, 0x40);
/// The selection highlight.
pub const SELECTED: Color32 = Color32::from_rgb(0xff, 0xd0, 0x20);
/// Raw sample clouds.
pub const SAMPLES: Color32 = Color32::from_rgba_premultiplied(0x50, 0x90, 0xc0, 0x40);

/// Badge colour of a status.
pub fn status_color(status: Status) -> Color32 {
    match status {
        Status::Ok => Color32::from_rgb(0x30, 0xa0, 0x50),
        _ => Color32::from_rgb(0xd0, 0x40, 0x30),
    }
}

/// Badge text of a status, in words ("NOT OK: too few points"); tooltips give the
/// CONVENTIONS word ([`Status::name`]).
pub fn status_badge(status: Status) -> String {
    match status {
        Status::Ok => "ok".into(),
        other => format!("NOT OK: {}", other.words()),
    }
}

/// The plots' legend: small text on a translucent box in `corner`.
pub fn legend(corner: egui_plot::Corner) -> egui_plot::Legend {
    egui_plot::Legend::default()
        .text_style(egui::TextStyle::Small)
        .background_alpha(0.55)
        .position(corner)
}
