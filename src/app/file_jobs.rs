//! File work off the UI thread: opening, saving, autosave, export, import previews, pose files
//! and the recovery file all run on one worker thread, in the order they were asked for (so
//! two writes of one file never race, and a recovery file is never cleared before the write
//! it follows). The UI thread hands over owned snapshots (a project clone, the solved poses)
//! and picks up [`JobDone`] results at the start of each frame.

use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, Sender, channel};

use crate::io::{IoError, Progress};
use crate::model::Project;

use super::file_activity::{FileActivity, Gate, JobCtx, JobKind};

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
        /// The read was cancelled (the preview says nothing then).
        cancelled: bool,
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
    /// The recent files that no longer exist (projects, data files).
    RecentChecked {
        /// Project files gone.
        projects: Vec<PathBuf>,
        /// Data files gone.
        data: Vec<PathBuf>,
    },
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

/// A job not yet finished.
#[derive(Debug)]
struct Running {
    id: u64,
    kind: JobKind,
    /// "Saving site.ron".
    what: String,
    /// The file's name, for the progress row.
    file: String,
    progress: Progress,
}

/// The worker and what it is doing.
pub struct FileJobs {
    jobs: Option<Sender<(String, Job)>>,
    done: Receiver<JobDone>,
    done_tx: Sender<JobDone>,
    /// The jobs not yet finished, oldest first (the worker does them in this order).
    running: Vec<Running>,
    next_id: u64,
    gate: Gate,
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
            next_id: 1,
            gate: Gate::default(),
        }
    }

    /// Queues a small `job` (deleting a file, looking for recovery files) described as `what`;
    /// it shows no progress row.
    pub fn spawn(
        &mut self,
        what: impl Into<String>,
        job: impl FnOnce() -> JobDone + Send + 'static,
    ) {
        self.spawn_tracked(JobKind::Other, what, Path::new(""), move |_| job());
    }

    /// Queues `job` of `kind` on `file`, described as `what` ("Saving site.ron"), with a
    /// [`Progress`] of its own (in the [`JobCtx`] it is given) that the views show and Cancel
    /// cancels. Returns the job's id.
    pub fn spawn_tracked(
        &mut self,
        kind: JobKind,
        what: impl Into<String>,
        file: &Path,
        job: impl FnOnce(&JobCtx) -> JobDone + Send + 'static,
    ) -> u64 {
        let what = what.into();
        let id = self.next_id;
        self.next_id += 1;
        let progress = Progress::new();
        let ctx = JobCtx::new(progress.clone(), self.gate.clone());
        self.running.push(Running {
            id,
            kind,
            what: what.clone(),
            file: file
                .file_name()
                .map(|f| f.to_string_lossy().into_owned())
                .unwrap_or_else(|| file.display().to_string()),
            progress,
        });
        let job: Job = Box::new(move || job(&ctx));
        let sent = match &self.jobs {
            Some(tx) => tx.send((what, job)).map_err(|e| e.0.1),
            None => Err(job),
        };
        // No worker (it could not start): do the work here rather than lose it.
        if let Err(job) = sent {
            let _ = self.done_tx.send(job());
        }
        id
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
        self.running.first().map(|r| r.what.as_str())
    }

    /// True while a job the user sees (not [`JobKind::Other`]) is queued or running.
    pub fn busy_shown(&self) -> bool {
        self.running.iter().any(|r| r.kind != JobKind::Other)
    }

    /// True while a job of `kind` is queued or running.
    pub fn has(&self, kind: JobKind) -> bool {
        self.running.iter().any(|r| r.kind == kind)
    }

    /// Asks job `id` to stop (it says "cancelled" when it does); false if it is not running or
    /// cannot be cancelled.
    pub fn cancel(&mut self, id: u64) -> bool {
        match self.running.iter().find(|r| r.id == id) {
            Some(r) if r.kind.cancellable() => {
                r.progress.cancel();
                true
            }
            _ => false,
        }
    }

    /// The oldest job the user should see (the one the worker is on, or next), with how many
    /// more wait behind it.
    pub fn activity(&self) -> Option<FileActivity> {
        let mut shown = self.running.iter().filter(|r| r.kind != JobKind::Other);
        let first = shown.next()?;
        Some(FileActivity {
            id: first.id,
            kind: first.kind,
            what: first.what.clone(),
            file: first.file.clone(),
            progress: first.progress.get(),
            fraction: first.progress.fraction(),
            cancelling: first.progress.is_cancelled(),
            queued: shown.count(),
        })
    }

    /// Holds every job at its start ([`JobCtx::begin`]) until [`FileJobs::release`] (tests:
    /// to see a job's progress row and cancel it while it runs).
    pub fn hold(&self) {
        self.gate.hold();
    }

    /// Lets held jobs go on.
    pub fn release(&self) {
        self.gate.release();
    }
}

impl Drop for FileJobs {
    fn drop(&mut self) {
        // A held worker (a test) must not outlive the app waiting.
        self.gate.release();
    }
}
