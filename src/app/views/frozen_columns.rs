//! Table rows whose first columns stay put while the rest scroll sideways (a spreadsheet's
//! frozen columns): on a narrow window the id and status of every row stay readable while the
//! user scrolls to the pose columns.
//!
//! Each row is split at `frozen_w`: the frozen cells are laid out at the row's left edge, the
//! other cells start at `frozen_w − offset` and are clipped to the right part. One horizontal
//! scroll bar under the table ([`FrozenColumns::body`]) sets `offset` for every row, so
//! the header and all rows scroll together.

use egui::{Rect, Sense, UiBuilder, Vec2, pos2, vec2};

/// The horizontal scroll state of one table.
#[derive(Debug, Default, Clone)]
pub struct FrozenColumns {
    /// How far the scrolled part is moved left (points).
    offset: f32,
}

impl FrozenColumns {
    /// Draws one row (or the header): `frozen` at the left edge, `scrolled` in the clipped part.
    pub fn row(
        &self,
        ui: &mut egui::Ui,
        frozen_w: f32,
        scrolled_w: f32,
        height: f32,
        frozen: impl FnOnce(&mut egui::Ui),
        scrolled: impl FnOnce(&mut egui::Ui),
    ) {
        let width = ui.available_width().max(frozen_w);
        let (rect, _) = ui.allocate_exact_size(vec2(width, height), Sense::hover());
        let layout = egui::Layout::left_to_right(egui::Align::Center);
        let frozen_rect = Rect::from_min_size(rect.min, vec2(frozen_w, height));
        let mut left = ui.new_child(UiBuilder::new().max_rect(frozen_rect).layout(layout));
        left.set_clip_rect(frozen_rect.intersect(ui.clip_rect()));
        frozen(&mut left);
        let visible = Rect::from_min_max(pos2(rect.min.x + frozen_w, rect.min.y), rect.max);
        let start = pos2(visible.min.x - self.offset, rect.min.y);
        let mut right = ui.new_child(
            UiBuilder::new()
                .max_rect(Rect::from_min_size(start, vec2(scrolled_w, height)))
                .layout(layout),
        );
        right.set_clip_rect(visible.intersect(ui.clip_rect()));
        scrolled(&mut right);
    }

    /// Lays the table body out in the rest of `ui`: `rows` in the space above, and under it,
    /// when the columns do not fit, the one scroll bar that moves the scrolled part of every
    /// row (`scrolled_w` wide, shown right of `frozen_w`).
    pub fn body(
        &mut self,
        ui: &mut egui::Ui,
        id: &str,
        frozen_w: f32,
        scrolled_w: f32,
        rows: impl FnOnce(&mut egui::Ui, &FrozenColumns),
    ) {
        let full = ui.available_rect_before_wrap();
        let visible_w = (full.width() - frozen_w).max(1.0);
        let needs_bar = scrolled_w > visible_w;
        if !needs_bar {
            self.offset = 0.0;
        }
        let bar_h = if needs_bar { 14.0 } else { 0.0 };
        let rows_rect = Rect::from_min_max(
            full.min,
            pos2(full.max.x, (full.max.y - bar_h).max(full.min.y)),
        );
        let mut rows_ui = ui.new_child(
            UiBuilder::new()
                .max_rect(rows_rect)
                .layout(egui::Layout::top_down(egui::Align::Min)),
        );
        rows_ui.shrink_clip_rect(rows_rect);
        rows(&mut rows_ui, self);
        if needs_bar {
            let bar_rect =
                Rect::from_min_max(pos2(full.min.x + frozen_w, full.max.y - bar_h), full.max);
            let mut bar_ui = ui.new_child(UiBuilder::new().max_rect(bar_rect));
            // A solid bar, always drawn: it is the only way to the hidden columns.
            bar_ui.spacing_mut().scroll = egui::style::ScrollStyle::solid();
            let out = egui::ScrollArea::horizontal()
                .id_salt(id)
                .auto_shrink([false, true])
                .scroll_bar_visibility(egui::scroll_area::ScrollBarVisibility::AlwaysVisible)
                .show(&mut bar_ui, |ui| {
                    ui.allocate_exact_size(Vec2::new(scrolled_w, 1.0), Sense::hover());
                });
            self.offset = out.state.clamped_offset().x;
        }
        ui.allocate_rect(full, Sense::hover());
    }
}
