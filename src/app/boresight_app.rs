//! The app: one document, the views, and the one place commands are carried out.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::mpsc::Receiver;

use egui::ViewportCommand;

use crate::geometry::Pose;
use crate::io::{IoError, load_project_with, save_project_with};
use crate::model::{Project, Role, RoughKnown, Sensor, SurveyPoint};
use crate::session::{Document, Edit};
use crate::sim::example_project;

pub use super::dialogs::{ImportDialog, Modal, Pending};
use super::file_activity::{FileActivity, JobKind};
use super::file_jobs::{FileJobs, JobDone, SaveError};
use super::files::{self, ExportFormat, ImportKind, ImportMode, ImportPreview, VendorChoice};
use super::frame_log::FrameLog;
use super::path_prompt::{PathPrompt, PathPurpose, file_stem};
use super::recent::RecentFiles;
use super::recovery::{Recovered, Recovery};
use super::settings::AppSettings;
use super::views::{self, Views};
use super::{AppCommand, PlotCache, Selection};

/// Start-up options.
#[derive(Debug, Clone)]
pub struct AppOptions {
    /// Where unsaved work is written every `autosave_interval_s`; `None` turns it off.
    pub recovery: Option<Recovery>,
    /// Seconds between recovery writes while there are unsaved changes (0: every frame, for
    /// tests; a write is skipped when nothing changed or one is still in flight).
    pub autosave_interval_s: f64,
    /// Record how long each frame's app code takes and write it to this CSV file at exit
    /// (`boresight --frame-log FILE`).
    pub frame_log: Option<PathBuf>,
    /// Connect to this live-capture source at start, with the capture window open
    /// (`boresight --capture SOURCE`).
    pub capture: Option<crate::capture::CaptureSource>,
}

impl AppOptions {
    /// The recovery directory from the environment ([`Recovery::default_location`]).
    pub fn from_env() -> Self {
        Self {
            recovery: Recovery::default_location(),
            autosave_interval_s: 10.0,
            frame_log: None,
            capture: None,
        }
    }

    /// Recovery files in `dir` (tests).
    pub fn with_recovery_dir(dir: impl Into<PathBuf>) -> Self {
        Self {
            recovery: Some(Recovery::in_dir(dir)),
            autosave_interval_s: 10.0,
            frame_log: None,
            capture: None,
        }
    }
}

/// The Boresight desktop app.
pub struct BoresightApp {
    pub(super) doc: Document,
    pub(super) selection: Selection,
    pub(super) cache: PlotCache,
    pub(super) views: Views,
    pub(super) commands: Vec<AppCommand>,
    pub(super) modal: Option<Modal>,
    pub(super) import: Option<ImportDialog>,
    pub(super) prompt: Option<PathPrompt>,
    pub(super) jobs: FileJobs,
    autosave_queued: bool,
    pub(super) status: String,
    pub(super) frame_ms: Option<f32>,
    options: AppOptions,
    recovered: Option<Recovered>,
    autosaved_state: Option<u64>,
    last_autosave_s: f64,
    title: String,
    allow_close: bool,
    /// Increases whenever another project is opened (index-based commands of older frames
    /// and cached plots are then void).
    pub(super) doc_generation: u64,
    /// Saves and exports asked while the solve was still working: sent to the worker once
    /// every sensor has its solution (a frame never waits for the solve).
    deferred: Vec<Deferred>,
    /// Recovery files written by this instance (tests: autosave skips what did not change).
    autosaves: u64,
    frame_log: Option<FrameLog>,
    frame_started: Option<std::time::Instant>,
    /// The import window's system file dialog: its answer, for the visits file or not, and
    /// when it opened.
    import_browse: Option<(Receiver<Option<PathBuf>>, bool, std::time::Instant)>,
    /// "Initialise all automatically" running on its worker.
    auto_init: Option<super::auto_init::Job>,
    /// "Initialise all automatically" asked while the solve was still aggregating: (document
    /// generation, sensors), started once it is current.
    auto_init_deferred: Option<(u64, Vec<usize>)>,
    /// Asks for a repaint (workers that finish).
    repaint: egui::Context,
    /// Which parts of each sensor's rough pose were known when the project was opened (for
    /// "Reset rough pose", with [`Document::opened_rough_pose`]).
    opened_known: std::collections::HashMap<String, RoughKnown>,
    /// The live capture source and its recorder.
    pub(super) capture: super::LiveCapture,
    /// Project files opened or saved lately (File > Open recent; remembered in the settings).
    pub(super) recent: RecentFiles,
    /// Data files imported lately (the import window's Recent).
    pub(super) recent_data: RecentFiles,
}

/// A write waiting for the solve (see [`BoresightApp::deferred`]).
#[derive(Debug)]
enum Deferred {
    Save {
        generation: u64,
        path: PathBuf,
        then: Option<Pending>,
        replace: bool,
    },
    Export {
        generation: u64,
        path: PathBuf,
        format: ExportFormat,
        replace: bool,
    },
}

impl BoresightApp {
    /// The app on `doc`; offers the recovery file if the last session left one.
    pub fn new(ctx: &egui::Context, mut doc: Document, options: AppOptions) -> Self {
        super::allocator::tune_for_frames();
        let repaint = ctx.clone();
        doc.live_mut()
            .set_notify(Arc::new(move || repaint.request_repaint()));
        let selection = first_sensor(doc.project());
        // Files are read and written on the worker; this thread only draws (and tests check
        // that it never touches a file).
        crate::io::mark_ui_thread();
        let frame_log = options.frame_log.clone().map(FrameLog::new);
        let opened_known = known_parts(doc.project());
        let mut app = Self {
            doc,
            selection,
            cache: PlotCache::default(),
            views: Views::default(),
            commands: Vec::new(),
            modal: None,
            import: None,
            prompt: None,
            jobs: FileJobs::new(),
            autosave_queued: false,
            status: String::new(),
            frame_ms: None,
            options,
            recovered: None,
            autosaved_state: None,
            last_autosave_s: 0.0,
            title: String::new(),
            allow_close: false,
            doc_generation: 0,
            deferred: Vec::new(),
            autosaves: 0,
            frame_log,
            frame_started: None,
            import_browse: None,
            opened_known,
            auto_init: None,
            auto_init_deferred: None,
            repaint: ctx.clone(),
            capture: super::LiveCapture::default(),
            recent: RecentFiles::default(),
            recent_data: RecentFiles::default(),
        };
        app.status = match app.doc.path() {
            Some(p) => format!("Opened {}", p.display()),
            None => "The embedded example project (File > Open for a site of yours)".into(),
        };
        if let Some(source) = app.options.capture.clone() {
            app.capture_command(super::CaptureCommand::ShowWindow(true));
            app.capture_command(super::CaptureCommand::Connect(source));
        }
        if let Some(recovery) = app.options.recovery.clone() {
            app.jobs.spawn("Looking for unsaved work", move || {
                JobDone::RecoveryRead(recovery.read().map(|r| {
                    r.map_err(|e| match recovery.set_aside(&e) {
                        Ok(p) => format!("{e}\nIt was kept as {}.", p.display()),
                        Err(m) => format!("{e}\n{m}"),
                    })
                }))
            });
        }
        app
    }

    /// The open document.
    pub fn document(&self) -> &Document {
        &self.doc
    }

    /// The open document, mutable (tests: wait for work with `finish`).
    pub fn document_mut(&mut self) -> &mut Document {
        &mut self.doc
    }

    /// The selection.
    pub fn selection(&self) -> &Selection {
        &self.selection
    }

    /// The modal window, if one is open.
    pub fn modal(&self) -> Option<&Modal> {
        self.modal.as_ref()
    }

    /// The import window, if open.
    pub fn import_dialog(&self) -> Option<&ImportDialog> {
        self.import.as_ref()
    }

    /// Where the site view drew a sensor's rough position in the last frame (for tests and
    /// scripted demos that click or drag it); `None` when its rough position is unknown (not
    /// drawn).
    pub fn site_view_position_of_sensor(&self, id: &str) -> Option<egui::Pos2> {
        let view = self.views.site.view_index();
        let s = self.cache.sensors.iter().find(|s| s.id == id)?;
        self.views.site.screen_position(s.rough_at(view)?)
    }

    /// What the plots draw (tests, scripts).
    pub fn plots(&self) -> &PlotCache {
        &self.cache
    }

    /// The last accuracy evaluation shown in the Accuracy tab.
    pub fn accuracy(&self) -> Option<&crate::locate::Evaluation> {
        self.views.accuracy.evaluation()
    }

    /// The granularity the Accuracy tab shows (its table, CDFs and fix arrows).
    pub fn accuracy_granularity(&self) -> crate::locate::Granularity {
        self.views.accuracy.granularity()
    }

    /// The CDF curve the Accuracy tab draws for `method` (`which`: 0 XY, 1 3D) at the
    /// granularity shown (tests, scripts).
    pub fn accuracy_curve(&self, method: &str, which: usize) -> Option<&[egui_plot::PlotPoint]> {
        self.views.accuracy.curve(method, which)
    }

    /// Waits for the Accuracy tab's evaluation if one is being computed.
    pub fn wait_for_accuracy(&mut self) {
        self.views.accuracy.wait();
    }

    /// The status-bar message.
    pub fn status(&self) -> &str {
        &self.status
    }

    /// The window title: project name, unsaved marker, file name.
    pub fn window_title(&self) -> String {
        let p = self.doc.project();
        let name = if p.name.is_empty() {
            "untitled"
        } else {
            &p.name
        };
        let marker = if self.doc.is_dirty() { "*" } else { "" };
        match self.doc.path().and_then(Path::file_name) {
            Some(f) => format!("{marker}{name} ({}) — Boresight", f.to_string_lossy()),
            None => format!("{marker}{name} — Boresight"),
        }
    }

    /// Queues a command (carried out after the frame, or by [`BoresightApp::apply_pending`]).
    pub fn push(&mut self, command: AppCommand) {
        self.commands.push(command);
    }

    /// Carries out the queued commands.
    ///
    /// Commands that name sensors or points by index were made against the project as drawn;
    /// once an earlier command of the same frame has changed the project (a delete, an undo),
    /// they are dropped rather than applied to whatever now sits at that index.
    pub fn apply_pending(&mut self, ctx: &egui::Context) {
        let commands = std::mem::take(&mut self.commands);
        let drawn = (self.doc_generation, self.doc.state());
        for c in commands {
            if c.uses_indices() && (self.doc_generation, self.doc.state()) != drawn {
                self.status =
                    "An edit made together with another change was not applied: please repeat it"
                        .into();
                continue;
            }
            self.apply(ctx, c);
        }
    }

    fn solve_summary(&self) -> String {
        let n = self.doc.project().sensors.len();
        let ok = (0..n)
            .filter(|&i| {
                self.doc
                    .report(i)
                    .is_some_and(|r| r.status() == crate::solve::Status::Ok)
            })
            .count();
        format!("{n} sensors, {ok} solved ok")
    }

    fn message(&mut self, title: &str, text: impl Into<String>) {
        self.modal = Some(Modal::Message {
            title: title.into(),
            text: text.into(),
        });
    }

    fn replace_document(&mut self, ctx: &egui::Context, project: Project, path: Option<PathBuf>) {
        let background = self.doc.live().background_samples;
        // The source keeps running for the next project; a recording belonged to this one.
        self.capture.abandon_recording("another project was opened");
        self.opened_known = known_parts(&project);
        let mut doc = Document::new(project, path);
        doc.live_mut().background_samples = background;
        let repaint = ctx.clone();
        doc.live_mut()
            .set_notify(Arc::new(move || repaint.request_repaint()));
        self.doc = doc;
        self.doc_generation += 1;
        self.auto_init = None;
        self.auto_init_deferred = None;
        // Nothing drawn or previewed for the old project may reach the new one.
        self.cache = PlotCache::default();
        self.import = None;
        self.selection = first_sensor(self.doc.project());
        self.autosaved_state = None;
        self.clear_recovery();
    }

    /// Deletes this instance's recovery files (another instance's work is never touched).
    fn clear_recovery(&mut self) {
        if let Some(r) = self.options.recovery.clone() {
            self.jobs.spawn("Deleting the recovery file", move || {
                r.clear();
                JobDone::Nothing
            });
        }
    }

    /// Deletes the files of recovered work (another, crashed instance's) on the worker.
    fn forget_recovered(&mut self, files: Vec<PathBuf>) {
        if let Some(r) = self.options.recovery.clone() {
            self.jobs.spawn("Deleting the old recovery file", move || {
                r.forget(&files);
                JobDone::Nothing
            });
        }
    }

    /// Waits for the file worker and takes in its results (tests; frames never wait).
    pub fn wait_for_files(&mut self, ctx: &egui::Context) {
        if !self.deferred.is_empty() {
            // Tests may wait: the writes that wait for the solve go now.
            self.doc.finish();
            self.send_deferred();
        }
        // A result may queue more work (a save that then opens a file): loop until idle.
        for _ in 0..8 {
            let done = self.jobs.wait();
            if done.is_empty() {
                break;
            }
            for d in done {
                self.job_done(ctx, d);
            }
        }
    }

    /// True while the file worker has work.
    pub fn files_busy(&self) -> Option<&str> {
        self.jobs.busy()
    }

    /// The file job the user sees (its progress row), if any.
    pub fn file_activity(&self) -> Option<FileActivity> {
        self.jobs.activity()
    }

    /// Holds the file worker: every job waits at its start, showing its progress row, until
    /// [`BoresightApp::release_file_worker`] (tests: see and cancel a running job).
    pub fn hold_file_worker(&self) {
        self.jobs.hold();
    }

    /// Lets the held file worker go on.
    pub fn release_file_worker(&self) {
        self.jobs.release();
    }

    /// How many times this instance wrote its recovery file.
    pub fn recovery_writes(&self) -> u64 {
        self.autosaves
    }

    /// The frame-time log, when `--frame-log` asked for one.
    pub fn frame_log(&self) -> Option<&FrameLog> {
        self.frame_log.as_ref()
    }

    /// Project files opened or saved lately, most recent first (File > Open recent).
    pub fn recent_files(&self) -> &RecentFiles {
        &self.recent
    }

    /// Data files imported lately, most recent first (the import window's Recent).
    pub fn recent_data_files(&self) -> &RecentFiles {
        &self.recent_data
    }

    /// The settings the app would remember now: the recent files and the view choices.
    pub fn settings(&self) -> AppSettings {
        let v = &self.views;
        AppSettings {
            recent_projects: self.recent.paths().to_vec(),
            recent_data: self.recent_data.paths().to_vec(),
            tab: super::settings::tab_name(v.tab).into(),
            site_projection: super::settings::projection_name(v.site.projection).into(),
            site_hide_key: v.site.hide_key,
            site_hide_fixes: v.site.hide_fixes,
            residual_scale: v.image.residual_scale,
            show_test_points: v.image.show_test,
            show_image_key: v.image.show_key,
            show_cost: v.show_cost,
            sensor_sort: super::settings::sort_name(v.sensors.sort).into(),
        }
    }

    /// Takes on remembered settings (the project open stays first in the recent files).
    pub fn apply_settings(&mut self, s: &AppSettings) {
        self.recent = RecentFiles::from_paths(s.recent_projects.iter().cloned());
        self.recent_data = RecentFiles::from_paths(s.recent_data.iter().cloned());
        if let Some(p) = self.doc.path().map(Path::to_path_buf) {
            self.recent.add(&p);
        }
        let v = &mut self.views;
        v.tab = s.table_tab();
        v.site.projection = s.projection();
        v.site.hide_key = s.site_hide_key;
        v.site.hide_fixes = s.site_hide_fixes;
        v.image.residual_scale = s.residual_scale;
        v.image.show_test = s.show_test_points;
        v.image.show_key = s.show_image_key;
        v.show_cost = s.show_cost;
        v.sensors.sort = s.sort();
    }

    /// Restores the settings eframe stored (`None`: none, the defaults stay); a stored value
    /// that does not parse gives the defaults. Whether the recent files still exist is checked
    /// on the file worker.
    pub fn restore_settings(&mut self, storage: Option<&dyn eframe::Storage>) {
        let settings = storage.map(AppSettings::load).unwrap_or_default();
        self.apply_settings(&settings);
        self.check_recent();
    }

    /// Writes the settings to eframe's storage (at exit and every 30 s: [`eframe::App::save`]).
    pub fn save_settings(&self, storage: &mut dyn eframe::Storage) {
        self.settings().store(storage);
    }

    /// Looks on the file worker for recent files that are gone (the menus show them greyed).
    fn check_recent(&mut self) {
        let projects = self.recent.paths().to_vec();
        let data = self.recent_data.paths().to_vec();
        if projects.is_empty() && data.is_empty() {
            return;
        }
        self.jobs.spawn("Looking for the recent files", move || {
            let gone = |v: Vec<PathBuf>| v.into_iter().filter(|p| !p.is_file()).collect();
            JobDone::RecentChecked {
                projects: gone(projects),
                data: gone(data),
            }
        });
    }

    /// The path prompt (Open, Save as, Export, Compare), if open.
    pub fn path_prompt(&self) -> Option<&PathPrompt> {
        self.prompt.as_ref()
    }

    fn default_dir(&self) -> PathBuf {
        self.doc
            .path()
            .and_then(Path::parent)
            .filter(|d| !d.as_os_str().is_empty())
            .map(Path::to_path_buf)
            .or_else(|| std::env::current_dir().ok())
            .unwrap_or_else(|| PathBuf::from("."))
    }

    fn ask_path(&mut self, purpose: PathPurpose) {
        let current = match purpose {
            PathPurpose::SaveProject { .. } => self.doc.path().map(Path::to_path_buf),
            _ => None,
        };
        let stem = file_stem(&self.doc.project().name);
        self.prompt = Some(PathPrompt::new(
            purpose,
            &self.default_dir(),
            current.as_deref(),
            &stem,
        ));
    }

    /// Opens a project file on the worker (no question asked: see [`AppCommand::Open`] for
    /// the guarded path). On failure the open project stays as it was and the error is shown.
    pub fn open_path(&mut self, _ctx: &egui::Context, path: &Path) {
        self.open_path_now(path);
    }

    fn open_path_now(&mut self, path: &Path) {
        let path = path.to_path_buf();
        let name = path.display().to_string();
        self.modal = Some(Modal::Busy(format!("Opening {name}…")));
        self.status = format!("Opening {name}…");
        let generation = self.doc_generation;
        let file = path.clone();
        self.jobs.spawn_tracked(
            JobKind::Open,
            format!("Opening {name}"),
            &file,
            move |job| {
                job.begin(std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0));
                JobDone::Opened {
                    generation,
                    result: load_project_with(&path, job.progress()),
                    path,
                }
            },
        );
    }

    /// Saves to `path` on the worker (replacing it if it exists); on failure the document stays
    /// unsaved and the error is shown.
    pub fn save_to(&mut self, path: &Path) {
        self.start_save(path.to_path_buf(), None, true);
    }

    fn start_save(&mut self, path: PathBuf, then: Option<Pending>, replace: bool) {
        let generation = self.doc_generation;
        if !self.doc.live().is_current() {
            // The file gets the solutions: it is written once the solve has them (this frame
            // does not wait for it).
            self.status = format!("Saving {} once the solve is done…", path.display());
            self.deferred.push(Deferred::Save {
                generation,
                path,
                then,
                replace,
            });
            return;
        }
        // Current: the snapshot waits for nothing.
        let (project, state) = (self.doc.shared(), self.doc.state());
        self.status = format!("Saving {}…", path.display());
        let file = path.clone();
        let id = self.jobs.spawn_tracked(
            JobKind::Save,
            format!("Saving {}", path.display()),
            &file,
            move |job| {
                job.begin(0);
                let result = write_unless_exists(&path, replace, || {
                    save_project_with(&path, &project, job.progress())
                });
                JobDone::Saved {
                    generation,
                    path,
                    state,
                    then,
                    result,
                }
            },
        );
        if let Some(prompt) = self.prompt_for(&file) {
            prompt.job = Some(id);
        }
    }

    /// Sends the writes that waited for the solve, now that it is done (those asked for a
    /// project since replaced are dropped).
    fn send_deferred(&mut self) {
        for d in std::mem::take(&mut self.deferred) {
            match d {
                Deferred::Save {
                    generation,
                    path,
                    then,
                    replace,
                } if generation == self.doc_generation => self.start_save(path, then, replace),
                Deferred::Export {
                    generation,
                    path,
                    format,
                    replace,
                } if generation == self.doc_generation => self.start_export(path, format, replace),
                _ => {}
            }
        }
    }

    /// Reads a CSV file (on the worker) and opens the import window with its preview;
    /// nothing changes yet.
    pub fn preview_import(&mut self, kind: ImportKind, path: &Path) {
        let (visits_text, tag_text, at_point_text, mode, role) = self
            .import
            .as_ref()
            .filter(|d| d.kind == kind)
            .map(|d| {
                (
                    d.visits_text.clone(),
                    d.tag_text.clone(),
                    d.at_point_text.clone(),
                    d.mode,
                    d.role,
                )
            })
            .unwrap_or_default();
        let role = role.filter(|_| kind == ImportKind::Points);
        self.import = Some(ImportDialog {
            kind,
            path_text: path.display().to_string(),
            visits_text,
            tag_text,
            at_point_text,
            mode,
            role,
            preview: None,
            reading: false,
            job: None,
            note: None,
            browsing: false,
        });
        self.read_import(false);
    }

    /// Reads the import window's file against the project as it is now (on the worker);
    /// `confirm`: carry the import out once read.
    fn read_import(&mut self, confirm: bool) {
        let Some(dialog) = self.import.as_mut() else {
            return;
        };
        let path = PathBuf::from(dialog.path_text.trim());
        let visits = Some(dialog.visits_text.trim())
            .filter(|v| !v.is_empty())
            .map(PathBuf::from);
        let (kind, mode) = (dialog.kind, dialog.mode);
        let role = dialog.role.filter(|_| kind == ImportKind::Points);
        let typed = |t: &str| Some(t.trim().to_owned()).filter(|t| !t.is_empty());
        let vendor = VendorChoice {
            tag: typed(&dialog.tag_text),
            at_point: typed(&dialog.at_point_text),
        };
        dialog.reading = true;
        dialog.note = None;
        let project = self.doc.shared();
        let against = (self.doc_generation, self.doc.state());
        let file = path.clone();
        let id = self.jobs.spawn_tracked(
            JobKind::Import,
            format!("Reading {}", path.display()),
            &file,
            move |job| {
                let size = |p: &Path| std::fs::metadata(p).map(|m| m.len()).unwrap_or(0);
                job.begin(size(&path) + visits.as_deref().map_or(0, size));
                let preview = ImportPreview::new_with(
                    &project,
                    (kind, path, visits),
                    (mode, role, vendor),
                    job.progress(),
                );
                JobDone::Previewed {
                    against,
                    confirm,
                    open_window: false,
                    cancelled: job.cancelled() && preview.outcome.is_err(),
                    preview: Box::new(preview),
                }
            },
        );
        if let Some(dialog) = self.import.as_mut() {
            dialog.job = Some(id);
        }
    }

    /// The pose files the Accuracy tab compares.
    pub fn compared_pose_files(&self) -> &[PathBuf] {
        self.views.accuracy.pose_files()
    }

    /// Adds a solved-pose CSV to the pose sets the Accuracy tab compares (re-read at every
    /// evaluation) once the worker has read it; a file that cannot be read is said so in the
    /// status bar, and nothing changes.
    pub fn compare_pose_file(&mut self, path: &Path) {
        let path = path.to_path_buf();
        let project = self.doc.shared();
        self.jobs
            .spawn(format!("Reading {}", path.display()), move || {
                JobDone::PoseFile {
                    result: crate::io::read_pose_set(&path, &project).map(|set| set.name),
                    path,
                }
            });
    }

    /// Writes the sensor configuration (on the worker, replacing the file); errors are shown.
    pub fn export_to(&mut self, path: &Path, format: ExportFormat) {
        self.start_export(path.to_path_buf(), format, true);
    }

    fn start_export(&mut self, path: PathBuf, format: ExportFormat, replace: bool) {
        if !self.doc.live().is_current() {
            self.status = format!("Exporting to {} once the solve is done…", path.display());
            self.deferred.push(Deferred::Export {
                generation: self.doc_generation,
                path,
                format,
                replace,
            });
            return;
        }
        // Current: collecting the reports waits for nothing.
        let (cal, data) = files::calibration(&mut self.doc);
        let adjustment = self.doc.site_adjustment().cloned();
        let project = self.doc.shared();
        // The report names the project file and the time; the rest is made on the worker.
        let provenance = crate::report::Provenance::now(self.doc.path());
        self.status = format!("Exporting to {}…", path.display());
        let file = path.clone();
        let id = self.jobs.spawn_tracked(
            JobKind::Export,
            format!("Exporting to {}", path.display()),
            &file,
            move |job| {
                job.begin(0);
                let result = write_unless_exists(&path, replace, || {
                    let text = files::export_text_of(
                        &project,
                        &cal,
                        &data,
                        adjustment.as_ref(),
                        format,
                        &provenance,
                    );
                    if job.cancelled() {
                        return Err(IoError::Cancelled { file: path.clone() });
                    }
                    crate::io::write_atomic(&path, text.as_bytes())
                });
                JobDone::Exported { path, result }
            },
        );
        if let Some(prompt) = self.prompt_for(&file) {
            prompt.job = Some(id);
        }
    }

    /// Writes the recovery file (on the worker) if there are unsaved changes not yet written
    /// (the autosave tick; tests call it directly). Skipped, not queued, while a write of it
    /// is in flight, and when the document is as last saved or autosaved. This thread only
    /// takes a shared snapshot: the serialising and writing happen on the worker.
    pub fn autosave_now(&mut self) {
        let Some(r) = self.options.recovery.clone() else {
            return;
        };
        // Each instance writes its own files: another's work, offered or not, is never touched.
        if self.autosave_queued || self.jobs.has(JobKind::Autosave) {
            return;
        }
        if !self.doc.is_dirty() || self.autosaved_state == Some(self.doc.state()) {
            return;
        }
        let (project, state) = (self.doc.shared(), self.doc.state());
        let path = self.doc.path().map(Path::to_path_buf);
        let generation = self.doc_generation;
        self.autosave_queued = true;
        let file = r.project_file();
        self.jobs.spawn_tracked(
            JobKind::Autosave,
            "Writing the recovery file",
            &file,
            move |job| {
                job.begin(0);
                JobDone::Autosaved {
                    generation,
                    state,
                    result: r.write(&project, path.as_deref()),
                }
            },
        );
    }

    /// Takes in one finished piece of file work.
    fn job_done(&mut self, ctx: &egui::Context, done: JobDone) {
        match done {
            JobDone::Opened {
                generation,
                path,
                result,
            } => {
                if matches!(self.modal, Some(Modal::Busy(_))) {
                    self.modal = None;
                }
                if generation != self.doc_generation {
                    // Another project (New, the example, restored work) came first: it stays.
                    self.status = format!(
                        "{} was not opened: another project was opened meanwhile",
                        path.display()
                    );
                    return;
                }
                match result {
                    Ok(project) => {
                        self.replace_document(ctx, project, Some(path.clone()));
                        self.recent.add(&path);
                        self.status = format!("Opened {}", path.display());
                    }
                    Err(IoError::Cancelled { .. }) => {
                        self.status = format!(
                            "Opening {} cancelled: the open project is unchanged",
                            path.display()
                        );
                    }
                    Err(e) => {
                        // A recent file may be gone: the menu then shows it so.
                        if self.recent.paths().contains(&path) {
                            self.check_recent();
                        }
                        self.status = "Open failed: the open project is unchanged".into();
                        self.message(
                            "Cannot open the project",
                            format!("{e}\n\nThe open project is unchanged."),
                        );
                    }
                }
            }
            JobDone::Saved {
                generation,
                path,
                state,
                then,
                result,
            } => match result {
                // The document it was saved from is gone (New, Open…): nothing to mark.
                Ok(()) if generation != self.doc_generation => {
                    self.recent.add(&path);
                    self.status = format!("Saved {} (the project then open)", path.display());
                }
                Ok(()) => {
                    self.recent.add(&path);
                    self.doc.mark_saved(path.clone(), state);
                    self.status = format!("Saved {}", path.display());
                    if self.prompt_for(&path).is_some() {
                        self.prompt = None;
                    }
                    self.autosaved_state = None;
                    if !self.doc.is_dirty() {
                        self.clear_recovery();
                    }
                    if let Some(pending) = then {
                        // Edits made while it saved are asked about again, never dropped.
                        if self.doc.is_dirty() {
                            self.guarded(ctx, pending);
                        } else {
                            self.go_on(ctx, pending);
                        }
                    }
                }
                Err(e) => self.write_failed(&path, e, "save", "the project still has its unsaved changes"),
            },
            JobDone::Autosaved {
                generation,
                state,
                result,
            } => {
                self.autosave_queued = false;
                match result {
                    Ok(()) if generation != self.doc_generation => {}
                    Ok(()) => {
                        self.autosaves += 1;
                        self.autosaved_state = Some(state);
                    }
                    Err(e) => self.status = format!("Could not write the recovery file: {e}"),
                }
            }
            JobDone::Exported { path, result } => match result {
                Ok(()) => {
                    if self.prompt_for(&path).is_some() {
                        self.prompt = None;
                    }
                    self.status =
                        format!("Exported the sensor configuration to {}", path.display());
                }
                Err(e) => self.write_failed(&path, e, "export", "nothing was written"),
            },
            JobDone::Previewed {
                against,
                confirm,
                open_window,
                cancelled,
                preview,
            } => {
                // A dropped file opens its own import window (over one showing another file).
                let other_file = self.import.as_ref().is_some_and(|d| {
                    d.path_text.trim() != preview.path.display().to_string().trim()
                });
                if open_window && (self.import.is_none() || other_file) {
                    self.import = Some(ImportDialog {
                        kind: preview.kind,
                        path_text: preview.path.display().to_string(),
                        visits_text: String::new(),
                    tag_text: String::new(),
                    at_point_text: String::new(),
                        mode: preview.mode,
                        role: preview.role,
                        preview: None,
                        reading: true,
                        job: None,
                        note: None,
                        browsing: false,
                    });
                }
                if cancelled {
                    self.import_cancelled(&preview.path);
                    return;
                }
                self.previewed(against, confirm, *preview);
            }
            JobDone::UnknownCsv(path) => self.message(
                "Unknown CSV file",
                format!(
                    "{}: the header names no known columns (points.csv: point,x,y,z; sensors.csv: sensor,x,y,z,yaw,…; aoa.csv: sensor,point,azimuth,elevation; tdoa.csv: point,sensor,reference,tdoa)",
                    path.display()
                ),
            ),
            JobDone::PoseFile { path, result } => match result {
                Ok(name) => {
                    self.views.accuracy.add_pose_file(path.clone());
                    self.status = format!("Comparing the poses of {} ({name})", path.display());
                }
                Err(e) => self.status = format!("Cannot compare: {e}"),
            },
            JobDone::RecoveryRead(found) => {
                match found {
                    Some(Ok(r)) => {
                        let age = r
                            .written
                            .and_then(|t| t.elapsed().ok())
                            .map(|d| format_age(d.as_secs()))
                            .unwrap_or_else(|| "at an unknown time".into());
                        self.modal = Some(Modal::Recovery {
                            name: r.project.name.clone(),
                            path: r.path.clone(),
                            age,
                        });
                        self.recovered = Some(r);
                    }
                    Some(Err(text)) => self.message("Recovery file unreadable", text),
                    None => {}
                }
            }
            JobDone::RecentChecked { projects, data } => {
                self.recent.set_missing(projects);
                self.recent_data.set_missing(data);
            }
            JobDone::Nothing => {}
            JobDone::Crashed(what) => {
                self.autosave_queued = false;
                if let Some(p) = self.prompt.as_mut() {
                    p.busy = false;
                    p.job = None;
                }
                if let Some(d) = self.import.as_mut() {
                    d.reading = false;
                    d.job = None;
                }
                if matches!(self.modal, Some(Modal::Busy(_))) {
                    self.modal = None;
                }
                self.message(
                    "Something went wrong",
                    format!("{what} failed unexpectedly (a bug in Boresight). The project is as it was; save it under another name to be safe."),
                );
            }
        }
    }

    /// A save or export that did not happen: said in the path prompt if it is open (so the
    /// user can correct the path), else in a message.
    /// The path prompt waiting for the result of writing `path`, if it is still open.
    fn prompt_for(&mut self, path: &Path) -> Option<&mut PathPrompt> {
        self.prompt
            .as_mut()
            .filter(|p| p.busy && p.purpose.writes() && p.path().ok().as_deref() == Some(path))
    }

    fn write_failed(&mut self, path: &Path, e: SaveError, verb: &str, consequence: &str) {
        if let SaveError::Io(IoError::Cancelled { .. }) = e {
            // Cancelled: the old file stays, and the document keeps its unsaved changes.
            self.status = format!(
                "{} cancelled: {} was not changed; {consequence}",
                capitalised(verb),
                path.display()
            );
            if let Some(prompt) = self.prompt_for(path) {
                prompt.busy = false;
                prompt.job = None;
                prompt.error = Some(format!("Cancelled: {} was not changed.", path.display()));
            }
            return;
        }
        let text = match e {
            SaveError::Exists => {
                if let Some(prompt) = self.prompt_for(path) {
                    prompt.busy = false;
                    prompt.job = None;
                    prompt.replace = true;
                    prompt.error = Some(format!(
                        "{} already exists: press {} again to replace it.",
                        path.display(),
                        prompt.purpose.action()
                    ));
                    return;
                }
                format!("{} already exists.", path.display())
            }
            SaveError::Io(e) => format!("{e}\n\nNothing was written; {consequence}."),
        };
        self.status = format!("Could not {verb} {}", path.display());
        match self.prompt_for(path) {
            Some(prompt) => {
                prompt.busy = false;
                prompt.job = None;
                prompt.error = Some(text);
            }
            None => self.message(&format!("Cannot {verb}"), text),
        }
    }

    fn previewed(&mut self, against: (u64, u64), confirm: bool, preview: ImportPreview) {
        let now = (self.doc_generation, self.doc.state());
        let Some(dialog) = self.import.as_mut() else {
            return;
        };
        if dialog.path_text.trim() != preview.path.display().to_string().trim() {
            // The user typed another file meanwhile; its own read follows.
            return;
        }
        if against != now {
            // The project changed while the file was read: read it again against this one.
            self.read_import(confirm);
            return;
        }
        dialog.reading = false;
        dialog.job = None;
        if confirm && let Ok(project) = &preview.outcome {
            let file = preview
                .path
                .file_name()
                .map(|f| f.to_string_lossy().into_owned())
                .unwrap_or_default();
            let project = project.clone();
            self.recent_data.add(&preview.path);
            self.import = None;
            // A mesh changes only the correction maps and which sensor uses which.
            let edit = match preview.kind {
                ImportKind::Mesh => Edit::corrections_of(&project),
                _ => Edit::ReplaceProject(Box::new(project)),
            };
            self.edit(edit, format!("import {file}"), None);
            if self.doc.project().sensors.len() == 1 || self.selection == Selection::None {
                self.selection = first_sensor(self.doc.project());
            }
            self.keep_selection_valid();
            return;
        }
        dialog.preview = Some(preview);
    }

    /// A read of the import window's file was cancelled: nothing changed, and it says so.
    fn import_cancelled(&mut self, path: &Path) {
        let text = format!("Reading {} cancelled: nothing changed", path.display());
        if let Some(d) = self.import.as_mut()
            && d.path_text.trim() == path.display().to_string().trim()
        {
            d.reading = false;
            d.job = None;
            d.preview = None;
            d.note = Some(text.clone());
        }
        self.status = text;
    }

    fn guarded(&mut self, ctx: &egui::Context, pending: Pending) {
        if self.doc.is_dirty() {
            self.modal = Some(Modal::Unsaved(pending));
        } else {
            self.go_on(ctx, pending);
        }
    }

    fn go_on(&mut self, ctx: &egui::Context, pending: Pending) {
        match pending {
            Pending::New => {
                let project = Project {
                    name: "untitled".into(),
                    ..Project::default()
                };
                self.replace_document(ctx, project, None);
                self.status =
                    "New project: import points, sensors and samples from the File menu".into();
            }
            Pending::OpenExample => match example_project() {
                Ok(p) => {
                    self.replace_document(ctx, p, None);
                    self.status = format!("Opened the example — {}", self.solve_summary());
                }
                Err(e) => self.message("Cannot open the example", e.to_string()),
            },
            Pending::Open(path) => self.open_path(ctx, &path),
            Pending::OpenDialog => self.ask_path(PathPurpose::OpenProject),
            Pending::Quit => {
                self.clear_recovery();
                self.allow_close = true;
                ctx.send_viewport_cmd(ViewportCommand::Close);
            }
        }
    }

    pub(super) fn edit(
        &mut self,
        edit: Edit,
        label: String,
        merge: Option<crate::session::MergeKey>,
    ) {
        // The status bar already says why a refused edit changed nothing.
        let _ = self.try_edit(edit, label, merge);
    }

    /// [`Self::edit`], returning the refusal for a caller that must act on it (a recording
    /// whose point was deleted stops).
    pub(super) fn try_edit(
        &mut self,
        edit: Edit,
        label: String,
        merge: Option<crate::session::MergeKey>,
    ) -> Result<(), crate::session::EditError> {
        // A renamed sensor or point stays selected under its new id.
        let p = self.doc.project();
        let follow = match &edit {
            Edit::SetSensor { index, sensor } => p
                .sensors
                .get(*index)
                .filter(|old| old.id != sensor.id)
                .map(|old| {
                    (
                        Selection::Sensor(old.id.clone()),
                        Selection::Sensor(sensor.id.clone()),
                    )
                }),
            Edit::SetPoint { index, point } => p
                .points
                .get(*index)
                .filter(|old| old.id != point.id)
                .map(|old| {
                    (
                        Selection::Point(old.id.clone()),
                        Selection::Point(point.id.clone()),
                    )
                }),
            _ => None,
        };
        match self.doc.apply(edit, label.clone(), merge) {
            Ok(()) => {
                self.status = label;
                if let Some((old, new)) = follow
                    && self.selection == old
                {
                    self.selection = new;
                }
                Ok(())
            }
            Err(e) => {
                self.status = format!("Not changed: {e}");
                Err(e)
            }
        }
    }

    fn set_rough(&mut self, index: usize, pose: Pose, known: RoughKnown, label: String) {
        if let Some(s) = self.doc.project().sensors.get(index) {
            let mut s = s.clone();
            s.rough_pose = pose;
            s.rough_known = known;
            self.edit(
                Edit::SetSensor {
                    index,
                    sensor: Box::new(s),
                },
                label,
                None,
            );
        }
    }

    /// "Initialise automatically" for the sensors at `indices`: each one's rough pose becomes
    /// its automatically initialised and refined pose, all in one undo step. Sensors whose
    /// initialisation fails keep their rough pose; the status bar (and, for one sensor, the
    /// solver panel) says why — never a silent no-op. One sensor is computed here (up to ~2 ms,
    /// or nothing when its report already carries the automatic result); several go to a
    /// worker ([`super::auto_init::Job`]), once every sensor's data is aggregated.
    fn initialise_automatically(&mut self, indices: &[usize]) {
        let p = self.doc.project();
        let settings = p.settings;
        if indices.len() == 1 {
            let results = indices
                .iter()
                .filter_map(|&i| {
                    let sensor = p.sensors.get(i)?;
                    let start = super::auto_init::automatic_start(
                        sensor,
                        self.doc.report(i),
                        self.doc.live().data(i),
                        &settings,
                    );
                    Some((i, start))
                })
                .collect();
            self.initialised(indices, results);
            return;
        }
        self.auto_init = None;
        if !self.doc.live().is_current() {
            self.auto_init_deferred = Some((self.doc_generation, indices.to_vec()));
            self.status = "Initialising automatically once the solve is done…".into();
            return;
        }
        let mut ready = Vec::new();
        let mut work = Vec::new();
        for &i in indices {
            let Some(sensor) = p.sensors.get(i) else {
                continue;
            };
            let report = self.doc.report(i);
            if report
                .and_then(|r| r.initialisation.as_ref())
                .is_some_and(|init| init.automatic.is_some())
            {
                // The solve already initialised it: nothing to compute.
                let start = super::auto_init::automatic_start(sensor, report, None, &settings);
                ready.push((i, start));
            } else {
                match self.doc.live().data(i) {
                    Some(d) => work.push((i, sensor.clone(), d.clone())),
                    None => ready.push((
                        i,
                        Err("its samples are still being read: try again in a moment".into()),
                    )),
                }
            }
        }
        let n = work.len();
        let repaint = self.repaint.clone();
        self.auto_init = Some(super::auto_init::Job::start(
            (self.doc_generation, self.doc.state()),
            indices.to_vec(),
            ready,
            work,
            settings,
            move || repaint.request_repaint(),
        ));
        self.status = format!("Initialising {n} sensors automatically…");
        self.repaint.request_repaint();
    }

    /// Starts a deferred "Initialise all" once the solve is current, and takes in the
    /// worker's results.
    fn poll_initialisation(&mut self) {
        if let Some((generation, _)) = &self.auto_init_deferred
            && *generation != self.doc_generation
        {
            self.auto_init_deferred = None;
        }
        if self.doc.live().is_current()
            && let Some((_, indices)) = self.auto_init_deferred.take()
        {
            self.initialise_automatically(&indices);
        }
        let Some(job) = self.auto_init.as_mut() else {
            return;
        };
        let Some(results) = job.try_take() else {
            self.repaint
                .request_repaint_after(std::time::Duration::from_millis(50));
            return;
        };
        self.finish_initialisation(results);
    }

    fn finish_initialisation(&mut self, results: super::auto_init::Results) {
        let Some(job) = self.auto_init.take() else {
            return;
        };
        if job.against != (self.doc_generation, self.doc.state()) {
            self.status =
                "The project changed while initialising automatically: nothing was changed; initialise again"
                    .into();
            return;
        }
        self.initialised(&job.indices, results);
    }

    /// Progress of "Initialise all automatically": (sensors computed, sensors to compute).
    pub fn initialisation_progress(&self) -> Option<(usize, usize)> {
        match (&self.auto_init, &self.auto_init_deferred) {
            (Some(job), _) => Some(job.progress()),
            (None, Some((_, indices))) => Some((0, indices.len())),
            (None, None) => None,
        }
    }

    /// Waits for "Initialise all automatically" and applies its results (tests; frames never
    /// wait).
    pub fn wait_for_initialisation(&mut self) {
        if self.auto_init_deferred.is_some() {
            self.doc.finish();
            self.poll_initialisation();
        }
        if let Some(job) = self.auto_init.as_mut() {
            let results = job.wait();
            self.finish_initialisation(results);
        }
    }

    /// Applies the automatic starts `results` of the sensors at `indices` (one undo step) and
    /// says what happened.
    fn initialised(&mut self, indices: &[usize], results: super::auto_init::Results) {
        let p = self.doc.project();
        let mut edits = Vec::new();
        let mut done: Vec<(String, super::auto_init::AutoStart)> = Vec::new();
        let mut failed: Vec<(String, String)> = Vec::new();
        let mut unchanged = 0;
        for (i, start) in results {
            let Some(sensor) = p.sensors.get(i) else {
                continue;
            };
            match start {
                Ok(start) => {
                    let s = super::auto_init::with_automatic_rough(sensor, &start.pose);
                    if s.rough_pose == sensor.rough_pose && s.rough_known == sensor.rough_known {
                        unchanged += 1;
                    } else {
                        edits.push(Edit::SetSensor {
                            index: i,
                            sensor: Box::new(s),
                        });
                    }
                    done.push((sensor.id.clone(), start));
                }
                Err(why) => failed.push((sensor.id.clone(), why)),
            }
        }
        let single = indices.len() == 1;
        let ambiguous: Vec<&str> = done
            .iter()
            .filter(|(_, s)| s.rivals > 0)
            .map(|(id, _)| id.as_str())
            .collect();
        let ambiguity = if ambiguous.is_empty() {
            String::new()
        } else {
            format!(
                "; ambiguous for {}: other poses explain the points about as well (see the solver panel)",
                ambiguous.join(", ")
            )
        };
        let failures = {
            let list: Vec<String> = failed
                .iter()
                .take(4)
                .map(|(id, why)| format!("{id}: {why}"))
                .collect();
            let more = failed.len().saturating_sub(4);
            let mut text = list.join("; ");
            if more > 0 {
                text.push_str(&format!("; and {more} more"));
            }
            text
        };
        let status = if single {
            match (done.first(), failed.first()) {
                (Some((id, start)), _) => {
                    let what = if unchanged > 0 {
                        "its rough pose already is the automatic pose"
                    } else {
                        "its rough pose is now the automatic pose"
                    };
                    format!(
                        "Initialised {id} automatically: {what} ({}, status {}){ambiguity}",
                        super::auto_init::pose_text(&start.pose),
                        start.status
                    )
                }
                (None, Some((id, why))) => format!(
                    "{id} could not be initialised automatically: {why}. Its rough pose is unchanged."
                ),
                (None, None) => "No such sensor: nothing was initialised".into(),
            }
        } else if done.is_empty() {
            format!("No sensor could be initialised automatically; nothing changed ({failures})")
        } else {
            let mut text = format!(
                "Initialised {} of {} sensors automatically",
                done.len(),
                indices.len()
            );
            if unchanged > 0 {
                text.push_str(&format!(" ({unchanged} already had that rough pose)"));
            }
            if !failed.is_empty() {
                text.push_str(&format!(
                    "; not initialised, rough pose unchanged: {failures}"
                ));
            }
            text.push_str(&ambiguity);
            text
        };
        if !edits.is_empty() {
            let label = match (single, done.first()) {
                (true, Some((id, _))) => format!("initialise {id} automatically"),
                _ => format!("initialise {} sensors automatically", edits.len()),
            };
            let edit = if edits.len() == 1 {
                edits.remove(0)
            } else {
                Edit::Batch(edits)
            };
            let before = self.doc.state();
            self.edit(edit, label, None);
            if self.doc.state() == before {
                // Refused (the status says why): nothing changed.
                return;
            }
        }
        let note = single
            .then(|| indices.first())
            .flatten()
            .and_then(|&i| self.doc.project().sensors.get(i))
            .map(|s| (s.id.clone(), self.doc.state(), status.clone()));
        self.views.solver.set_note(note);
        self.status = status;
    }

    fn unique_id(&self, prefix: &str, taken: impl Fn(&str) -> bool) -> String {
        (1..)
            .map(|k| format!("{prefix}{k}"))
            .find(|id| !taken(id))
            .unwrap_or_else(|| prefix.to_owned())
    }

    /// Carries out one command.
    pub fn apply(&mut self, ctx: &egui::Context, command: AppCommand) {
        match command {
            AppCommand::Edit { edit, label, merge } => self.edit(edit, label, merge),
            AppCommand::Undo => {
                self.status = match self.doc.undo() {
                    Ok(Some(l)) => format!("Undid: {l}"),
                    Ok(None) => "Nothing to undo".into(),
                    Err(e) => format!("Undo failed, the project is unchanged: {e}"),
                };
                self.keep_selection_valid();
            }
            AppCommand::Redo => {
                self.status = match self.doc.redo() {
                    Ok(Some(l)) => format!("Redid: {l}"),
                    Ok(None) => "Nothing to redo".into(),
                    Err(e) => format!("Redo failed, the project is unchanged: {e}"),
                };
                self.keep_selection_valid();
            }
            AppCommand::Select(s) => self.selection = s,
            AppCommand::New => self.guarded(ctx, Pending::New),
            AppCommand::OpenExample => self.guarded(ctx, Pending::OpenExample),
            AppCommand::OpenDialog => self.guarded(ctx, Pending::OpenDialog),
            AppCommand::ClearRecent { data } => {
                if data {
                    self.recent_data.clear();
                } else {
                    self.recent.clear();
                }
            }
            AppCommand::Open(path) => self.guarded(ctx, Pending::Open(path)),
            AppCommand::Save => match self.doc.path().map(Path::to_path_buf) {
                Some(p) => self.save_to(&p),
                None => self.ask_path(PathPurpose::SaveProject { then: None }),
            },
            AppCommand::SaveAsDialog => self.ask_path(PathPurpose::SaveProject { then: None }),
            AppCommand::SaveAs(path) => self.save_to(&path),
            AppCommand::PromptConfirm => self.prompt_confirm(),
            AppCommand::PromptBrowse => {
                if let Some(p) = self.prompt.as_mut() {
                    p.browse();
                }
            }
            AppCommand::PromptCancel => {
                let waiting = self.prompt.as_ref().filter(|p| p.busy).map(|p| p.job);
                match waiting {
                    // Its job is running: Cancel stops it; the prompt says so when it has.
                    Some(Some(id)) => self.cancel_file_job(id),
                    // Waiting for the solve: nothing was sent yet.
                    Some(None) => {
                        self.deferred.clear();
                        if let Some(p) = self.prompt.as_mut() {
                            p.busy = false;
                            p.error = Some("Cancelled: nothing was written.".into());
                        }
                        self.status = "Cancelled".into();
                    }
                    None => {
                        self.prompt = None;
                        self.status = "Cancelled".into();
                    }
                }
            }
            AppCommand::CancelFileJob(id) => self.cancel_file_job(id),
            AppCommand::ImportDialog(kind) => {
                self.import = Some(ImportDialog {
                    kind,
                    path_text: String::new(),
                    visits_text: String::new(),
                    tag_text: String::new(),
                    at_point_text: String::new(),
                    mode: ImportMode::Merge,
                    role: None,
                    preview: None,
                    reading: false,
                    job: None,
                    note: None,
                    browsing: false,
                });
            }
            AppCommand::PreviewImport { kind, path } => self.preview_import(kind, &path),
            AppCommand::ConfirmImport => {
                // Read the file again against the project as it is now (it, or the file, may
                // have changed since the preview), then import.
                if self.import.as_ref().is_some_and(|d| d.preview.is_some()) {
                    self.read_import(true);
                }
            }
            AppCommand::RereadImport => self.read_import(false),
            AppCommand::ImportBrowse { visits } => {
                let title = if visits {
                    "visits.csv"
                } else {
                    "CSV file to import"
                };
                match super::path_prompt::pick_file_in_thread(title.into(), ("CSV", &["csv"])) {
                    Ok(rx) => {
                        self.import_browse = Some((rx, visits, std::time::Instant::now()));
                        if let Some(d) = self.import.as_mut() {
                            d.browsing = true;
                        }
                    }
                    Err(e) => self.status = format!("The system file dialog could not start: {e}"),
                }
            }
            AppCommand::CancelImport => {
                if let Some(id) = self.import.take().and_then(|d| d.job) {
                    self.jobs.cancel(id);
                }
            }
            AppCommand::ExportDialog(format) => self.ask_path(PathPurpose::Export(format)),
            AppCommand::Export { path, format } => self.export_to(&path, format),
            AppCommand::ComparePoseFileDialog => self.ask_path(PathPurpose::ComparePoses),
            AppCommand::ComparePoseFile(path) => self.compare_pose_file(&path),
            AppCommand::RemovePoseFile(k) => self.views.accuracy.remove_pose_file(k),
            AppCommand::ResolveAll => {
                self.doc.resolve_all();
                self.status = format!("Re-solved — {}", self.solve_summary());
            }
            AppCommand::UseSolvedAsRough(i) => {
                let solved = self.doc.report(i).map(|r| (r.pose, r.status()));
                let id = self
                    .doc
                    .project()
                    .sensors
                    .get(i)
                    .map(|s| s.id.clone())
                    .unwrap_or_default();
                match solved {
                    Some((pose, crate::solve::Status::Ok)) => {
                        self.set_rough(
                            i,
                            pose.wrapped(),
                            RoughKnown::ALL,
                            format!("use solved pose of {id} as rough pose"),
                        );
                    }
                    _ => self.status = format!("{id} has no trustworthy solved pose to use"),
                }
            }
            AppCommand::ResetRough(i) => {
                let Some(id) = self.doc.project().sensors.get(i).map(|s| s.id.clone()) else {
                    return;
                };
                let known = self.opened_known.get(&id).copied().unwrap_or_default();
                match self.doc.opened_rough_pose(&id) {
                    Some(pose) => {
                        self.set_rough(i, pose, known, format!("reset rough pose of {id}"))
                    }
                    None => {
                        self.status = format!("{id} was added after opening: nothing to reset to")
                    }
                }
            }
            AppCommand::InitialiseAutomatically(i) => self.initialise_automatically(&[i]),
            AppCommand::InitialiseSelected => {
                let selected = self
                    .selection
                    .sensor()
                    .and_then(|id| self.doc.project().sensor_index(id));
                match selected {
                    Some(i) => self.initialise_automatically(&[i]),
                    None => {
                        self.status = "Select a sensor to initialise it automatically".into();
                    }
                }
            }
            AppCommand::InitialiseAll => {
                let all: Vec<usize> = (0..self.doc.project().sensors.len()).collect();
                self.initialise_automatically(&all);
            }
            AppCommand::AddSensor => {
                let p = self.doc.project();
                let id = self.unique_id("S", |id| p.sensor_index(id).is_some());
                let centre = site_centre(p);
                let sensor = Sensor::new(id.clone(), Pose::new(centre, 0.0, 0.0, 0.0));
                let index = p.sensors.len();
                self.edit(
                    Edit::InsertSensor {
                        index,
                        sensor: Box::new(sensor),
                        samples: Vec::new(),
                        tdoa: Vec::new(),
                    },
                    format!("add sensor {id}"),
                    None,
                );
                self.selection = Selection::Sensor(id);
            }
            AppCommand::DuplicateSensor(i) => {
                let p = self.doc.project();
                let Some(src) = p.sensors.get(i) else { return };
                let id = self.unique_id(&format!("{}-copy", src.id), |id| {
                    p.sensor_index(id).is_some()
                });
                let mut sensor = src.clone();
                sensor.id = id.clone();
                sensor.solved = None;
                self.edit(
                    Edit::InsertSensor {
                        index: i + 1,
                        sensor: Box::new(sensor),
                        samples: Vec::new(),
                        tdoa: Vec::new(),
                    },
                    format!("duplicate sensor as {id}"),
                    None,
                );
                self.selection = Selection::Sensor(id);
            }
            AppCommand::DeleteSensor(i) => {
                let Some(id) = self.doc.project().sensors.get(i).map(|s| s.id.clone()) else {
                    return;
                };
                self.edit(
                    Edit::RemoveSensor { index: i },
                    format!("delete sensor {id}"),
                    None,
                );
                self.keep_selection_valid();
            }
            AppCommand::AddPoint => {
                let p = self.doc.project();
                let id = self.unique_id("P", |id| p.point_index(id).is_some());
                let mut at = site_centre(p);
                at.z = p.points.last().map_or(0.0, |q| q.point_in_world.z);
                let point = SurveyPoint {
                    id: id.clone(),
                    point_in_world: at,
                    surveyed: true,
                    sigma_m: None,
                    role: Role::Calibration,
                };
                let index = p.points.len();
                self.edit(
                    Edit::InsertPoint {
                        index,
                        point,
                        samples: Vec::new(),
                        tdoa: Vec::new(),
                    },
                    format!("add point {id}"),
                    None,
                );
                self.selection = Selection::Point(id);
            }
            AppCommand::DeletePoint(i) => {
                let Some(id) = self.doc.project().points.get(i).map(|p| p.id.clone()) else {
                    return;
                };
                self.edit(
                    Edit::RemovePoint { index: i },
                    format!("delete point {id}"),
                    None,
                );
                self.keep_selection_valid();
            }
            AppCommand::RestoreRecovery => {
                self.modal = None;
                if let Some(r) = self.recovered.take() {
                    let name = r.project.name.clone();
                    let files = r.files().to_vec();
                    self.replace_document(ctx, r.project, r.path);
                    self.doc.mark_unsaved();
                    self.status = format!("Restored unsaved work on {name}: save it to keep it");
                    // Adopt it: written as this instance's recovery state, then the crashed
                    // instance's files go (in this order, on the worker).
                    self.autosaved_state = None;
                    self.autosave_queued = false;
                    self.autosave_now();
                    self.forget_recovered(files);
                }
            }
            AppCommand::DiscardRecovery => {
                self.modal = None;
                if let Some(r) = self.recovered.take() {
                    self.forget_recovered(r.files().to_vec());
                }
            }
            AppCommand::ConfirmSave => {
                if let Some(Modal::Unsaved(pending)) = self.modal.take() {
                    match self.doc.path().map(Path::to_path_buf) {
                        Some(p) => self.start_save(p, Some(pending), true),
                        None => self.ask_path(PathPurpose::SaveProject {
                            then: Some(pending),
                        }),
                    }
                }
            }
            AppCommand::ConfirmDiscard => {
                if let Some(Modal::Unsaved(pending)) = self.modal.take() {
                    self.go_on(ctx, pending);
                }
            }
            AppCommand::ConfirmCancel => self.modal = None,
            AppCommand::Quit => self.guarded(ctx, Pending::Quit),
            AppCommand::DismissMessage => self.modal = None,
            AppCommand::Notify(text) => self.status = text,
            AppCommand::Capture(c) => self.capture_command(c),
        }
    }

    fn cancel_file_job(&mut self, id: u64) {
        if self.jobs.cancel(id) {
            self.status = "Cancelling…".into();
        }
    }

    /// The path prompt's confirm button (or Enter).
    fn prompt_confirm(&mut self) {
        let Some(prompt) = self.prompt.as_mut() else {
            return;
        };
        let path = match prompt.path() {
            Ok(p) => p,
            Err(e) => {
                prompt.error = Some(e);
                return;
            }
        };
        prompt.error = None;
        prompt.busy = true;
        let replace = prompt.replace;
        match prompt.purpose.clone() {
            PathPurpose::OpenProject => {
                self.prompt = None;
                self.open_path_now(&path);
            }
            PathPurpose::SaveProject { then } => self.start_save(path, then, replace),
            PathPurpose::Export(format) => self.start_export(path, format, replace),
            PathPurpose::ComparePoses => {
                self.prompt = None;
                self.compare_pose_file(&path);
            }
        }
    }

    fn keep_selection_valid(&mut self) {
        let p = self.doc.project();
        let valid = match &self.selection {
            Selection::None => true,
            Selection::Sensor(id) => p.sensor_index(id).is_some(),
            Selection::Point(id) => p.point_index(id).is_some(),
        };
        if !valid {
            self.selection = Selection::None;
        }
    }

    /// Work before drawing: background results, dropped files, shortcuts, closing, autosave.
    pub fn logic_pass(&mut self, ctx: &egui::Context) {
        for done in self.jobs.poll() {
            self.job_done(ctx, done);
        }
        if let Some(prompt) = self.prompt.as_mut()
            && prompt.poll_browse().is_some()
        {
            // A file chosen in the system dialog: carry on as if typed and confirmed.
            self.commands.push(AppCommand::PromptConfirm);
        }
        self.poll_import_browse();
        if self.jobs.busy().is_some()
            || self.prompt.as_ref().is_some_and(PathPrompt::browsing)
            || self.import_browse.is_some()
        {
            ctx.request_repaint_after(std::time::Duration::from_millis(50));
        }
        self.doc.update();
        self.poll_initialisation();
        self.poll_capture(ctx);
        if !self.deferred.is_empty() && self.doc.live().is_current() {
            self.send_deferred();
        }
        if self.doc.live().progress().is_some() {
            ctx.request_repaint_after(std::time::Duration::from_millis(100));
        }
        // Files dropped on the window.
        let dropped: Vec<PathBuf> = ctx.input(|i| {
            i.raw
                .dropped_files
                .iter()
                .map(|f| f.path().to_path_buf())
                .collect()
        });
        for path in dropped {
            if self.modal.is_some() {
                self.status = format!(
                    "{} was not opened: answer the open question first",
                    path.display()
                );
            } else {
                self.dropped(path);
            }
        }
        // Shortcuts (not while a text field has the keyboard: it has its own undo).
        if !ctx.egui_wants_keyboard_input() && self.modal.is_none() {
            // One table for the menus, the shortcuts window and these key presses.
            let pressed = super::shortcuts::pressed(ctx);
            self.commands.extend(pressed);
        }
        // A gesture (drag, typing) ends when nothing is held or focused. A recording is a
        // gesture too (all its additions one undo step): it ends when the recording stops.
        let idle = !ctx.input(|i| i.pointer.any_down()) && ctx.memory(|m| m.focused().is_none());
        if idle && self.capture.recorder().recording().is_none() {
            self.doc.end_gesture();
        }
        // Closing with unsaved changes asks first.
        if ctx.input(|i| i.viewport().close_requested()) {
            if self.doc.is_dirty() && !self.allow_close {
                ctx.send_viewport_cmd(ViewportCommand::CancelClose);
                self.modal = Some(Modal::Unsaved(Pending::Quit));
            } else {
                self.clear_recovery();
            }
        }
        // Autosave.
        let now = ctx.input(|i| i.time);
        if now - self.last_autosave_s >= self.options.autosave_interval_s {
            self.last_autosave_s = now;
            self.autosave_now();
        }
        if self.doc.is_dirty() && self.autosaved_state != Some(self.doc.state()) {
            // Wake up for the autosave even if the user does nothing more.
            let wait = self.options.autosave_interval_s - (now - self.last_autosave_s);
            ctx.request_repaint_after(std::time::Duration::from_secs_f64(wait.clamp(0.1, 3600.0)));
        }
        let title = self.window_title();
        if title != self.title {
            ctx.send_viewport_cmd(ViewportCommand::Title(title.clone()));
            self.title = title;
        }
        self.cache.refresh(&self.doc, &self.selection);
    }

    /// Picks up the import window's system dialog: a chosen file fills its field and is read.
    fn poll_import_browse(&mut self) {
        let Some((rx, visits, started)) = &self.import_browse else {
            return;
        };
        let Ok(answer) = rx.try_recv() else {
            return;
        };
        let (visits, quick) = (*visits, started.elapsed().as_millis() < 1500);
        self.import_browse = None;
        let Some(d) = self.import.as_mut() else {
            return;
        };
        d.browsing = false;
        match answer {
            Some(p) => {
                let text = p.display().to_string();
                if visits {
                    d.visits_text = text;
                } else {
                    d.path_text = text;
                }
                if !d.path_text.trim().is_empty() {
                    let (kind, path) = (d.kind, PathBuf::from(d.path_text.trim()));
                    self.commands.push(AppCommand::PreviewImport { kind, path });
                }
            }
            None if quick => {
                d.note = Some(
                    "The system file dialog could not open (no desktop portal is running): \
                     type the path."
                        .into(),
                )
            }
            None => {}
        }
    }

    fn dropped(&mut self, path: PathBuf) {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        match ext.as_str() {
            "ron" => self.commands.push(AppCommand::Open(path)),
            // Vendor logs (u-blox +UUDF, Silicon Labs captures) come as .log or .txt.
            "csv" | "log" | "txt" => {
                // The header says what the file holds: read on the worker.
                let project = self.doc.shared();
                let against = (self.doc_generation, self.doc.state());
                let file = path.clone();
                self.jobs.spawn_tracked(
                    JobKind::Import,
                    format!("Reading {}", path.display()),
                    &file,
                    move |job| {
                        job.begin(std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0));
                        match ImportKind::guess(&path) {
                            Some(kind) => {
                                let preview = ImportPreview::new_with(
                                    &project,
                                    (kind, path, None),
                                    (ImportMode::Merge, None, VendorChoice::default()),
                                    job.progress(),
                                );
                                JobDone::Previewed {
                                    against,
                                    confirm: false,
                                    open_window: true,
                                    cancelled: job.cancelled() && preview.outcome.is_err(),
                                    preview: Box::new(preview),
                                }
                            }
                            None => JobDone::UnknownCsv(path),
                        }
                    },
                );
            }
            _ => self.message(
                "Cannot open this file",
                format!(
                    "{}: drop a project (.ron), a CSV file or a vendor log (.log, .txt)",
                    path.display()
                ),
            ),
        }
    }

    /// Draws one frame and carries out the commands it produced.
    pub fn ui_pass(&mut self, ui: &mut egui::Ui) {
        self.cache.refresh(&self.doc, &self.selection);
        views::draw(self, ui);
        let ctx = ui.ctx().clone();
        self.apply_pending(&ctx);
        self.cache.refresh(&self.doc, &self.selection);
    }
}

/// Runs `write` (on the worker) unless `path` exists and replacing it was not confirmed.
fn write_unless_exists(
    path: &Path,
    replace: bool,
    write: impl FnOnce() -> Result<(), crate::io::IoError>,
) -> Result<(), SaveError> {
    if !replace && path.exists() {
        Err(SaveError::Exists)
    } else {
        write().map_err(SaveError::Io)
    }
}

/// Which parts of each sensor's rough pose are known, by sensor id.
fn known_parts(p: &Project) -> std::collections::HashMap<String, RoughKnown> {
    p.sensors
        .iter()
        .map(|s| (s.id.clone(), s.rough_known))
        .collect()
}

/// The first sensor, selected when a project opens (nothing without sensors).
fn first_sensor(p: &Project) -> Selection {
    p.sensors
        .first()
        .map(|s| Selection::Sensor(s.id.clone()))
        .unwrap_or_default()
}

fn site_centre(p: &Project) -> nalgebra::Vector3<f64> {
    let n = p.points.len().max(1) as f64;
    let mut c = p
        .points
        .iter()
        .fold(nalgebra::Vector3::zeros(), |acc, q| acc + q.point_in_world)
        / n;
    c.z = p
        .sensors
        .iter()
        .rev()
        .find(|s| s.rough_known.position)
        .map_or(2.0, |s| s.rough_pose.position_m.z);
    c
}

fn capitalised(verb: &str) -> String {
    let mut c = verb.chars();
    c.next()
        .map(|f| f.to_uppercase().chain(c).collect())
        .unwrap_or_default()
}

fn format_age(secs: u64) -> String {
    match secs {
        0..=119 => format!("{secs} s ago"),
        120..=7199 => format!("{} min ago", secs / 60),
        _ => format!("{} h ago", secs / 3600),
    }
}

impl eframe::App for BoresightApp {
    fn logic(&mut self, ctx: &egui::Context, _frame: &mut eframe::Frame) {
        if self.frame_log.is_some() {
            self.frame_started = Some(std::time::Instant::now());
        }
        self.logic_pass(ctx);
    }

    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let started = self.frame_started.take();
        let started =
            (self.frame_log.is_some()).then(|| started.unwrap_or_else(std::time::Instant::now));
        self.frame_ms = frame.info().cpu_usage.map(|s| s * 1000.0);
        self.ui_pass(ui);
        if let (Some(log), Some(t)) = (self.frame_log.as_mut(), started) {
            log.record(t, self.jobs.busy_shown() || !self.deferred.is_empty());
            if let Some(copy) = log.due() {
                // Off this thread, in the order of the other file work.
                self.jobs.spawn("Writing the frame-time log", move || {
                    if let Err(e) = copy.write() {
                        eprintln!("boresight: {e}");
                    }
                    JobDone::Nothing
                });
            }
        }
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        self.save_settings(storage);
    }

    fn on_exit(&mut self) {
        // A clean exit with nothing unsaved leaves no recovery file; with unsaved changes
        // (the user chose to discard them, or the exit was forced) the last autosave stays
        // only if they were not discarded.
        if !self.doc.is_dirty() || self.allow_close {
            self.clear_recovery();
        }
        // A forced exit with unsaved changes keeps them in the recovery file; then queued
        // writes (a save just asked for, the recovery file) finish: the window is gone, so
        // waiting blocks nothing.
        if self.doc.is_dirty() && !self.allow_close {
            self.autosave_queued = false;
            self.autosave_now();
        }
        // Writes that waited for the solve go now (the window is gone: waiting blocks nothing).
        if !self.deferred.is_empty() {
            self.doc.finish();
            self.send_deferred();
        }
        // The frame-time log is written by the worker, after the window closed.
        if let Some(log) = self.frame_log.take() {
            self.jobs.spawn("Writing the frame-time log", move || {
                if let Err(e) = log.write() {
                    eprintln!("boresight: {e}");
                }
                JobDone::Nothing
            });
        }
        let _ = self.jobs.wait();
    }
}
