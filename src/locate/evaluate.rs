//! Accuracy evaluation (thesis ch. 4.2.3, Table 4.4): locate the tag at points whose true
//! position is known, with the poses of each calibration method, and report the XY and 3D
//! error percentiles.
//!
//! The points are the project's `test` points; without any, each calibration point in turn is
//! left out (leave-one-out): every method calibrates without it, then the point is located with
//! those poses, so no point ever influences the poses that locate it. A fix that fails counts
//! as an error larger than any other (CONVENTIONS, as in the thesis) and is reported in
//! `failed`. A sensor is used only where its pose is trustworthy (status `ok`); the rough poses
//! as entered ("manual") are always used. Every pose set is located on the same epochs (formed
//! from all sensors' samples), so one that loses sensors loses fixes, counted as failures.
//! A fix is a fix only by the rule of [`super::locate`] (module docs of the engine): one that
//! collapses onto a sensor, lies outside a used sensor's view, outside the site's box (sensors
//! and surveyed points, grown by [`super::SITE_MARGIN_M`]) or is undetermined is failed.
//!
//! **Leave-one-out, cheaply.** Leaving point `q` out changes only the calibration of the
//! sensors that observed `q`: the others' poses equal those of the all-points solve, which is
//! computed once. Points that form no epoch (seen by too few sensors at once) are skipped before
//! any solving. So the solves are `3 × (sensors + Σ_q observers(q))`, not
//! `3 × sensors × points`; the results are the same as re-solving every sensor.
//!
//! **Granularities.** Every pose set is located at each granularity of
//! [`EvalOptions::granularities`] (default: per sample, 1 s windows, per dwell; see
//! [`super::Granularity`] and the epochs module): a windowed or per-dwell fix locates the robust
//! aggregates of each sensor's samples in the window or visit, exactly as an epoch of single
//! samples is located, with the same held-out poses (a window never contains samples of another
//! point, so leave-one-out is unchanged). Each fix, method row and verdict carries its
//! granularity; rows are ordered granularity first, in the order asked for. Time windows need
//! times: without them no window fixes are made and the granularity is listed in
//! [`Evaluation::without_times`]. The recommendation and "too few places" are read at the first
//! granularity evaluated ([`Evaluation::primary`]).
//!
//! **Time differences.** When the project has TDOA samples, every pose set is located three
//! times on the epochs of angles and time differences ([`super::form_joint_epochs`]): from the
//! angles ([`Terms::Aoa`]), the time differences ([`Terms::Tdoa`]: `|x − p_s| − |x − p_r| +
//! c_s − c_r = d`, each with its σ from the data) and both ([`Terms::AoaTdoa`]); rows are
//! ordered granularity, pose set, terms. The cable offsets `c` are the pose set's
//! ([`cable_offsets_m`]: the solved offset where the set holds the stored solution, else the
//! given one, else 0). The comparison with the rough poses and the recommendation are made on
//! the angle rows. Without TDOA there are only angle rows, as before.
//!
//! **Nothing to judge.** When no fix can be formed (no point seen by enough sensors at once,
//! no held-out point), when every fix failed, or when the run was cancelled or ran out of its
//! time budget, the evaluation says so ([`Evaluation::not_evaluated`], with the reason) and
//! makes no comparison and no recommendation.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use nalgebra::Vector3;

use crate::geometry::Pose;
use std::borrow::Cow;

use crate::correction::Corrections;
use crate::model::{Project, Role, SampleColumns, SampleSeries};
use crate::solve::{Method, SensorData, SiteData, Status, solve_sensor};
use crate::stats::quantile;

use super::epochs::{
    EpochMinimum, TDOA_SIGMA_FLOOR_M, TdoaInput, form_joint_aggregate_epochs, form_joint_epochs,
    tdoa_sample_sigma_m,
};
use super::{Epoch, FixOptions, Granularity, LocatorSensor, Term, locate};

pub use crate::model::PoseSet;

/// Which measurements a fix is made from (module docs, "Time differences").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Terms {
    /// Angles of arrival only (every fix of a project without TDOA).
    Aoa,
    /// Time differences of arrival only.
    Tdoa,
    /// Both in one fix.
    AoaTdoa,
}

impl Terms {
    /// The rows of a project with TDOA, in report order.
    pub const ALL: [Self; 3] = [Self::Aoa, Self::Tdoa, Self::AoaTdoa];

    /// The word of the reports: `aoa`, `tdoa`, `aoa+tdoa`.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Aoa => "aoa",
            Self::Tdoa => "tdoa",
            Self::AoaTdoa => "aoa+tdoa",
        }
    }

    /// Whether fixes of this kind use the angles.
    pub const fn uses_aoa(self) -> bool {
        matches!(self, Self::Aoa | Self::AoaTdoa)
    }

    /// Whether fixes of this kind use the time differences.
    pub const fn uses_tdoa(self) -> bool {
        matches!(self, Self::Tdoa | Self::AoaTdoa)
    }

    /// Whether an epoch is located with this kind: `aoa` every epoch but those formed by time
    /// differences alone, `tdoa` those with a time difference, `aoa+tdoa` every epoch.
    pub fn locates(self, epoch: &Epoch) -> bool {
        match self {
            Self::Aoa => !epoch.bearings.is_empty() || epoch.differences.is_empty(),
            Self::Tdoa => !epoch.differences.is_empty(),
            Self::AoaTdoa => true,
        }
    }
}

/// One evaluated fix.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalFix {
    /// Pose set name.
    pub method: String,
    /// Point id.
    pub point: String,
    /// Epoch time, if the samples have times.
    pub time_s: Option<f64>,
    /// The surveyed position.
    pub truth: Vector3<f64>,
    /// The fix, or `None` if it failed.
    pub estimate: Option<Vector3<f64>>,
    /// Sensors the fix used.
    pub sensors_used: Vec<String>,
    /// How the fix ended (why it failed, when it did).
    pub termination: super::FixTermination,
    /// From what samples its bearings came (single samples, a time window, a dwell).
    pub granularity: Granularity,
    /// Which measurements it was made from ([`Terms::Aoa`] without TDOA).
    pub terms: Terms,
}

impl EvalFix {
    /// Horizontal error (m); infinite for a failed fix.
    pub fn error_xy_m(&self) -> f64 {
        self.estimate.map_or(f64::INFINITY, |e| {
            (e.x - self.truth.x).hypot(e.y - self.truth.y)
        })
    }

    /// 3D error (m); infinite for a failed fix.
    pub fn error_xyz_m(&self) -> f64 {
        self.estimate
            .map_or(f64::INFINITY, |e| (e - self.truth).norm())
    }
}

/// Percentiles of one pose set.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodAccuracy {
    /// Pose set name.
    pub name: String,
    /// The granularity of the fixes summarised.
    pub granularity: Granularity,
    /// Which measurements the fixes were made from ([`Terms::Aoa`] without TDOA).
    pub terms: Terms,
    /// Fixes attempted.
    pub fixes: usize,
    /// Fixes that failed.
    pub failed: usize,
    /// XY error at 50, 90, 95 % (m; infinite when failures reach that share).
    pub xy_m: [f64; 3],
    /// 3D error at 50, 90, 95 % (m).
    pub xyz_m: [f64; 3],
    /// The largest XY error (m): infinite when any fix failed, NaN without fixes.
    pub xy_max_m: f64,
    /// The largest 3D error (m): infinite when any fix failed, NaN without fixes.
    pub xyz_max_m: f64,
}

/// Which points were located.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Holdout {
    /// The project's test points.
    TestPoints,
    /// Each calibration point, left out of the calibration that locates it.
    LeaveOneOut,
}

/// The evaluation of every pose set on the same points.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// Which points.
    pub holdout: Holdout,
    /// The granularities evaluated, in the order asked for (those without any fix dropped).
    pub granularities: Vec<Granularity>,
    /// Time windows asked for that formed no fix: the samples have no times.
    pub without_times: Vec<Granularity>,
    /// Every fix of every pose set, grouped by granularity, then pose set.
    pub fixes: Vec<EvalFix>,
    /// Per granularity, per pose set, in evaluation order.
    pub methods: Vec<MethodAccuracy>,
    /// Per granularity, every other pose set against the rough poses (see
    /// [`super::Verdict`]), except those in `not_held_out`.
    pub versus_manual: Vec<super::Comparison>,
    /// Pose sets the located points were not held out from (saved pose files in
    /// leave-one-out: they were calibrated with every point), so never compared or
    /// recommended.
    pub not_held_out: Vec<String>,
    /// Why nothing can be judged from this evaluation (then `versus_manual` is empty and
    /// nothing is recommended); `None` when it is complete and has fixes.
    pub not_evaluated: Option<NotEvaluated>,
    /// The project has TDOA samples: every pose set has a row (and fixes) per [`Terms`]; without,
    /// only [`Terms::Aoa`], as the reports were before TDOA.
    pub with_tdoa: bool,
}

/// Why an evaluation cannot judge any pose set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NotEvaluated {
    /// No test point and no calibration point has samples.
    NoPoints,
    /// No held-out point was seen by `needed` or more sensors at once, so no fix can be formed.
    NoEpochs {
        /// Held-out points with samples.
        points: usize,
        /// Bearings a fix needs (2 in 3D, 1 with the tag height known).
        needed: usize,
    },
    /// Every fix of every pose set failed.
    EveryFixFailed {
        /// Fixes attempted per pose set.
        fixes: usize,
    },
    /// Cancelled after `done` of `total` points.
    Cancelled {
        /// Points evaluated.
        done: usize,
        /// Points to evaluate.
        total: usize,
    },
    /// The time budget ran out after `done` of `total` points.
    OutOfTime {
        /// Points evaluated.
        done: usize,
        /// Points to evaluate.
        total: usize,
        /// The budget (s).
        budget_s: f64,
    },
}

impl NotEvaluated {
    /// The sentence for the installer: that it could not evaluate, and why.
    pub fn explain(&self) -> String {
        match *self {
            Self::NoPoints => "could not evaluate: no test point and no calibration point has \
                               samples"
                .to_owned(),
            Self::NoEpochs { points, needed } => format!(
                "could not evaluate: none of the {points} held-out points was seen by {needed} or \
                 more sensors at once; a 3D fix needs 2 bearings (1 with the tag height known)"
            ),
            Self::EveryFixFailed { fixes } => format!(
                "could not evaluate: all {fixes} fixes of every pose set failed (see the fix \
                 rules in docs/accuracy.md)"
            ),
            Self::Cancelled { done, total } => {
                format!("not evaluated: cancelled after {done} of {total} points")
            }
            Self::OutOfTime {
                done,
                total,
                budget_s,
            } => format!(
                "not evaluated: the time budget of {budget_s:.0} s ran out after {done} of \
                 {total} points"
            ),
        }
    }
}

/// Progress of, and control over, a running [`evaluate_with`]: shared between the worker and
/// whoever watches it (counters are only ever increased by the worker).
#[derive(Debug, Default)]
pub struct EvalProgress {
    /// Set to stop the evaluation at the next point (or pose set).
    pub cancel: AtomicBool,
    /// Held-out points that form epochs (known once the epochs are formed).
    pub points_total: AtomicUsize,
    /// Points located so far.
    pub points_done: AtomicUsize,
    /// Fixes made so far, per pose set (one per epoch).
    pub fixes: AtomicUsize,
    /// Sensor calibrations solved so far (the evaluation's main cost).
    pub solves: AtomicUsize,
    /// Stop after this long (`None`: no limit).
    pub budget: Option<Duration>,
}

impl EvalProgress {
    /// A progress with a time budget.
    pub fn with_budget(budget: Duration) -> Self {
        Self {
            budget: Some(budget),
            ..Self::default()
        }
    }

    /// `(points done, points total, fixes so far)`.
    pub fn counts(&self) -> (usize, usize, usize) {
        (
            self.points_done.load(Ordering::Relaxed),
            self.points_total.load(Ordering::Relaxed),
            self.fixes.load(Ordering::Relaxed),
        )
    }

    /// Asks the evaluation to stop.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
}

/// Evaluation options.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalOptions {
    /// The fix options (e.g. a known tag height).
    pub fix: FixOptions,
    /// Samples of different sensors within this many seconds form one epoch.
    pub epoch_tolerance_s: f64,
    /// The granularities to locate at, the first one the recommendation's (default
    /// [`Granularity::DEFAULT`]: per sample, 1 s windows, per dwell; duplicates are ignored,
    /// none means per sample).
    pub granularities: Vec<Granularity>,
}

impl Default for EvalOptions {
    fn default() -> Self {
        Self {
            fix: FixOptions::default(),
            epoch_tolerance_s: 0.25,
            granularities: Granularity::DEFAULT.to_vec(),
        }
    }
}

impl EvalOptions {
    /// The default options at the single-sample granularity only.
    pub fn per_sample() -> Self {
        Self {
            granularities: vec![Granularity::Sample],
            ..Self::default()
        }
    }

    /// The granularities asked for, without duplicates (per sample when none is).
    fn distinct_granularities(&self) -> Vec<Granularity> {
        let mut out: Vec<Granularity> = Vec::new();
        for g in &self.granularities {
            if !out.contains(g) {
                out.push(*g);
            }
        }
        if out.is_empty() {
            out.push(Granularity::Sample);
        }
        out
    }
}

/// Each sensor's angle noise: the median sample spread of its aggregated pairs (0.01 rad if
/// it has none).
fn sensor_sigmas(data: &SiteData) -> Vec<f64> {
    data.sensors
        .iter()
        .map(|d| {
            let mut spreads: Vec<f64> = d
                .observations
                .iter()
                .chain(&d.test_observations)
                .filter_map(|o| o.aggregate.as_ref())
                .map(|a| 0.5 * (a.spread_rad[0] + a.spread_rad[1]))
                .filter(|s| s.is_finite() && *s > 0.0)
                .collect();
            if spreads.is_empty() {
                0.01
            } else {
                quantile(&mut spreads, 0.5).unwrap_or(0.01)
            }
        })
        .collect()
}

const METHODS: [Method; 3] = [
    Method::Flexible,
    Method::SinglePoint,
    Method::MultiPointMedian,
];

/// One sensor's pose by `method` (`None` unless its status is `ok`).
fn solve_one(
    project: &Project,
    i: usize,
    d: &SensorData,
    method: Method,
    progress: &EvalProgress,
) -> Option<Pose> {
    let mut settings = project.settings;
    settings.method = method;
    progress.solves.fetch_add(1, Ordering::Relaxed);
    let r = solve_sensor(&project.sensors[i], d, &settings);
    (r.status() == Status::Ok).then_some(r.pose)
}

/// The rough poses as entered.
fn manual_set(project: &Project) -> PoseSet {
    PoseSet {
        name: "manual".into(),
        poses: project.sensors.iter().map(|s| Some(s.rough_pose)).collect(),
    }
}

/// The calibrated pose sets (flexible, single point, multi-point median) with `holdout` left
/// out of every sensor's calibration, then the rough poses ("manual").
pub fn pose_sets(project: &Project, data: &SiteData, holdout: Option<&str>) -> Vec<PoseSet> {
    let all = all_point_sets(project, data, &EvalProgress::default());
    match holdout {
        Some(q) => held_out_sets(project, data, &all, q, &EvalProgress::default()),
        None => all,
    }
}

/// [`pose_sets`] with every point: every sensor solved once per method.
fn all_point_sets(project: &Project, data: &SiteData, progress: &EvalProgress) -> Vec<PoseSet> {
    let mut sets: Vec<PoseSet> = METHODS
        .iter()
        .map(|&method| PoseSet {
            name: method.name().into(),
            poses: data
                .sensors
                .iter()
                .enumerate()
                .take(project.sensors.len())
                .map(|(i, d)| solve_one(project, i, d, method, progress))
                .collect(),
        })
        .collect();
    sets.push(manual_set(project));
    sets
}

/// [`pose_sets`] with point `q` left out, from those with every point (`all`): only the
/// sensors that observed `q` are solved again, the others' poses are the same.
fn held_out_sets(
    project: &Project,
    data: &SiteData,
    all: &[PoseSet],
    q: &str,
    progress: &EvalProgress,
) -> Vec<PoseSet> {
    let observers: Vec<usize> = data
        .sensors
        .iter()
        .enumerate()
        .take(project.sensors.len())
        .filter(|(_, d)| d.observations.iter().any(|o| &*o.point == q))
        .map(|(i, _)| i)
        .collect();
    let without: Vec<(usize, SensorData)> = observers
        .iter()
        .map(|&i| {
            let mut d = data.sensors[i].clone();
            d.observations.retain(|o| &*o.point != q);
            (i, d)
        })
        .collect();
    let mut sets = all.to_vec();
    for (set, &method) in sets.iter_mut().zip(&METHODS) {
        for (i, d) in &without {
            if let Some(slot) = set.poses.get_mut(*i) {
                *slot = solve_one(project, *i, d, method, progress);
            }
        }
    }
    sets
}

/// The box (min, max corner) of the project's sensors (rough positions) and surveyed points,
/// grown by [`super::SITE_MARGIN_M`]; `None` for an empty project.
pub fn site_bounds_m(project: &Project) -> Option<[Vector3<f64>; 2]> {
    let mut it = project
        .sensors
        .iter()
        .map(|s| s.rough_pose.position_m)
        .chain(project.points.iter().filter_map(|p| p.surveyed_position()))
        .filter(|p| p.iter().all(|v| v.is_finite()));
    let first = it.next()?;
    let (lo, hi) = it.fold((first, first), |(lo, hi), p| (lo.inf(&p), hi.sup(&p)));
    let m = Vector3::repeat(super::SITE_MARGIN_M);
    Some([lo - m, hi + m])
}

/// The 1-σ of one sample of a TDOA series when its own samples cannot tell (fewer than 3) and
/// no other series of the project can either (m of range): a conservative guess.
pub const TDOA_SIGMA_DEFAULT_M: f64 = 0.1;

/// Per series of `project.tdoa`, the 1-σ (m) of one of its samples: its robust scale
/// `1.4826 · MAD` at its point ([`super::tdoa_sample_sigma_m`]); for a series with fewer than 3
/// samples the median of the others' scales ([`TDOA_SIGMA_DEFAULT_M`] when none has one); at
/// least [`super::TDOA_SIGMA_FLOOR_M`].
pub fn tdoa_sigmas_m(project: &Project) -> Vec<f64> {
    let own: Vec<Option<f64>> = project.tdoa.iter().map(tdoa_sample_sigma_m).collect();
    let mut known: Vec<f64> = own
        .iter()
        .flatten()
        .copied()
        .filter(|v| v.is_finite())
        .collect();
    let pooled = quantile(&mut known, 0.5).unwrap_or(TDOA_SIGMA_DEFAULT_M);
    own.iter()
        .map(|s| {
            s.filter(|v| v.is_finite())
                .unwrap_or(pooled)
                .max(TDOA_SIGMA_FLOOR_M)
        })
        .collect()
}

/// The cable offsets (m of range) that pose set `set` locates time differences with, per project
/// sensor: the offset the solve estimated (`solved.cable_offset_m`) where the set holds that very
/// solve's pose (the sensor's `solved` pose, status `ok`: the pose set is the solved one), else
/// the sensor's given `cable_offset_m`, else 0. A held-out pose, another method's, the rough
/// pose or a saved file's never takes the solved offset: it was not estimated with that pose.
pub fn cable_offsets_m(project: &Project, set: &PoseSet) -> Vec<f64> {
    project
        .sensors
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let pose = set.poses.get(i).copied().flatten();
            s.solved
                .as_ref()
                .filter(|v| v.status == Status::Ok && pose == Some(v.pose))
                .and_then(|v| v.cable_offset_m)
                .or(s.cable_offset_m)
                .filter(|c| c.is_finite())
                .unwrap_or(0.0)
        })
        .collect()
}

/// The TDOA series of point `point_index` whose sensor and reference are in the project, each
/// with the 1-σ of one sample (`tdoa_sigmas`, per `project.tdoa`, from [`tdoa_sigmas_m`]).
fn point_tdoa<'a>(
    project: &'a Project,
    tdoa_sigmas: &[f64],
    point_index: usize,
) -> Vec<TdoaInput<'a>> {
    let point = &project.points[point_index];
    project
        .tdoa
        .iter()
        .zip(tdoa_sigmas)
        .filter(|(t, _)| {
            t.point == point.id
                && !t.is_empty()
                && project.sensor_index(&t.sensor).is_some()
                && project.sensor_index(&t.reference).is_some()
        })
        .map(|(series, &sigma_m)| TdoaInput { series, sigma_m })
        .collect()
}

/// The sample series of point `point_index` (of sensors the project has), each through its
/// sensor's correction map where it has one ([`crate::correction`]; a corrected copy, the
/// others borrowed).
///
/// THE one place where raw series enter the epoch, window and dwell builders: every fix of
/// [`evaluate`] at every granularity is made from what this returns (through
/// [`point_epochs`]), so positioning sees the same corrected angles as the calibration.
fn point_series<'a>(
    project: &'a Project,
    corrections: &Corrections,
    point_index: usize,
) -> Vec<Cow<'a, SampleSeries>> {
    let point = &project.points[point_index];
    project
        .samples
        .iter()
        .filter_map(|s| {
            if s.point != point.id {
                return None;
            }
            let sensor = project.sensor_index(&s.sensor)?;
            Some(
                match corrections.correct(sensor, s.azimuth_rad(), s.elevation_rad()) {
                    Some(c) => Cow::Owned(SampleSeries::with_columns(
                        s.sensor.clone(),
                        s.point.clone(),
                        SampleColumns {
                            azimuth_rad: c.azimuth_rad,
                            elevation_rad: c.elevation_rad,
                            time_s: s.time_s().to_vec(),
                        },
                    )),
                    None => Cow::Borrowed(s),
                },
            )
        })
        .collect()
}

/// The epochs of point `point_index` at `granularity`, from every sensor's samples whatever a
/// pose set can use: every pose set is judged on the same epochs, and one it cannot locate (its
/// usable sensors did not see the tag then) is a failed fix, not a fix that never happened.
/// Single samples form epochs by [`form_epochs`], windows and dwells by
/// [`form_aggregate_epochs`] with the project's aggregation settings; all from the
/// (corrected) series of `point_series`.
pub fn point_epochs(
    project: &Project,
    point_index: usize,
    options: &EvalOptions,
    granularity: Granularity,
) -> Vec<Epoch> {
    let corrections = Corrections::for_project(project).unwrap_or_default();
    let tdoa_sigmas = tdoa_sigmas_m(project);
    point_epochs_with(
        project,
        &corrections,
        &tdoa_sigmas,
        point_index,
        options,
        granularity,
    )
}

/// [`point_epochs`] with the project's corrections already built (once per evaluation).
fn point_epochs_with(
    project: &Project,
    corrections: &Corrections,
    tdoa_sigmas: &[f64],
    point_index: usize,
    options: &EvalOptions,
    granularity: Granularity,
) -> Vec<Epoch> {
    let point = &project.points[point_index];
    let owned = point_series(project, corrections, point_index);
    let series: Vec<&SampleSeries> = owned.iter().map(|c| c.as_ref()).collect();
    let tdoa = point_tdoa(project, tdoa_sigmas, point_index);
    let known_z = options.fix.known_z_m.is_some();
    let min = EpochMinimum {
        bearings: if known_z { 1 } else { 2 },
        differences: if known_z { 2 } else { 3 },
    };
    match granularity {
        Granularity::Sample => {
            form_joint_epochs(&point.id, &series, &tdoa, options.epoch_tolerance_s, min)
        }
        Granularity::Window(_) | Granularity::Dwell => {
            let fovs: Vec<_> = series
                .iter()
                .map(|s| {
                    project
                        .sensor_index(&s.sensor)
                        .map(|i| project.sensors[i].fov)
                        .unwrap_or_default()
                })
                .collect();
            form_joint_aggregate_epochs(
                &point.id,
                &series,
                &fovs,
                &tdoa,
                &project.settings.aggregation,
                granularity,
                min,
            )
        }
    }
}

/// Locates `epochs` (of point `point_index`, see [`point_epochs`]) with `set`, from the angles
/// ([`Terms::Aoa`]).
pub fn locate_epochs(
    project: &Project,
    set: &PoseSet,
    sigmas: &[f64],
    point_index: usize,
    epochs: &[Epoch],
    options: &EvalOptions,
) -> Vec<EvalFix> {
    locate_epochs_with(
        project,
        set,
        sigmas,
        point_index,
        epochs,
        options,
        Terms::Aoa,
    )
}

/// Locates the `epochs` that `terms` locates ([`Terms::locates`]) with `set`, from the
/// measurements `terms` names: angles with each sensor's σ (`sigmas`), time differences with
/// their own σ and the set's cable offsets ([`cable_offsets_m`]). A time difference whose sensor
/// or reference has no pose in the set is left out; a fix with too few equations left (3 in 3D,
/// 2 with a known height) fails.
pub fn locate_epochs_with(
    project: &Project,
    set: &PoseSet,
    sigmas: &[f64],
    point_index: usize,
    epochs: &[Epoch],
    options: &EvalOptions,
    terms: Terms,
) -> Vec<EvalFix> {
    let point = &project.points[point_index];
    // (project sensor index, locator) for the sensors with a pose in the set.
    let (project_index, locators): (Vec<usize>, Vec<LocatorSensor>) = project
        .sensors
        .iter()
        .enumerate()
        .filter_map(|(i, s)| {
            set.poses.get(i).copied().flatten().map(|pose| {
                (
                    i,
                    LocatorSensor {
                        id: s.id.clone(),
                        pose,
                        sigma_rad: sigmas.get(i).copied().unwrap_or(0.01),
                        fov: s.fov,
                    },
                )
            })
        })
        .unzip();
    let cable_m = if terms.uses_tdoa() {
        cable_offsets_m(project, set)
    } else {
        Vec::new()
    };
    let cable_of = |k: usize| {
        project_index
            .get(k)
            .and_then(|&i| cable_m.get(i))
            .copied()
            .unwrap_or(0.0)
    };
    let locator = |id: &str| locators.iter().position(|l| l.id == id);
    epochs
        .iter()
        .filter(|epoch| terms.locates(epoch))
        .map(|epoch| {
            let mut fix_terms: Vec<Term> = Vec::new();
            if terms.uses_aoa() {
                fix_terms.extend(epoch.bearings.iter().filter_map(|(id, aoa)| {
                    locator(id).map(|k| Term::Aoa {
                        sensor: k,
                        measured: *aoa,
                    })
                }));
            }
            if terms.uses_tdoa() {
                fix_terms.extend(epoch.differences.iter().filter_map(|d| {
                    let (s, r) = (locator(&d.sensor)?, locator(&d.reference)?);
                    Some(Term::Tdoa {
                        sensor: s,
                        reference: r,
                        measured_m: d.tdoa_m,
                        offset_m: cable_of(s) - cable_of(r),
                        sigma_m: d.sigma_m,
                    })
                }));
            }
            let fix = locate(&locators, &fix_terms, &options.fix);
            // The sensors used, then the references of the time differences used.
            let mut used = fix.used.clone();
            for &(_, r, _) in &fix.tdoa_residuals_m {
                if !used.contains(&r) {
                    used.push(r);
                }
            }
            EvalFix {
                method: set.name.clone(),
                point: point.id.clone(),
                time_s: epoch.time_s,
                truth: point.point_in_world,
                estimate: fix.position_m,
                sensors_used: used.iter().map(|&k| locators[k].id.clone()).collect(),
                termination: fix.termination,
                granularity: epoch.granularity,
                terms,
            }
        })
        .collect()
}

/// The percentiles of one pose set's fixes (all of one granularity: that of the first fix, per
/// sample without fixes).
pub fn summarize(name: &str, fixes: &[EvalFix]) -> MethodAccuracy {
    let mut xy: Vec<f64> = fixes.iter().map(EvalFix::error_xy_m).collect();
    let mut xyz: Vec<f64> = fixes.iter().map(EvalFix::error_xyz_m).collect();
    let q = |v: &mut Vec<f64>| {
        // No fixes: no percentiles (NaN, shown as "—"; the evaluation says why).
        [0.5, 0.9, 0.95].map(|p| quantile(v, p).unwrap_or(f64::NAN))
    };
    let max = |v: &[f64]| v.iter().copied().reduce(f64::max).unwrap_or(f64::NAN);
    MethodAccuracy {
        name: name.to_owned(),
        granularity: fixes.first().map_or(Granularity::Sample, |f| f.granularity),
        terms: fixes.first().map_or(Terms::Aoa, |f| f.terms),
        fixes: fixes.len(),
        failed: fixes.iter().filter(|f| f.estimate.is_none()).count(),
        xy_max_m: max(&xy),
        xyz_max_m: max(&xyz),
        xy_m: q(&mut xy),
        xyz_m: q(&mut xyz),
    }
}

/// Evaluates every method (and `extra` pose sets) on the same points: the test points, or
/// leave-one-out over the calibration points when there are none.
pub fn evaluate(
    project: &Project,
    data: &SiteData,
    extra: &[PoseSet],
    options: &EvalOptions,
) -> Evaluation {
    evaluate_with(project, data, extra, options, &EvalProgress::default())
}

/// [`evaluate`], reporting progress into `progress` and stopping (with
/// [`NotEvaluated::Cancelled`] or [`NotEvaluated::OutOfTime`], keeping the fixes made so far)
/// when it is cancelled or its budget runs out.
pub fn evaluate_with(
    project: &Project,
    data: &SiteData,
    extra: &[PoseSet],
    options: &EvalOptions,
    progress: &EvalProgress,
) -> Evaluation {
    let started = Instant::now();
    let mut options = options.clone();
    if options.fix.site_bounds_m.is_none() {
        options.fix.site_bounds_m = site_bounds_m(project);
    }
    let options = &options;
    let sigmas = sensor_sigmas(data);
    let tdoa_sigmas = tdoa_sigmas_m(project);
    let with_tdoa = project.tdoa.iter().any(|t| !t.is_empty());
    let terms: Vec<Terms> = if with_tdoa {
        Terms::ALL.to_vec()
    } else {
        vec![Terms::Aoa]
    };
    let has_samples = |id: &str| {
        project
            .samples
            .iter()
            .any(|s| s.point == id && !s.is_empty())
            || project.tdoa.iter().any(|t| t.point == id && !t.is_empty())
    };
    let tests: Vec<usize> = (0..project.points.len())
        .filter(|&i| {
            project.points[i].role == Role::Test
                && project.points[i].surveyed
                && has_samples(&project.points[i].id)
        })
        .collect();
    let holdout = if tests.is_empty() {
        Holdout::LeaveOneOut
    } else {
        Holdout::TestPoints
    };
    let candidates: Vec<usize> = match holdout {
        Holdout::TestPoints => tests,
        // A point that is not surveyed has no truth to measure an error against.
        Holdout::LeaveOneOut => (0..project.points.len())
            .filter(|&i| {
                project.points[i].role == Role::Calibration
                    && project.points[i].surveyed
                    && has_samples(&project.points[i].id)
            })
            .collect(),
    };
    let requested = options.distinct_granularities();
    // A map that cannot be built leaves the angles raw here, as in the aggregation (whose
    // `SensorData::correction` reports it).
    let corrections = Corrections::for_project(project).unwrap_or_default();
    // Epochs first (per granularity): a point that forms none costs no solve.
    let located: Vec<(usize, Vec<Vec<Epoch>>)> = candidates
        .iter()
        .map(|&i| {
            let per_g: Vec<Vec<Epoch>> = requested
                .iter()
                .map(|&g| point_epochs_with(project, &corrections, &tdoa_sigmas, i, options, g))
                .collect();
            (i, per_g)
        })
        .filter(|(_, e)| e.iter().any(|e| !e.is_empty()))
        .collect();
    let formed = |k: usize| located.iter().any(|(_, e)| !e[k].is_empty());
    let evaluated: Vec<usize> = (0..requested.len()).filter(|&k| formed(k)).collect();
    let without_times: Vec<Granularity> = (0..requested.len())
        .filter(|&k| matches!(requested[k], Granularity::Window(_)) && !formed(k))
        .map(|k| requested[k])
        .collect();
    let granularities: Vec<Granularity> = evaluated.iter().map(|&k| requested[k]).collect();
    let total = located.len();
    progress.points_total.store(total, Ordering::Relaxed);
    let mut names: Vec<String> = Vec::new();
    // Per granularity, per pose set, so that the fixes are grouped as the tables read them.
    let mut per_g: Vec<Vec<Vec<EvalFix>>> = Vec::new();
    let mut stopped = None;
    if !located.is_empty() {
        let all = all_point_sets(project, data, progress);
        let with_extra = |mut sets: Vec<PoseSet>| {
            // Saved pose sets (in leave-one-out made with every point) are evaluated as they are.
            sets.extend(extra.iter().cloned());
            sets
        };
        let all_sets = with_extra(all.clone());
        names = all_sets.iter().map(|s| s.name.clone()).collect();
        per_g = vec![vec![Vec::new(); names.len() * terms.len()]; evaluated.len()];
        'points: for (done, (i, per_granularity)) in located.iter().enumerate() {
            let budget_over = progress.budget.is_some_and(|b| started.elapsed() > b);
            if progress.cancelled() || budget_over {
                stopped = Some(if budget_over {
                    NotEvaluated::OutOfTime {
                        done,
                        total,
                        budget_s: progress.budget.map_or(0.0, |b| b.as_secs_f64()),
                    }
                } else {
                    NotEvaluated::Cancelled { done, total }
                });
                break 'points;
            }
            let held_out;
            let sets = match holdout {
                Holdout::TestPoints => &all_sets,
                Holdout::LeaveOneOut => {
                    held_out = with_extra(held_out_sets(
                        project,
                        data,
                        &all,
                        &project.points[*i].id,
                        progress,
                    ));
                    &held_out
                }
            };
            for (per_set, &k) in per_g.iter_mut().zip(&evaluated) {
                let epochs = &per_granularity[k];
                // Rows per pose set, per terms (`aoa` first).
                let rows = sets
                    .iter()
                    .flat_map(|set| terms.iter().map(move |&t| (set, t)));
                for ((set, t), out) in rows.zip(per_set.iter_mut()) {
                    out.extend(locate_epochs_with(
                        project, set, &sigmas, *i, epochs, options, t,
                    ));
                }
                progress.fixes.fetch_add(epochs.len(), Ordering::Relaxed);
            }
            progress.points_done.store(done + 1, Ordering::Relaxed);
        }
    }
    let methods: Vec<MethodAccuracy> = per_g
        .iter()
        .zip(&granularities)
        .flat_map(|(per_set, &g)| {
            let terms = &terms;
            names
                .iter()
                .flat_map(move |n| terms.iter().map(move |&t| (n, t)))
                .zip(per_set)
                .map(move |((n, t), own)| MethodAccuracy {
                    granularity: g,
                    terms: t,
                    ..summarize(n, own)
                })
        })
        .collect();
    let fixes: Vec<EvalFix> = per_g.into_iter().flatten().flatten().collect();
    let not_evaluated = if candidates.is_empty() {
        Some(NotEvaluated::NoPoints)
    } else if located.is_empty() {
        Some(NotEvaluated::NoEpochs {
            points: candidates.len(),
            needed: if options.fix.known_z_m.is_some() {
                1
            } else {
                2
            },
        })
    } else if stopped.is_some() {
        stopped
    } else if fixes.iter().all(|f| f.estimate.is_none()) {
        Some(NotEvaluated::EveryFixFailed {
            fixes: methods.first().map_or(0, |m| m.fixes),
        })
    } else {
        None
    };
    let not_held_out: Vec<String> = match holdout {
        Holdout::TestPoints => Vec::new(),
        Holdout::LeaveOneOut => extra.iter().map(|p| p.name.clone()).collect(),
    };
    let versus_manual = if not_evaluated.is_some() {
        Vec::new()
    } else {
        // The verdict is on the angle rows (as before TDOA; docs/accuracy.md).
        let compared: Vec<MethodAccuracy> = methods
            .iter()
            .filter(|m| !not_held_out.contains(&m.name) && m.terms == Terms::Aoa)
            .cloned()
            .collect();
        super::verdict::compare_with_manual(&compared, &fixes)
    };
    Evaluation {
        holdout,
        granularities,
        without_times,
        fixes,
        methods,
        versus_manual,
        not_held_out,
        not_evaluated,
        with_tdoa,
    }
}
