//! A project's calibration as a configuration of the site adjustment ([`crate::adjust`]; the
//! [`Adjustment`] setting): the project, its aggregated data and the settings become a
//! [`SiteInput`], [`adjust`] runs (once, or in phases), and the result comes back per sensor
//! and per estimated point, with a status per sensor as the per-sensor solve gives.
//!
//! # Terms
//! - **AOA**: each (sensor, point) aggregate of [`SiteData`] (corrected first when the sensor
//!   has a map), at surveyed calibration points and at points that are not surveyed; test
//!   points are never used. σ is the aggregate's standard error (RMS of azimuth and elevation),
//!   at least [`MIN_SIGMA_RAD`].
//! - **TDOA**: each (sensor, reference, point) series aggregated by the project's aggregator
//!   ([`crate::aggregate::aggregate_values`]: gross NLOS outliers dropped, median or Huber).
//!   σ is its standard error, at least the pooled spread (median over series with ≥ 3
//!   samples, else [`DEFAULT_TDOA_SIGMA_M`]) over √n, so a one-sample series is not trusted
//!   to the millimetre.
//! - **Priors**: a surveyed point with a `sigma` is a prior of that σ in the joint and hybrid
//!   adjustments (held exactly otherwise).
//!
//! # Configurations
//! | kind | terms | free |
//! |---|---|---|
//! | `tdoa` (thesis 5.1) | TDOA | positions, cable offsets, unsurveyed points |
//! | `cable_offsets` (Ubisense) | TDOA at surveyed points | cable offsets |
//! | `joint` | AOA (+ TDOA) | poses, cable offsets, unsurveyed points |
//! | `hybrid` (thesis ch. 6) | 1. `tdoa`; 2. AOA with positions and points held: orientations; 3. `joint` from there | all |
//!
//! Every sensor's `fixed` set is honoured (`cable_offset` included). Only differences of
//! cable offsets are observable: when no sensor holds its offset, the reference of the first
//! TDOA series keeps its given value (0 if none) and the result says so (CONVENTIONS).
//!
//! # Starting values
//! Sensor poses start at the per-sensor AOA solution where it is `ok` (so a sensor with no
//! rough pose is initialised from its bearings, as in the per-sensor calibration), else at the
//! rough pose. A sensor that has neither a rough position nor an `ok` AOA solution cannot
//! start a TDOA adjustment: that is an error naming it. In the hybrid's second phase an
//! orientation that was not given is initialised from the bearings at the known position
//! ([`crate::solve::init::initialise`]). Points that are not surveyed start at a tag fix
//! ([`crate::locate::locate`]) from the start poses with their AOA and TDOA terms.

use std::collections::HashMap;

use nalgebra::{Matrix3, Vector3};
use thiserror::Error;

use crate::aggregate::aggregate_values;
use crate::geometry::Pose;
use crate::locate::{FixOptions, LocatorSensor, Term, locate};
use crate::model::{Adjustment, FixedParams, Project, Status};
use crate::solve::{SiteCalibration, SiteData};

use crate::adjust::{
    AdjustError, AdjustOptions, AdjustPoint, AdjustReport, AdjustSensor, AoaTerm, PointKnowledge,
    SiteInput, TdoaTerm, adjust,
};

/// The smallest σ an AOA term is given (rad).
pub const MIN_SIGMA_RAD: f64 = 1e-4;
/// The TDOA σ (m) assumed when no series has enough samples to measure its spread.
pub const DEFAULT_TDOA_SIGMA_M: f64 = 0.05;
/// The smallest σ a TDOA term is given (m).
pub const MIN_SIGMA_M: f64 = 1e-4;
/// Times the TDOA phase re-locates the tags from its solved sensors and solves again.
pub const RELOCATE_ROUNDS: usize = 4;
/// The fewest iterations a phase is allowed.
pub const MAX_ITERATIONS: usize = 500;
/// Huber threshold (σ) of the adjustment's robust loss.
pub const HUBER_K: f64 = 3.0;

/// Why a project's site adjustment could not run.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SiteAdjustError {
    /// The configuration needs TDOA and the project has none.
    #[error(
        "the '{0}' calibration needs TDOA samples: give --tdoa tdoa.csv (CONVENTIONS 'tdoa.csv')"
    )]
    NoTdoa(&'static str),
    /// The configuration needs AOA and the project has none usable.
    #[error("the '{0}' calibration needs AOA samples and there are none usable")]
    NoAoa(&'static str),
    /// A sensor has no start value the data can give.
    #[error("sensor '{sensor}' has no rough position and no AOA solution to start from: {hint}")]
    NoStart {
        /// Sensor id.
        sensor: String,
        /// What would help.
        hint: &'static str,
    },
    /// A point that is not surveyed has no start value.
    #[error("point '{point}' is not surveyed and cannot be located from the start poses: {why}")]
    PointStart {
        /// Point id.
        point: String,
        /// Why the fix failed.
        why: String,
    },
    /// The adjustment refused its input.
    #[error(transparent)]
    Adjust(#[from] AdjustError),
}

/// One phase of a calibration and its report.
#[derive(Debug, Clone, PartialEq)]
pub struct AdjustPhase {
    /// `tdoa`, `orientation`, `joint`, `cable_offsets`.
    pub name: &'static str,
    /// What was solved.
    pub input: SiteInput,
    /// The report.
    pub report: AdjustReport,
}

/// A sensor after the adjustment.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorAdjusted {
    /// Sensor id.
    pub id: String,
    /// `ok`, or why the pose must not be used.
    pub status: Status,
    /// The solved pose (orientation as given when it was not estimated).
    pub pose: Pose,
    /// 1-σ of `x, y, z, yaw, pitch, roll` (m, rad); `None` where held or undetermined.
    pub sigma: [Option<f64>; 6],
    /// True when the orientation was estimated (false for TDOA-only calibrations).
    pub orientation_estimated: bool,
    /// The cable offset (m), when the project has TDOA.
    pub cable_offset_m: Option<f64>,
    /// Its 1-σ (m), when estimated and determined.
    pub sigma_cable_offset_m: Option<f64>,
    /// AOA terms of this sensor.
    pub aoa_terms: usize,
    /// TDOA terms this sensor is in (as sensor or reference).
    pub tdoa_terms: usize,
    /// RMS of its AOA residuals (rad), over both angles.
    pub rms_aoa_rad: Option<f64>,
    /// RMS of the TDOA residuals it is in (m).
    pub rms_tdoa_m: Option<f64>,
    /// Why the status is not `ok`, in words.
    pub reason: Option<String>,
}

/// A point whose position was estimated.
#[derive(Debug, Clone, PartialEq)]
pub struct PointAdjusted {
    /// Point id.
    pub id: String,
    /// Estimated position.
    pub position_m: Vector3<f64>,
    /// 1-σ of x, y, z (m), when determined.
    pub sigma_m: [Option<f64>; 3],
    /// The 3 × 3 covariance (m²), when determined.
    pub covariance: Option<Matrix3<f64>>,
    /// True for a point that was surveyed with a σ (a prior), false for one not surveyed.
    pub surveyed: bool,
}

/// A project's site adjustment.
#[derive(Debug, Clone, PartialEq)]
pub struct SiteAdjustment {
    /// The configuration that ran (never `auto`).
    pub kind: Adjustment,
    /// The phases, in order; the last one's values are the result.
    pub phases: Vec<AdjustPhase>,
    /// Per project sensor, in project order.
    pub sensors: Vec<SensorAdjusted>,
    /// Estimated points (not surveyed, or surveyed with a σ), in project order.
    pub points: Vec<PointAdjusted>,
    /// Things the user should know (which offset was held for the gauge, points left out).
    pub notes: Vec<String>,
}

impl SiteAdjustment {
    /// Stores the result in the project: each sensor's solution (with its cable offset) and
    /// the estimated positions of points that are not surveyed (they stay not surveyed).
    pub fn store_in(&self, project: &mut Project) {
        let iterations: usize = self.phases.iter().map(|p| p.report.lsq.iterations).sum();
        for (sensor, s) in project.sensors.iter_mut().zip(&self.sensors) {
            sensor.solved = Some(crate::model::SolvedPose {
                pose: s.pose,
                status: s.status,
                method: crate::model::Method::Flexible,
                // CONVENTIONS: 0 for held parameters; NaN for one that is undetermined.
                sigma: std::array::from_fn(|k| s.sigma[k].unwrap_or(0.0)),
                rms_rad: s.rms_aoa_rad.unwrap_or(0.0),
                iterations,
                cable_offset_m: s.cable_offset_m,
                sigma_cable_offset_m: s.sigma_cable_offset_m,
            });
        }
        for p in &self.points {
            if let Some(i) = project.point_index(&p.id)
                && !project.points[i].surveyed
            {
                project.points[i].point_in_world = p.position_m;
            }
        }
    }

    /// The final phase.
    pub fn last(&self) -> Option<&AdjustPhase> {
        self.phases.last()
    }

    /// True when every sensor is `ok`.
    pub fn all_ok(&self) -> bool {
        self.sensors.iter().all(|s| s.status == Status::Ok)
    }
}

/// The configuration `auto` stands for in `project` (others are returned as they are).
pub fn resolve(project: &Project) -> Adjustment {
    match project.settings.adjustment {
        Adjustment::Auto => {
            let aoa = !project.samples.is_empty();
            let tdoa = !project.tdoa.is_empty();
            let unsurveyed = project.points.iter().any(|p| !p.surveyed);
            match (aoa, tdoa) {
                (true, true) => Adjustment::Hybrid,
                (false, true) => Adjustment::Tdoa,
                (true, false) if unsurveyed => Adjustment::Joint,
                _ => Adjustment::PerSensor,
            }
        }
        other => other,
    }
}

/// The terms every configuration draws from.
struct Terms {
    /// AOA terms, point indices into the project's points.
    aoa: Vec<AoaTerm>,
    /// TDOA terms, point indices into the project's points.
    tdoa: Vec<TdoaTerm>,
}

fn aoa_terms(project: &Project, data: &SiteData) -> Vec<AoaTerm> {
    let index: HashMap<&str, usize> = project
        .points
        .iter()
        .enumerate()
        .map(|(i, p)| (p.id.as_str(), i))
        .collect();
    let mut out = Vec::new();
    for (s, d) in data.sensors.iter().enumerate() {
        for o in d.observations.iter().chain(&d.unsurveyed_observations) {
            let Some(&point) = index.get(&*o.point) else {
                continue;
            };
            let [a, e] = o.std_error_rad;
            let sigma = ((a * a + e * e) / 2.0).sqrt();
            let sigma_rad = if sigma > 0.0 {
                sigma.max(MIN_SIGMA_RAD)
            } else {
                0.01
            };
            out.push(AoaTerm {
                sensor: s,
                point,
                measured: o.measured,
                sigma_rad,
            });
        }
    }
    out
}

fn tdoa_terms(project: &Project) -> Vec<TdoaTerm> {
    let settings = &project.settings.aggregation;
    let aggregates: Vec<_> = project
        .tdoa
        .iter()
        .map(|t| aggregate_values(t.tdoa_m(), settings))
        .collect();
    let mut spreads: Vec<f64> = aggregates
        .iter()
        .flatten()
        .filter(|a| a.samples_used >= 3 && a.spread > 0.0)
        .map(|a| a.spread)
        .collect();
    let pooled = crate::stats::median(&mut spreads).unwrap_or(DEFAULT_TDOA_SIGMA_M);
    project
        .tdoa
        .iter()
        .zip(aggregates)
        .filter_map(|(t, a)| {
            let a = a?;
            Some(TdoaTerm {
                sensor: project.sensor_index(&t.sensor)?,
                reference: project.sensor_index(&t.reference)?,
                point: project.point_index(&t.point)?,
                tdoa_m: a.value,
                sigma_m: a
                    .std_error
                    .max(pooled / (a.samples_used as f64).sqrt())
                    .max(MIN_SIGMA_M),
            })
        })
        .collect()
}

/// Start poses: the per-sensor AOA solution where `ok`, else the rough pose; `None` for a
/// sensor with neither a rough position nor an `ok` solution. Where positions are known (the
/// cable-offset calibration, or a sensor holding `x y z`) the given position is kept.
fn start_poses(
    project: &Project,
    per_sensor: &SiteCalibration,
    positions_known: bool,
) -> Vec<Option<Pose>> {
    project
        .sensors
        .iter()
        .zip(&per_sensor.sensors)
        .map(|(s, c)| {
            let held = positions_known || !s.fixed.position_free();
            if held && s.rough_known.position {
                let mut pose = if c.report.status() == Status::Ok {
                    c.report.pose
                } else {
                    s.rough_pose
                };
                pose.position_m = s.rough_pose.position_m;
                Some(pose)
            } else if c.report.status() == Status::Ok {
                Some(c.report.pose)
            } else if s.rough_known.position {
                Some(s.rough_pose)
            } else {
                None
            }
        })
        .collect()
}

/// The cable-offset gauge: which sensors estimate their offset, and a note when the
/// reference of the first series is held for the gauge.
fn cable_gauge(project: &Project, notes: &mut Vec<String>) -> Vec<bool> {
    let mut solve: Vec<bool> = project
        .sensors
        .iter()
        .map(|s| !s.fixed.cable_offset_fixed())
        .collect();
    if project.tdoa.is_empty() {
        return vec![false; solve.len()];
    }
    if solve.iter().all(|&s| s)
        && let Some(r) = project
            .tdoa
            .first()
            .and_then(|t| project.sensor_index(&t.reference))
    {
        solve[r] = false;
        let s = &project.sensors[r];
        notes.push(format!(
            "no sensor holds its cable offset (fixed: cable_offset): '{}', the reference of the first TDOA row, keeps {} m; offsets are relative to it",
            s.id,
            s.cable_offset_m.unwrap_or(0.0)
        ));
    }
    solve
}

/// Start positions of the points that are not surveyed: a tag fix from the start poses.
fn locate_point(
    point: usize,
    project: &Project,
    poses: &[Pose],
    offsets_m: &[f64],
    terms: &Terms,
) -> Result<Vector3<f64>, SiteAdjustError> {
    let sensors: Vec<LocatorSensor> = project
        .sensors
        .iter()
        .zip(poses)
        .map(|(s, pose)| LocatorSensor {
            id: s.id.clone(),
            pose: *pose,
            sigma_rad: 0.02,
            fov: s.fov,
        })
        .collect();
    let mut fix_terms: Vec<Term> = terms
        .aoa
        .iter()
        .filter(|t| t.point == point)
        .map(|t| Term::Aoa {
            sensor: t.sensor,
            measured: t.measured,
        })
        .collect();
    fix_terms.extend(
        terms
            .tdoa
            .iter()
            .filter(|t| t.point == point)
            .map(|t| Term::Tdoa {
                sensor: t.sensor,
                reference: t.reference,
                measured_m: t.tdoa_m,
                offset_m: offsets_m[t.sensor] - offsets_m[t.reference],
                sigma_m: t.sigma_m.max(0.05),
            }),
    );
    let options = FixOptions {
        // The start poses are rough: nothing is rejected for a large residual here.
        reject_sigmas: f64::INFINITY,
        max_sigma_m: f64::INFINITY,
        max_range_m: 1e4,
        ..FixOptions::default()
    };
    let fix = locate(&sensors, &fix_terms, &options);
    let has_aoa = fix_terms.iter().any(|t| matches!(t, Term::Aoa { .. }));
    let bounds = crate::locate::site_bounds_m(project).map(|[lo, hi]| {
        let margin = crate::locate::SITE_MARGIN_M - 1.0;
        [lo.add_scalar(margin), hi.add_scalar(-margin)]
    });
    let inside = |q: &Vector3<f64>| {
        bounds.is_none_or(|[lo, hi]| (0..3).all(|k| q[k] >= lo[k] && q[k] <= hi[k]))
    };
    if let Some(p) = fix.position_m
        && has_aoa
    {
        return Ok(p);
    }
    // Time differences alone have a mirror solution (on the other side of the sensors, often
    // above the ceiling), and a fix from rough poses may not descend at all: the best cell of
    // a 0.5 m grid over the site near the sensors that heard the tag, by the same terms with
    // forgiving σ, or the fix when it is inside the site and explains the terms better. The
    // adjustment refines the start.
    let mut candidates: Vec<Vector3<f64>> =
        fix.position_m.filter(|q| inside(q)).into_iter().collect();
    if let Some([lo, hi]) = bounds {
        let (mut nlo, mut nhi) = (hi, lo);
        for t in &fix_terms {
            let mut grow = |k: usize| {
                nlo = nlo.inf(&poses[k].position_m);
                nhi = nhi.sup(&poses[k].position_m);
            };
            grow(t.sensor());
            if let Term::Tdoa { reference, .. } = t {
                grow(*reference);
            }
        }
        let reach = Vector3::new(10.0, 10.0, 0.0);
        let glo = (nlo - reach).sup(&lo);
        let ghi = (nhi + reach).inf(&hi);
        let glo = Vector3::new(glo.x, glo.y, lo.z);
        let ghi = Vector3::new(ghi.x, ghi.y, hi.z);
        let step = 0.5;
        let n: [usize; 3] = std::array::from_fn(|k| {
            (((ghi[k] - glo[k]) / step).ceil().max(0.0) as usize).min(200) + 1
        });
        let at =
            |i: usize, j: usize, k: usize| glo + Vector3::new(i as f64, j as f64, k as f64) * step;
        let mut cost = vec![0.0; n[0] * n[1] * n[2]];
        let idx = |i: usize, j: usize, k: usize| (i * n[1] + j) * n[2] + k;
        for i in 0..n[0] {
            for j in 0..n[1] {
                for k in 0..n[2] {
                    cost[idx(i, j, k)] = start_cost(&at(i, j, k), poses, offsets_m, &fix_terms);
                }
            }
        }
        // The grid's local minima (no lower neighbour), best first: each is polished below.
        let mut minima: Vec<(f64, Vector3<f64>)> = Vec::new();
        for i in 0..n[0] {
            for j in 0..n[1] {
                for k in 0..n[2] {
                    let c = cost[idx(i, j, k)];
                    let mut lowest = true;
                    for (di, dj, dk) in NEIGHBOURS {
                        let (a, b, d) = (i as isize + di, j as isize + dj, k as isize + dk);
                        if a < 0 || b < 0 || d < 0 {
                            continue;
                        }
                        let (a, b, d) = (a as usize, b as usize, d as usize);
                        if a < n[0] && b < n[1] && d < n[2] && cost[idx(a, b, d)] < c {
                            lowest = false;
                            break;
                        }
                    }
                    if lowest {
                        minima.push((c, at(i, j, k)));
                    }
                }
            }
        }
        minima.sort_by(|a, b| a.0.total_cmp(&b.0));
        candidates.extend(minima.iter().take(START_CANDIDATES).map(|(_, q)| *q));
    }
    // Each candidate polished by the tag fix of the same least-squares core (the point alone
    // free, sensors held), the lowest cost inside the site wins.
    let mut best: Option<(f64, Vector3<f64>)> = None;
    for q in &candidates {
        let (cost, p) =
            polish_point(point, q, poses, offsets_m, terms).unwrap_or((f64::INFINITY, *q));
        let p = if inside(&p) { p } else { continue };
        if best.is_none_or(|(c, _)| cost < c) {
            best = Some((cost, p));
        }
    }
    if best.is_none() {
        best = candidates.first().map(|q| (0.0, *q));
    }
    let count = |aoa: bool| {
        fix_terms
            .iter()
            .filter(|t| matches!(t, Term::Aoa { .. }) == aoa)
            .count()
    };
    best.map(|(_, q)| q)
        .filter(|q| q.iter().all(|v| v.is_finite()))
        .ok_or_else(|| SiteAdjustError::PointStart {
            point: project.points[point].id.clone(),
            why: format!(
                "{:?} ({} AOA and {} TDOA terms)",
                fix.termination,
                count(true),
                count(false)
            ),
        })
}

/// Grid neighbours of a cell (the 26 around it).
const NEIGHBOURS: [(isize, isize, isize); 26] = {
    let mut out = [(0, 0, 0); 26];
    let mut n = 0;
    let mut i = -1;
    while i <= 1 {
        let mut j = -1;
        while j <= 1 {
            let mut k = -1;
            while k <= 1 {
                if !(i == 0 && j == 0 && k == 0) {
                    out[n] = (i, j, k);
                    n += 1;
                }
                k += 1;
            }
            j += 1;
        }
        i += 1;
    }
    out
};

/// Grid minima polished per point that is not surveyed.
const START_CANDIDATES: usize = 6;

/// The tag fix of `point` from `start` with every sensor held: [`adjust`] with one unknown
/// point. Returns its final cost and position.
fn polish_point(
    point: usize,
    start: &Vector3<f64>,
    poses: &[Pose],
    offsets_m: &[f64],
    terms: &Terms,
) -> Option<(f64, Vector3<f64>)> {
    let all = FixedParams::POSITION
        .with(crate::geometry::PoseParam::Yaw)
        .with(crate::geometry::PoseParam::Pitch)
        .with(crate::geometry::PoseParam::Roll);
    let input = SiteInput {
        sensors: poses
            .iter()
            .zip(offsets_m)
            .enumerate()
            .map(|(i, (pose, c))| AdjustSensor {
                id: format!("#{i}"),
                pose: *pose,
                fixed: all,
                solve_orientation: false,
                cable_offset_m: *c,
                solve_cable_offset: false,
                position_prior_sigma_m: None,
                orientation_prior_sigma_rad: None,
            })
            .collect(),
        points: vec![AdjustPoint {
            id: "start".into(),
            position_m: *start,
            knowledge: PointKnowledge::Unknown,
        }],
        aoa: terms
            .aoa
            .iter()
            .filter(|t| t.point == point)
            .map(|t| AoaTerm { point: 0, ..*t })
            .collect(),
        tdoa: terms
            .tdoa
            .iter()
            .filter(|t| t.point == point)
            .map(|t| TdoaTerm { point: 0, ..*t })
            .collect(),
        options: AdjustOptions {
            huber_k: Some(HUBER_K),
            max_iterations: 30,
            ..AdjustOptions::default()
        },
    };
    let report = adjust(&input).ok()?;
    let p = report.points.first()?.position_m;
    (report.lsq.final_cost.is_finite() && p.iter().all(|v| v.is_finite()))
        .then_some((report.lsq.final_cost, p))
}

/// The cost of a start candidate `q`: angle residuals over 0.05 rad and range-difference
/// residuals over 0.3 m, squared (forgiving: the poses are rough).
fn start_cost(q: &Vector3<f64>, poses: &[Pose], offsets_m: &[f64], terms: &[Term]) -> f64 {
    terms
        .iter()
        .map(|t| match *t {
            Term::Aoa { sensor, measured } => {
                let s = poses[sensor].point_in_sensor(q);
                match crate::geometry::Aoa::from_point_in_sensor(&s) {
                    Ok(a) if s.x > 0.0 => {
                        let da =
                            crate::geometry::wrap_angle_rad(a.azimuth_rad - measured.azimuth_rad);
                        let de = a.elevation_rad - measured.elevation_rad;
                        (da * da + de * de) / 0.05f64.powi(2)
                    }
                    _ => 1e4,
                }
            }
            Term::Tdoa {
                sensor,
                reference,
                measured_m,
                ..
            } => {
                let d = (poses[sensor].position_m - q).norm() + offsets_m[sensor]
                    - (poses[reference].position_m - q).norm()
                    - offsets_m[reference]
                    - measured_m;
                d * d / 0.09
            }
        })
        .sum()
}

/// What one phase estimates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    Tdoa,
    CableOffsets,
    Orientation,
    Joint,
}

impl Phase {
    const fn name(self) -> &'static str {
        match self {
            Self::Tdoa => "tdoa",
            Self::CableOffsets => "cable_offsets",
            Self::Orientation => "orientation",
            Self::Joint => "joint",
        }
    }
}

/// The values a phase starts from (and the previous phase ended with).
#[derive(Debug, Clone)]
struct State {
    poses: Vec<Pose>,
    offsets_m: Vec<f64>,
    /// Per project point: the current position (surveyed, or estimate).
    points_m: Vec<Vector3<f64>>,
}

/// Builds one phase's input, with point indices of the phase's own point list; returns the
/// input and, per phase point, the project point index.
fn phase_input(
    phase: Phase,
    project: &Project,
    state: &State,
    terms: &Terms,
    solve_cable: &[bool],
) -> (SiteInput, Vec<usize>) {
    let use_aoa = matches!(phase, Phase::Orientation | Phase::Joint);
    let use_tdoa = matches!(phase, Phase::Tdoa | Phase::CableOffsets | Phase::Joint);
    let point_allowed = |p: usize| {
        (phase != Phase::CableOffsets || project.points[p].surveyed)
            && project.points[p].role == crate::model::Role::Calibration
    };
    let aoa: Vec<AoaTerm> = if use_aoa {
        terms
            .aoa
            .iter()
            .filter(|t| point_allowed(t.point))
            .copied()
            .collect()
    } else {
        Vec::new()
    };
    let tdoa: Vec<TdoaTerm> = if use_tdoa {
        terms
            .tdoa
            .iter()
            .filter(|t| point_allowed(t.point))
            .copied()
            .collect()
    } else {
        Vec::new()
    };
    let mut used: Vec<usize> = aoa
        .iter()
        .map(|t| t.point)
        .chain(tdoa.iter().map(|t| t.point))
        .collect();
    used.sort_unstable();
    used.dedup();
    let local: HashMap<usize, usize> = used.iter().enumerate().map(|(k, &p)| (p, k)).collect();
    let points = used
        .iter()
        .map(|&p| {
            let sp = &project.points[p];
            let knowledge = match phase {
                Phase::Orientation | Phase::CableOffsets => PointKnowledge::Surveyed,
                _ if !sp.surveyed => PointKnowledge::Unknown,
                _ => match sp.sigma_m {
                    Some(s) if s > 0.0 && phase == Phase::Joint => {
                        PointKnowledge::Prior { sigma_m: s }
                    }
                    _ => PointKnowledge::Surveyed,
                },
            };
            AdjustPoint {
                id: sp.id.clone(),
                position_m: state.points_m[p],
                knowledge,
            }
        })
        .collect();
    let has_aoa: Vec<bool> = (0..project.sensors.len())
        .map(|s| aoa.iter().any(|t| t.sensor == s))
        .collect();
    let sensors = project
        .sensors
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let fixed = match phase {
                Phase::Tdoa | Phase::Joint => s.fixed,
                Phase::CableOffsets | Phase::Orientation => s.fixed.union(FixedParams::POSITION),
            };
            AdjustSensor {
                id: s.id.clone(),
                pose: state.poses[i],
                fixed: fixed.with_cable_offset(false),
                solve_orientation: use_aoa && has_aoa[i],
                cable_offset_m: state.offsets_m[i],
                solve_cable_offset: use_tdoa && solve_cable[i],
                position_prior_sigma_m: None,
                orientation_prior_sigma_rad: None,
            }
        })
        .collect();
    let input = SiteInput {
        sensors,
        points,
        aoa: aoa
            .into_iter()
            .map(|t| AoaTerm {
                point: local[&t.point],
                ..t
            })
            .collect(),
        tdoa: tdoa
            .into_iter()
            .map(|t| TdoaTerm {
                point: local[&t.point],
                ..t
            })
            .collect(),
        options: AdjustOptions {
            huber_k: Some(HUBER_K),
            // Weakly conditioned TDOA geometry converges slowly; iterations are cheap.
            max_iterations: project.settings.max_iterations.max(MAX_ITERATIONS),
            ..AdjustOptions::default()
        },
    };
    (input, used)
}

/// Runs one phase and moves the state to its result.
fn run_phase(
    phase: Phase,
    project: &Project,
    state: &mut State,
    terms: &Terms,
    solve_cable: &[bool],
) -> Result<AdjustPhase, SiteAdjustError> {
    let (input, used) = phase_input(phase, project, state, terms, solve_cable);
    let report = adjust(&input)?;
    for (i, s) in report.sensors.iter().enumerate() {
        state.poses[i] = s.pose;
        state.offsets_m[i] = s.cable_offset_m;
    }
    for (k, p) in report.points.iter().enumerate() {
        if p.estimated {
            state.points_m[used[k]] = p.position_m;
        }
    }
    Ok(AdjustPhase {
        name: phase.name(),
        input,
        report,
    })
}

/// The hybrid's orientation start for sensors whose orientation was not given: from the
/// bearings at the known position (robust, RANSAC over point pairs).
fn initialise_orientations(project: &Project, state: &mut State, terms: &Terms) {
    for (i, s) in project.sensors.iter().enumerate() {
        if s.rough_known.orientation {
            continue;
        }
        let pairs: Vec<crate::solve::init::BearingPair> = terms
            .aoa
            .iter()
            .filter(|t| t.sensor == i)
            .map(|t| {
                crate::solve::init::BearingPair::new(
                    project.points[t.point].id.as_str(),
                    state.points_m[t.point],
                    t.measured.direction_in_sensor(),
                )
            })
            .collect();
        let settings = crate::solve::init::InitSettings::default();
        if let Ok(init) =
            crate::solve::init::initialise(&pairs, Some(state.poses[i].position_m), &settings)
        {
            let p = state.poses[i].position_m;
            state.poses[i] = init.best.pose;
            state.poses[i].position_m = p;
        }
    }
}

/// Runs the project's site adjustment (`None` when the configuration is `per_sensor`).
/// `per_sensor` is the per-sensor AOA calibration of the same data, used for start values.
pub fn adjust_site(
    project: &Project,
    data: &SiteData,
    per_sensor: &SiteCalibration,
) -> Result<Option<SiteAdjustment>, SiteAdjustError> {
    let kind = resolve(project);
    let phases: &[Phase] = match kind {
        Adjustment::Auto | Adjustment::PerSensor => return Ok(None),
        Adjustment::Tdoa => &[Phase::Tdoa],
        Adjustment::CableOffsets => &[Phase::CableOffsets],
        Adjustment::Hybrid => &[Phase::Tdoa, Phase::Orientation, Phase::Joint],
        Adjustment::Joint => &[Phase::Joint],
    };
    let terms = Terms {
        aoa: aoa_terms(project, data),
        tdoa: tdoa_terms(project),
    };
    let needs_tdoa = matches!(
        kind,
        Adjustment::Tdoa | Adjustment::CableOffsets | Adjustment::Hybrid
    );
    if needs_tdoa && terms.tdoa.is_empty() {
        return Err(SiteAdjustError::NoTdoa(kind.name()));
    }
    if matches!(kind, Adjustment::Hybrid | Adjustment::Joint) && terms.aoa.is_empty() {
        return Err(SiteAdjustError::NoAoa(kind.name()));
    }
    let mut notes = Vec::new();
    let solve_cable = cable_gauge(project, &mut notes);
    let starts = start_poses(project, per_sensor, kind == Adjustment::CableOffsets);
    let mut poses = Vec::with_capacity(starts.len());
    for (s, start) in project.sensors.iter().zip(&starts) {
        match start {
            Some(p) => poses.push(*p),
            None => {
                return Err(SiteAdjustError::NoStart {
                    sensor: s.id.clone(),
                    hint: "give a rough position (x,y,z in sensors.csv), or AOA at ≥ 3 surveyed points it sees",
                });
            }
        }
    }
    let offsets_m: Vec<f64> = project
        .sensors
        .iter()
        .map(|s| s.cable_offset_m.unwrap_or(0.0))
        .collect();
    let mut state = State {
        points_m: project.points.iter().map(|p| p.point_in_world).collect(),
        poses,
        offsets_m,
    };
    let mut done = Vec::new();
    // Cable offsets of several metres make tag fixes from the given offsets (often 0) land
    // metres off, and the TDOA adjustment then ends in a wrong minimum. When the TDOA has
    // terms at surveyed points, the offsets are started there first (the cable-offset
    // configuration at the start positions: one more phase, shown in the report).
    let at_surveyed = terms.tdoa.iter().any(|t| project.points[t.point].surveyed);
    if kind != Adjustment::CableOffsets
        && !terms.tdoa.is_empty()
        && at_surveyed
        && solve_cable.iter().any(|&c| c)
    {
        let mut start = run_phase(
            Phase::CableOffsets,
            project,
            &mut state,
            &terms,
            &solve_cable,
        )?;
        start.name = "cable_offsets_start";
        done.push(start);
    }
    for (p, point) in project.points.iter().enumerate() {
        if point.surveyed || point.role != crate::model::Role::Calibration {
            continue;
        }
        let seen =
            terms.aoa.iter().any(|t| t.point == p) || terms.tdoa.iter().any(|t| t.point == p);
        if !seen || kind == Adjustment::CableOffsets {
            continue;
        }
        state.points_m[p] = locate_point(p, project, &state.poses, &state.offsets_m, &terms)?;
    }
    for &phase in phases {
        if phase == Phase::Orientation {
            initialise_orientations(project, &mut state, &terms);
        }
        let mut result = run_phase(phase, project, &mut state, &terms, &solve_cable)?;
        if phase == Phase::Tdoa {
            // TDOA alone is not convex: a tag start that was off by the rough poses can hold
            // the solve in a wrong minimum. Re-locate the tags from the solved sensors (the
            // same candidate search) and solve again while the cost drops by more than noise.
            for _ in 0..RELOCATE_ROUNDS {
                let mut retry = state.clone();
                for (p, point) in project.points.iter().enumerate() {
                    if point.surveyed || point.role != crate::model::Role::Calibration {
                        continue;
                    }
                    if terms.tdoa.iter().any(|t| t.point == p)
                        && let Ok(q) =
                            locate_point(p, project, &retry.poses, &retry.offsets_m, &terms)
                    {
                        retry.points_m[p] = q;
                    }
                }
                let again = run_phase(phase, project, &mut retry, &terms, &solve_cable)?;
                let (old, new) = (result.report.lsq.final_cost, again.report.lsq.final_cost);
                if new < old - 1.0 {
                    result = again;
                    state = retry;
                } else {
                    break;
                }
            }
        }
        done.push(result);
    }
    let skipped = project
        .points
        .iter()
        .filter(|p| !p.surveyed && p.role == crate::model::Role::Calibration)
        .filter(|p| {
            done.last()
                .is_none_or(|ph| !ph.input.points.iter().any(|q| q.id == p.id))
        })
        .count();
    if skipped > 0 {
        notes.push(format!(
            "{skipped} point(s) that are not surveyed have no terms in this calibration and were not estimated"
        ));
    }
    Ok(Some(finish(kind, project, done, notes)))
}

fn finish(
    kind: Adjustment,
    project: &Project,
    phases: Vec<AdjustPhase>,
    notes: Vec<String>,
) -> SiteAdjustment {
    let Some(last) = phases.last() else {
        return SiteAdjustment {
            kind,
            phases,
            sensors: Vec::new(),
            points: Vec::new(),
            notes,
        };
    };
    let report = &last.report;
    let converged = report.lsq.termination.converged();
    let has_tdoa = !project.tdoa.is_empty();
    let orientation_estimated: Vec<bool> = last
        .input
        .sensors
        .iter()
        .map(|s| s.solve_orientation)
        .collect();
    let sensors = project
        .sensors
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let r = &report.sensors[i];
            let a = &last.input.sensors[i];
            let aoa_idx: Vec<usize> = (0..last.input.aoa.len())
                .filter(|&k| last.input.aoa[k].sensor == i)
                .collect();
            let tdoa_idx: Vec<usize> = (0..last.input.tdoa.len())
                .filter(|&k| last.input.tdoa[k].sensor == i || last.input.tdoa[k].reference == i)
                .collect();
            let rms = |v: &mut dyn Iterator<Item = f64>, n: usize| {
                (n > 0).then(|| (v.map(|x| x * x).sum::<f64>() / n as f64).sqrt())
            };
            let rms_aoa_rad = rms(
                &mut aoa_idx.iter().flat_map(|&k| report.aoa_residuals_rad[k]),
                2 * aoa_idx.len(),
            );
            let rms_tdoa_m = rms(
                &mut tdoa_idx.iter().map(|&k| report.tdoa_residuals_m[k]),
                tdoa_idx.len(),
            );
            // Free parameters: position unless held, angles when estimated, the offset when
            // estimated. One of them undetermined makes the pose ill-conditioned.
            let sigma = r.covariance.sigma;
            let mut free: Vec<usize> = (0..3)
                .filter(|&k| !a.fixed.contains(crate::geometry::PoseParam::ALL[k]))
                .collect();
            if a.solve_orientation {
                free.extend(
                    (3..6).filter(|&k| !a.fixed.contains(crate::geometry::PoseParam::ALL[k])),
                );
            }
            let undetermined = free.iter().any(|&k| sigma[k].is_none())
                || (a.solve_cable_offset && r.covariance.sigma_cable_offset_m.is_none());
            let (status, reason) = if aoa_idx.is_empty() && tdoa_idx.is_empty() {
                (
                    Status::TooFewPoints,
                    Some("no AOA or TDOA term in this calibration".to_string()),
                )
            } else if !converged {
                (
                    Status::NotConverged,
                    Some(format!(
                        "the adjustment ended with {}",
                        report.lsq.termination.name()
                    )),
                )
            } else if undetermined {
                let named: Vec<&str> = report
                    .undetermined
                    .iter()
                    .map(|u| u.message.as_str())
                    .collect();
                (
                    Status::IllConditioned,
                    Some(if named.is_empty() {
                        "a parameter of this sensor is not determined by the data".to_string()
                    } else {
                        named.join("; ")
                    }),
                )
            } else {
                (Status::Ok, None)
            };
            SensorAdjusted {
                id: s.id.clone(),
                status,
                pose: r.pose,
                sigma: std::array::from_fn(|k| if free.contains(&k) { sigma[k] } else { None }),
                orientation_estimated: orientation_estimated[i],
                cable_offset_m: has_tdoa.then_some(r.cable_offset_m),
                sigma_cable_offset_m: if a.solve_cable_offset {
                    r.covariance.sigma_cable_offset_m
                } else {
                    None
                },
                aoa_terms: aoa_idx.len(),
                tdoa_terms: tdoa_idx.len(),
                rms_aoa_rad,
                rms_tdoa_m,
                reason,
            }
        })
        .collect();
    // Points: every point any phase estimated, at its last estimate.
    let mut estimated: Vec<Option<PointAdjusted>> = vec![None; project.points.len()];
    for phase in &phases {
        for (k, p) in phase.report.points.iter().enumerate() {
            if !p.estimated {
                continue;
            }
            let Some(index) = project.point_index(&phase.input.points[k].id) else {
                continue;
            };
            let cov = p.covariance.as_ref();
            estimated[index] = Some(PointAdjusted {
                id: p.id.clone(),
                position_m: p.position_m,
                sigma_m: cov.map_or([None; 3], |c| c.sigma_m),
                covariance: cov.and_then(|c| c.covariance),
                surveyed: project.points[index].surveyed,
            });
        }
    }
    SiteAdjustment {
        kind,
        phases,
        sensors,
        points: estimated.into_iter().flatten().collect(),
        notes,
    }
}
