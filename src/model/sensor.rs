use crate::geometry::{Fov, Pose};
use crate::solve::{Method, Status};

use super::FixedParams;

/// A base station: its rough pose as entered and, once solved, the solved pose.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensor {
    /// Unique id, e.g. `S1` or a hardware serial.
    pub id: String,
    /// Optional human label ("north wall, above door").
    pub label: Option<String>,
    /// The rough initial pose the installer typed or dragged.
    pub rough_pose: Pose,
    /// Parameters held at their rough values while solving.
    pub fixed: FixedParams,
    /// TDOA cable offset as metres of range, if known.
    pub cable_offset_m: Option<f64>,
    /// Field-of-view limits; samples outside are dropped.
    pub fov: Fov,
    /// The last solution, if any.
    pub solved: Option<SolvedPose>,
}

impl Sensor {
    /// A sensor with default field of view, nothing fixed and no solution.
    pub fn new(id: impl Into<String>, rough_pose: Pose) -> Self {
        Self {
            id: id.into(),
            label: None,
            rough_pose,
            fixed: FixedParams::NONE,
            cable_offset_m: None,
            fov: Fov::default(),
            solved: None,
        }
    }
}

/// What a project keeps of a solve (the full report is recomputed on demand).
#[derive(Debug, Clone, PartialEq)]
pub struct SolvedPose {
    /// The solved pose.
    pub pose: Pose,
    /// `ok` or why the pose must not be used.
    pub status: Status,
    /// The method that produced it.
    pub method: Method,
    /// 1-σ of `x, y, z, yaw, pitch, roll` (m, rad); 0 for fixed parameters.
    pub sigma: [f64; 6],
    /// RMS angle residual (rad).
    pub rms_rad: f64,
    /// Gauss-Newton iterations.
    pub iterations: usize,
}
