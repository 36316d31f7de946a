//! Undo and redo as stacks of inverse edits.
//!
//! Each state of the project has an id; the document is unsaved when the current id differs
//! from the id at the last save, so undoing back to the saved state clears the marker. Edits
//! made during one gesture (a drag of a value) with the same [`MergeKey`] become one undo step.

use super::Edit;

/// Identifies a continuous gesture on one field, e.g. `("sensor", 3, "yaw")`.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct MergeKey(pub String);

#[derive(Debug, Clone)]
struct Entry {
    /// Undoes the step.
    inverse: Edit,
    /// A short description ("edit S1 yaw").
    label: String,
    /// State id before the step.
    before: u64,
    /// State id after the step.
    after: u64,
    /// Open gesture this step may still absorb.
    merge: Option<MergeKey>,
}

/// The undo and redo stacks.
#[derive(Debug, Clone, Default)]
pub struct History {
    undo: Vec<Entry>,
    redo: Vec<Entry>,
    state: u64,
    next_state: u64,
}

impl History {
    /// The id of the current project state.
    pub fn state(&self) -> u64 {
        self.state
    }

    /// Records an applied step given its inverse. With a `merge` key equal to the open gesture
    /// of the last step, the step joins it (its inverse is dropped: the first inverse of the
    /// gesture already restores the state before it) and its label becomes the step's (a
    /// recording's label counts all its samples).
    pub fn push(&mut self, inverse: Edit, label: String, merge: Option<MergeKey>) {
        self.redo.clear();
        self.next_state += 1;
        let after = self.next_state;
        if let (Some(key), Some(last)) = (&merge, self.undo.last_mut())
            && last.merge.as_ref() == Some(key)
            && last.after == self.state
        {
            last.after = after;
            last.label = label;
            self.state = after;
            return;
        }
        self.undo.push(Entry {
            inverse,
            label,
            before: self.state,
            after,
            merge,
        });
        self.state = after;
    }

    /// Ends the open gesture: the next edit starts a new undo step.
    pub fn end_gesture(&mut self) {
        if let Some(last) = self.undo.last_mut() {
            last.merge = None;
        }
    }

    /// The edit that undoes the last step, with its label; call [`History::undone`] after
    /// applying it.
    pub fn undo_edit(&self) -> Option<(&Edit, &str)> {
        self.undo.last().map(|e| (&e.inverse, e.label.as_str()))
    }

    /// The edit that redoes the last undone step.
    pub fn redo_edit(&self) -> Option<(&Edit, &str)> {
        self.redo.last().map(|e| (&e.inverse, e.label.as_str()))
    }

    /// Moves the last step to the redo stack; `redo_inverse` is what re-applies it.
    pub fn undone(&mut self, redo_inverse: Edit) {
        if let Some(mut entry) = self.undo.pop() {
            entry.inverse = redo_inverse;
            entry.merge = None;
            self.state = entry.before;
            self.redo.push(entry);
        }
    }

    /// Moves the last undone step back to the undo stack.
    pub fn redone(&mut self, undo_inverse: Edit) {
        if let Some(mut entry) = self.redo.pop() {
            entry.inverse = undo_inverse;
            self.state = entry.after;
            self.undo.push(entry);
        }
    }

    /// Label of the step Undo would undo.
    pub fn undo_label(&self) -> Option<&str> {
        self.undo.last().map(|e| e.label.as_str())
    }

    /// Label of the step Redo would redo.
    pub fn redo_label(&self) -> Option<&str> {
        self.redo.last().map(|e| e.label.as_str())
    }

    /// Forgets every step (a new project was opened).
    pub fn clear(&mut self) {
        self.undo.clear();
        self.redo.clear();
        self.next_state += 1;
        self.state = self.next_state;
    }
}
