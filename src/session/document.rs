//! The open project: its file, undo history, unsaved state and live solve.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::geometry::Pose;
use crate::io::{IoError, save_project};
use crate::model::Project;
use crate::solve::SolveReport;

use super::{Edit, EditError, History, LiveSolve, MergeKey};

/// One open project.
#[derive(Debug)]
pub struct Document {
    /// Shared with workers (saves, evaluations, aggregation) as a snapshot: an edit while one
    /// runs copies the project once (copy on write), so no worker ever needs a deep copy.
    project: Arc<Project>,
    path: Option<PathBuf>,
    history: History,
    /// History state at the last save or open; `None` if never saved.
    saved_state: Option<u64>,
    live: LiveSolve,
    /// Rough poses as they were when the project was opened, for "reset".
    opened_rough: HashMap<String, Pose>,
    /// `(series, samples)` of the project, kept with every edit: views ask for it every frame,
    /// and counting reaches into each series' shared columns (a cache miss per series).
    sample_counts: (usize, usize),
}

impl Document {
    /// Opens `project` (read from `path`, if any) and solves it. It starts unmodified.
    pub fn new(project: Project, path: Option<PathBuf>) -> Self {
        let history = History::default();
        let saved_state = Some(history.state());
        let opened_rough = project
            .sensors
            .iter()
            .map(|s| (s.id.clone(), s.rough_pose))
            .collect();
        let mut doc = Self {
            project: Arc::new(project),
            path,
            history,
            saved_state,
            live: LiveSolve::new(),
            opened_rough,
            sample_counts: (0, 0),
        };
        doc.count_samples();
        doc.live.restart(&doc.project);
        doc.live.update(&mut doc.project);
        doc
    }

    /// The project as edited.
    pub fn project(&self) -> &Project {
        &self.project
    }

    /// Number of raw samples in the project (kept up to date with every edit).
    pub fn sample_count(&self) -> usize {
        self.sample_counts.1
    }

    /// Number of sample series in the project.
    pub fn series_count(&self) -> usize {
        self.sample_counts.0
    }

    fn count_samples(&mut self) {
        self.sample_counts = (self.project.samples.len(), self.project.sample_count());
    }

    /// The project as it is now, shared (a worker's snapshot: no copy is made).
    pub fn shared(&self) -> Arc<Project> {
        Arc::clone(&self.project)
    }

    /// The file it was opened from or last saved to.
    pub fn path(&self) -> Option<&Path> {
        self.path.as_deref()
    }

    /// True if there are changes since the last save (or open).
    pub fn is_dirty(&self) -> bool {
        self.saved_state != Some(self.history.state())
    }

    /// Marks the document as needing a save (e.g. restored from a recovery file).
    pub fn mark_unsaved(&mut self) {
        self.saved_state = None;
    }

    /// The history state id (changes with every edit, undo and redo).
    pub fn state(&self) -> u64 {
        self.history.state()
    }

    /// The live solve (reports, progress).
    pub fn live(&self) -> &LiveSolve {
        &self.live
    }

    /// The live solve, to configure it.
    pub fn live_mut(&mut self) -> &mut LiveSolve {
        &mut self.live
    }

    /// The report of sensor `index`, once solved.
    pub fn report(&self, index: usize) -> Option<&SolveReport> {
        self.live.report(index)
    }

    /// The configuration of the site adjustment the project gets (`PerSensor`: none runs);
    /// `auto` resolved ([`crate::calibrate::resolve`]).
    pub fn site_kind(&self) -> crate::model::Adjustment {
        self.live.site_kind()
    }

    /// The site adjustment of the current solutions, once it ran (TDOA, the hybrid, a joint
    /// adjustment). While it is there, the project's solutions are its poses.
    pub fn site_adjustment(&self) -> Option<&crate::calibrate::SiteAdjustment> {
        self.live.site_adjustment()
    }

    /// Why the site adjustment could not run (the per-sensor solutions show meanwhile).
    pub fn site_adjustment_error(&self) -> Option<&str> {
        self.live.site_adjustment_error()
    }

    /// True while the site adjustment is wanted and not yet computed.
    pub fn site_adjustment_pending(&self) -> bool {
        self.live.site_adjustment_pending()
    }

    /// Sensor `index` as the site adjustment solved it, when it ran.
    pub fn site_sensor(&self, index: usize) -> Option<&crate::calibrate::SensorAdjusted> {
        self.live.site_adjustment()?.sensors.get(index)
    }

    /// The pose shown (and exported) for sensor `index` and its status: the site
    /// adjustment's when it ran, else the per-sensor solve's.
    pub fn shown_pose(&self, index: usize) -> Option<(Pose, crate::model::Status)> {
        match self.site_sensor(index) {
            Some(s) => Some((s.pose, s.status)),
            None => self.report(index).map(|r| (r.pose, r.status())),
        }
    }

    /// The rough pose a sensor had when the project was opened.
    pub fn opened_rough_pose(&self, sensor_id: &str) -> Option<Pose> {
        self.opened_rough.get(sensor_id).copied()
    }

    /// Applies an edit as one undo step (or part of the open gesture `merge`) and re-solves
    /// what it touched. A refused edit changes nothing.
    pub fn apply(
        &mut self,
        edit: Edit,
        label: impl Into<String>,
        merge: Option<MergeKey>,
    ) -> Result<(), EditError> {
        if edit.is_noop(&self.project) {
            return Ok(());
        }
        let (inverse, changes) = edit.apply(Arc::make_mut(&mut self.project))?;
        self.count_samples();
        self.live.invalidate(&changes, &self.project);
        self.history.push(inverse, label.into(), merge);
        self.live.update(&mut self.project);
        Ok(())
    }

    /// Ends the open gesture (pointer released).
    pub fn end_gesture(&mut self) {
        self.history.end_gesture();
    }

    /// Undoes the last step; returns its label, or `None` if there was nothing to undo. An
    /// inverse applies to the state it was made from, so an error here is a bug; it is
    /// returned (and the project left as it was), never swallowed.
    pub fn undo(&mut self) -> Result<Option<String>, EditError> {
        let Some((edit, label)) = self.history.undo_edit() else {
            return Ok(None);
        };
        let (edit, label) = (edit.clone(), label.to_owned());
        let (redo, changes) = edit.apply(Arc::make_mut(&mut self.project))?;
        self.count_samples();
        self.live.invalidate(&changes, &self.project);
        self.history.undone(redo);
        self.live.update(&mut self.project);
        Ok(Some(label))
    }

    /// Redoes the last undone step; returns its label (see [`Document::undo`]).
    pub fn redo(&mut self) -> Result<Option<String>, EditError> {
        let Some((edit, label)) = self.history.redo_edit() else {
            return Ok(None);
        };
        let (edit, label) = (edit.clone(), label.to_owned());
        let (undo, changes) = edit.apply(Arc::make_mut(&mut self.project))?;
        self.count_samples();
        self.live.invalidate(&changes, &self.project);
        self.history.redone(undo);
        self.live.update(&mut self.project);
        Ok(Some(label))
    }

    /// What Undo would undo.
    pub fn undo_label(&self) -> Option<&str> {
        self.history.undo_label()
    }

    /// What Redo would redo.
    pub fn redo_label(&self) -> Option<&str> {
        self.history.redo_label()
    }

    /// Picks up finished background work; true if reports changed.
    pub fn update(&mut self) -> bool {
        self.live.update(&mut self.project)
    }

    /// Waits for background work: afterwards every sensor has a report.
    pub fn finish(&mut self) -> bool {
        self.live.finish(&mut self.project)
    }

    /// Solves everything again from the rough poses (the "re-solve" button).
    pub fn resolve_all(&mut self) {
        self.live.restart(&self.project);
        self.live.update(&mut self.project);
    }

    /// The project with its current solutions (waits for background solves) and the history
    /// state it is at: what a save on another thread writes.
    pub fn snapshot(&mut self) -> (Arc<Project>, u64) {
        self.finish();
        (self.shared(), self.history.state())
    }

    /// Records that the project as it was at `state` was saved to `path` (see
    /// [`Document::snapshot`]): it is unmodified if nothing changed since.
    pub fn mark_saved(&mut self, path: PathBuf, state: u64) {
        self.path = Some(path);
        self.saved_state = Some(state);
    }

    /// Saves atomically to `path` (with the current solutions) and makes it the document's
    /// file. On failure the file on disk and the document are unchanged.
    pub fn save_to(&mut self, path: &Path) -> Result<(), IoError> {
        self.finish();
        save_project(path, &self.project)?;
        self.path = Some(path.to_path_buf());
        self.saved_state = Some(self.history.state());
        Ok(())
    }
}
