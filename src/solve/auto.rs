//! The automatic initialisation inside a sensor's solve: when it runs, and which result wins.
//!
//! A sensor with a complete rough pose is solved from it as before (nothing else runs: the
//! single solve costs what it did). [`super::init::initialise`] runs when
//! - the rough pose is incomplete (CONVENTIONS "Unknown values": empty cells), or
//! - the solve from it failed (points behind, diverged, no convergence), or
//! - it converged with residuals far above the sample noise (σ̂ above the inlier threshold,
//!   or more than [`SUSPECT_NOISE_RATIO`] × the samples' own noise): the symptom of a wrong
//!   minimum — and of systematic errors, in which case the automatic start reaches the same
//!   pose and the typed one's result is kept; or it converged without some points that were
//!   behind the rough pose (a start far off: the pose fits fewer points than there are);
//! - or the user asks for it ([`solve_sensor_automatic`]).
//!
//! With the position fixed (all of `x y z` in `fixed`, a surveyed sensor) only the rotation is
//! searched. The inlier test starts at about 3° and widens (6°, 12°) while no
//! hypothesis explains enough points: real data's systematic errors reach several degrees. Up to [`MAX_REFINED`] distinct candidates are refined by the flexible Gauss-Newton
//! (from the candidate's pose, with fixed parameters at their given values), and the results
//! are ranked by (status `ok`, points used, cost). The automatic result replaces the typed
//! rough pose's only when it ranks higher (a cost at least 1 % lower for the same points).
//!
//! Ambiguity is reported, never hidden: when the initialisation saw rivals and, after
//! refinement, another distinct pose (over 5 cm or 1° away) with the same rank has a cost
//! within `1.5 × best + 2n·σ²` (σ the initialisation's noise level, `n` the points: what noise
//! alone can explain), the status is `ill_conditioned` (`Degeneracy::AmbiguousPose`) with
//! every such pose in the report. Only a rough pose that worked settles it.

use crate::geometry::{Pose, PoseParam};
use crate::model::{FixedParams, Sensor, Status};

use super::init::{BearingPair, InitError, InitSettings, Initialisation, initialise};
use super::{
    Degeneracy, InitReason, InitReport, Method, Observation, RefinedStart, SolveReport,
    SolverSettings, Termination, solve_flexible,
};

/// σ̂ over the samples' noise above which a converged solve is checked (module docs).
pub const SUSPECT_NOISE_RATIO: f64 = 5.0;

/// Candidates refined by Gauss-Newton at most.
pub const MAX_REFINED: usize = 4;

/// The noise levels tried in turn (rad): 1°, then 2° and 4° (inlier thresholds of about 3°,
/// 6° and 12°) while no hypothesis has enough inliers. Real indoor data has systematic angle
/// errors of several degrees (the BLE data set: RMS residuals of 4–20° at its best poses),
/// which a 3° test would call outliers. It stops at 12°: at 24° half of twelve random
/// bearings agree with some pose by chance (tested), and a consensus means nothing.
const NOISE_LEVELS_RAD: [f64; 3] = [
    super::init::DEFAULT_NOISE_RAD,
    2.0 * super::init::DEFAULT_NOISE_RAD,
    4.0 * super::init::DEFAULT_NOISE_RAD,
];

/// [`initialise`] at the first noise level of [`NOISE_LEVELS_RAD`] that reaches a consensus;
/// the settings used, and the last error when none does.
fn initialise_escalating(
    pairs: &[BearingPair],
    known: Option<nalgebra::Vector3<f64>>,
) -> (InitSettings, Result<Initialisation, InitError>) {
    let mut last = None;
    for noise in NOISE_LEVELS_RAD {
        let settings = InitSettings::for_noise(noise);
        match initialise(pairs, known, &settings) {
            Err(InitError::NoConsensus { .. }) => {}
            other => return (settings, other),
        }
        last = Some(settings);
    }
    let settings = last.unwrap_or_default();
    let result = initialise(pairs, known, &settings);
    (settings, result)
}

/// Relative cost decrease the automatic result needs to replace the typed rough pose's.
const BETTER_COST_RATIO: f64 = 0.99;

/// Solves `sensor` with the flexible calibration, initialising automatically where the module
/// docs say.
pub fn solve_flexible_auto(
    sensor: &Sensor,
    obs: &[Observation],
    settings: &SolverSettings,
) -> SolveReport {
    if !sensor.rough_known.is_complete() {
        return automatic(sensor, obs, settings, InitReason::NoRoughPose, None);
    }
    let from_rough = solve_flexible(&sensor.rough_pose, sensor.fixed, obs, settings);
    match check_reason(&from_rough, obs.len()) {
        None => from_rough,
        Some(reason) => automatic(sensor, obs, settings, reason, Some(from_rough)),
    }
}

/// Solves `sensor` from the automatic initialisation, whatever its rough pose (the app's
/// "Initialise automatically"); the rough pose's result is still reported next to it.
pub fn solve_sensor_automatic(
    sensor: &Sensor,
    obs: &[Observation],
    settings: &SolverSettings,
) -> SolveReport {
    let from_rough = sensor
        .rough_known
        .is_complete()
        .then(|| solve_flexible(&sensor.rough_pose, sensor.fixed, obs, settings));
    automatic(sensor, obs, settings, InitReason::Requested, from_rough)
}

/// Why a converged (or failed) solve from the rough pose should be checked, if it should.
fn check_reason(r: &SolveReport, observations: usize) -> Option<InitReason> {
    match r.status() {
        Status::Ok => {
            // σ̂ is already in the report (the RMS would cost a pass over the residuals:
            // 20 % of a 15-point solve).
            let threshold = InitSettings::default().threshold_rad();
            // Points left behind the rough pose that the solved pose did not re-admit: the
            // solve used fewer points than it had (a start far off).
            let left_behind = r
                .rejected_points
                .iter()
                .any(|p| p.reason == super::RejectReason::BehindSensor);
            let suspect = left_behind
                || r.sigma_residual.is_some_and(|s| s > threshold)
                || r.residual_to_sample_noise()
                    .is_some_and(|q| q > SUSPECT_NOISE_RATIO);
            suspect.then_some(InitReason::RoughPoseSuspect)
        }
        // Too few points in all: no initialisation can do better.
        Status::TooFewPoints if !matches!(r.termination, Termination::PointBehindSensor { .. }) => {
            None
        }
        _ if observations < 2 => None,
        _ => Some(InitReason::RoughPoseFailed),
    }
}

/// The known position the rotation-only search uses: a given position held fixed.
fn known_position(sensor: &Sensor) -> Option<nalgebra::Vector3<f64>> {
    (sensor.rough_known.position && !sensor.fixed.position_free())
        .then_some(sensor.rough_pose.position_m)
}

/// The start a candidate gives: its pose, with fixed parameters at their given values.
fn start_from(candidate: &Pose, rough: &Pose, fixed: FixedParams) -> Pose {
    let mut a = candidate.to_array();
    let r = rough.to_array();
    for p in PoseParam::ALL {
        if fixed.contains(p) {
            a[p.index()] = r[p.index()];
        }
    }
    Pose::from_array(a)
}

/// The solver's final cost.
fn final_cost(r: &SolveReport) -> f64 {
    r.cost_history.last().copied().unwrap_or(f64::INFINITY)
}

fn refined(r: &SolveReport) -> RefinedStart {
    RefinedStart {
        pose: r.pose,
        status: r.status(),
        used_points: r.used_points.len(),
        cost: final_cost(r),
        rms_rad: r.rms_rad(),
    }
}

/// True if `a` ranks above `b` (module docs).
fn better(a: &SolveReport, b: &SolveReport) -> bool {
    let rank = |r: &SolveReport| (r.status() == Status::Ok, r.used_points.len());
    let (ra, rb) = (rank(a), rank(b));
    if ra != rb {
        return ra > rb;
    }
    final_cost(a) < BETTER_COST_RATIO * final_cost(b)
}

/// True if two poses are more than 5 cm or 1° apart.
fn distinct(a: &Pose, b: &Pose, settings: &InitSettings) -> bool {
    let dp = (a.position_m - b.position_m).norm();
    let relative = a.world_from_sensor_rotation().transpose() * b.world_from_sensor_rotation();
    let angle = crate::geometry::log_so3(&relative).norm();
    dp > settings.distinct_position_m || angle > settings.distinct_angle_rad
}

/// The refined candidates of an initialisation, best first.
fn refine_all(
    sensor: &Sensor,
    obs: &[Observation],
    settings: &SolverSettings,
    init: &Initialisation,
) -> Vec<SolveReport> {
    let mut reports: Vec<SolveReport> = init
        .candidates
        .iter()
        .take(MAX_REFINED)
        .map(|c| {
            let start = start_from(&c.pose, &sensor.rough_pose, sensor.fixed);
            solve_flexible(&start, sensor.fixed, obs, settings)
        })
        .collect();
    // Best first (a stable insertion by rank).
    let mut sorted: Vec<SolveReport> = Vec::with_capacity(reports.len());
    for r in reports.drain(..) {
        let at = sorted
            .iter()
            .position(|s| better(&r, s))
            .unwrap_or(sorted.len());
        sorted.insert(at, r);
    }
    sorted
}

/// Runs the initialisation and chooses the result (module docs).
fn automatic(
    sensor: &Sensor,
    obs: &[Observation],
    settings: &SolverSettings,
    reason: InitReason,
    from_rough: Option<SolveReport>,
) -> SolveReport {
    let pairs = BearingPair::from_observations(obs);
    let known = known_position(sensor);
    let (init_settings, result) = initialise_escalating(&pairs, known);
    let mut info = InitReport {
        reason,
        used: false,
        failure: None,
        samples: 0,
        hypotheses: 0,
        exhaustive: false,
        inliers: 0,
        usable: pairs.iter().filter(|p| p.is_usable()).count(),
        needed_inliers: 0,
        threshold_rad: init_settings.threshold_rad(),
        rotation_only: known.is_some(),
        automatic: None,
        rough: from_rough.as_ref().map(refined),
        rivals: Vec::new(),
    };
    let init = match result {
        Ok(init) => init,
        Err(e) => {
            info.failure = Some(e.to_string());
            if let InitError::NoConsensus {
                best_inliers,
                needed,
            } = e
            {
                info.inliers = best_inliers;
                info.needed_inliers = needed;
            }
            let mut report = from_rough.unwrap_or_else(|| failed(sensor, e));
            report.initialisation = Some(info);
            return report;
        }
    };
    info.samples = init.samples;
    info.hypotheses = init.hypotheses;
    info.exhaustive = init.exhaustive;
    info.inliers = init.best.inlier_count();
    info.needed_inliers = init.needed_inliers;
    let mut reports = refine_all(sensor, obs, settings, &init);
    if reports.is_empty() {
        let mut report = from_rough.unwrap_or_else(|| {
            failed(
                sensor,
                InitError::NoConsensus {
                    best_inliers: 0,
                    needed: init.needed_inliers,
                },
            )
        });
        report.initialisation = Some(info);
        return report;
    }
    let best = reports.remove(0);
    info.automatic = Some(refined(&best));
    // Asked for, the automatic result is shown even where the rough pose's is as good.
    if let Some(rough) = from_rough
        && reason != InitReason::Requested
        && !better(&best, &rough)
    {
        let mut rough = rough;
        rough.initialisation = Some(info);
        return rough;
    }
    // Rivals: other refined poses of the same rank that noise could explain as well.
    let rank = |r: &SolveReport| (r.status() == Status::Ok, r.used_points.len());
    let noise = init_settings.noise_rad;
    let allowance = 2.0 * best.used_points.len() as f64 * noise * noise;
    let limit = init_settings.ambiguity_cost_ratio * final_cost(&best) + allowance;
    let mut rivals: Vec<&SolveReport> = Vec::new();
    if init.ambiguity.is_some() {
        for r in &reports {
            if rank(r) == rank(&best)
                && final_cost(r) <= limit
                && distinct(&r.pose, &best.pose, &init_settings)
                && rivals
                    .iter()
                    .all(|k| distinct(&k.pose, &r.pose, &init_settings))
            {
                rivals.push(r);
            }
        }
    }
    info.rivals = rivals.iter().map(|r| refined(r)).collect();
    info.used = true;
    let mut report = best;
    if !rivals.is_empty() && report.status() == Status::Ok {
        let mut poses = vec![report.pose.to_array()];
        let mut costs = vec![final_cost(&report)];
        for r in &rivals {
            poses.push(r.pose.to_array());
            costs.push(final_cost(r));
        }
        report.termination =
            Termination::DegenerateGeometry(Degeneracy::AmbiguousPose { poses, costs });
    }
    report.initialisation = Some(info);
    report
}

/// The report of a sensor that has no usable start.
fn failed(sensor: &Sensor, e: InitError) -> SolveReport {
    let termination = match e {
        InitError::TooFewPoints { needed, have } => Termination::TooFewPoints { needed, have },
        InitError::Collinear => Termination::DegenerateGeometry(Degeneracy::CollinearPoints),
        InitError::NoConsensus {
            best_inliers,
            needed,
        } => Termination::NoConsensus {
            best_inliers,
            needed,
        },
    };
    SolveReport::not_started(
        Method::Flexible,
        termination,
        sensor.rough_pose,
        sensor.fixed,
        Vec::new(),
    )
}
