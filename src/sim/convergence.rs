//! The convergence study of `boresight simulate convergence` (issue 10): from how far off a
//! rough pose does the calibration still reach the right pose, with and without the automatic
//! initialisation?
//!
//! Each run of a cell draws a rough start — the true pose offset by U(±`offset_m`) per axis
//! and U(±`offset_deg`) per angle (the cell "none" gives no rough pose at all: every cell of
//! sensors.csv empty) — and `samples_per_point` noisy samples of every point of the thesis
//! scenario (aggregated with the default Huber aggregator). It is solved twice from the same
//! observations:
//! - **rough only**: the flexible Gauss-Newton from the rough start ([`solve_flexible`]);
//! - **automatic**: what `calibrate` does ([`solve_flexible_auto`]: the rough start, and the
//!   automatic initialisation where it is missing, fails or looks wrong).
//!
//! A run *reaches the right pose* when its status is `ok` and its pose is the one the
//! Gauss-Newton reaches from the true pose on the same observations (the global minimum the
//! data defines), to 1 mm and 0.01°: this measures the basin, not the noise. A run that ends
//! `ok` elsewhere is a *wrong minimum* (the dangerous case: a pose presented as good); the
//! rest are reported failures.

use crate::aggregate::{AggregateSettings, aggregate_pair};
use crate::geometry::{Pose, log_so3};
use crate::model::{FixedParams, RoughKnown, Sensor};
use crate::solve::{
    Observation, SolveReport, SolverSettings, Status, solve_flexible, solve_flexible_auto,
};

use super::{Rng, simulate_samples, thesis_scenario};

/// One cell of the study: how far off the rough start is (`None`: no rough pose).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StartOffset {
    /// Per-axis offset bound (m).
    pub offset_m: f64,
    /// Per-angle offset bound (deg).
    pub offset_deg: f64,
}

/// Convergence study settings.
#[derive(Debug, Clone, PartialEq)]
pub struct ConvergenceConfig {
    /// Runs per cell.
    pub runs: usize,
    /// Seed.
    pub seed: u64,
    /// Points of the thesis scenario (15, 7, 4 or 3).
    pub points: usize,
    /// Angle noise (rad).
    pub noise_rad: f64,
    /// Samples per point.
    pub samples_per_point: usize,
    /// The cells; `None` = no rough pose.
    pub cells: Vec<Option<StartOffset>>,
}

impl Default for ConvergenceConfig {
    fn default() -> Self {
        let cell = |offset_m, offset_deg| {
            Some(StartOffset {
                offset_m,
                offset_deg,
            })
        };
        Self {
            runs: 1000,
            seed: 2010,
            points: 15,
            noise_rad: 0.01,
            samples_per_point: 100,
            cells: vec![
                cell(1.0, 30.0),
                cell(2.0, 60.0),
                cell(2.0, 90.0),
                cell(3.0, 120.0),
                cell(3.0, 180.0),
                None,
            ],
        }
    }
}

/// How the runs of one solver ended in one cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Outcomes {
    /// Status `ok` at the right pose.
    pub right: usize,
    /// Status `ok` at another pose (a wrong minimum presented as good).
    pub wrong_minimum: usize,
    /// Any other status (reported as not usable).
    pub failed: usize,
    /// Runs that used the automatic initialisation's pose.
    pub automatic: usize,
}

impl Outcomes {
    /// Share of runs at the right pose.
    pub fn right_share(&self) -> f64 {
        let n = self.right + self.wrong_minimum + self.failed;
        if n == 0 {
            0.0
        } else {
            self.right as f64 / n as f64
        }
    }
}

/// One cell's result.
#[derive(Debug, Clone, PartialEq)]
pub struct ConvergenceRow {
    /// The cell.
    pub offset: Option<StartOffset>,
    /// Gauss-Newton from the rough start only (no runs when there is no rough pose).
    pub rough_only: Outcomes,
    /// With the automatic initialisation.
    pub automatic: Outcomes,
}

/// True if two poses agree to 1 mm and 0.01°.
fn same_pose(a: &Pose, b: &Pose) -> bool {
    let dr = a.world_from_sensor_rotation().transpose() * b.world_from_sensor_rotation();
    (a.position_m - b.position_m).norm() < 1e-3 && log_so3(&dr).norm() < 0.01f64.to_radians()
}

fn classify(out: &mut Outcomes, report: &SolveReport, right: &Pose) {
    if report.status() != Status::Ok {
        out.failed += 1;
    } else if same_pose(&report.pose, right) {
        out.right += 1;
    } else {
        out.wrong_minimum += 1;
    }
    if report.initialisation.as_ref().is_some_and(|i| i.used) {
        out.automatic += 1;
    }
}

/// Runs the study.
pub fn run_convergence(config: &ConvergenceConfig) -> Vec<ConvergenceRow> {
    let scenario = thesis_scenario(config.points);
    let truth = scenario.true_pose;
    let settings = SolverSettings::default();
    let aggregation = AggregateSettings::default();
    let mut rows = Vec::with_capacity(config.cells.len());
    for (ci, cell) in config.cells.iter().enumerate() {
        let mut rng = Rng::new(config.seed).fork(ci as u64 + 1);
        let mut row = ConvergenceRow {
            offset: *cell,
            rough_only: Outcomes::default(),
            automatic: Outcomes::default(),
        };
        for _ in 0..config.runs {
            let rough = cell.map(|o| {
                let mut a = truth.to_array();
                for v in a.iter_mut().take(3) {
                    *v += rng.range(-o.offset_m, o.offset_m);
                }
                for v in a.iter_mut().skip(3) {
                    *v += rng.range(-o.offset_deg, o.offset_deg).to_radians();
                }
                // Any rotation is a valid rough orientation; stored with pitch in ±90°.
                let p = Pose::from_array(a);
                Pose::from_rotation(p.position_m, &p.world_from_sensor_rotation())
            });
            let mut obs = Vec::with_capacity(scenario.points.len());
            for (k, q) in scenario.points.iter().enumerate() {
                let Some((az, el)) = simulate_samples(
                    &mut rng,
                    &truth,
                    q,
                    config.samples_per_point,
                    config.noise_rad,
                    0.0,
                    &scenario.fov,
                ) else {
                    continue;
                };
                if let Ok(a) = aggregate_pair(&az, &el, &scenario.fov, &aggregation)
                    && let Ok(o) = Observation::from_aggregate(format!("P{:02}", k + 1), *q, a)
                {
                    obs.push(o);
                }
            }
            let right = solve_flexible(&truth, FixedParams::NONE, &obs, &settings).pose;
            let mut sensor = Sensor::new("S", rough.unwrap_or(Pose::from_array([0.0; 6])));
            match rough {
                Some(r) => classify(
                    &mut row.rough_only,
                    &solve_flexible(&r, FixedParams::NONE, &obs, &settings),
                    &right,
                ),
                None => sensor.rough_known = RoughKnown::NONE,
            }
            let rep = solve_flexible_auto(&sensor, &obs, &settings);
            classify(&mut row.automatic, &rep, &right);
        }
        rows.push(row);
    }
    rows
}

/// The table printed by `boresight simulate convergence`.
pub fn format_convergence(config: &ConvergenceConfig, rows: &[ConvergenceRow]) -> String {
    let mut out = format!(
        "Convergence from rough starts: thesis scenario, {} points, noise {} rad, {} samples per point, {} runs per cell.\n\
         Right = status ok at the pose Gauss-Newton reaches from the truth (1 mm, 0.01 deg); wrong = ok elsewhere.\n\n",
        config.points, config.noise_rad, config.samples_per_point, config.runs
    );
    out.push_str(&format!(
        "{:<16} | {:>8} {:>6} {:>6} | {:>8} {:>6} {:>6} {:>10}\n",
        "rough start", "right %", "wrong", "failed", "right %", "wrong", "failed", "automatic"
    ));
    out.push_str(&format!(
        "{:<16} | {:^22} | {:^33}\n",
        "", "rough pose only", "with automatic initialisation"
    ));
    for r in rows {
        let cell = match r.offset {
            Some(o) => format!("{} m / {} deg", o.offset_m, o.offset_deg),
            None => "no rough pose".to_string(),
        };
        let rough = if r.offset.is_some() {
            format!(
                "{:>8.1} {:>6} {:>6}",
                100.0 * r.rough_only.right_share(),
                r.rough_only.wrong_minimum,
                r.rough_only.failed
            )
        } else {
            format!("{:>8} {:>6} {:>6}", "-", "-", "-")
        };
        out.push_str(&format!(
            "{:<16} | {} | {:>8.1} {:>6} {:>6} {:>10}\n",
            cell,
            rough,
            100.0 * r.automatic.right_share(),
            r.automatic.wrong_minimum,
            r.automatic.failed,
            r.automatic.automatic
        ));
    }
    out
}
