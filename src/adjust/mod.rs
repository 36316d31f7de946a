//! The site adjustment: sensor poses, cable offsets and unsurveyed tag positions estimated
//! jointly from AOA and TDOA terms and priors, through [`crate::lsq`].
//!
//! Parameters θ: per sensor its free position `p`, its orientation (incremental
//! `R ← R · Exp(δω)` when all three angles are free, the free Euler angles when some are held,
//! nothing when `solve_orientation` is false) and its cable offset `c`; per unknown or prior
//! point its position `q` (an eliminable 3-D block of the Schur solver). Residuals, all divided
//! by their σ:
//!
//! ```text
//!   AOA   (wrap(az(Rᵀ(q − p)) − az_meas), el(Rᵀ(q − p)) − el_meas) / σ
//!   TDOA  ((‖p_s − q‖ + c_s) − (‖p_r − q‖ + c_r) − tdoa_m) / σ        (CONVENTIONS, tdoa.csv)
//!   prior (p − p₀)/σ_p,  Log(R₀ᵀ R)/σ_R (or the free angles' change),  (q − q₀)/σ_q
//! ```
//!
//! with `az(s) = atan2(s_y, s_x)`, `el(s) = atan2(s_z, hypot(s_x, s_y))`. This is the
//! pseudorange self-calibration of the thesis (ch. 5.1, eq. 5.1–5.4) when only TDOA terms
//! are given, the Ubisense cable-offset measurement at known points when only offsets are
//! free, a joint AOA adjustment with a walked tag, and the one-step hybrid with both.
//!
//! Robust: a Huber threshold (σ units) down-weights whole AOA/TDOA terms (priors are never
//! down-weighted). Gauge: only differences of cable offsets, and only relative geometry when
//! nothing surveyed or held fixes the frame, are observable; such freedoms are not errors but
//! are named in [`AdjustReport::undetermined`] (translation, rotation, scale, the common
//! cable offset, or the parameters of any other null direction). [`crlb`] evaluates the
//! same model's Fisher information at the given (true) values without iterating.

mod error;
mod gauge;
mod input;
mod problem;
mod report;
mod validate;

pub use crate::lsq::LinearSolver;
pub use error::AdjustError;
pub use input::{
    AdjustOptions, AdjustPoint, AdjustSensor, AoaTerm, PointKnowledge, SiteInput, TdoaTerm,
};
pub use report::{
    AdjustReport, Covariances, Matrix7, PointCovariance, PointResult, SensorCovariance,
    SensorResult, Undetermined, UndeterminedKind,
};

use crate::lsq::{self, Loss, LsqOptions};
use problem::SiteProblem;

fn loss(options: &AdjustOptions) -> Result<Loss, AdjustError> {
    match options.huber_k {
        None => Ok(Loss::Squared),
        Some(k) if k.is_finite() && k > 0.0 => Ok(Loss::Huber { k }),
        Some(k) if !k.is_finite() => Err(AdjustError::NonFinite {
            what: "options.huber_k".into(),
        }),
        Some(k) => Err(AdjustError::NonPositiveSigma {
            what: "options.huber_k".into(),
            sigma: k,
        }),
    }
}

fn prepare(input: &SiteInput) -> Result<(SiteProblem<'_>, Loss), AdjustError> {
    validate::validate(input)?;
    let loss = loss(&input.options)?;
    let problem = SiteProblem::new(input);
    if problem.blocks.is_empty() {
        return Err(AdjustError::NothingToEstimate);
    }
    Ok((problem, loss))
}

/// Adjusts the site from the input's start values. Bad input is an [`AdjustError`]; failure
/// to converge and undetermined freedoms are in the report.
pub fn adjust(input: &SiteInput) -> Result<AdjustReport, AdjustError> {
    let (mut problem, loss) = prepare(input)?;
    let options = LsqOptions {
        loss,
        max_iterations: input.options.max_iterations,
        linear: input.options.linear,
    };
    let lsq = lsq::solve(&mut problem, &options)?;
    let cov = report::covariances(&problem, &lsq.analysis);
    let undetermined = gauge::undetermined(&problem, &lsq.analysis);
    let sensors = input
        .sensors
        .iter()
        .zip(cov.sensors)
        .enumerate()
        .map(|(i, (s, covariance))| SensorResult {
            id: s.id.clone(),
            pose: problem.pose(i),
            cable_offset_m: problem.state.sensors[i].offset_m,
            covariance,
        })
        .collect();
    let points = input
        .points
        .iter()
        .zip(cov.points)
        .enumerate()
        .map(|(i, (p, covariance))| PointResult {
            id: p.id.clone(),
            position_m: problem.state.points[i],
            estimated: problem.point_blocks[i].is_some(),
            covariance,
        })
        .collect();
    let aoa_residuals_rad = input
        .aoa
        .iter()
        .map(|t| {
            let q = problem.state.points[t.point];
            let (pred, _, _) = problem.aoa_model(t.sensor, &q);
            [
                crate::geometry::wrap_angle_rad(pred[0] - t.measured.azimuth_rad),
                pred[1] - t.measured.elevation_rad,
            ]
        })
        .collect();
    let tdoa_residuals_m = (0..input.tdoa.len())
        .map(|t| problem.tdoa_model(t).0 - input.tdoa[t].tdoa_m)
        .collect();
    Ok(AdjustReport {
        lsq,
        sensors,
        points,
        aoa_residuals_rad,
        tdoa_residuals_m,
        undetermined,
    })
}

/// The Cramér-Rao bound of the input's model: the marginal blocks of `(Jᵀ W J)⁻¹` evaluated
/// at the input's values (call it with the true poses, points and offsets; no iteration, no
/// robust weights). Undetermined parameters have σ `None`.
pub fn crlb(input: &SiteInput) -> Result<Covariances, AdjustError> {
    let (problem, _) = prepare(input)?;
    let analysis = lsq::analyse(&problem, Loss::Squared, input.options.linear)?;
    Ok(report::covariances(&problem, &analysis))
}
