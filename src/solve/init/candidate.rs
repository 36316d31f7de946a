use std::sync::Arc;

use nalgebra::{Matrix3, Vector3};

use crate::geometry::Pose;

/// One distinct pose hypothesis and how well it explains the points.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// The pose (`point_in_world = R · point_in_sensor + p`).
    pub pose: Pose,
    /// Its rotation `R` (world from sensor), exact where the Euler angles of `pose` are not
    /// (near pitch ±90°).
    pub world_from_sensor: Matrix3<f64>,
    /// Indices (into the pairs given to [`super::initialise`]) of the inliers.
    pub inliers: Vec<usize>,
    /// Their point ids.
    pub inlier_points: Vec<Arc<str>>,
    /// The robust (MSAC) cost over all usable points: `Σ min(θᵢ², T²)` (rad²), `θᵢ` the angle
    /// between predicted and measured bearing, `T` the inlier threshold.
    pub cost: f64,
    /// RMS of `θᵢ` over the inliers (rad).
    pub rms_rad: f64,
    /// True if the pose was refined on its inliers after the minimal-sample solution.
    pub refined: bool,
}

impl Candidate {
    /// The number of inliers.
    pub fn inlier_count(&self) -> usize {
        self.inliers.len()
    }

    /// The sensor position (m).
    pub fn position_m(&self) -> Vector3<f64> {
        self.pose.position_m
    }
}
