//! Editing a project live: edits with inverses, undo/redo, and the live solve.
//!
//! The desktop app is a thin layer over this module: every user action becomes an [`Edit`]
//! applied to a [`Document`] in one place. [`Edit::apply`] validates and returns the inverse
//! edit, which [`History`] keeps for undo (consecutive edits of one gesture, such as dragging a
//! yaw value, merge into one step). [`LiveSolve`] then recomputes only what the edit touched:
//! a rough-pose edit re-solves one sensor (~10 µs), a moved point updates the observations of
//! the sensors that see it and re-solves them, and an aggregation change re-aggregates the
//! samples — on a worker thread when that would take more than a few milliseconds.
//! [`Recorder`] turns a live capture at a point into edits of the same kind.

mod document;
mod edit;
mod history;
mod live;
mod recorder;

pub use document::Document;
pub use edit::{Change, Edit, EditError};
pub use history::{History, MergeKey};
pub use live::{DEFAULT_BACKGROUND_SAMPLES, LiveSolve, Notify};
pub use recorder::{
    Connection, FLUSH_INTERVAL, FeedCounts, RATE_WINDOW, RecordError, Recorder, Recording,
    SensorFeed,
};
