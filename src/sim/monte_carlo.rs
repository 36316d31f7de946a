//! The Monte Carlo of `boresight simulate monte-carlo`: the thesis's simulation (ch. 5.2.3,
//! Tables 5.1 and 5.2) repeated with both aggregators and compared with the Cramér-Rao bound.
//!
//! Each run draws a rough start (the true pose offset by up to ±`rough_offset_m` per axis and
//! ±`rough_offset_deg` per angle, uniformly), `samples_per_point` noisy samples per point, and
//! solves the flexible calibration twice from the same samples: once after the median filter,
//! once after the Huber aggregator. Errors are `‖p̂ − p‖` and the angle of `R_trueᵀ R̂`. A run
//! whose status is not `ok` counts as an infinite error (as the thesis counts failed fixes) and
//! in `failures`.

use crate::aggregate::{AggregateSettings, Aggregator, aggregate_pair};
use crate::geometry::{Pose, log_so3};
use crate::model::FixedParams;
use crate::solve::{Observation, SolverSettings, Status, solve_flexible};
use crate::stats::quantile;

use super::{Crlb, Rng, simulate_samples, thesis_scenario};

/// Monte Carlo settings.
#[derive(Debug, Clone, PartialEq)]
pub struct McConfig {
    /// Runs per (points, noise) cell.
    pub runs: usize,
    /// Seed of the whole experiment.
    pub seed: u64,
    /// Point counts to simulate.
    pub point_counts: Vec<usize>,
    /// Noise levels (rad).
    pub noise_rad: Vec<f64>,
    /// Samples per point.
    pub samples_per_point: usize,
    /// Share of gross outliers among the samples.
    pub outlier_fraction: f64,
    /// Rough-start offset per axis (m).
    pub rough_offset_m: f64,
    /// Rough-start offset per angle (deg).
    pub rough_offset_deg: f64,
    /// What the flexible calibration minimises.
    pub residuals: crate::solve::Residuals,
}

impl Default for McConfig {
    fn default() -> Self {
        Self {
            runs: 1000,
            seed: 2010,
            point_counts: vec![15, 7, 4, 3],
            noise_rad: vec![0.01, 0.02],
            samples_per_point: 100,
            outlier_fraction: 0.0,
            rough_offset_m: 0.3,
            rough_offset_deg: 10.0,
            residuals: crate::solve::Residuals::Angle,
        }
    }
}

/// Errors of one estimator over the runs of a cell.
#[derive(Debug, Clone, PartialEq)]
pub struct McStats {
    /// 95th percentile of the position error (m).
    pub position_p95_m: f64,
    /// 95th percentile of the orientation error (rad).
    pub orientation_p95_rad: f64,
    /// Runs whose status was not `ok`.
    pub failures: usize,
    /// Mean of the reported 1-σ of x (m), to compare with the spread of x errors.
    pub mean_reported_sigma_x_m: f64,
    /// Standard deviation of the x errors (m).
    pub std_x_error_m: f64,
}

/// One (points, noise) cell.
#[derive(Debug, Clone, PartialEq)]
pub struct McRow {
    /// Number of points.
    pub points: usize,
    /// Noise (rad).
    pub noise_rad: f64,
    /// The thesis's Table 5.1 value (m), when it has one.
    pub thesis_position_m: Option<f64>,
    /// The thesis's Table 5.2 value (rad), when it has one.
    pub thesis_orientation_rad: Option<f64>,
    /// CRLB 95th percentile of the position error (m).
    pub crlb_position_m: f64,
    /// CRLB 95th percentile of the orientation error (rad).
    pub crlb_orientation_rad: f64,
    /// Flexible calibration after the median filter.
    pub median: McStats,
    /// Flexible calibration after the Huber aggregator.
    pub huber: McStats,
}

/// Thesis Tables 5.1/5.2 (mm, deg) for (points, noise).
fn thesis_values(points: usize, noise_rad: f64) -> Option<(f64, f64)> {
    let col = if (noise_rad - 0.01).abs() < 1e-9 {
        0
    } else if (noise_rad - 0.02).abs() < 1e-9 {
        1
    } else {
        return None;
    };
    let table: [(usize, [f64; 2], [f64; 2]); 4] = [
        (15, [10.0, 18.0], [0.14, 0.22]),
        (7, [14.0, 27.0], [0.17, 0.39]),
        (4, [15.0, 31.0], [0.2, 0.41]),
        (3, [18.0, 42.0], [0.25, 0.58]),
    ];
    table
        .iter()
        .find(|r| r.0 == points)
        .map(|r| (r.1[col] / 1000.0, r.2[col].to_radians()))
}

struct Acc {
    pos: Vec<f64>,
    ori: Vec<f64>,
    failures: usize,
    sigma_x: Vec<f64>,
    err_x: Vec<f64>,
}

impl Acc {
    fn new(n: usize) -> Self {
        Self {
            pos: Vec::with_capacity(n),
            ori: Vec::with_capacity(n),
            failures: 0,
            sigma_x: Vec::new(),
            err_x: Vec::new(),
        }
    }

    fn add(&mut self, truth: &Pose, report: &crate::solve::SolveReport) {
        if report.status() != Status::Ok {
            self.failures += 1;
            self.pos.push(f64::INFINITY);
            self.ori.push(f64::INFINITY);
            return;
        }
        let e = report.pose.position_m - truth.position_m;
        self.pos.push(e.norm());
        let dr = truth.world_from_sensor_rotation().transpose()
            * report.pose.world_from_sensor_rotation();
        self.ori.push(log_so3(&dr).norm());
        self.sigma_x.push(report.sigma()[0]);
        self.err_x.push(e.x);
    }

    fn stats(mut self) -> McStats {
        let n = self.err_x.len().max(1) as f64;
        let mean = self.err_x.iter().sum::<f64>() / n;
        let var = self.err_x.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
        McStats {
            position_p95_m: quantile(&mut self.pos, 0.95).unwrap_or(f64::NAN),
            orientation_p95_rad: quantile(&mut self.ori, 0.95).unwrap_or(f64::NAN),
            failures: self.failures,
            mean_reported_sigma_x_m: self.sigma_x.iter().sum::<f64>() / n,
            std_x_error_m: var.sqrt(),
        }
    }
}

/// Runs the Monte Carlo.
pub fn run_monte_carlo(config: &McConfig) -> Vec<McRow> {
    let mut rows = Vec::new();
    let settings = SolverSettings {
        residuals: config.residuals,
        ..SolverSettings::default()
    };
    let median = AggregateSettings {
        aggregator: Aggregator::Median,
        ..AggregateSettings::default()
    };
    let huber = AggregateSettings {
        aggregator: Aggregator::Huber,
        ..AggregateSettings::default()
    };
    for (ci, &count) in config.point_counts.iter().enumerate() {
        let scenario = thesis_scenario(count);
        let truth = scenario.true_pose;
        for (ni, &noise) in config.noise_rad.iter().enumerate() {
            let mut rng = Rng::new(config.seed).fork((ci * 1000 + ni) as u64 + 1);
            let crlb = Crlb::new(&truth, &scenario.points, noise, config.samples_per_point);
            let (mut acc_m, mut acc_h) = (Acc::new(config.runs), Acc::new(config.runs));
            for _ in 0..config.runs {
                let mut rough = truth.to_array();
                for v in rough.iter_mut().take(3) {
                    *v += rng.range(-config.rough_offset_m, config.rough_offset_m);
                }
                for v in rough.iter_mut().skip(3) {
                    *v += rng
                        .range(-config.rough_offset_deg, config.rough_offset_deg)
                        .to_radians();
                }
                let rough = Pose::from_array(rough);
                let mut obs_m = Vec::with_capacity(count);
                let mut obs_h = Vec::with_capacity(count);
                for (k, q) in scenario.points.iter().enumerate() {
                    let Some((az, el)) = simulate_samples(
                        &mut rng,
                        &truth,
                        q,
                        config.samples_per_point,
                        noise,
                        config.outlier_fraction,
                        &scenario.fov,
                    ) else {
                        continue;
                    };
                    let id = format!("P{:02}", k + 1);
                    for (agg, out) in [(&median, &mut obs_m), (&huber, &mut obs_h)] {
                        if let Ok(a) = aggregate_pair(&az, &el, &scenario.fov, agg)
                            && let Ok(o) = Observation::from_aggregate(id.clone(), *q, a)
                        {
                            out.push(o);
                        }
                    }
                }
                acc_m.add(
                    &truth,
                    &solve_flexible(&rough, FixedParams::NONE, &obs_m, &settings),
                );
                acc_h.add(
                    &truth,
                    &solve_flexible(&rough, FixedParams::NONE, &obs_h, &settings),
                );
            }
            let thesis = thesis_values(count, noise);
            rows.push(McRow {
                points: count,
                noise_rad: noise,
                thesis_position_m: thesis.map(|t| t.0),
                thesis_orientation_rad: thesis.map(|t| t.1),
                crlb_position_m: crlb.as_ref().map_or(f64::NAN, Crlb::position_p95_m),
                crlb_orientation_rad: crlb.as_ref().map_or(f64::NAN, Crlb::orientation_p95_rad),
                median: acc_m.stats(),
                huber: acc_h.stats(),
            });
        }
    }
    rows
}

/// The table printed by `boresight simulate monte-carlo`.
pub fn format_table(config: &McConfig, rows: &[McRow]) -> String {
    let mut out = String::new();
    out.push_str(&format!(
        "Monte Carlo of the flexible calibration, thesis scenario (ch. 5.2.3): {} runs per cell, {} samples per point, seed {}\n",
        config.runs, config.samples_per_point, config.seed
    ));
    out.push_str("Layout: sensor (0, 0, 2.3) m, yaw 24.44 deg, pitch -20 deg; points at z = 0.91 m on the 5 x 3 grid\n");
    out.push_str("x in {1, 3.25, 5.5, 7.75, 10}, y in {0.5, 2.5, 4.5} m (7 = corners + middle column, 4 = corners, 3 = three corners).\n");
    out.push_str(&format!(
        "Rough start: truth + U(+-{} m) per axis, U(+-{} deg) per angle; outliers {:.1} %; {} residuals.\n",
        config.rough_offset_m,
        config.rough_offset_deg,
        100.0 * config.outlier_fraction,
        match config.residuals {
            crate::solve::Residuals::Angle => "angle",
            crate::solve::Residuals::ImagePlane => "image-plane",
        }
    ));
    out.push_str("95th percentiles. Position error |p - p_true| (mm); orientation error = angle of R_true^T R (deg).\n");
    out.push_str("The thesis's values are printed for reference only: they lie below the Cramer-Rao bound (shared/reference/README.md).\n\n");
    out.push_str("points  noise  | position mm: thesis   CRLB  median  huber  huber/CRLB | orientation deg: thesis   CRLB  median  huber  huber/CRLB | failures m/h\n");
    let opt = |v: Option<f64>, scale: f64, prec: usize| {
        v.map_or("-".to_string(), |x| format!("{:.*}", prec, x * scale))
    };
    for r in rows {
        let deg = 180.0 / std::f64::consts::PI;
        out.push_str(&format!(
            "{:>6}  {:.3}  | {:>18} {:>6.1} {:>7.1} {:>6.1} {:>11.3} | {:>21} {:>6.3} {:>7.3} {:>6.3} {:>11.3} | {}/{}\n",
            r.points,
            r.noise_rad,
            opt(r.thesis_position_m, 1000.0, 0),
            r.crlb_position_m * 1000.0,
            r.median.position_p95_m * 1000.0,
            r.huber.position_p95_m * 1000.0,
            r.huber.position_p95_m / r.crlb_position_m,
            opt(r.thesis_orientation_rad, deg, 2),
            r.crlb_orientation_rad * deg,
            r.median.orientation_p95_rad * deg,
            r.huber.orientation_p95_rad * deg,
            r.huber.orientation_p95_rad / r.crlb_orientation_rad,
            r.median.failures,
            r.huber.failures,
        ));
    }
    out
}
