//! The Accuracy tab: how well this site will locate tags with each method's poses — the
//! percentile table of XY and 3D error (thesis Table 4.4), each calibrated set's verdict
//! against the rough poses on the held-out fixes (only a better one is ever recommended), and
//! the CDFs of XY and 3D error per method with the 90 % line (Figure 5.14). Recomputed when the project or a solve changes; on large
//! sites only on request. The evaluation (leave-one-out re-solves the sensors that saw each
//! point, and every epoch is a fix) runs on a worker thread; the tab shows the points done, the
//! fixes so far and a Cancel button meanwhile, and a superseded evaluation is cancelled. When
//! nothing could be evaluated (e.g. no point seen by two sensors at once) the tab and the status
//! bar say so and why, and recommend nothing.
//!
//! Fixes are made per sample, per 1 s window and per dwell (the evaluation's granularities,
//! [`crate::locate::Granularity`]): a "granularity" selector picks which rows the table, the
//! CDF plots and the site view's fix arrows show, and a line per calibrated method says its
//! verdict at every granularity. The CDFs and arrows of every granularity are made on the
//! worker, with the evaluation: switching is a lookup, not a computation on the UI thread.

use egui_plot::{HLine, Line, Plot, PlotPoint, PlotPoints};

use super::ViewCtx;
use crate::app::AppCommand;
use std::sync::Arc;

use crate::locate::{
    EvalOptions, EvalProgress, Evaluation, Granularity, Holdout, Verdict, evaluate_with,
};
use crate::solve::SiteData;

/// Above this many samples the evaluation runs only when asked (leave-one-out re-solves
/// every sensor once per point).
const AUTO_SAMPLES: usize = 50_000;

/// An evaluation stops after this long (then it reports how far it got, and judges nothing).
const BUDGET: std::time::Duration = std::time::Duration::from_secs(600);

/// What an evaluation was computed from: document generation, edit state, solve version, and
/// the known tag height (bits of the f64).
type Key = (u64, u64, usize, Option<u64>, u64);

/// Per method: CDF of XY error, CDF of 3D error.
type Curves = Vec<(String, [Vec<PlotPoint>; 2])>;

/// What the worker sends back: the evaluation, why pose files could not be read, and per
/// granularity the CDF curves, the plots' x ranges and the flexible fixes' arrows.
struct Outcome {
    evaluation: Evaluation,
    file_errors: Vec<String>,
    views: Vec<GranularityView>,
}

/// What the tab draws at one granularity (made on the worker).
#[derive(Debug)]
struct GranularityView {
    granularity: Granularity,
    curves: Curves,
    /// The plots' x range (m): 1.5 × the largest finite p95 at this granularity.
    x_max_m: [f64; 2],
    arrows: Option<FixArrows>,
}

impl GranularityView {
    fn of(e: &Evaluation, g: Granularity) -> Self {
        let x_max_m = [0, 1].map(|k| {
            let p95 = e
                .methods_at(g)
                .map(|m| if k == 0 { m.xy_m[2] } else { m.xyz_m[2] })
                .filter(|v| v.is_finite())
                .fold(0.0, f64::max);
            if p95 > 0.0 { 1.5 * p95 } else { 1.0 }
        });
        Self {
            granularity: g,
            curves: curves(e, g),
            x_max_m,
            arrows: fix_arrows(e, g),
        }
    }
}

/// How the selector names a granularity.
fn granularity_name(g: Granularity) -> String {
    match g {
        Granularity::Sample => "per sample".to_owned(),
        Granularity::Window(w) => format!("{w} s windows"),
        Granularity::Dwell => "per dwell".to_owned(),
    }
}

/// The flexible method's fixes as arrows from the true to the estimated position, in three
/// bins of 3D error (≤ p50, ≤ p90, beyond), for the plan (0) and elevation (1) views.
#[derive(Debug, Clone, Default)]
pub struct FixArrows {
    /// Per view, per bin: (tails at the truth, heads at the estimates).
    pub bins: [[(Vec<PlotPoint>, Vec<PlotPoint>); 3]; 2],
    /// The bin limits (m): p50 and p90 of the 3D error.
    pub limits_m: [f64; 2],
    /// Per arrow (every bin): per view its tail and head, and what hovering it tells.
    pub arrows: Vec<ArrowInfo>,
    /// The point ids the arrows refer to.
    pub points: Vec<String>,
}

/// One fix arrow, for hovering (the text is made only for the arrow hovered: a big site has
/// hundreds of thousands).
#[derive(Debug, Clone, PartialEq)]
pub struct ArrowInfo {
    /// Per view (plan, elevation): `[tail at the truth, head at the fix]`.
    pub ends: [[[f64; 2]; 2]; 2],
    /// Index into [`FixArrows::points`].
    pub point: usize,
    /// The epoch's index within its point.
    pub epoch: usize,
    /// The epoch's time, if the samples have times.
    pub time_s: Option<f64>,
    /// 3D and XY error (m).
    pub error_m: [f64; 2],
}

impl FixArrows {
    /// What hovering an arrow tells, e.g. "fix at T3, epoch 17 (t = 12.30 s): 3D error
    /// 12.4 cm, XY 8.1 cm".
    pub fn describe(&self, a: &ArrowInfo) -> String {
        let when = a
            .time_s
            .map_or(String::new(), |t| format!(" (t = {t:.2} s)"));
        format!(
            "fix at {}, epoch {}{when}: 3D error {} cm, XY {} cm",
            self.points.get(a.point).map_or("?", String::as_str),
            a.epoch,
            cm(a.error_m[0]),
            cm(a.error_m[1])
        )
    }

    /// The arrow nearest to `at` in `view` by `distance` (e.g. screen pixels from a point to a
    /// segment), if within `limit`.
    pub fn nearest(
        &self,
        view: usize,
        limit: f32,
        distance: impl Fn([f64; 2], [f64; 2]) -> f32,
    ) -> Option<&ArrowInfo> {
        self.arrows
            .iter()
            .map(|a| (distance(a.ends[view][0], a.ends[view][1]), a))
            .filter(|(d, _)| *d <= limit)
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, a)| a)
    }
}

fn fix_arrows(e: &Evaluation, g: Granularity) -> Option<FixArrows> {
    let m = e.methods_at(g).find(|m| m.name == "flexible")?;
    let limits_m = [m.xyz_m[0], m.xyz_m[1]];
    let mut out = FixArrows {
        limits_m,
        ..FixArrows::default()
    };
    // Per point: its index in `out.points` and the epochs seen so far (fixes are in epoch
    // order per point, one point's fixes together).
    let mut current: Option<(usize, usize)> = None;
    for f in e.fixes_of("flexible", g) {
        let (point, epoch) = match current {
            Some((k, n)) if out.points.get(k) == Some(&f.point) => (k, n),
            _ => {
                out.points.push(f.point.clone());
                (out.points.len() - 1, 0)
            }
        };
        current = Some((point, epoch + 1));
        let Some(est) = f.estimate else { continue };
        let err = f.error_xyz_m();
        out.arrows.push(ArrowInfo {
            ends: [
                [[f.truth.x, f.truth.y], [est.x, est.y]],
                [[f.truth.x, f.truth.z], [est.x, est.z]],
            ],
            point,
            epoch,
            time_s: f.time_s,
            error_m: [err, f.error_xy_m()],
        });
        let bin = if err <= limits_m[0] {
            0
        } else if err <= limits_m[1] {
            1
        } else {
            2
        };
        for (view, (a, b)) in [
            ((f.truth.x, f.truth.y), (est.x, est.y)),
            ((f.truth.x, f.truth.z), (est.x, est.z)),
        ]
        .into_iter()
        .enumerate()
        {
            out.bins[view][bin].0.push(PlotPoint::new(a.0, a.1));
            out.bins[view][bin].1.push(PlotPoint::new(b.0, b.1));
        }
    }
    Some(out)
}

/// View state: the last evaluation, what it was computed from, and the one being computed.
#[derive(Debug, Default)]
pub struct AccuracyView {
    /// Fixes assume the tag at this height (m): "2D mode", as many installations run.
    pub known_height_m: Option<f64>,
    key: Option<Key>,
    evaluation: Option<Evaluation>,
    /// Per granularity: the CDFs, the plots' x range (1.5 × the largest finite p95, so that
    /// one wild fix — a ray nearly parallel to the floor in 2D mode lands kilometres away —
    /// does not squash the curves against the axis) and the arrows. The plots are refitted
    /// with each new evaluation and each change of granularity.
    views: Vec<GranularityView>,
    /// The granularity shown (`None`: the evaluation's first).
    granularity: Option<Granularity>,
    refit: bool,
    /// The tab has been shown (the site view draws the fixes from then on).
    shown: bool,
    /// The evaluation being computed (its progress and cancel flag), and why pose files could
    /// not be read for it.
    pending: Option<Pending>,
    /// Saved pose files (solved-pose CSV) compared with the methods, re-read at each
    /// evaluation so that they follow the project's sensors.
    pose_files: Vec<std::path::PathBuf>,
    files_version: u64,
    /// Why a pose file could not be read at the last evaluation.
    file_errors: Vec<String>,
}

/// A running evaluation.
#[derive(Debug)]
struct Pending {
    key: Key,
    rx: std::sync::mpsc::Receiver<Outcome>,
    progress: Arc<EvalProgress>,
}

fn curves(e: &Evaluation, g: Granularity) -> Curves {
    e.methods_at(g)
        .map(|m| {
            let own = || e.fixes_of(&m.name, g);
            let mut xy: Vec<f64> = own().map(|f| f.error_xy_m()).collect();
            let mut xyz: Vec<f64> = own().map(|f| f.error_xyz_m()).collect();
            (
                m.name.clone(),
                [
                    crate::app::plot_cache::cdf_of(&mut xy, m.fixes),
                    crate::app::plot_cache::cdf_of(&mut xyz, m.fixes),
                ],
            )
        })
        .collect()
}

/// The median height of the points (where a tag is usually carried), 1 m without points.
fn typical_height_m(project: &crate::model::Project) -> f64 {
    let mut z: Vec<f64> = project.points.iter().map(|p| p.point_in_world.z).collect();
    if z.is_empty() {
        1.0
    } else {
        crate::stats::median(&mut z).unwrap_or(1.0)
    }
}

fn cm(v: f64) -> String {
    if v.is_finite() {
        format!("{:.1}", 100.0 * v)
    } else {
        "failed".into()
    }
}

impl AccuracyView {
    /// The last evaluation shown.
    pub fn evaluation(&self) -> Option<&Evaluation> {
        self.evaluation.as_ref()
    }

    /// Waits for the evaluation being computed, if any (tests, scripts).
    pub fn wait(&mut self) {
        if let Some(p) = self.pending.take()
            && let Ok(outcome) = p.rx.recv()
        {
            self.accept(p.key, outcome);
        }
    }

    /// The granularity shown: the one selected if the evaluation has it, else its first.
    pub fn granularity(&self) -> Granularity {
        let e = self.evaluation.as_ref();
        match self.granularity {
            Some(g) if e.is_none_or(|e| e.granularities.contains(&g)) => g,
            _ => e.map_or(Granularity::Sample, Evaluation::primary),
        }
    }

    /// Shows granularity `g` (the table, the CDFs and the arrows follow).
    pub fn select_granularity(&mut self, g: Granularity) {
        if self.granularity() != g {
            self.refit = true;
        }
        self.granularity = Some(g);
    }

    fn view(&self) -> Option<&GranularityView> {
        let g = self.granularity();
        self.views.iter().find(|v| v.granularity == g)
    }

    /// The CDF of `method` (`which`: 0 XY, 1 3D error) at the granularity shown.
    pub fn curve(&self, method: &str, which: usize) -> Option<&[PlotPoint]> {
        self.view()?
            .curves
            .iter()
            .find(|(n, _)| n == method)
            .and_then(|(_, c)| c.get(which))
            .map(Vec::as_slice)
    }

    /// The flexible fixes (at the granularity shown) as arrows for the site view (once
    /// evaluated, and once the user has looked at the Accuracy tab: until then the site view
    /// stays uncluttered).
    pub fn arrows(&self) -> Option<&FixArrows> {
        self.view()
            .and_then(|v| v.arrows.as_ref())
            .filter(|_| self.shown)
    }

    fn accept(&mut self, key: Key, outcome: Outcome) {
        self.file_errors = outcome.file_errors;
        self.views = outcome.views;
        self.refit = true;
        self.evaluation = Some(outcome.evaluation);
        self.key = Some(key);
    }

    fn poll(&mut self) {
        let Some(p) = &self.pending else {
            return;
        };
        match p.rx.try_recv() {
            Ok(outcome) => {
                let key = p.key;
                self.pending = None;
                self.accept(key, outcome);
            }
            Err(std::sync::mpsc::TryRecvError::Empty) => {}
            Err(std::sync::mpsc::TryRecvError::Disconnected) => self.pending = None,
        }
    }

    fn compute(&mut self, ctx: &egui::Context, v: &ViewCtx<'_>, key: Key) {
        if self.pending.as_ref().is_some_and(|p| p.key == key) {
            return;
        }
        let project = v.doc.shared();
        let data = SiteData {
            sensors: (0..project.sensors.len())
                .filter_map(|i| v.doc.live().data(i).cloned())
                .collect(),
        };
        if data.sensors.len() != project.sensors.len() {
            return; // still aggregating
        }
        // A superseded evaluation stops at its next point.
        if let Some(old) = self.pending.take() {
            old.progress.cancel();
        }
        let (tx, rx) = std::sync::mpsc::channel();
        let progress = Arc::new(EvalProgress::with_budget(BUDGET));
        let worker_progress = Arc::clone(&progress);
        let ctx = ctx.clone();
        let known_z_m = self.known_height_m;
        let pose_files = self.pose_files.clone();
        std::thread::spawn(move || {
            // The pose files are read here, off the UI thread, against this project.
            let mut errors = Vec::new();
            let mut extra = Vec::new();
            for path in &pose_files {
                match crate::io::read_pose_set(path, &project) {
                    Ok(set) => extra.push(set),
                    Err(e) => errors.push(e.to_string()),
                }
            }
            crate::io::name_pose_sets(&mut extra);
            let mut options = EvalOptions::default();
            options.fix.known_z_m = known_z_m;
            let e = evaluate_with(&project, &data, &extra, &options, &worker_progress);
            // The curves and arrows of every granularity, here rather than on the UI thread.
            let views = e
                .granularities
                .iter()
                .map(|&g| GranularityView::of(&e, g))
                .collect();
            // The tab may be gone (another project): then nobody listens, which is fine.
            let _ = tx.send(Outcome {
                evaluation: e,
                file_errors: errors,
                views,
            });
            ctx.request_repaint();
        });
        self.pending = Some(Pending { key, rx, progress });
    }

    /// Compares the poses of a solved-pose CSV too (from the next evaluation on).
    pub fn add_pose_file(&mut self, path: std::path::PathBuf) {
        if !self.pose_files.contains(&path) {
            self.pose_files.push(path);
            self.files_version += 1;
        }
    }

    /// Stops comparing the k-th pose file.
    pub fn remove_pose_file(&mut self, k: usize) {
        if k < self.pose_files.len() {
            self.pose_files.remove(k);
            self.files_version += 1;
        }
    }

    /// The pose files compared.
    pub fn pose_files(&self) -> &[std::path::PathBuf] {
        &self.pose_files
    }

    fn key(&self, v: &ViewCtx<'_>, generation: u64) -> Key {
        (
            generation,
            v.doc.state(),
            v.doc.live().version() as usize,
            self.known_height_m.map(f64::to_bits),
            self.files_version,
        )
    }

    /// Takes a finished evaluation and, on small sites, starts a new one when the project, a
    /// solve or the options changed (not while a pointer is held: a drag evaluates once, at its
    /// end). Runs every frame, whichever tab is shown, so the status bar can tell.
    pub fn update(&mut self, ctx: &egui::Context, v: &ViewCtx<'_>, generation: u64) {
        self.poll();
        let key = self.key(v, generation);
        let stale = self.key != Some(key) && self.pending.as_ref().is_none_or(|p| p.key != key);
        if stale
            && v.doc.sample_count() <= AUTO_SAMPLES
            && v.doc.live().is_current()
            && !ctx.input(|i| i.pointer.any_down())
        {
            self.compute(ctx, v, key);
        }
    }

    /// One line for the status bar: the pose set to use on the held-out fixes, and whether
    /// it is a warning (no calibration beats the rough poses); `None` before an evaluation or
    /// when it is out of date.
    pub fn summary(&self, v: &ViewCtx<'_>, generation: u64) -> Option<(String, bool)> {
        if let Some(p) = &self.pending {
            let (done, total, fixes) = p.progress.counts();
            return Some((
                format!("evaluating accuracy: {done}/{total} points, {fixes} fixes"),
                false,
            ));
        }
        let e = self.evaluation.as_ref()?;
        if self.key != Some(self.key(v, generation)) {
            return None;
        }
        // Nothing evaluated: say so, as information (no fixes are no evidence of a problem).
        if let Some(reason) = e.not_evaluated {
            return Some((
                format!("held-out fixes: {} (Accuracy tab)", reason.explain()),
                false,
            ));
        }
        if e.too_few_places().is_some() {
            return Some((
                "held-out fixes: too few places to compare poses (Accuracy tab)".to_owned(),
                true,
            ));
        }
        let best = e.recommended()?;
        Some(if best.name == "manual" {
            (
                "held-out fixes: no calibration beats the rough poses (Accuracy tab)".to_owned(),
                true,
            )
        } else {
            (
                format!(
                    "held-out fixes: {} is best, 3D p90 {} cm (Accuracy tab)",
                    best.name,
                    cm(best.xyz_m[1])
                ),
                false,
            )
        })
    }

    /// Draws the tab.
    pub fn ui(&mut self, ui: &mut egui::Ui, v: &mut ViewCtx<'_>, generation: u64) {
        self.shown = true;
        let key = self.key(v, generation);
        ui.horizontal(|ui| {
            if ui
                .button("Evaluate")
                .on_hover_text("Locate the tag at the held-out points with every method's poses")
                .clicked()
            {
                self.compute(ui.ctx(), v, key);
            }
            let mut known = self.known_height_m.is_some();
            if ui
                .checkbox(&mut known, "tag height known")
                .on_hover_text("Fix x and y only, with the tag at this height (2D mode)")
                .changed()
            {
                self.known_height_m = known.then(|| typical_height_m(v.doc.project()));
            }
            if let Some(h) = &mut self.known_height_m {
                let l = ui.label("height");
                ui.add(
                    egui::DragValue::new(h)
                        .speed(0.01)
                        .range(-10.0..=50.0)
                        .suffix(" m"),
                )
                .labelled_by(l.id);
            }
            if ui
                .button("Compare pose file…")
                .on_hover_text(
                    "Add the poses of a solved-pose CSV (e.g. a survey, or an earlier \
                     calibration) to the comparison",
                )
                .clicked()
            {
                v.commands.push(AppCommand::ComparePoseFileDialog);
            }
            if let Some(p) = &self.pending {
                let (done, total, fixes) = p.progress.counts();
                ui.spinner();
                ui.label(format!(
                    "evaluating: {done}/{total} points, {fixes} fixes so far"
                ));
                if ui
                    .button("Cancel")
                    .on_hover_text("Stop the evaluation (nothing is judged from a part of it)")
                    .clicked()
                {
                    p.progress.cancel();
                }
                // The counters move on the worker: show them as they do.
                ui.ctx()
                    .request_repaint_after(std::time::Duration::from_millis(250));
            }
            match &self.evaluation {
                Some(e) => {
                    let what = match e.holdout {
                        Holdout::TestPoints => "fixes at the test points",
                        Holdout::LeaveOneOut => {
                            "fixes at each calibration point, left out of its own calibration"
                        }
                    };
                    ui.label(what);
                    if self.key != Some(key) {
                        ui.weak("(out of date: press Evaluate)");
                    }
                }
                None => {
                    ui.weak("No evaluation yet.");
                }
            }
        });
        if !self.pose_files.is_empty() {
            ui.horizontal_wrapped(|ui| {
                ui.weak("Pose files:");
                for (k, path) in self.pose_files.iter().enumerate() {
                    let name = path.file_name().map_or_else(
                        || path.display().to_string(),
                        |n| n.to_string_lossy().into(),
                    );
                    ui.label(&name).on_hover_text(path.display().to_string());
                    if ui
                        .small_button("remove")
                        .on_hover_text(format!("Stop comparing {name}"))
                        .clicked()
                    {
                        v.commands.push(AppCommand::RemovePoseFile(k));
                    }
                }
            });
            for error in &self.file_errors {
                ui.colored_label(ui.visuals().error_fg_color, error);
            }
        }
        if self.evaluation.is_none() {
            return;
        }
        let shown = self.granularity();
        let offered: Vec<Granularity> = self
            .evaluation
            .as_ref()
            .map_or_else(Vec::new, |e| e.granularities.clone());
        if !offered.is_empty() {
            let mut picked = shown;
            ui.horizontal(|ui| {
                egui::ComboBox::from_label("granularity")
                    .selected_text(granularity_name(shown))
                    .show_ui(ui, |ui| {
                        for g in &offered {
                            ui.selectable_value(&mut picked, *g, granularity_name(*g));
                        }
                    })
                    .response
                    .on_hover_text(
                        "From what samples each fix is made: one per sensor, a robust \
                         aggregate of each sensor's samples in a time window, or of all its \
                         samples of one visit (dwell)",
                    );
            });
            if picked != shown {
                self.select_granularity(picked);
            }
        }
        let Some(e) = &self.evaluation else { return };
        let g = self.granularity();
        let empty = Curves::new();
        let view = self.views.iter().find(|v| v.granularity == g);
        let curves = view.map_or(&empty, |v| &v.curves);
        let x_max_m = view.map_or([1.0; 2], |v| v.x_max_m);
        let refit = std::mem::take(&mut self.refit);
        ui.horizontal_top(|ui| {
            ui.vertical(|ui| {
                ui.set_max_width(ui.available_width().min(660.0));
                table(ui, e, g);
            });
            let width = (ui.available_width() - ui.spacing().item_spacing.x) / 2.0;
            let height = ui.available_height();
            for (which, (id, label)) in [
                ("accuracy-cdf-xy", "XY error (m)"),
                ("accuracy-cdf-3d", "3D error (m)"),
            ]
            .into_iter()
            .enumerate()
            {
                cdf_plot(
                    ui,
                    curves,
                    which,
                    (id, label),
                    (x_max_m[which], refit),
                    [width, height],
                );
            }
        });
    }
}

/// The percentile table at granularity `g`, each calibrated set's verdict against the rough
/// poses (at `g`, and a line per set with its verdict at every granularity), and the
/// recommendation — or, when nothing could be evaluated, why.
fn table(ui: &mut egui::Ui, e: &Evaluation, g: Granularity) {
    if let Some(reason) = e.not_evaluated {
        ui.strong(capitalised(&reason.explain()));
        if e.methods.iter().all(|m| m.fixes == 0) {
            return;
        }
    }
    egui::Grid::new("accuracy-table")
        .striped(true)
        .show(ui, |ui| {
            for h in [
                "method",
                "fixes",
                "failed",
                "XY p50",
                "XY p90",
                "XY p95",
                "3D p50",
                "3D p90",
                "3D p95",
                "3D max",
                "vs manual",
            ] {
                ui.strong(h);
            }
            ui.end_row();
            let comparisons: Vec<_> = e.comparisons_at(g).collect();
            for m in e.methods_at(g) {
                ui.label(&m.name);
                ui.label(m.fixes.to_string());
                ui.label(m.failed.to_string());
                for q in m.xy_m.iter().chain(&m.xyz_m).chain([&m.xyz_max_m]) {
                    ui.label(if q.is_finite() {
                        format!("{} cm", cm(*q))
                    } else {
                        cm(*q)
                    });
                }
                match comparisons.iter().find(|c| c.name == m.name) {
                    Some(c) => {
                        ui.colored_label(verdict_color(c.verdict), c.verdict.name())
                            .on_hover_text(c.sentence());
                    }
                    None if e.not_held_out.contains(&m.name) => {
                        ui.weak("not held out").on_hover_text(
                            "Calibrated with every point, so leave-one-out cannot judge it",
                        );
                    }
                    None => {
                        ui.weak("—");
                    }
                }
                ui.end_row();
            }
        });
    if e.granularities.len() > 1 {
        let mut names: Vec<&str> = Vec::new();
        for c in e.comparisons() {
            if !names.contains(&c.name.as_str()) {
                names.push(&c.name);
            }
        }
        for n in names {
            ui.horizontal_wrapped(|ui| {
                ui.label(format!("{n} vs manual:"));
                for c in e.comparisons().iter().filter(|c| c.name == n) {
                    ui.colored_label(
                        verdict_color(c.verdict),
                        format!("{} {}", c.verdict.name(), c.granularity.phrase()),
                    )
                    .on_hover_text(c.sentence());
                }
            });
        }
    }
    for w in &e.without_times {
        ui.weak(format!(
            "No {} windows: the samples have no times (per sample and per dwell only).",
            w.label()
        ));
    }
    if let Some(places) = e.too_few_places() {
        ui.colored_label(
            verdict_color(Verdict::TooFewPlaces),
            format!(
                "Cannot tell which poses are better: {places} held-out places, at least {} \
                 needed. Add test points.",
                crate::locate::MIN_POINTS
            ),
        );
    } else if let Some(best) = e.recommended() {
        if best.name == "manual" {
            ui.colored_label(
                verdict_color(Verdict::Worse),
                "No calibrated pose set locates the held-out fixes better than the rough poses: \
                 keep the rough poses (or survey the orientations).",
            );
        } else {
            ui.colored_label(
                verdict_color(Verdict::Better),
                format!(
                    "Recommended: {} — better than the rough poses on the held-out fixes {}.",
                    best.name,
                    e.primary().phrase()
                ),
            );
        }
    }
    ui.weak(
        "A failed fix counts as the largest error. \"vs manual\": 3D p50 and p90 against the \
         rough poses; a difference counts only beyond its 95 % interval over the places.",
    );
}

/// One CDF plot (`which`: 0 = XY error, 1 = 3D error) of every method, with the 90 % line.
fn cdf_plot(
    ui: &mut egui::Ui,
    curves: &[(String, [Vec<PlotPoint>; 2])],
    which: usize,
    (id, label): (&str, &str),
    (x_max_m, refit): (f64, bool),
    [width, height]: [f32; 2],
) {
    let colors = [
        crate::app::style::SOLVED,
        crate::app::style::CALIBRATION,
        crate::app::style::TEST,
        crate::app::style::ROUGH,
        crate::app::style::PREDICTED,
    ];
    let mut plot = Plot::new(id);
    if refit {
        plot = plot.reset();
    }
    plot.legend(crate::app::style::legend(egui_plot::Corner::RightBottom))
        .x_axis_label(label)
        .y_axis_label("fraction of fixes")
        .default_x_bounds(0.0, x_max_m)
        .default_y_bounds(-0.02, 1.05)
        .width(width.max(120.0))
        .height(height.max(100.0))
        .show(ui, |plot| {
            for (k, (name, pts)) in curves.iter().enumerate() {
                plot.line(
                    Line::new(name.clone(), PlotPoints::Borrowed(&pts[which]))
                        .color(colors[k % colors.len()])
                        .allow_band(false)
                        .width(if k == 0 { 2.0 } else { 1.2 }),
                );
            }
            plot.hline(HLine::new("90 %", 0.9).color(crate::app::style::ROUGH));
        });
}

fn capitalised(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_uppercase().chain(c).collect())
        .unwrap_or_default()
}

fn verdict_color(v: Verdict) -> egui::Color32 {
    match v {
        Verdict::Better => crate::app::style::status_color(crate::solve::Status::Ok),
        Verdict::Similar | Verdict::Mixed | Verdict::TooFewPlaces => {
            egui::Color32::from_rgb(0xd0, 0xa0, 0x20)
        }
        Verdict::Worse => crate::app::style::status_color(crate::solve::Status::NotConverged),
    }
}
