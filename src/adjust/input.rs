//! The plain-data input of a site adjustment.

use nalgebra::Vector3;

use crate::geometry::{Aoa, Pose};
use crate::lsq::LinearSolver;
use crate::model::FixedParams;

/// Everything a site adjustment needs: sensors, points, measurements and options.
#[derive(Debug, Clone, PartialEq)]
pub struct SiteInput {
    /// The sensors (start values and what is held).
    pub sensors: Vec<AdjustSensor>,
    /// The points (surveyed, surveyed with σ, or unknown tag positions).
    pub points: Vec<AdjustPoint>,
    /// Angle-of-arrival terms.
    pub aoa: Vec<AoaTerm>,
    /// Time-difference terms.
    pub tdoa: Vec<TdoaTerm>,
    /// How to solve.
    pub options: AdjustOptions,
}

/// One sensor of the adjustment.
#[derive(Debug, Clone, PartialEq)]
pub struct AdjustSensor {
    /// Sensor id (for names in reports).
    pub id: String,
    /// The start value of the pose.
    pub pose: Pose,
    /// Pose parameters held at their start value.
    pub fixed: FixedParams,
    /// False: the orientation is not estimated at all (TDOA only) and is held.
    pub solve_orientation: bool,
    /// Cable offset (m of range): the start value, or the held value.
    pub cable_offset_m: f64,
    /// True if the cable offset is estimated.
    pub solve_cable_offset: bool,
    /// A prior on the position: `(p − p_start) / σ` is a residual.
    pub position_prior_sigma_m: Option<f64>,
    /// A prior on the orientation: the rotation from the start orientation, `/ σ`.
    pub orientation_prior_sigma_rad: Option<f64>,
}

/// What is known about a point's position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PointKnowledge {
    /// Surveyed; held exactly.
    Surveyed,
    /// Surveyed with standard deviation `sigma_m` per axis: estimated, with a prior term.
    Prior {
        /// Survey σ (m).
        sigma_m: f64,
    },
    /// Not surveyed: estimated; the position given is the start value.
    Unknown,
}

/// One point (a surveyed point or a tag position).
#[derive(Debug, Clone, PartialEq)]
pub struct AdjustPoint {
    /// Point id.
    pub id: String,
    /// The position (surveyed value, prior mean or start value).
    pub position_m: Vector3<f64>,
    /// What is known about it.
    pub knowledge: PointKnowledge,
}

/// An AOA measurement of `point` by `sensor`: residuals (predicted − measured azimuth
/// (wrapped), predicted − measured elevation) / σ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AoaTerm {
    /// Sensor index.
    pub sensor: usize,
    /// Point index.
    pub point: usize,
    /// Measured angles.
    pub measured: Aoa,
    /// Angle σ (rad), both angles.
    pub sigma_rad: f64,
}

/// A TDOA measurement (CONVENTIONS model):
/// `tdoa_m = (|p_sensor − q| + c_sensor) − (|p_reference − q| + c_reference)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TdoaTerm {
    /// Sensor index.
    pub sensor: usize,
    /// Reference sensor index.
    pub reference: usize,
    /// Point index (the tag position).
    pub point: usize,
    /// The measured difference (m of range).
    pub tdoa_m: f64,
    /// Its σ (m).
    pub sigma_m: f64,
}

/// How to solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdjustOptions {
    /// Huber threshold in σ units (`None`: plain least squares).
    pub huber_k: Option<f64>,
    /// Iteration limit (default 200: weakly determined TDOA sites converge linearly, e.g.
    /// the six-sensor pseudorange hall of the tests needs a median 12 and up to ~200 steps).
    pub max_iterations: usize,
    /// The linear solver.
    pub linear: LinearSolver,
}

impl Default for AdjustOptions {
    fn default() -> Self {
        Self {
            huber_k: None,
            max_iterations: 200,
            linear: LinearSolver::Schur,
        }
    }
}
