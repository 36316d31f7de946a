use crate::correction::RadialCorrection;
use crate::geometry::Pose;

/// Why an in-situ fit could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InSituError {
    /// The group has no sensor with a usable (status `ok`, flexible) uncorrected solve.
    #[error("no sensor of the group has a usable uncorrected pose to start from")]
    NoSensors,
    /// Fewer residuals than parameters.
    #[error("too few observations: {residuals} residuals for {parameters} parameters")]
    TooFewObservations {
        /// Residuals (2 per observation).
        residuals: usize,
        /// Free pose parameters plus correction parameters.
        parameters: usize,
    },
    /// A point went behind its sensor during the fit.
    #[error("point {point} went behind the sensor")]
    BehindSensor {
        /// Point id.
        point: String,
    },
    /// The joint iteration did not converge.
    #[error("the joint fit did not converge ({iterations} steps)")]
    NotConverged {
        /// Accepted steps.
        iterations: usize,
    },
    /// A value became NaN or infinite.
    #[error("the joint fit became non-finite")]
    NonFinite,
}

/// Held-out (leave-one-point-out) angle prediction errors of one way of calibrating.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LooStats {
    /// RMS over the held-out predictions of the angle error `√(Δaz² + Δel²)` (deg).
    pub rms_deg: f64,
    /// Median of the same errors (deg).
    pub median_deg: f64,
}

/// The in-situ correction of one group of sensors: the fit, how well it is determined, and
/// whether the held-out points say it helps.
#[derive(Debug, Clone, PartialEq)]
pub struct InSituReport {
    /// The group's sensors (ids, project order).
    pub sensors: Vec<String>,
    /// Their indices in the project.
    pub sensor_indices: Vec<usize>,
    /// Parameter names (`k1`, `k2`).
    pub names: Vec<&'static str>,
    /// The fitted parameters.
    pub parameters: Vec<f64>,
    /// Their 1-σ, with the poses marginalised, scaled by the residual σ̂ (∞ when not
    /// determined at all).
    pub sigma: Vec<f64>,
    /// Column-scaled condition number of the reduced correction system (see the module docs;
    /// 1 = the poses absorb nothing of the correction, ∞ = they absorb all of it).
    pub condition: f64,
    /// Whether the correction is determined (condition and σ below their limits).
    pub determined: bool,
    /// The angle-noise σ̂ of the joint fit (rad).
    pub sigma_residual_rad: f64,
    /// Calibration points of the group (distinct ids).
    pub points: usize,
    /// Held-out predictions made (a point seen by two sensors counts twice).
    pub loo_predictions: usize,
    /// Held-out errors with the correction (`None` when no point could be held out).
    pub loo_with: Option<LooStats>,
    /// Held-out errors without it.
    pub loo_without: Option<LooStats>,
    /// Whether the corrected poses are the sensors' solutions.
    pub used: bool,
    /// Why (or why not), in words.
    pub reason: String,
    /// The poses of the corrected fit, per group sensor.
    pub poses: Vec<Pose>,
    /// Per group sensor, what not knowing the correction adds to the pose covariance given it
    /// (`x, y, z, yaw, pitch, roll`, m and rad).
    pub pose_covariance_added: Vec<[[f64; 6]; 6]>,
    /// The fitted correction (what `parameters` lists).
    pub correction: RadialCorrection,
    /// Joint Gauss-Newton steps.
    pub iterations: usize,
}

impl InSituReport {
    /// RMS held-out error with the correction (deg), if any point could be held out.
    pub fn loo_with_deg(&self) -> Option<f64> {
        self.loo_with.map(|s| s.rms_deg)
    }

    /// RMS held-out error without the correction (deg).
    pub fn loo_without_deg(&self) -> Option<f64> {
        self.loo_without.map(|s| s.rms_deg)
    }

    /// `k1 = … ± …, k2 = …` for reports.
    pub fn parameters_text(&self) -> String {
        self.names
            .iter()
            .zip(&self.parameters)
            .zip(&self.sigma)
            .map(|((n, k), s)| format!("{n} = {k:+.4} ± {s:.4}"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}
