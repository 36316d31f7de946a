//! File work off the UI thread: opening, saving, autosave, export, import previews, pose files
//! and the recovery file all run on one worker thread, in the order they were asked for (so
//! two writes of one file never race, and a recovery file is never cleared before the write
//! it follows). The UI thread hands over owned snapshots (a project clone, the solved poses)
//! and picks up [`JobDone`] results at the start of each frame.

use std::path::PathBuf;
use std::sync::mpsc::{Receiver, Sender, channel};

use crate::io::IoError;
use crate::model::Project;

use super::ImportPreview;
use super::Pending;
use super::recovery::Recovered;

/// A finished piece of file work.
#[derive(Debug)]
pub enum JobDone {
    /// A project file was read.
    Opened {
        /// The document generation it was asked in (a result for a document since replaced is
        /// not applied).
        generation: u64,
        /// The file.
        path: PathBuf,
        /// The project, or why not.
        result: Result<Project, IoError>,
    },
    /// A project was written.
    Saved {
        /// The document generation it was asked in.
        generation: u64,
        /// The file.
        path: PathBuf,
        /// The document state that was written.
        state: u64,
        /// What to do next once saved (the unsaved-changes question).
        then: Option<Pending>,
        /// Done, or why not.
        result: Result<(), SaveError>,
    },
    /// The recovery file was written.
    Autosaved {
        /// The document generation it was asked in.
        generation: u64,
        /// The document state written.
        state: u64,
        /// Done, or why not.
        result: Result<(), IoError>,
    },
    /// The sensor configuration was written.
    Exported {
        /// The file.
        path: PathBuf,
        /// Done, or why not.
        result: Result<(), SaveError>,
    },
    /// An import file was read and its preview worked out.
    Previewed {
        /// The document generation and state it was made against.
        against: (u64, u64),
        /// Carry it out once read (the import window's Import button).
        confirm: bool,
        /// Open the import window for it (a dropped file).
        open_window: bool,
        /// The preview.
        preview: Box<ImportPreview>,
    },
    /// A dropped CSV file had no known header.
    UnknownCsv(PathBuf),
    /// A pose file to compare was read.
    PoseFile {
        /// The file.
        path: PathBuf,
        /// Its pose-set name, or why it cannot be compared.
        result: Result<String, IoError>,
    },
    /// The recovery file left by the last session (`None`: there is none).
    RecoveryRead(Option<Result<Recovered, String>>),
    /// Nothing to report (a recovery file deleted).
    Nothing,
    /// A job failed unexpectedly (a bug): what it was doing.
    Crashed(String),
}

/// Why a save did not happen.
#[derive(Debug)]
pub enum SaveError {
    /// The file exists and replacing it was not confirmed (Save as).
    Exists,
    /// Reading or writing failed.
    Io(IoError),
}

type Job = Box<dyn FnOnce() -> JobDone + Send>;

/// The worker and what it is doing.
pub struct FileJobs {
    jobs: Option<Sender<(String, Job)>>,
    done: Receiver<JobDone>,
    done_tx: Sender<JobDone>,
    /// Descriptions of the jobs not yet finished, oldest first.
    running: Vec<String>,
}

impl std::fmt::Debug for FileJobs {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FileJobs")
            .field("running", &self.running)
            .finish()
    }
}

impl Default for FileJobs {
    fn default() -> Self {
        Self::new()
    }
}

impl FileJobs {
    /// A worker thread waiting for jobs.
    pub fn new() -> Self {
        let (tx, rx) = channel::<(String, Job)>();
        let (done_tx, done) = channel();
        let results = done_tx.clone();
        let spawned = std::thread::Builder::new()
            .name("boresight-files".into())
            .spawn(move || {
                for (what, job) in rx {
                    // A job that panics (a bug) is reported, and the worker goes on: the UI
                    // never waits for a result that cannot come.
                    let done = std::panic::catch_unwind(std::panic::AssertUnwindSafe(job))
                        .unwrap_or(JobDone::Crashed(what));
                    if results.send(done).is_err() {
                        break;
                    }
                }
            });
        Self {
            jobs: spawned.ok().map(|_| tx),
            done,
            done_tx,
            running: Vec::new(),
        }
    }

    /// Queues `job`, described for the status bar as `what` ("Saving site.ron").
    pub fn spawn(
        &mut self,
        what: impl Into<String>,
        job: impl FnOnce() -> JobDone + Send + 'static,
    ) {
        let what = what.into();
        self.running.push(what.clone());
        let job: Job = Box::new(job);
        let sent = match &self.jobs {
            Some(tx) => tx.send((what, job)).map_err(|e| e.0.1),
            None => Err(job),
        };
        // No worker (it could not start): do the work here rather than lose it.
        if let Err(job) = sent {
            let _ = self.done_tx.send(job());
        }
    }

    /// Results that have arrived.
    pub fn poll(&mut self) -> Vec<JobDone> {
        let out: Vec<JobDone> = self.done.try_iter().collect();
        self.retire(out.len());
        out
    }

    /// Waits for every queued job and returns their results (tests, exit).
    pub fn wait(&mut self) -> Vec<JobDone> {
        let mut out = Vec::new();
        while self.running.len() > out.len() {
            match self.done.recv() {
                Ok(d) => out.push(d),
                Err(_) => break,
            }
        }
        self.retire(out.len());
        out
    }

    fn retire(&mut self, n: usize) {
        let n = n.min(self.running.len());
        self.running.drain(..n);
    }

    /// What the worker is doing, if anything.
    pub fn busy(&self) -> Option<&str> {
        self.running.first().map(String::as_str)
    }
}
