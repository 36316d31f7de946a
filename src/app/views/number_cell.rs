//! A table cell holding one number: drag it to change it, click (or double-click) it to type.
//!
//! Rules, each one a defect users met with egui's plain `DragValue` in a table:
//! - **Looking changes nothing.** Entering the editor and pressing Enter (or clicking away)
//!   without changing the text is not an edit: the stored value keeps its full precision. The
//!   editor shows the value with up to six decimals, not the table's rounded display.
//! - **Typing replaces the value.** The whole text is selected when the editor opens, and again
//!   while the second click of a double-click lands in it, so typing "3" gives 3, never "0.35".
//! - **Bad input says so.** Text that is not a number, or a number outside the allowed range,
//!   keeps the editor open with a red frame and the reason ([`CellEdit::Invalid`]); Escape, or
//!   clicking elsewhere, leaves the value as it was.
//! - Dragging changes the value by `speed` per point of horizontal (or upward) movement,
//!   rounded to the displayed decimals, from the value the drag started at.
//!
//! The cell is named for screen readers and tests by its tooltip (the `label`), in both modes,
//! and takes accesskit "set value" requests like a `DragValue`.

use std::ops::RangeInclusive;

use egui::text::{CCursor, CCursorRange};
use egui::{Sense, TextEdit, Vec2};

/// What the user did with a cell this frame.
#[derive(Debug, Clone, PartialEq)]
pub enum CellEdit {
    /// Nothing.
    None,
    /// Dragged to this value (one gesture: several per drag).
    Dragged(f64),
    /// Typed (or set through accessibility) this value.
    Typed(f64),
    /// The typed text was refused, with the reason.
    Invalid(String),
}

/// Editing state kept in egui's memory while the editor is open.
#[derive(Debug, Clone)]
struct Editing {
    /// The text as typed.
    text: String,
    /// The text the editor opened with (unchanged text is no edit).
    original: String,
    /// Why the last Enter was refused.
    error: Option<String>,
    /// When the editor opened (a second click soon after re-selects everything).
    opened_s: f64,
    /// The editor has been drawn and focused.
    focused: bool,
}

/// A number cell (see the module docs).
pub struct NumberCell<'a> {
    value: f64,
    decimals: usize,
    speed: f64,
    range: RangeInclusive<f64>,
    label: &'a str,
    size: Vec2,
    /// No value was given: the cell shows "auto" (the editor opens empty; drags start from
    /// `value`).
    unknown: bool,
}

/// The text the editor opens with: up to six decimals, trailing zeros dropped.
pub fn edit_text(value: f64) -> String {
    let s = format!("{value:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

/// Reads a typed number: `.` or `,` as decimal mark, an optional unit (`°`, `deg`, `m`).
pub fn parse_number(text: &str) -> Option<f64> {
    let t = text.trim();
    let t = ["°", "deg", "m"]
        .iter()
        .find_map(|u| t.strip_suffix(u))
        .unwrap_or(t)
        .trim();
    let t = t.replace(',', ".").replace('−', "-");
    t.parse::<f64>().ok().filter(|v| v.is_finite())
}

impl<'a> NumberCell<'a> {
    /// A cell showing `value` with `decimals` decimals, named `label`.
    pub fn new(value: f64, decimals: usize, label: &'a str) -> Self {
        Self {
            value,
            decimals,
            speed: 0.01,
            range: f64::NEG_INFINITY..=f64::INFINITY,
            label,
            size: Vec2::new(60.0, 20.0),
            unknown: false,
        }
    }

    /// The value is not known (an empty cell: found automatically): the cell shows "auto",
    /// typing or dragging gives it a value (a drag starts from `value`).
    pub fn unknown(mut self, unknown: bool) -> Self {
        self.unknown = unknown;
        self
    }

    /// Change per point dragged.
    pub fn speed(mut self, speed: f64) -> Self {
        self.speed = speed;
        self
    }

    /// Allowed values (typed values outside are refused; drags stop at the ends).
    pub fn range(mut self, range: RangeInclusive<f64>) -> Self {
        self.range = range;
        self
    }

    /// The cell's size.
    pub fn size(mut self, size: Vec2) -> Self {
        self.size = size;
        self
    }

    fn check(&self, text: &str) -> Result<f64, String> {
        let Some(v) = parse_number(text) else {
            return Err(format!(
                "{}: \"{}\" is not a number",
                self.label,
                text.trim()
            ));
        };
        if !self.range.contains(&v) {
            return Err(format!(
                "{}: {v} is outside {} … {}",
                self.label,
                self.range.start(),
                self.range.end()
            ));
        }
        Ok(v)
    }

    /// Draws the cell; returns its response and what the user did.
    pub fn show(self, ui: &mut egui::Ui) -> (egui::Response, CellEdit) {
        let id = ui.make_persistent_id(("number-cell", self.label));
        let now = ui.input(|i| i.time);
        let editing: Option<Editing> = ui.data(|d| d.get_temp(id));
        match editing {
            Some(state) => self.show_editor(ui, id, state, now),
            None => self.show_value(ui, id, now),
        }
    }

    fn show_value(self, ui: &mut egui::Ui, id: egui::Id, now: f64) -> (egui::Response, CellEdit) {
        let (_, rect) = ui.allocate_space(self.size);
        let response = ui.interact(rect, id, Sense::click_and_drag());
        let text = if self.unknown {
            "auto".to_owned()
        } else {
            format!("{:.d$}", self.value, d = self.decimals)
        };
        if ui.is_rect_visible(rect) {
            let visuals = ui.style().interact(&response);
            ui.painter().rect(
                rect,
                visuals.corner_radius,
                visuals.weak_bg_fill,
                visuals.bg_stroke,
                egui::StrokeKind::Inside,
            );
            let color = if self.unknown {
                ui.visuals().weak_text_color()
            } else {
                visuals.text_color()
            };
            let galley = ui.painter().layout_no_wrap(
                text,
                egui::TextStyle::Button.resolve(ui.style()),
                color,
            );
            let at = egui::pos2(
                rect.right() - 4.0 - galley.size().x,
                rect.center().y - galley.size().y / 2.0,
            );
            ui.painter()
                .with_clip_rect(rect.shrink(1.0))
                .galley(at, galley, visuals.text_color());
        }
        let mut edit = CellEdit::None;
        // Accessibility (and tests): "set value" like a DragValue.
        ui.input(|input| {
            use egui::accesskit::{Action, ActionData};
            for request in input.accesskit_action_requests(id, Action::SetValue) {
                if let Some(ActionData::NumericValue(v)) = request.data
                    && v.is_finite()
                {
                    edit = CellEdit::Typed(v.clamp(*self.range.start(), *self.range.end()));
                }
            }
        });
        let value = self.value;
        if response.clicked() || response.double_clicked() {
            let text = if self.unknown {
                String::new()
            } else {
                edit_text(value)
            };
            ui.data_mut(|d| {
                d.insert_temp(
                    id,
                    Editing {
                        original: text.clone(),
                        text,
                        error: None,
                        opened_s: now,
                        focused: false,
                    },
                )
            });
            ui.ctx().request_repaint();
        } else if response.dragged() {
            let start_id = id.with("drag-start");
            if response.drag_started() {
                ui.data_mut(|d| d.insert_temp(start_id, (value, 0.0_f64)));
            }
            let (start, moved) = ui
                .data(|d| d.get_temp::<(f64, f64)>(start_id))
                .unwrap_or((value, 0.0));
            let delta = response.drag_delta();
            let moved = moved + f64::from(delta.x - delta.y);
            ui.data_mut(|d| d.insert_temp(start_id, (start, moved)));
            let slow = if ui.input(|i| i.modifiers.shift_only()) {
                0.1
            } else {
                1.0
            };
            let target =
                egui::emath::round_to_decimals(start + moved * self.speed * slow, self.decimals)
                    .clamp(*self.range.start(), *self.range.end());
            if target != value && target.is_finite() {
                edit = CellEdit::Dragged(target);
            }
        }
        if response.dragged() || response.hovered() {
            ui.ctx().set_cursor_icon(egui::CursorIcon::ResizeHorizontal);
        }
        let response = response.on_hover_text(self.label);
        response.widget_info(|| egui::WidgetInfo::drag_value(ui.is_enabled(), value));
        (response, edit)
    }

    fn show_editor(
        self,
        ui: &mut egui::Ui,
        id: egui::Id,
        mut state: Editing,
        now: f64,
    ) -> (egui::Response, CellEdit) {
        let edit_id = id.with("editor");
        let frame_color = state.error.as_ref().map(|_| ui.visuals().error_fg_color);
        let mut editor = TextEdit::singleline(&mut state.text)
            .id(edit_id)
            .desired_width(self.size.x - 8.0)
            .align(egui::Align2::RIGHT_CENTER);
        if let Some(c) = frame_color {
            editor = editor.text_color(c);
        }
        let output = ui.allocate_ui(self.size, |ui| editor.show(ui)).inner;
        let mut response = output.response.response.clone();
        if let Some(c) = frame_color {
            ui.painter().rect_stroke(
                response.rect,
                2.0,
                egui::Stroke::new(1.5, c),
                egui::StrokeKind::Outside,
            );
        }
        let select_all = |ui: &egui::Ui, text: &str| {
            let mut s = TextEdit::load_state(ui.ctx(), edit_id).unwrap_or_default();
            s.cursor.set_char_range(Some(CCursorRange::two(
                CCursor::new(0),
                CCursor::new(text.chars().count()),
            )));
            s.store(ui.ctx(), edit_id);
        };
        if !state.focused {
            response.request_focus();
            select_all(ui, &state.text);
            state.focused = true;
            ui.ctx().request_repaint();
        } else if state.text == state.original && now - state.opened_s < 0.6 {
            // The second click of the double-click that opened the editor lands in it and
            // would place the cursor (or select a word): until the user types, or the moment
            // of a double-click has passed, the whole value stays selected.
            select_all(ui, &state.text);
        }
        let enter = ui.input(|i| i.key_pressed(egui::Key::Enter));
        let escape = ui.input(|i| i.key_pressed(egui::Key::Escape));
        let mut edit = CellEdit::None;
        let mut close = false;
        if escape {
            close = true;
        } else if response.lost_focus()
            || (enter && response.has_focus())
            || (state.focused && !response.has_focus() && !response.gained_focus())
        {
            // The last case: the editor lost the keyboard without a "lost focus" event (its
            // row scrolled out of view, focus moved elsewhere): like clicking away.
            if state.text.trim() == state.original.trim() {
                // Looked at, not changed: no edit.
                close = true;
            } else {
                match self.check(&state.text) {
                    Ok(v) => {
                        edit = CellEdit::Typed(v);
                        close = true;
                    }
                    Err(e) if enter => {
                        // Keep the editor open on the bad text, and say why.
                        state.error = Some(e.clone());
                        edit = CellEdit::Invalid(e);
                        response.request_focus();
                    }
                    Err(e) => {
                        // Clicked away from bad text: nothing changes, and the user is told.
                        edit = CellEdit::Invalid(format!("{e}; the value was not changed"));
                        close = true;
                    }
                }
            }
        } else if response.changed() {
            state.error = None;
        }
        // Named like the cell it replaces (screen readers, tests).
        let label = self.label.to_owned();
        ui.ctx()
            .accesskit_node_builder(response.id, |b| b.set_label(label));
        if close {
            ui.data_mut(|d| d.remove::<Editing>(id));
        } else {
            let tip = match &state.error {
                Some(e) => e.clone(),
                None => "Enter to set, Esc to cancel".to_owned(),
            };
            ui.data_mut(|d| d.insert_temp(id, state));
            response = response.on_hover_text(tip);
        }
        (response, edit)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edit_text_keeps_precision_and_trims() {
        assert_eq!(edit_text(-137.270_4), "-137.2704");
        assert_eq!(edit_text(0.5), "0.5");
        assert_eq!(edit_text(2.0), "2");
        assert_eq!(edit_text(-0.0), "0");
    }

    #[test]
    fn numbers_parse_with_comma_and_units() {
        assert_eq!(parse_number(" 3 "), Some(3.0));
        assert_eq!(parse_number("-1,5"), Some(-1.5));
        assert_eq!(parse_number("12.5°"), Some(12.5));
        assert_eq!(parse_number("0.2 m"), Some(0.2));
        assert_eq!(parse_number("−4"), Some(-4.0));
        assert_eq!(parse_number("-13-1307.3"), None);
        assert_eq!(parse_number("nan"), None);
        assert_eq!(parse_number("inf"), None);
        assert_eq!(parse_number(""), None);
    }
}
