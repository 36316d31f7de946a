//! What the file worker is doing, as the views show it: the kind of job, its file, its
//! [`Progress`] and whether it can be cancelled; and what a job is given to report with.

use std::sync::{Arc, Condvar, Mutex};

use crate::io::Progress;

/// What a file job does (decides where its progress shows and whether it can be cancelled).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JobKind {
    /// Reading a project file.
    Open,
    /// Writing a project file.
    Save,
    /// Reading a CSV file to import (preview or import).
    Import,
    /// Writing the sensor configuration.
    Export,
    /// Writing the recovery file.
    Autosave,
    /// Small work shown nowhere (deleting a file, looking for recovery files, a pose file).
    Other,
}

impl JobKind {
    /// True when the user can cancel it (the recovery file is always written whole).
    pub fn cancellable(self) -> bool {
        matches!(self, Self::Open | Self::Save | Self::Import | Self::Export)
    }
}

/// One job's progress, copied out for a frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FileActivity {
    /// The job (for [`super::AppCommand::CancelFileJob`]).
    pub id: u64,
    /// What it does.
    pub kind: JobKind,
    /// "Saving site.ron".
    pub what: String,
    /// The file's name.
    pub file: String,
    /// `(done, total)`, total 0 when not known.
    pub progress: (u64, u64),
    /// The fraction done, when the total is known.
    pub fraction: Option<f32>,
    /// Cancel was pressed; it stops at its next check.
    pub cancelling: bool,
    /// Jobs waiting behind it.
    pub queued: usize,
}

/// Holds jobs at their start while closed (tests); open, it costs one uncontended lock.
#[derive(Debug, Clone, Default)]
pub struct Gate(Arc<(Mutex<bool>, Condvar)>);

impl Gate {
    /// Jobs wait at [`JobCtx::begin`] from now on.
    pub fn hold(&self) {
        if let Ok(mut held) = self.0.0.lock() {
            *held = true;
        }
    }

    /// Waiting jobs go on.
    pub fn release(&self) {
        if let Ok(mut held) = self.0.0.lock() {
            *held = false;
        }
        self.0.1.notify_all();
    }

    fn pass(&self) {
        let Ok(mut held) = self.0.0.lock() else {
            return;
        };
        while *held {
            match self.0.1.wait(held) {
                Ok(h) => held = h,
                Err(_) => return,
            }
        }
    }
}

/// What a file job is given: its progress (to report on and to check for Cancel).
#[derive(Debug, Clone)]
pub struct JobCtx {
    progress: Progress,
    gate: Gate,
}

impl JobCtx {
    /// A job's context.
    pub fn new(progress: Progress, gate: Gate) -> Self {
        Self { progress, gate }
    }

    /// The job's progress: pass it to the `_with` readers and writers.
    pub fn progress(&self) -> &Progress {
        &self.progress
    }

    /// Says how much work there is (bytes; 0 when not known) as the job starts; a held
    /// worker (tests) waits here.
    pub fn begin(&self, total: u64) {
        if total > 0 {
            self.progress.set_total(total);
        }
        self.gate.pass();
    }

    /// True once Cancel was pressed.
    pub fn cancelled(&self) -> bool {
        self.progress.is_cancelled()
    }
}
