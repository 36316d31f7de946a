use super::{Method, Status};
use crate::geometry::{Fov, Pose};

use super::{FixedParams, ModelError, RoughKnown};

/// A base station: its rough pose as entered and, once solved, the solved pose.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensor {
    /// Unique id, e.g. `S1` or a hardware serial.
    pub id: String,
    /// Optional human label ("north wall, above door").
    pub label: Option<String>,
    /// The rough initial pose the installer typed or dragged (placeholders where
    /// `rough_known` says a part is unknown).
    pub rough_pose: Pose,
    /// Which parts of `rough_pose` were given; unknown parts are initialised automatically.
    pub rough_known: RoughKnown,
    /// Parameters held at their rough values while solving.
    pub fixed: FixedParams,
    /// TDOA cable offset as metres of range, if known.
    pub cable_offset_m: Option<f64>,
    /// Field-of-view limits; samples outside are dropped.
    pub fov: Fov,
    /// The name of the project's correction map for this sensor's antenna, if any.
    pub correction: Option<String>,
    /// The last solution, if any.
    pub solved: Option<SolvedPose>,
}

impl Sensor {
    /// Checks the values a sensor may hold on its own (finite rough pose, pitch within ±90°,
    /// field of view in (0°, 90°), finite cable offset). Ids are checked by the project.
    pub fn check(&self) -> Result<(), ModelError> {
        let what = |name: &str| format!("sensor '{}' {name}", self.id);
        if !self.rough_pose.is_finite() {
            return Err(ModelError::NonFinite {
                what: what("rough pose"),
            });
        }
        let pitch_deg = self.rough_pose.pitch_rad.to_degrees();
        if pitch_deg.abs() > 90.0 {
            return Err(ModelError::OutOfRange {
                what: what("pitch (deg)"),
                value: pitch_deg,
                range: "[-90, 90]",
            });
        }
        let fov = [
            self.fov.azimuth_rad.to_degrees(),
            self.fov.elevation_rad.to_degrees(),
        ];
        for (value, name, max) in [
            (fov[0], "azimuth field of view (deg)", 90.0),
            (fov[1], "elevation field of view (deg)", 90.0),
        ] {
            if !value.is_finite() {
                return Err(ModelError::NonFinite { what: what(name) });
            }
            if value <= 0.0 || value >= max {
                return Err(ModelError::OutOfRange {
                    what: what(name),
                    value,
                    range: "(0, 90)",
                });
            }
        }
        if let Some(c) = self.cable_offset_m
            && !c.is_finite()
        {
            return Err(ModelError::NonFinite {
                what: what("cable offset"),
            });
        }
        Ok(())
    }

    /// A sensor with default field of view, nothing fixed and no solution.
    pub fn new(id: impl Into<String>, rough_pose: Pose) -> Self {
        Self {
            id: id.into(),
            label: None,
            rough_pose,
            rough_known: RoughKnown::ALL,
            fixed: FixedParams::NONE,
            cable_offset_m: None,
            fov: Fov::default(),
            correction: None,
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
    /// The cable offset the site adjustment estimated (m of range), when it estimated one.
    pub cable_offset_m: Option<f64>,
    /// Its 1-σ (m), when determined.
    pub sigma_cable_offset_m: Option<f64>,
}
