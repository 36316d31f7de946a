#![allow(clippy::needless_range_loop)] // index loops mirror the matrix formulas
//! The flexible calibration: Gauss-Newton on image-plane residuals (see [`crate::solve`]).

use std::borrow::Cow;

use nalgebra::{Matrix3, Vector3};

use crate::geometry::{Pose, exp_so3};
use crate::linalg::{MAX_N, Sym, cholesky_inverse, cholesky_solve, sym_eigen, sym_eigenvalues};
use crate::model::FixedParams;

use super::{
    Degeneracy, Method, Observation, PointResidual, RejectReason, RejectedPoint, Residuals,
    RotationParams, SolveReport, SolverSettings, Termination, point_terms,
};

/// Relative eigenvalue cutoff of the scaled normal matrix: singular values below 10⁻⁶ of the
/// largest are treated as zero.
const RANK_CUTOFF: f64 = 1e-12;
/// Remaining step, in units of the parameters' σ, below which the iteration has converged.
const STATISTICAL_TOLERANCE: f64 = 0.01;
/// Relative cost decrease below which an accepted step counts as converged.
const COST_TOLERANCE: f64 = 1e-12;
/// Step halvings tried before giving up on a direction.
const MAX_HALVINGS: usize = 30;

/// The free Jacobian columns (indices into `x, y, z, r₁, r₂, r₃`).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Columns {
    pub idx: [usize; MAX_N],
    pub k: usize,
    pub mode: RotationParams,
}

impl Columns {
    pub(crate) fn new(fixed: FixedParams) -> Self {
        let mode = if fixed.all_angles_free() {
            RotationParams::Incremental
        } else {
            RotationParams::Euler
        };
        let mut idx = [0; MAX_N];
        let mut k = 0;
        for p in fixed.free() {
            idx[k] = p.index();
            k += 1;
        }
        Self { idx, k, mode }
    }

    pub(crate) fn cols(&self) -> &[usize] {
        &self.idx[..self.k]
    }
}

/// The normal equations at one pose.
struct Normal {
    n: Sym,
    g: [f64; MAX_N],
    cost: f64,
}

/// The iterate: with incremental rotations the rotation matrix is the state (composed with
/// `Exp(δω)` each step, Euler angles extracted only at the end); with Euler steps the angles are.
#[derive(Debug, Clone, Copy)]
pub(crate) struct State {
    pub(crate) pose: Pose,
    pub(crate) rotation: Matrix3<f64>,
}

impl State {
    pub(crate) fn new(pose: &Pose) -> Self {
        Self {
            pose: *pose,
            rotation: pose.world_from_sensor_rotation(),
        }
    }

    pub(crate) fn pose(&self, mode: RotationParams) -> Pose {
        match mode {
            RotationParams::Incremental => {
                Pose::from_rotation(self.pose.position_m, &self.rotation)
            }
            RotationParams::Euler => self.pose,
        }
    }

    pub(crate) fn is_finite(&self) -> bool {
        self.pose
            .position_m
            .iter()
            .chain(self.rotation.iter())
            .all(|v| v.is_finite())
            && (self.pose.yaw_rad + self.pose.pitch_rad + self.pose.roll_rad).is_finite()
    }
}

pub(crate) fn body_rates(state: &State, mode: RotationParams) -> Option<Matrix3<f64>> {
    match mode {
        RotationParams::Incremental => None,
        RotationParams::Euler => Some(state.pose.body_rates_from_angle_rates()),
    }
}

/// Applies the residual weighting: identity for image-plane residuals, `∂(az, el)/∂(u, v)` for
/// angle residuals (rows of `jacobian` and `residual` alike).
#[inline(always)]
fn weigh(
    o: &Observation,
    residuals: Residuals,
    residual: &mut [f64; 2],
    jacobian: &mut [[f64; 6]; 2],
) {
    if residuals == Residuals::ImagePlane {
        return;
    }
    let b = &o.angle_from_image;
    let r = *residual;
    residual[0] = b[0][0] * r[0];
    residual[1] = b[1][0] * r[0] + b[1][1] * r[1];
    for c in 0..6 {
        let (j0, j1) = (jacobian[0][c], jacobian[1][c]);
        jacobian[0][c] = b[0][0] * j0;
        jacobian[1][c] = b[1][0] * j0 + b[1][1] * j1;
    }
}

/// Accumulates `JᵀJ`, `Jᵀe` and the cost without forming `J`. `Err(i)`: observation `i` is behind.
fn normal_equations(
    state: &State,
    obs: &[Observation],
    cols: &Columns,
    residuals: Residuals,
) -> Result<Normal, usize> {
    let r = state.rotation;
    let pose = &state.pose;
    let e = body_rates(state, cols.mode);
    // Accumulate over all six columns (fixed-size loops the compiler unrolls), then keep the
    // free ones.
    let mut full = [[0.0; 6]; 6];
    let mut full_g = [0.0; 6];
    let mut cost = 0.0;
    for (i, o) in obs.iter().enumerate() {
        let mut t = point_terms(
            &r,
            &pose.position_m,
            e.as_ref(),
            &o.point_in_world,
            &o.measured_image,
        )
        .map_err(|_| i)?;
        weigh(o, residuals, &mut t.residual, &mut t.jacobian);
        for row in 0..2 {
            let jr = &t.jacobian[row];
            let res = t.residual[row];
            cost += res * res;
            for a in 0..6 {
                full_g[a] += jr[a] * res;
                for b in a..6 {
                    full[a][b] += jr[a] * jr[b];
                }
            }
        }
    }
    let c = cols.cols();
    let mut n = [[0.0; MAX_N]; MAX_N];
    let mut g = [0.0; MAX_N];
    for a in 0..c.len() {
        g[a] = full_g[c[a]];
        for b in 0..c.len() {
            let (lo, hi) = if c[a] <= c[b] {
                (c[a], c[b])
            } else {
                (c[b], c[a])
            };
            n[a][b] = full[lo][hi];
        }
    }
    Ok(Normal { n, g, cost })
}

/// The cost, or `None` if a point is behind the sensor.
fn cost_at(state: &State, obs: &[Observation], residuals: Residuals) -> Option<f64> {
    let r = state.rotation;
    let pose = &state.pose;
    let mut cost = 0.0;
    for o in obs {
        let s = r.tr_mul(&(o.point_in_world - pose.position_m));
        if s.x.is_nan() || s.x <= 0.0 {
            return None;
        }
        let du = s.y / s.x - o.measured_image.u;
        let dv = s.z / s.x - o.measured_image.v;
        let (eu, ev) = match residuals {
            Residuals::ImagePlane => (du, dv),
            Residuals::Angle => {
                let b = &o.angle_from_image;
                (b[0][0] * du, b[1][0] * du + b[1][1] * dv)
            }
        };
        cost += eu * eu + ev * ev;
    }
    cost.is_finite().then_some(cost)
}

/// `p + δp`, and `R · Exp(δω)` or the Euler angles plus their steps.
pub(crate) fn apply_step(state: &State, step: &[f64; MAX_N], cols: &Columns, alpha: f64) -> State {
    let mut full = [0.0; 6];
    for (a, &col) in cols.cols().iter().enumerate() {
        full[col] = alpha * step[a];
    }
    let p = &state.pose;
    let position = p.position_m + Vector3::new(full[0], full[1], full[2]);
    match cols.mode {
        RotationParams::Incremental => {
            let rotation = state.rotation * exp_so3(&Vector3::new(full[3], full[4], full[5]));
            State {
                pose: Pose::new(position, p.yaw_rad, p.pitch_rad, p.roll_rad),
                rotation,
            }
        }
        RotationParams::Euler => {
            // Pitch stays in [−90°, 90°]: beyond it the same rotation has another yaw and roll,
            // which would break a locked yaw or roll.
            let half_pi = std::f64::consts::FRAC_PI_2;
            let pitch = (p.pitch_rad + full[4]).clamp(-half_pi, half_pi);
            State::new(
                &Pose::new(position, p.yaw_rad + full[3], pitch, p.roll_rad + full[5]).wrapped(),
            )
        }
    }
}

/// Column scaling `D = diag(1/√Nᵢᵢ)` and the scaled matrix `D N D` (unit diagonal).
fn scale(normal: &Sym, k: usize) -> ([f64; MAX_N], Sym) {
    let mut d = [1.0; MAX_N];
    for a in 0..k {
        if normal[a][a] > 0.0 {
            d[a] = 1.0 / normal[a][a].sqrt();
        }
    }
    let mut s = [[0.0; MAX_N]; MAX_N];
    for a in 0..k {
        for b in 0..k {
            s[a][b] = normal[a][b] * d[a] * d[b];
        }
    }
    (d, s)
}

/// The SVD pseudo-inverse Gauss-Newton step `−D (J D)⁺ e`. While `J D` has full rank this is
/// the unique least-squares step and is found by Cholesky of the scaled normal matrix (unit
/// diagonal, so a pivot below `RANK_CUTOFF` means near rank loss); otherwise the minimum-norm
/// step comes from the eigen-decomposition with small singular values dropped.
fn gn_step(normal: &Normal, k: usize) -> [f64; MAX_N] {
    let (d, scaled) = scale(&normal.n, k);
    let mut gs = [0.0; MAX_N];
    for a in 0..k {
        gs[a] = -normal.g[a] * d[a];
    }
    let mut x = match cholesky_solve(&scaled, k, &gs, RANK_CUTOFF) {
        Some(x) => x,
        None => {
            let eig = sym_eigen(&scaled, k);
            eig.pinv_apply(&gs, RANK_CUTOFF * eig.max_value().max(0.0))
                .0
        }
    };
    for a in 0..k {
        x[a] *= d[a];
    }
    x
}

fn step_is_small(
    step: &[f64; MAX_N],
    cols: &Columns,
    alpha: f64,
    settings: &SolverSettings,
) -> bool {
    let (mut pos, mut rot) = (0.0, 0.0);
    for (a, &col) in cols.cols().iter().enumerate() {
        let v = alpha * step[a];
        if col < 3 {
            pos += v * v;
        } else {
            rot += v * v;
        }
    }
    pos.sqrt() <= settings.step_tolerance_m && rot.sqrt() <= settings.step_tolerance_rad
}

/// Statistical convergence: the remaining Gauss-Newton step `δ` is below 1 % of the parameters'
/// own uncertainty. Its size in σ units is `√(δᵀ JᵀJ δ / σ̂²)` with `σ̂² = cost / dof`, and
/// `δᵀ JᵀJ δ = −gᵀδ` is the cost decrease the step predicts. Moving by 1 % of σ changes nothing
/// a user could see (it adds 10⁻⁴ to the error variance), so the iteration stops there instead of
/// taking one more step. Needs residual degrees of freedom; exact data converge by step size.
fn within_noise(normal: &Normal, step: &[f64; MAX_N], k: usize, dof: usize) -> bool {
    if dof == 0 || normal.cost <= 0.0 {
        return false;
    }
    let predicted_decrease: f64 = -(0..k).map(|a| normal.g[a] * step[a]).sum::<f64>();
    predicted_decrease <= STATISTICAL_TOLERANCE * STATISTICAL_TOLERANCE * normal.cost / dof as f64
}

/// The least number of points for the free parameters: three while any position coordinate is
/// free (the thesis's minimum), otherwise enough for `2n ≥ k`.
pub(crate) fn min_points(fixed: FixedParams) -> usize {
    if fixed.position_free() {
        3
    } else {
        fixed.free_count().div_ceil(2).max(1)
    }
}

/// Residuals of `obs` at `pose`; points behind the sensor are skipped.
pub(crate) fn residuals_at(pose: &Pose, obs: &[Observation], used: bool) -> Vec<PointResidual> {
    let r = pose.world_from_sensor_rotation();
    let mut out = Vec::with_capacity(obs.len());
    for o in obs {
        let s = r.tr_mul(&(o.point_in_world - pose.position_m));
        if let Ok(predicted) = crate::geometry::ImagePoint::from_point_in_sensor(&s) {
            out.push(PointResidual {
                point: o.point.clone(),
                used,
                measured: o.measured,
                measured_image: o.measured_image,
                predicted_image: predicted,
            });
        }
    }
    out
}

/// The prior angle noise σ (rad) from the observations' standard errors.
pub(crate) fn prior_sigma(obs: &[Observation]) -> Option<f64> {
    if obs.is_empty() {
        return None;
    }
    let total: f64 = obs
        .iter()
        .map(|o| o.std_error_rad.iter().map(|s| s * s).sum::<f64>())
        .sum();
    let var = total / (2.0 * obs.len() as f64);
    (var > 0.0 && var.is_finite()).then(|| var.sqrt())
}

/// Conditioning and covariance at the final pose.
struct Analysis {
    pub singular_values: Vec<f64>,
    pub condition_number: f64,
    pub rank: usize,
    /// The covariance for unit angle noise, mapped to `x, y, z, yaw, pitch, roll`.
    pub unit_covariance: [[f64; 6]; 6],
    /// `Σ ‖angle residual‖²` (rad²): `angle_cost / dof` estimates the angle noise variance.
    pub angle_cost: f64,
}

/// `Σ (Aᵢᵀ Jᵢ)ᵀ (Aᵢᵀ Jᵢ)` over the free columns, with `Aᵢ = ∂(u, v)/∂(az, el)`: the "meat" of
/// the sandwich covariance of unweighted image-plane least squares when the angle noise is
/// i.i.d. (then the image noise of point `i` has covariance `σ² Aᵢ Aᵢᵀ`).
fn image_noise_information(state: &State, obs: &[Observation], cols: &Columns) -> Option<Sym> {
    let r = state.rotation;
    let pose = &state.pose;
    let e = body_rates(state, cols.mode);
    let c = cols.cols();
    let mut m = [[0.0; MAX_N]; MAX_N];
    for o in obs {
        let t = point_terms(
            &r,
            &pose.position_m,
            e.as_ref(),
            &o.point_in_world,
            &o.measured_image,
        )
        .ok()?;
        let b = &o.angle_from_image;
        // Aᵀ for the lower-triangular B = A⁻¹.
        let at = [
            [1.0 / b[0][0], -b[1][0] / (b[0][0] * b[1][1])],
            [0.0, 1.0 / b[1][1]],
        ];
        let mut p = [[0.0; 6]; 2];
        for row in 0..2 {
            for col in 0..6 {
                p[row][col] = at[row][0] * t.jacobian[0][col] + at[row][1] * t.jacobian[1][col];
            }
        }
        for row in &p {
            for a in 0..c.len() {
                for bb in 0..c.len() {
                    m[a][bb] += row[c[a]] * row[c[bb]];
                }
            }
        }
    }
    Some(m)
}

fn analyse(
    pose: &Pose,
    obs: &[Observation],
    cols: &Columns,
    residuals: Residuals,
    normal: Option<Normal>,
) -> Option<Analysis> {
    // The state (its rotation matrix) is needed only for what was not computed already.
    let state = || State::new(pose);
    let normal = match normal {
        Some(n) => n,
        None => normal_equations(&state(), obs, cols, residuals).ok()?,
    };
    let angle_cost = match residuals {
        Residuals::Angle => normal.cost,
        Residuals::ImagePlane => cost_at(&state(), obs, Residuals::Angle)?,
    };
    let k = cols.k;
    let (d, scaled) = scale(&normal.n, k);
    let values = sym_eigenvalues(&scaled, k);
    let singular_values: Vec<f64> = values
        .sorted_values_desc()
        .iter()
        .map(|l| l.max(0.0).sqrt())
        .collect();
    let lmax = values.max_value().max(0.0);
    let cutoff = RANK_CUTOFF * lmax;
    let rank = values.values[..k].iter().filter(|&&l| l > cutoff).count();
    let lmin = values.min_value();
    let condition_number = if rank == k && lmin > 0.0 {
        (lmax / lmin).sqrt()
    } else {
        f64::INFINITY
    };
    // Full rank: the inverse by Cholesky; otherwise the pseudo-inverse from the eigenvectors.
    let pinv = match (rank == k)
        .then(|| cholesky_inverse(&scaled, k, cutoff))
        .flatten()
    {
        Some(inv) => inv,
        None => sym_eigen(&scaled, k).pinv(cutoff),
    };
    // N⁺ = D (D N D)⁺ D in solve columns. For angle residuals the unit covariance is N⁺; for
    // plain image-plane residuals it is the sandwich N⁺ M N⁺ (the image noise is not i.i.d.).
    let mut n_pinv = [[0.0; MAX_N]; MAX_N];
    for a in 0..k {
        for b in 0..k {
            n_pinv[a][b] = d[a] * pinv[a][b] * d[b];
        }
    }
    let cs = match residuals {
        Residuals::Angle => n_pinv,
        Residuals::ImagePlane => {
            let m = image_noise_information(&state(), obs, cols)?;
            let mut nm = [[0.0; MAX_N]; MAX_N];
            for a in 0..k {
                for b in 0..k {
                    nm[a][b] = (0..k).map(|i| n_pinv[a][i] * m[i][b]).sum();
                }
            }
            let mut out = [[0.0; MAX_N]; MAX_N];
            for a in 0..k {
                for b in 0..k {
                    out[a][b] = (0..k).map(|i| nm[a][i] * n_pinv[i][b]).sum();
                }
            }
            out
        }
    };
    // Map to x y z yaw pitch roll: identity for positions and Euler columns, E⁻¹ for δω.
    let mut t = [[0.0; MAX_N]; 6];
    let e_inv = match cols.mode {
        RotationParams::Incremental => pose.body_rates_from_angle_rates().try_inverse(),
        RotationParams::Euler => Some(Matrix3::identity()),
    };
    let mut angles_unobservable = false;
    for (a, &col) in cols.cols().iter().enumerate() {
        if col < 3 || cols.mode == RotationParams::Euler {
            t[col][a] = 1.0;
        } else if let Some(ei) = e_inv {
            for j in 0..3 {
                t[3 + j][a] = ei[(j, col - 3)];
            }
        } else {
            angles_unobservable = true;
        }
    }
    // cov = T C Tᵀ, as (T C) then · Tᵀ.
    let mut tc = [[0.0; MAX_N]; 6];
    for r in 0..6 {
        for b in 0..k {
            tc[r][b] = (0..k).map(|a| t[r][a] * cs[a][b]).sum();
        }
    }
    let mut cov = [[0.0; 6]; 6];
    for r in 0..6 {
        for c in r..6 {
            let v: f64 = (0..k).map(|b| tc[r][b] * t[c][b]).sum();
            cov[r][c] = v;
            cov[c][r] = v;
        }
    }
    if angles_unobservable {
        // Gimbal lock (pitch ±90°): the rotation is determined but yaw and roll separately are not.
        for (i, row) in cov.iter_mut().enumerate().skip(3) {
            row[i] = f64::INFINITY;
        }
    }
    Some(Analysis {
        singular_values,
        condition_number,
        rank,
        unit_covariance: cov,
        angle_cost,
    })
}

/// Plain Gauss-Newton from `initial` over all `obs` (which must be in front of the sensor).
pub(crate) fn gauss_newton(
    initial: &Pose,
    fixed: FixedParams,
    obs: &[Observation],
    settings: &SolverSettings,
    method: Method,
) -> SolveReport {
    let cols = Columns::new(fixed);
    let dof = (2 * obs.len()).saturating_sub(cols.k);
    let mut state = State::new(initial);
    let mut history = Vec::with_capacity(12);
    let mut termination = Termination::MaxIterations;
    let mut iterations = 0;
    let mut final_normal = None;
    for _ in 0..settings.max_iterations {
        let normal = match normal_equations(&state, obs, &cols, settings.residuals) {
            Ok(n) => n,
            Err(i) => {
                termination = Termination::Diverged {
                    detail: format!("point {} went behind the sensor", obs[i].point),
                };
                break;
            }
        };
        if history.is_empty() {
            history.push(normal.cost);
        }
        let step = gn_step(&normal, cols.k);
        if step_is_small(&step, &cols, 1.0, settings) || within_noise(&normal, &step, cols.k, dof) {
            termination = Termination::Converged;
            final_normal = Some(normal);
            break;
        }
        let mut alpha = 1.0;
        let mut accepted = None;
        for _ in 0..MAX_HALVINGS {
            let trial = apply_step(&state, &step, &cols, alpha);
            if let Some(c) = cost_at(&trial, obs, settings.residuals)
                && c <= normal.cost
            {
                accepted = Some((trial, c));
                break;
            }
            alpha *= 0.5;
        }
        let Some((trial, c)) = accepted else {
            // No descent along the Gauss-Newton direction: at a minimum up to round-off if
            // the cost is already flat, otherwise a failure.
            termination = if normal.cost <= 1e-24 || step_is_small(&step, &cols, 1e-3, settings) {
                Termination::Converged
            } else {
                Termination::Diverged {
                    detail: "no step along the Gauss-Newton direction lowers the cost".into(),
                }
            };
            break;
        };
        if !trial.is_finite() {
            termination = Termination::Diverged {
                detail: "the pose became non-finite".into(),
            };
            break;
        }
        state = trial;
        history.push(c);
        iterations += 1;
        // Converged when the step is below the tolerance, or when it no longer lowers the cost
        // measurably (large residuals make Gauss-Newton converge only linearly; by then the
        // pose is within ~10⁻⁶ of the minimum, far inside its σ).
        // Both tests are on the full Gauss-Newton step: a step that had to be halved many times
        // is short because the line search stalled, not because the iteration converged.
        if alpha == 1.0
            && (step_is_small(&step, &cols, 1.0, settings)
                || normal.cost - c <= COST_TOLERANCE * normal.cost)
        {
            termination = Termination::Converged;
            break;
        }
    }
    let pose = state.pose(cols.mode);
    finish(
        initial,
        pose,
        fixed,
        obs,
        settings,
        method,
        termination,
        iterations,
        history,
        final_normal,
    )
}

#[allow(clippy::too_many_arguments)]
fn finish(
    initial: &Pose,
    pose: Pose,
    fixed: FixedParams,
    obs: &[Observation],
    settings: &SolverSettings,
    method: Method,
    mut termination: Termination,
    iterations: usize,
    cost_history: Vec<f64>,
    normal_at_pose: Option<Normal>,
) -> SolveReport {
    let cols = Columns::new(fixed);
    let dof = (2 * obs.len()).saturating_sub(cols.k);
    let residuals = residuals_at(&pose, obs, true);
    let prior = prior_sigma(obs);
    let mut report = SolveReport {
        method,
        termination: Termination::Converged,
        pose,
        initial_pose: *initial,
        fixed,
        rotation_params: cols.mode,
        iterations,
        cost_history,
        residuals,
        singular_values: Vec::new(),
        condition_number: f64::INFINITY,
        rank: 0,
        dof,
        residual_kind: settings.residuals,
        sigma_residual: None,
        sigma_prior: prior,
        covariance: [[0.0; 6]; 6],
        used_points: obs.iter().map(|o| o.point.clone()).collect(),
        rejected_points: Vec::new(),
        initialisation: None,
    };
    if let Some(a) = analyse(&pose, obs, &cols, settings.residuals, normal_at_pose) {
        let residual_sigma = (dof > 0).then(|| (a.angle_cost / dof as f64).sqrt());
        // No residual degrees of freedom and no sample spread: the noise, and so the
        // covariance, is unknown (NaN, shown as unknown / null), never a made-up zero.
        let sigma = residual_sigma.or(prior).unwrap_or(f64::NAN);
        let var = sigma * sigma;
        for (r, row) in a.unit_covariance.iter().enumerate() {
            for (c, v) in row.iter().enumerate() {
                report.covariance[r][c] = if v.is_infinite() {
                    f64::INFINITY
                } else {
                    v * var
                };
            }
        }
        report.sigma_residual = residual_sigma;
        report.singular_values = a.singular_values;
        report.condition_number = a.condition_number;
        report.rank = a.rank;
        if termination == Termination::Converged {
            if a.rank < cols.k {
                termination = Termination::DegenerateGeometry(Degeneracy::RankDeficient {
                    rank: a.rank,
                    free: cols.k,
                });
            } else if a.condition_number > settings.max_condition {
                termination = Termination::DegenerateGeometry(Degeneracy::IllConditioned {
                    condition_number: a.condition_number,
                    limit: settings.max_condition,
                });
            }
        }
    }
    report.termination = termination;
    report
}

/// The preconditions every pose solve checks: enough points in front of the sensor and, while the
/// position is free, points that are not collinear. Returns the points in front, the rejected
/// ones, and the termination that stops the solve if the checks fail.
pub(crate) fn usable_points<'a>(
    start: &Pose,
    fixed: FixedParams,
    obs: &'a [Observation],
) -> (
    Cow<'a, [Observation]>,
    Vec<RejectedPoint>,
    Option<Termination>,
) {
    let r = start.world_from_sensor_rotation();
    let in_front = |o: &Observation| r.tr_mul(&(o.point_in_world - start.position_m)).x > 0.0;
    let behind: Vec<&Observation> = obs.iter().filter(|o| !in_front(o)).collect();
    let front: Cow<'a, [Observation]> = if behind.is_empty() {
        Cow::Borrowed(obs)
    } else {
        Cow::Owned(obs.iter().filter(|o| in_front(o)).cloned().collect())
    };
    let rejected: Vec<RejectedPoint> = behind
        .iter()
        .map(|o| RejectedPoint {
            point: o.point.clone(),
            reason: RejectReason::BehindSensor,
        })
        .collect();
    let needed = min_points(fixed);
    let stop = if front.len() < needed || 2 * front.len() < fixed.free_count() {
        Some(if behind.is_empty() {
            Termination::TooFewPoints {
                needed,
                have: front.len(),
            }
        } else {
            Termination::PointBehindSensor {
                points: behind.iter().map(|o| o.point.to_string()).collect(),
            }
        })
    } else if fixed.position_free()
        && crate::geometry::points_collinear(front.iter().map(|o| o.point_in_world))
    {
        Some(Termination::DegenerateGeometry(Degeneracy::CollinearPoints))
    } else {
        None
    };
    (front, rejected, stop)
}

/// The thesis's flexible calibration of one sensor from its observations.
///
/// Points behind the sensor at the rough pose are left out (and re-admitted once if they are in
/// front of the solved pose); the rest are solved by Gauss-Newton (see the module docs). The
/// report says whether the pose can be trusted; this never panics and never returns NaN for a
/// usable pose.
pub fn solve_flexible(
    rough: &Pose,
    fixed: FixedParams,
    obs: &[Observation],
    settings: &SolverSettings,
) -> SolveReport {
    let method = Method::Flexible;
    let (front, rejected, stop) = usable_points(rough, fixed, obs);
    if let Some(termination) = stop {
        let mut report = SolveReport::not_started(method, termination, *rough, fixed, rejected);
        report.residuals = residuals_at(rough, &front, true);
        return report;
    }
    let mut report = gauss_newton(rough, fixed, &front, settings, method);
    if !rejected.is_empty() && report.termination == Termination::Converged {
        // Points that were behind the rough pose but are in front of the solved one rejoin.
        let (front_again, rejected_again, stop_again) = usable_points(&report.pose, fixed, obs);
        if stop_again.is_none() && front_again.len() > front.len() {
            let mut again = gauss_newton(&report.pose, fixed, &front_again, settings, method);
            // The cost history is that of the final point set (the first pass had fewer points).
            again.initial_pose = *rough;
            again.iterations += report.iterations;
            again.rejected_points = rejected_again;
            return again;
        }
    }
    report.rejected_points = rejected;
    report
}
