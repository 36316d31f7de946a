//! Everything that controls aggregation and solving: the settings a project holds.

use serde::{Deserialize, Serialize};

use super::{AggregateSettings, Method};

/// What the flexible calibration minimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Residuals {
    /// Image-plane residuals scaled to angles by `∂(az, el)/∂(u, v)` at each measured point:
    /// the maximum-likelihood fit for equal angle noise (the default).
    #[default]
    Angle,
    /// Plain image-plane residuals, exactly the thesis's eq. 5.19.
    ImagePlane,
}

/// Whether (and how) a smooth angle correction is fitted at the site, jointly with the poses
/// (`--correction in-situ`; see [`crate::solve`]'s in-situ fit).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InSitu {
    /// No in-situ correction (the default).
    #[default]
    Off,
    /// One model per sensor.
    PerSensor,
    /// One model shared by the sensors of one antenna model (sensors naming the same
    /// correction map; sensors without one form one group).
    PerAntenna,
}

impl InSitu {
    /// The word used in files and on the command line.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Off => "off",
            Self::PerSensor => "per_sensor",
            Self::PerAntenna => "per_antenna",
        }
    }
}

/// Which calibration the site gets: the per-sensor AOA calibration of the thesis (ch. 5.2), or
/// one configuration of the joint site adjustment ([`crate::adjust`]) over sensors, cable
/// offsets and tag positions that were not surveyed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Adjustment {
    /// Chosen from the data: `hybrid` with TDOA and AOA, `tdoa` with TDOA only, `joint` with
    /// AOA and points that are not surveyed, else `per_sensor`.
    #[default]
    Auto,
    /// Each sensor's pose from its own AOA at surveyed points (the flexible calibration and
    /// its baselines); points that are not surveyed and TDOA are not used.
    PerSensor,
    /// Pseudorange self-calibration (thesis 5.1): TDOA only; sensor positions, cable offsets
    /// and unsurveyed tag positions; orientations stay as given.
    Tdoa,
    /// Cable offsets only (Ubisense's method): sensor positions and tag positions held.
    CableOffsets,
    /// Two phases (thesis ch. 6), then one joint adjustment: TDOA gives positions and cable
    /// offsets, AOA then orientations, and a joint TDOA + AOA adjustment refines all of it.
    Hybrid,
    /// One joint adjustment of every term (AOA, and TDOA when there is some) from the rough
    /// poses: poses, cable offsets and unsurveyed tag positions together.
    Joint,
}

impl Adjustment {
    /// The word used in files and on the command line.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Auto => "auto",
            Self::PerSensor => "per_sensor",
            Self::Tdoa => "tdoa",
            Self::CableOffsets => "cable_offsets",
            Self::Hybrid => "hybrid",
            Self::Joint => "joint",
        }
    }

    /// Every choice, in menu order.
    pub const ALL: [Self; 6] = [
        Self::Auto,
        Self::PerSensor,
        Self::Tdoa,
        Self::CableOffsets,
        Self::Hybrid,
        Self::Joint,
    ];
}

/// Everything that controls aggregation and solving.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverSettings {
    /// Calibration method.
    pub method: Method,
    /// What the flexible calibration minimises.
    pub residuals: Residuals,
    /// How raw samples become one measurement per (sensor, point).
    pub aggregation: AggregateSettings,
    /// Gauss-Newton step limit.
    pub max_iterations: usize,
    /// Converged when the position step is below this (m) …
    pub step_tolerance_m: f64,
    /// … and the rotation step below this (rad).
    pub step_tolerance_rad: f64,
    /// Poses whose column-scaled Jacobian has a larger condition number are `ill_conditioned`.
    pub max_condition: f64,
    /// Apply the sensors' correction maps to raw samples before aggregation (on by default;
    /// off shows what the raw angles give).
    pub apply_corrections: bool,
    /// Fit a smooth correction at the site, jointly with the poses.
    pub in_situ: InSitu,
    /// The per-sensor calibration or a configuration of the site adjustment.
    pub adjustment: Adjustment,
}

impl SolverSettings {
    /// Checks every setting's range; the message names the setting.
    pub fn validate(&self) -> Result<(), String> {
        let a = &self.aggregation;
        let checks: [(bool, &str); 6] = [
            (
                a.huber_k.is_finite() && a.huber_k > 0.0,
                "huber_k_sigma must be a positive number",
            ),
            (
                a.outlier_cutoff.is_finite() && a.outlier_cutoff >= 1.0,
                "outlier_cutoff_sigma must be at least 1",
            ),
            (
                self.max_iterations >= 1,
                "max_iterations must be at least 1",
            ),
            (
                self.step_tolerance_m.is_finite() && self.step_tolerance_m > 0.0,
                "step_tolerance_m must be positive",
            ),
            (
                self.step_tolerance_rad.is_finite() && self.step_tolerance_rad > 0.0,
                "step_tolerance_rad must be positive",
            ),
            (
                self.max_condition.is_finite() && self.max_condition > 1.0,
                "max_condition must be a number above 1",
            ),
        ];
        match checks.iter().find(|(ok, _)| !ok) {
            Some((_, message)) => Err((*message).to_string()),
            None => Ok(()),
        }
    }
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            method: Method::Flexible,
            residuals: Residuals::Angle,
            aggregation: AggregateSettings::default(),
            max_iterations: 50,
            step_tolerance_m: 1e-7,
            step_tolerance_rad: 1e-8,
            max_condition: 1e4,
            apply_corrections: true,
            in_situ: InSitu::Off,
            adjustment: Adjustment::Auto,
        }
    }
}
