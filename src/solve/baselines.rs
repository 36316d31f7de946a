//! The Ubisense calibrations of thesis ch. 4.2.4, for comparison with the flexible one.
//!
//! Both keep the sensor position (and roll) as entered and estimate only yaw and pitch:
//!
//! * **single point** — from the one point whose measured AOA is nearest the boresight: two
//!   equations, two unknowns, solved exactly by the same Gauss-Newton iteration with
//!   `x y z roll` locked;
//! * **multi-point median** — the single-point estimate at every usable point, then the median
//!   of the yaw and of the pitch estimates. Its 1-σ is `1.2533 · 1.4826 · MAD / √n` of the
//!   per-point estimates (the standard error of a median), so it reflects how much the points
//!   disagree.
//!
//! Residuals are reported at every usable point, marked `used` only for the point(s) that set
//! the pose, so the three methods can be compared on the same points.

use crate::aggregate::{mad_scale, median};
use crate::geometry::{Pose, PoseParam, wrap_angle_rad};
use crate::model::FixedParams;

use super::gauss_newton::{gauss_newton, residuals_at, usable_points};
use super::{Method, Observation, SolveReport, SolverSettings, Status, Termination};

fn baseline_fixed(fixed: FixedParams) -> FixedParams {
    fixed.union(FixedParams::POSITION).with(PoseParam::Roll)
}

fn single_from(
    rough: &Pose,
    fixed: FixedParams,
    obs: &Observation,
    settings: &SolverSettings,
) -> SolveReport {
    gauss_newton(
        rough,
        fixed,
        std::slice::from_ref(obs),
        settings,
        Method::SinglePoint,
    )
}

/// Ubisense "single point": yaw and pitch from the point nearest the boresight.
pub fn solve_single_point(
    rough: &Pose,
    fixed: FixedParams,
    obs: &[Observation],
    settings: &SolverSettings,
) -> SolveReport {
    let fixed = baseline_fixed(fixed);
    let (front, rejected, stop) = usable_points(rough, fixed, obs);
    if let Some(termination) = stop {
        return SolveReport::not_started(Method::SinglePoint, termination, *rough, fixed, rejected);
    }
    let off_axis =
        |o: &Observation| o.measured.azimuth_rad.powi(2) + o.measured.elevation_rad.powi(2);
    let Some(best) = front
        .iter()
        .min_by(|a, b| off_axis(a).total_cmp(&off_axis(b)))
    else {
        let termination = Termination::TooFewPoints { needed: 1, have: 0 };
        return SolveReport::not_started(Method::SinglePoint, termination, *rough, fixed, rejected);
    };
    let mut report = single_from(rough, fixed, best, settings);
    let others: Vec<Observation> = front
        .iter()
        .filter(|o| o.point != best.point)
        .cloned()
        .collect();
    report
        .residuals
        .extend(residuals_at(&report.pose, &others, false));
    report.rejected_points = rejected;
    report
}

/// Ubisense "multi-point median": the median of single-point yaw and pitch over every point.
pub fn solve_multi_point_median(
    rough: &Pose,
    fixed: FixedParams,
    obs: &[Observation],
    settings: &SolverSettings,
) -> SolveReport {
    let method = Method::MultiPointMedian;
    let fixed = baseline_fixed(fixed);
    let (front, rejected, stop) = usable_points(rough, fixed, obs);
    if let Some(termination) = stop {
        return SolveReport::not_started(method, termination, *rough, fixed, rejected);
    }
    let singles: Vec<SolveReport> = front
        .iter()
        .map(|o| single_from(rough, fixed, o, settings))
        .collect();
    let good: Vec<&SolveReport> = singles
        .iter()
        .filter(|r| r.status() == Status::Ok)
        .collect();
    if good.is_empty() {
        let termination = singles
            .first()
            .map(|r| r.termination.clone())
            .unwrap_or(Termination::TooFewPoints { needed: 1, have: 0 });
        let mut report = SolveReport::not_started(method, termination, *rough, fixed, rejected);
        report.residuals = residuals_at(rough, &front, true);
        return report;
    }
    // Yaw is a circular quantity: take the median of the offsets from the rough yaw.
    let mut yaw_offsets: Vec<f64> = good
        .iter()
        .map(|r| wrap_angle_rad(r.pose.yaw_rad - rough.yaw_rad))
        .collect();
    let mut pitches: Vec<f64> = good.iter().map(|r| r.pose.pitch_rad).collect();
    let mut scratch = Vec::new();
    let yaw_offset = median(&mut yaw_offsets.clone()).unwrap_or(0.0);
    let pitch = median(&mut pitches.clone()).unwrap_or(rough.pitch_rad);
    let n = good.len();
    let sigma_of = |values: &mut Vec<f64>, centre: f64, fallback: f64, scratch: &mut Vec<f64>| {
        if n >= 3 {
            1.2533 * mad_scale(values, centre, scratch) / (n as f64).sqrt()
        } else {
            fallback
        }
    };
    let median_single_sigma = |i: usize| {
        let mut s: Vec<f64> = good.iter().map(|r| r.sigma()[i]).collect();
        median(&mut s).unwrap_or(0.0)
    };
    let sigma_yaw = sigma_of(
        &mut yaw_offsets,
        yaw_offset,
        median_single_sigma(3),
        &mut scratch,
    );
    let sigma_pitch = sigma_of(&mut pitches, pitch, median_single_sigma(4), &mut scratch);
    let mut pose = *rough;
    if !fixed.contains(PoseParam::Yaw) {
        pose.yaw_rad = wrap_angle_rad(rough.yaw_rad + yaw_offset);
    }
    if !fixed.contains(PoseParam::Pitch) {
        pose.pitch_rad = pitch;
    }
    let residuals = residuals_at(&pose, &front, true);
    let mut covariance = [[0.0; 6]; 6];
    covariance[3][3] = sigma_yaw * sigma_yaw;
    covariance[4][4] = sigma_pitch * sigma_pitch;
    let cost_at = |p: &Pose| {
        residuals_at(p, &front, true)
            .iter()
            .map(|r| r.image().iter().map(|e| e * e).sum::<f64>())
            .sum::<f64>()
    };
    let single_ok = good.first();
    SolveReport {
        method,
        termination: Termination::Converged,
        pose,
        initial_pose: *rough,
        fixed,
        rotation_params: super::RotationParams::Euler,
        iterations: good.iter().map(|r| r.iterations).max().unwrap_or(0),
        cost_history: vec![cost_at(rough), cost_at(&pose)],
        residuals,
        singular_values: single_ok
            .map(|r| r.singular_values.clone())
            .unwrap_or_default(),
        condition_number: single_ok
            .map(|r| r.condition_number)
            .unwrap_or(f64::INFINITY),
        rank: single_ok.map(|r| r.rank).unwrap_or(0),
        dof: n.saturating_sub(1),
        residual_kind: settings.residuals,
        sigma_residual: None,
        sigma_prior: super::gauss_newton::prior_sigma(&front),
        covariance,
        used_points: good.iter().flat_map(|r| r.used_points.clone()).collect(),
        rejected_points: rejected,
        initialisation: None,
    }
}
