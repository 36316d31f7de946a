//! Table rows whose first columns stay put while the rest scroll sideways (a spreadsheet's
//! frozen columns): on a narrow window the id and status of every row stay readable while the
//! user scrolls to the pose columns.
//!
//! Each row is split at `frozen_w`: the frozen cells are laid out at the row's left edge, the
//! other cells start at `frozen_w − offset` and are clipped to the right part. One horizontal
//! scroll bar under the table ([`FrozenColumns::scroll_bar`]) sets `offset` for every row, so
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

    /// The scroll bar for the scrolled part (`scrolled_w` wide, shown in what is left of the
    /// row after `frozen_w`); it only appears when the columns do not fit.
    pub fn scroll_bar(&mut self, ui: &mut egui::Ui, id: &str, frozen_w: f32, scrolled_w: f32) {
        let visible_w = (ui.available_width() - frozen_w).max(1.0);
        if scrolled_w <= visible_w {
            self.offset = 0.0;
            return;
        }
        ui.horizontal(|ui| {
            ui.add_space(frozen_w);
            let out = egui::ScrollArea::horizontal()
                .id_salt(id)
                .max_width(visible_w)
                .scroll_bar_visibility(egui::scroll_area::ScrollBarVisibility::AlwaysVisible)
                .show(ui, |ui| {
                    ui.allocate_exact_size(Vec2::new(scrolled_w, 1.0), Sense::hover());
                });
            self.offset = out.state.clamped_offset().x;
        });
    }
}
