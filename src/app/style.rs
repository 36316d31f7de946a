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

/// Raw samples where a correction map corrected them (faint grey, under the corrected ones).
pub const RAW_SAMPLES: Color32 = Color32::from_rgba_premultiplied(0x70, 0x70, 0x70, 0x38);
/// Correction vectors of a correction map.
pub const CORRECTION: Color32 = Color32::from_rgb(0x20, 0x80, 0xd0);
/// The in-situ (radial) correction's arrows.
pub const IN_SITU: Color32 = Color32::from_rgb(0xd0, 0x30, 0x90);
/// Nodes of a correction map.
pub const MESH_NODE: Color32 = Color32::from_rgb(0x30, 0x30, 0x30);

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

/// How a series is drawn, for its legend entry.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Swatch {
    /// A filled circle.
    Dot,
    /// A hollow circle (estimated positions).
    Ring,
    /// A small filled circle (sample clouds).
    SmallDot,
    /// A filled square.
    Square,
    /// A filled diamond.
    Diamond,
    /// An × cross.
    Cross,
    /// A + cross.
    Plus,
    /// A six-armed star.
    Asterisk,
    /// A solid line.
    Line,
    /// A dashed line.
    Dashed,
    /// An arrow.
    Arrow,
    /// A bar.
    Bar,
    /// Coloured text (labels drawn in this colour).
    Text,
}

/// One series in a legend row.
#[derive(Debug, Clone, PartialEq)]
pub struct LegendEntry {
    /// The series name, as shown.
    pub name: String,
    /// Its colour.
    pub color: Color32,
    /// Its marker.
    pub swatch: Swatch,
}

impl LegendEntry {
    /// An entry.
    pub fn new(name: impl Into<String>, color: Color32, swatch: Swatch) -> Self {
        Self {
            name: name.into(),
            color,
            swatch,
        }
    }
}

/// A legend as its own wrapped rows of (marker, name), rows as tight as their small text (see
/// [`legend_entries`]).
pub fn legend_row(ui: &mut egui::Ui, entries: &[LegendEntry]) {
    ui.scope(|ui| {
        ui.spacing_mut().interact_size.y = ui.text_style_height(&egui::TextStyle::Small) + 1.0;
        ui.spacing_mut().item_spacing.y = 1.0;
        ui.horizontal_wrapped(|ui| legend_entries(ui, entries));
    });
}

/// A legend as entries of (marker, name) in the current wrapping row (a header above a plot),
/// so it never covers data; each entry is drawn with its series' colour and marker and its
/// marker and name always stay on one line.
pub fn legend_entries(ui: &mut egui::Ui, entries: &[LegendEntry]) {
    let font = egui::TextStyle::Small.resolve(ui.style());
    let text_color = ui.visuals().text_color();
    for e in entries {
        // One widget per entry, so a wrap never separates a marker from its name.
        let galley = ui
            .painter()
            .layout_no_wrap(e.name.clone(), font.clone(), text_color);
        let h = galley.size().y.max(10.0);
        let size = egui::vec2(SWATCH_W + 3.0 + galley.size().x + 4.0, h);
        let (rect, response) = ui.allocate_exact_size(size, egui::Sense::hover());
        response.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Label, true, e.name.clone()));
        let swatch = egui::Rect::from_min_size(rect.min, egui::vec2(SWATCH_W, h));
        paint_swatch(ui.painter(), swatch, e.color, e.swatch);
        ui.painter().galley(
            egui::pos2(swatch.right() + 3.0, rect.top()),
            galley,
            text_color,
        );
    }
}

const SWATCH_W: f32 = 16.0;

fn paint_swatch(p: &egui::Painter, rect: egui::Rect, color: Color32, swatch: Swatch) {
    use egui::{Pos2, Stroke, pos2, vec2};
    let c = rect.center();
    let r = 4.0;
    let stroke = Stroke::new(1.5, color);
    let left = pos2(rect.left() + 1.0, c.y);
    let right = pos2(rect.right() - 1.0, c.y);
    match swatch {
        Swatch::Dot => {
            p.circle_filled(c, r - 0.5, color);
        }
        Swatch::Ring => {
            p.circle_stroke(c, r - 0.5, egui::Stroke::new(1.5, color));
        }
        Swatch::SmallDot => {
            // Sample clouds are faint: draw a few dots, as the cloud looks.
            let solid = color.to_opaque();
            for d in [vec2(-4.0, 1.5), vec2(0.0, -2.0), vec2(3.5, 2.0)] {
                p.circle_filled(c + d, 1.3, solid);
            }
        }
        Swatch::Square => {
            p.rect_filled(egui::Rect::from_center_size(c, vec2(7.0, 7.0)), 0.0, color);
        }
        Swatch::Diamond => {
            let pts: Vec<Pos2> = [vec2(0.0, -r), vec2(r, 0.0), vec2(0.0, r), vec2(-r, 0.0)]
                .iter()
                .map(|d| c + *d)
                .collect();
            p.add(egui::Shape::convex_polygon(pts, color, Stroke::NONE));
        }
        Swatch::Cross => {
            p.line_segment([c + vec2(-r, -r), c + vec2(r, r)], stroke);
            p.line_segment([c + vec2(-r, r), c + vec2(r, -r)], stroke);
        }
        Swatch::Plus => {
            p.line_segment([c + vec2(-r, 0.0), c + vec2(r, 0.0)], stroke);
            p.line_segment([c + vec2(0.0, -r), c + vec2(0.0, r)], stroke);
        }
        Swatch::Asterisk => {
            for k in 0..3 {
                let a = std::f32::consts::PI * k as f32 / 3.0 + std::f32::consts::FRAC_PI_2;
                let d = vec2(a.cos(), a.sin()) * r;
                p.line_segment([c - d, c + d], stroke);
            }
        }
        Swatch::Line => {
            p.line_segment([left, right], stroke);
        }
        Swatch::Dashed => {
            p.add(egui::Shape::dashed_line(&[left, right], stroke, 3.0, 2.0));
        }
        Swatch::Arrow => {
            p.arrow(left, right - left, stroke);
        }
        Swatch::Bar => {
            p.rect_filled(
                egui::Rect::from_min_max(pos2(c.x - 3.0, c.y - r), pos2(c.x + 3.0, c.y + r)),
                0.0,
                color,
            );
        }
        Swatch::Text => {
            p.text(
                c,
                egui::Align2::CENTER_CENTER,
                "Id",
                egui::FontId::proportional(10.0),
                color,
            );
        }
    }
}

/// A legend inside a plot: small text on a translucent box in `corner` (only where the plot
/// has no data there, as in a CDF's lower right).
pub fn legend(corner: egui_plot::Corner) -> egui_plot::Legend {
    egui_plot::Legend::default()
        .text_style(egui::TextStyle::Small)
        .background_alpha(0.55)
        .position(corner)
}

/// Greedy label placement: a label goes where it overlaps no label placed before it. Screen
/// rectangles are bucketed in a coarse grid, so a 6 000-point site costs a few lookups per label.
pub struct LabelPlacer {
    frame: egui::Rect,
    placed: Vec<egui::Rect>,
    grid: std::collections::HashMap<(i32, i32), Vec<usize>>,
}

const LABEL_CELL_PX: f32 = 48.0;

impl LabelPlacer {
    /// A placer for labels inside `frame` (screen coordinates).
    pub fn new(frame: egui::Rect) -> Self {
        Self {
            frame,
            placed: Vec::new(),
            grid: std::collections::HashMap::new(),
        }
    }

    fn cells(rect: egui::Rect) -> impl Iterator<Item = (i32, i32)> {
        let c = |v: f32| (v / LABEL_CELL_PX).floor() as i32;
        let (x0, x1, y0, y1) = (c(rect.min.x), c(rect.max.x), c(rect.min.y), c(rect.max.y));
        (x0..=x1).flat_map(move |x| (y0..=y1).map(move |y| (x, y)))
    }

    /// Places `rect` if it is on screen and free; returns whether it was placed.
    pub fn place(&mut self, rect: egui::Rect, force: bool) -> bool {
        if !rect.is_finite() || !self.frame.intersects(rect) {
            return false;
        }
        let free = Self::cells(rect).all(|cell| {
            self.grid
                .get(&cell)
                .is_none_or(|ids| ids.iter().all(|&k| !self.placed[k].intersects(rect)))
        });
        if !(free || force) {
            return false;
        }
        let k = self.placed.len();
        self.placed.push(rect);
        for cell in Self::cells(rect) {
            self.grid.entry(cell).or_default().push(k);
        }
        true
    }
}

/// The screen rectangle of a label of `chars` characters anchored at `at`.
pub fn label_rect(
    at: egui::Pos2,
    chars: usize,
    glyph: egui::Vec2,
    anchor: egui::Align2,
) -> egui::Rect {
    let size = egui::vec2(glyph.x * chars as f32, glyph.y);
    anchor.anchor_size(at, size)
}
