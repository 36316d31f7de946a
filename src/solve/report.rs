use std::sync::Arc;

use serde::Serialize;

use crate::geometry::{Aoa, ImagePoint, Pose};
use crate::model::FixedParams;

use super::{Method, RotationParams, Status, Termination};

/// Why a point was left out of a sensor's solve (the rest are still solved).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RejectReason {
    /// Behind the sensor at the pose the solve started from.
    BehindSensor,
    /// Every sample was outside the field of view.
    OutsideFov,
    /// No sample survived aggregation (non-finite or outside the field of view).
    NoUsableSamples,
}

impl RejectReason {
    /// The word used in reports.
    pub const fn name(&self) -> &'static str {
        match self {
            Self::BehindSensor => "behind_sensor",
            Self::OutsideFov => "outside_fov",
            Self::NoUsableSamples => "no_usable_samples",
        }
    }
}

/// A point left out, and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RejectedPoint {
    /// Point id.
    pub point: Arc<str>,
    /// Why.
    pub reason: RejectReason,
}

/// One point's fit at the final pose.
#[derive(Debug, Clone, PartialEq)]
pub struct PointResidual {
    /// Point id.
    pub point: Arc<str>,
    /// False for points only evaluated, not used to estimate (single-point baseline).
    pub used: bool,
    /// The measured (aggregated) AOA.
    pub measured: Aoa,
    /// `measured` on the image plane.
    pub measured_image: ImagePoint,
    /// The prediction on the image plane.
    pub predicted_image: ImagePoint,
}

impl PointResidual {
    /// The AOA the pose predicts (derived from `predicted_image`).
    pub fn predicted(&self) -> Aoa {
        self.predicted_image.to_aoa()
    }

    /// Predicted − measured azimuth (rad).
    pub fn azimuth_rad(&self) -> f64 {
        crate::geometry::wrap_angle_rad(self.predicted().azimuth_rad - self.measured.azimuth_rad)
    }

    /// Predicted − measured elevation (rad).
    pub fn elevation_rad(&self) -> f64 {
        self.predicted().elevation_rad - self.measured.elevation_rad
    }

    /// Both angle residuals `[azimuth, elevation]` (rad), with one image → AOA conversion.
    pub fn angles_rad(&self) -> [f64; 2] {
        let p = self.predicted();
        [
            crate::geometry::wrap_angle_rad(p.azimuth_rad - self.measured.azimuth_rad),
            p.elevation_rad - self.measured.elevation_rad,
        ]
    }

    /// Image-plane residual `[du, dv]`.
    pub fn image(&self) -> [f64; 2] {
        [
            self.predicted_image.u - self.measured_image.u,
            self.predicted_image.v - self.measured_image.v,
        ]
    }
}

/// Everything a solve found out: the pose, whether to trust it, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveReport {
    /// The method used.
    pub method: Method,
    /// Why the iteration ended.
    pub termination: Termination,
    /// The solved pose (the starting pose when nothing could be solved).
    pub pose: Pose,
    /// The pose the solve started from.
    pub initial_pose: Pose,
    /// Parameters held fixed.
    pub fixed: FixedParams,
    /// How rotation steps were parametrised.
    pub rotation_params: RotationParams,
    /// Accepted Gauss-Newton steps.
    pub iterations: usize,
    /// Image-plane cost `Σ‖e‖²` at the start and after each accepted step.
    pub cost_history: Vec<f64>,
    /// Residuals at the final pose, one per point (used points first).
    pub residuals: Vec<PointResidual>,
    /// Singular values of the column-scaled Jacobian `J D` of the free parameters (each column
    /// scaled to unit norm, so they are free of units), largest first; their ratio is the
    /// condition number.
    pub singular_values: Vec<f64>,
    /// Condition number of the column-scaled Jacobian (∞ when rank-deficient).
    pub condition_number: f64,
    /// Numerical rank of the Jacobian.
    pub rank: usize,
    /// Residual degrees of freedom, `2n − k` (or `n − 1` per angle for the median baseline).
    pub dof: usize,
    /// What was minimised.
    pub residual_kind: super::Residuals,
    /// Angle noise σ (rad) estimated from the angle residuals, `√(Σ‖e‖² / dof)` (needs `dof > 0`).
    pub sigma_residual: Option<f64>,
    /// Angle noise σ (rad) implied by the aggregated samples' standard errors.
    pub sigma_prior: Option<f64>,
    /// Covariance of `x, y, z, yaw, pitch, roll` (m, rad); zero rows for fixed parameters; NaN
    /// when the noise level is unknown (see [`SolveReport::sigma`]), ∞ for yaw/roll at pitch ±90°.
    pub covariance: [[f64; 6]; 6],
    /// Points used.
    pub used_points: Vec<Arc<str>>,
    /// Points left out, with the reason.
    pub rejected_points: Vec<RejectedPoint>,
    /// What the automatic initialisation did, when it ran (`initialised: automatic` when its
    /// pose is the one reported).
    pub initialisation: Option<super::InitReport>,
}

impl SolveReport {
    /// The verdict.
    pub fn status(&self) -> Status {
        self.termination.status()
    }

    /// How the pose the solve refined was found: `automatic` when it came from the automatic
    /// initialisation, `rough` when from the typed rough pose.
    pub fn initialised(&self) -> &'static str {
        match &self.initialisation {
            Some(i) if i.used => "automatic",
            _ => "rough",
        }
    }

    /// RMS of the used points' azimuth and elevation residuals (rad); 0 with no used point.
    pub fn rms_rad(&self) -> f64 {
        let (mut ss, mut n) = (0.0, 0usize);
        for r in self.residuals.iter().filter(|r| r.used) {
            let [a, e] = r.angles_rad();
            ss += a * a + e * e;
            n += 1;
        }
        if n == 0 {
            0.0
        } else {
            (ss / (2 * n) as f64).sqrt()
        }
    }

    /// 1-σ of `x, y, z, yaw, pitch, roll` (m, rad); 0 for fixed parameters; NaN when the noise
    /// cannot be known (no residual degrees of freedom and no sample spread) — shown as unknown,
    /// `null` in JSON, an empty CSV field.
    pub fn sigma(&self) -> [f64; 6] {
        std::array::from_fn(|i| {
            let v = self.covariance[i][i];
            if v.is_nan() {
                f64::NAN
            } else {
                v.max(0.0).sqrt()
            }
        })
    }

    /// Residual σ over prior σ: ≈ 1 when the residuals are sample noise, ≫ 1 when something
    /// systematic (multipath, a wrong survey) dominates.
    pub fn residual_to_sample_noise(&self) -> Option<f64> {
        match (self.sigma_residual, self.sigma_prior) {
            (Some(r), Some(p)) if p > 0.0 => Some(r / p),
            _ => None,
        }
    }

    /// A report for a solve that could not start.
    pub(crate) fn not_started(
        method: Method,
        termination: Termination,
        initial_pose: Pose,
        fixed: FixedParams,
        rejected_points: Vec<RejectedPoint>,
    ) -> Self {
        Self {
            method,
            termination,
            pose: initial_pose,
            initial_pose,
            fixed,
            rotation_params: if fixed.all_angles_free() {
                RotationParams::Incremental
            } else {
                RotationParams::Euler
            },
            iterations: 0,
            cost_history: Vec::new(),
            residuals: Vec::new(),
            singular_values: Vec::new(),
            condition_number: f64::INFINITY,
            rank: 0,
            dof: 0,
            residual_kind: super::Residuals::default(),
            sigma_residual: None,
            sigma_prior: None,
            covariance: [[0.0; 6]; 6],
            used_points: Vec::new(),
            rejected_points,
            initialisation: None,
        }
    }
}
