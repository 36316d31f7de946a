//! The joint Gauss-Newton over the poses of a group of sensors and one shared radial
//! correction (see [`super`] for the maths).

use nalgebra::{DMatrix, DVector, SymmetricEigen};

use crate::correction::RadialCorrection;
use crate::geometry::Pose;
use crate::linalg::MAX_N;
use crate::model::FixedParams;
use crate::solve::gauss_newton::{Columns, State, apply_step, body_rates};
use crate::solve::{Observation, RotationParams, SolverSettings, point_terms};

use super::InSituError;

/// Relative eigenvalue cutoff of the column-scaled blocks (as in the pose solve).
const RANK_CUTOFF: f64 = 1e-12;
/// Relative cost decrease below which an accepted step counts as converged.
const COST_TOLERANCE: f64 = 1e-12;
/// Remaining step in σ units below which the iteration has converged (as in the pose solve).
const STATISTICAL_TOLERANCE: f64 = 0.01;
/// Step halvings tried before giving up on a direction.
const MAX_HALVINGS: usize = 30;
/// Correction steps below this count as converged (dimensionless `k`).
const K_TOLERANCE: f64 = 1e-10;

/// One sensor of a joint fit: where it starts, what it holds fixed, what it measured.
#[derive(Debug, Clone, PartialEq)]
pub struct JointMember {
    /// Sensor id.
    pub sensor: String,
    /// The starting pose (the uncorrected solve's).
    pub pose: Pose,
    /// Parameters held at their value.
    pub fixed: FixedParams,
    /// The calibration observations (raw measured angles, in front of the sensor).
    pub observations: Vec<Observation>,
}

/// The result of a joint fit.
#[derive(Debug, Clone, PartialEq)]
pub struct JointFit {
    /// Per member, the fitted pose.
    pub poses: Vec<Pose>,
    /// The fitted correction.
    pub correction: RadialCorrection,
    /// Accepted steps.
    pub iterations: usize,
    /// Final cost `Σ‖B (û − p_c)‖²` (rad²).
    pub cost: f64,
    /// Residual degrees of freedom `2n − Σ kₛ − n_k`.
    pub dof: usize,
    /// The reduced (Schur-complement) normal matrix of the correction at the solution, unit
    /// noise: `S = N_kk − Σₛ N_kp N_pp⁻¹ N_pk`; its inverse is the covariance of `k` with the
    /// poses marginalised, divided by σ².
    pub schur: DMatrix<f64>,
    /// `N_kk`, the correction's own normal block (for the column scaling of the condition
    /// number).
    pub n_kk: DMatrix<f64>,
    /// Per member, what not knowing `k` adds to the covariance of `x, y, z, yaw, pitch, roll`
    /// given `k` (m, rad; σ̂² included): the marginal covariance is the sum.
    pub pose_covariance_added: Vec<[[f64; 6]; 6]>,
}

/// Per member: the state and its free columns.
struct MemberState {
    state: State,
    cols: Columns,
}

/// The blocks of the normal equations.
struct Blocks {
    /// Per member `N_pp`, `N_pk`, `g_p`.
    pp: Vec<DMatrix<f64>>,
    pk: Vec<DMatrix<f64>>,
    gp: Vec<DVector<f64>>,
    kk: DMatrix<f64>,
    gk: DVector<f64>,
    cost: f64,
}

/// The weighted residual and Jacobian rows of one observation: residual `B (û − p_c)`, pose
/// columns `B ∂û/∂pose` (free columns only), correction columns `−B ∂p_c/∂k`.
struct Rows {
    residual: [f64; 2],
    pose: [[f64; MAX_N]; 2],
    k: [[f64; 2]; 2],
}

fn rows(
    m: &MemberState,
    o: &Observation,
    correction: &RadialCorrection,
) -> Result<Rows, InSituError> {
    let e = body_rates(&m.state, m.cols.mode);
    let corrected = correction.apply(&o.measured_image);
    let t = point_terms(
        &m.state.rotation,
        &m.state.pose.position_m,
        e.as_ref(),
        &o.point_in_world,
        &corrected,
    )
    .map_err(|_| InSituError::BehindSensor {
        point: o.point.to_string(),
    })?;
    let b = &o.angle_from_image;
    let weigh = |x: [f64; 2]| [b[0][0] * x[0], b[1][0] * x[0] + b[1][1] * x[1]];
    let residual = weigh(t.residual);
    let mut pose = [[0.0; MAX_N]; 2];
    for (a, &col) in m.cols.cols().iter().enumerate() {
        let w = weigh([t.jacobian[0][col], t.jacobian[1][col]]);
        pose[0][a] = w[0];
        pose[1][a] = w[1];
    }
    let basis = correction.basis(&o.measured_image);
    let mut k = [[0.0; 2]; 2];
    for j in 0..correction.terms {
        let w = weigh(basis[j]);
        k[0][j] = -w[0];
        k[1][j] = -w[1];
    }
    Ok(Rows { residual, pose, k })
}

fn blocks(
    members: &[MemberState],
    obs: &[&[Observation]],
    correction: &RadialCorrection,
) -> Result<Blocks, InSituError> {
    let nk = correction.terms;
    let mut out = Blocks {
        pp: Vec::with_capacity(members.len()),
        pk: Vec::with_capacity(members.len()),
        gp: Vec::with_capacity(members.len()),
        kk: DMatrix::zeros(nk, nk),
        gk: DVector::zeros(nk),
        cost: 0.0,
    };
    for (m, list) in members.iter().zip(obs) {
        let kp = m.cols.k;
        let mut pp = DMatrix::zeros(kp, kp);
        let mut pk = DMatrix::zeros(kp, nk);
        let mut gp = DVector::zeros(kp);
        for o in *list {
            let r = rows(m, o, correction)?;
            for row in 0..2 {
                let e = r.residual[row];
                out.cost += e * e;
                for a in 0..kp {
                    gp[a] += r.pose[row][a] * e;
                    for b in 0..kp {
                        pp[(a, b)] += r.pose[row][a] * r.pose[row][b];
                    }
                    for j in 0..nk {
                        pk[(a, j)] += r.pose[row][a] * r.k[row][j];
                    }
                }
                for i in 0..nk {
                    out.gk[i] += r.k[row][i] * e;
                    for j in 0..nk {
                        out.kk[(i, j)] += r.k[row][i] * r.k[row][j];
                    }
                }
            }
        }
        out.pp.push(pp);
        out.pk.push(pk);
        out.gp.push(gp);
    }
    if out.cost.is_finite() {
        Ok(out)
    } else {
        Err(InSituError::NonFinite)
    }
}

/// The pseudo-inverse of a symmetric positive semi-definite matrix through its column scaling
/// `D A D` (unit diagonal), with eigenvalues below `RANK_CUTOFF` of the largest dropped; and
/// the rank.
pub(crate) fn scaled_pinv(a: &DMatrix<f64>) -> (DMatrix<f64>, usize) {
    let n = a.nrows();
    if n == 0 {
        return (DMatrix::zeros(0, 0), 0);
    }
    let d: Vec<f64> = (0..n)
        .map(|i| {
            if a[(i, i)] > 0.0 {
                1.0 / a[(i, i)].sqrt()
            } else {
                0.0
            }
        })
        .collect();
    let scaled = DMatrix::from_fn(n, n, |i, j| a[(i, j)] * d[i] * d[j]);
    let eig = SymmetricEigen::new(scaled);
    let lmax = eig.eigenvalues.iter().copied().fold(0.0, f64::max);
    let cutoff = RANK_CUTOFF * lmax;
    let mut inv = DMatrix::zeros(n, n);
    let mut rank = 0;
    for (k, &l) in eig.eigenvalues.iter().enumerate() {
        if l > cutoff && l > 0.0 {
            rank += 1;
            let v = eig.eigenvectors.column(k);
            inv += (v * v.transpose()) / l;
        }
    }
    (
        DMatrix::from_fn(n, n, |i, j| inv[(i, j)] * d[i] * d[j]),
        rank,
    )
}

/// The solution of the bordered system by the Schur complement onto `k`.
struct SchurStep {
    dp: Vec<DVector<f64>>,
    dk: DVector<f64>,
    s: DMatrix<f64>,
    /// Per member `N_pp⁻¹ N_pk`: how the poses follow a change of `k`.
    pose_from_k: Vec<DMatrix<f64>>,
}

/// Solves the bordered system by the Schur complement onto `k`.
fn schur_step(b: &Blocks) -> SchurStep {
    let mut s = b.kk.clone();
    let mut r = b.gk.clone();
    let mut inverses = Vec::with_capacity(b.pp.len());
    let mut pose_from_k = Vec::with_capacity(b.pp.len());
    for ((pp, pk), gp) in b.pp.iter().zip(&b.pk).zip(&b.gp) {
        let (inv, _) = scaled_pinv(pp);
        let inv_pk = &inv * pk;
        s -= pk.transpose() * &inv_pk;
        r -= inv_pk.transpose() * gp;
        inverses.push(inv);
        pose_from_k.push(inv_pk);
    }
    let (s_inv, _) = scaled_pinv(&s);
    let dk = -(&s_inv * r);
    let dp = inverses
        .iter()
        .zip(&b.pk)
        .zip(&b.gp)
        .map(|((inv, pk), gp)| -(inv * (gp + pk * &dk)))
        .collect();
    SchurStep {
        dp,
        dk,
        s,
        pose_from_k,
    }
}

/// A covariance in a member's solve columns as `x, y, z, yaw, pitch, roll` (through `E⁻¹`
/// for incremental rotation columns, as the pose solve maps it).
fn to_pose_params(m: &MemberState, c: &DMatrix<f64>) -> [[f64; 6]; 6] {
    let k = m.cols.k;
    let mut t = DMatrix::zeros(6, k);
    let e_inv = match m.cols.mode {
        RotationParams::Incremental => m
            .state
            .pose(m.cols.mode)
            .body_rates_from_angle_rates()
            .try_inverse(),
        RotationParams::Euler => Some(nalgebra::Matrix3::identity()),
    };
    for (a, &col) in m.cols.cols().iter().enumerate() {
        if col < 3 || m.cols.mode == RotationParams::Euler {
            t[(col, a)] = 1.0;
        } else if let Some(ei) = e_inv {
            for j in 0..3 {
                t[(3 + j, a)] = ei[(j, col - 3)];
            }
        }
    }
    let full = &t * c * t.transpose();
    std::array::from_fn(|i| std::array::from_fn(|j| full[(i, j)]))
}

fn stepped(
    members: &[MemberState],
    correction: &RadialCorrection,
    dp: &[DVector<f64>],
    dk: &DVector<f64>,
    alpha: f64,
) -> (Vec<MemberState>, RadialCorrection) {
    let states = members
        .iter()
        .zip(dp)
        .map(|(m, d)| {
            let mut step = [0.0; MAX_N];
            for (a, v) in d.iter().enumerate().take(MAX_N) {
                step[a] = *v;
            }
            MemberState {
                state: apply_step(&m.state, &step, &m.cols, alpha),
                cols: m.cols,
            }
        })
        .collect();
    let mut c = *correction;
    for j in 0..c.terms {
        c.k[j] += alpha * dk[j];
    }
    (states, c)
}

fn cost_at(
    members: &[MemberState],
    obs: &[&[Observation]],
    correction: &RadialCorrection,
) -> Option<f64> {
    let mut cost = 0.0;
    for (m, list) in members.iter().zip(obs) {
        if !m.state.is_finite() {
            return None;
        }
        for o in *list {
            let s = m
                .state
                .rotation
                .tr_mul(&(o.point_in_world - m.state.pose.position_m));
            if s.x.is_nan() || s.x <= 0.0 {
                return None;
            }
            let c = correction.apply(&o.measured_image);
            let (du, dv) = (s.y / s.x - c.u, s.z / s.x - c.v);
            let b = &o.angle_from_image;
            let (eu, ev) = (b[0][0] * du, b[1][0] * du + b[1][1] * dv);
            cost += eu * eu + ev * ev;
        }
    }
    cost.is_finite().then_some(cost)
}

fn member_states(members: &[JointMember]) -> Vec<MemberState> {
    members
        .iter()
        .map(|m| MemberState {
            state: State::new(&m.pose),
            cols: Columns::new(m.fixed),
        })
        .collect()
}

fn dof(members: &[JointMember], terms: usize) -> usize {
    let n: usize = members.iter().map(|m| 2 * m.observations.len()).sum();
    let k: usize = members.iter().map(|m| m.fixed.free_count()).sum::<usize>() + terms;
    n.saturating_sub(k)
}

/// The joint Gauss-Newton from the members' poses and `start` (normally `k = 0`).
///
/// Each iteration accumulates the block normal equations (a `kₛ × kₛ` pose block per sensor, a
/// `kₛ × n_k` coupling block, one `n_k × n_k` correction block), eliminates the poses (Schur
/// complement onto `k`), solves for `δk`, back-substitutes the pose steps and halves the step
/// until the cost does not rise — the pose solve's iteration (`gauss_newton.rs`), with the
/// correction's columns bordering its normal matrix.
pub fn fit_joint(
    members: &[JointMember],
    start: RadialCorrection,
    settings: &SolverSettings,
) -> Result<JointFit, InSituError> {
    if members.is_empty() {
        return Err(InSituError::NoSensors);
    }
    let dof = dof(members, start.terms);
    if dof == 0 {
        return Err(InSituError::TooFewObservations {
            residuals: members.iter().map(|m| 2 * m.observations.len()).sum(),
            parameters: members.iter().map(|m| m.fixed.free_count()).sum::<usize>() + start.terms,
        });
    }
    let obs: Vec<&[Observation]> = members.iter().map(|m| m.observations.as_slice()).collect();
    let mut states = member_states(members);
    let mut correction = start;
    let mut iterations = 0;
    let mut converged = false;
    for _ in 0..settings.max_iterations {
        let b = blocks(&states, &obs, &correction)?;
        let SchurStep { dp, dk, .. } = schur_step(&b);
        // Predicted decrease −gᵀδ against the noise level (the pose solve's statistical test).
        let predicted: f64 =
            -(b.gp.iter().zip(&dp).map(|(g, d)| g.dot(d)).sum::<f64>() + b.gk.dot(&dk));
        let small_step = dp.iter().zip(&states).all(|(d, m)| {
            let (mut pos, mut rot) = (0.0, 0.0);
            for (a, &col) in m.cols.cols().iter().enumerate() {
                if col < 3 {
                    pos += d[a] * d[a];
                } else {
                    rot += d[a] * d[a];
                }
            }
            pos.sqrt() <= settings.step_tolerance_m && rot.sqrt() <= settings.step_tolerance_rad
        }) && dk.amax() <= K_TOLERANCE;
        if small_step
            || predicted <= STATISTICAL_TOLERANCE * STATISTICAL_TOLERANCE * b.cost / dof as f64
        {
            converged = true;
            break;
        }
        let mut alpha = 1.0;
        let mut accepted = None;
        for _ in 0..MAX_HALVINGS {
            let (trial, c) = stepped(&states, &correction, &dp, &dk, alpha);
            if let Some(cost) = cost_at(&trial, &obs, &c)
                && cost <= b.cost
            {
                accepted = Some((trial, c, cost));
                break;
            }
            alpha *= 0.5;
        }
        let Some((trial, c, cost)) = accepted else {
            // No descent: a minimum up to round-off, or a failure.
            converged = b.cost <= 1e-24 || predicted <= 1e-12 * b.cost.max(1e-300);
            break;
        };
        states = trial;
        correction = c;
        iterations += 1;
        if alpha == 1.0 && b.cost - cost <= COST_TOLERANCE * b.cost {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(InSituError::NotConverged { iterations });
    }
    let b = blocks(&states, &obs, &correction)?;
    let step = schur_step(&b);
    let (s_inv, _) = scaled_pinv(&step.s);
    let var = b.cost / dof as f64;
    // The marginal pose covariance adds (N_pp⁻¹ N_pk) S⁻¹ (N_pp⁻¹ N_pk)ᵀ σ̂² to the
    // conditional one; here in each member's solve columns, then as x y z yaw pitch roll.
    let pose_covariance_added = states
        .iter()
        .zip(&step.pose_from_k)
        .map(|(m, g)| to_pose_params(m, &(g * &s_inv * g.transpose() * var)))
        .collect();
    Ok(JointFit {
        poses: states.iter().map(|m| m.state.pose(m.cols.mode)).collect(),
        correction,
        iterations,
        cost: b.cost,
        dof,
        schur: step.s,
        n_kk: b.kk,
        pose_covariance_added,
    })
}

/// The joint problem's weighted residual vector and its analytic Jacobian at the members'
/// poses and `correction`: rows = 2 per observation (member order), columns = each member's
/// free pose parameters (the pose solve's parametrisation: `x, y, z`, then `δω` when every
/// angle is free, else the free Euler angles) followed by `k`. For tests and diagnostics.
pub fn joint_jacobian(
    members: &[JointMember],
    correction: &RadialCorrection,
) -> Result<(DVector<f64>, DMatrix<f64>), InSituError> {
    let states = member_states(members);
    let n_rows: usize = members.iter().map(|m| 2 * m.observations.len()).sum();
    let n_cols: usize = states.iter().map(|m| m.cols.k).sum::<usize>() + correction.terms;
    let mut e = DVector::zeros(n_rows);
    let mut j = DMatrix::zeros(n_rows, n_cols);
    let k_col = n_cols - correction.terms;
    let (mut row, mut col0) = (0, 0);
    for (m, member) in states.iter().zip(members) {
        for o in &member.observations {
            let r = rows(m, o, correction)?;
            for i in 0..2 {
                e[row + i] = r.residual[i];
                for a in 0..m.cols.k {
                    j[(row + i, col0 + a)] = r.pose[i][a];
                }
                for t in 0..correction.terms {
                    j[(row + i, k_col + t)] = r.k[i][t];
                }
            }
            row += 2;
        }
        col0 += m.cols.k;
    }
    Ok((e, j))
}

/// The residual vector of [`joint_jacobian`] after the parameter step `step` (same column
/// order), applied as the fit applies it (rotation steps composed on the right).
pub fn joint_residuals_after_step(
    members: &[JointMember],
    correction: &RadialCorrection,
    step: &DVector<f64>,
) -> Result<DVector<f64>, InSituError> {
    let states = member_states(members);
    let mut dp = Vec::with_capacity(states.len());
    let mut at = 0;
    for m in &states {
        dp.push(DVector::from_iterator(
            m.cols.k,
            (0..m.cols.k).map(|a| step.get(at + a).copied().unwrap_or(0.0)),
        ));
        at += m.cols.k;
    }
    let dk = DVector::from_iterator(
        correction.terms,
        (0..correction.terms).map(|t| step.get(at + t).copied().unwrap_or(0.0)),
    );
    let (trial, c) = stepped(&states, correction, &dp, &dk, 1.0);
    let moved: Vec<JointMember> = members
        .iter()
        .zip(&trial)
        .map(|(m, t)| JointMember {
            pose: t.state.pose(t.cols.mode),
            ..m.clone()
        })
        .collect();
    Ok(joint_jacobian(&moved, &c)?.0)
}
