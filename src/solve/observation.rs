use std::sync::Arc;

use nalgebra::Vector3;

use crate::aggregate::PairAggregate;
use crate::geometry::{Aoa, GeometryError, ImagePoint};

/// One calibration point as one sensor measured it: the input of the pose solvers.
#[derive(Debug, Clone, PartialEq)]
pub struct Observation {
    /// Point id (shared, so reports copy it for free).
    pub point: Arc<str>,
    /// Surveyed position.
    pub point_in_world: Vector3<f64>,
    /// Aggregated AOA.
    pub measured: Aoa,
    /// `measured` on the image plane.
    pub measured_image: ImagePoint,
    /// Standard error of the measured angles `[azimuth, elevation]` (rad); 0 if unknown.
    pub std_error_rad: [f64; 2],
    /// How the samples were aggregated, when they were.
    pub aggregate: Option<PairAggregate>,
    /// `∂(az, el)/∂(u, v)` at the measured image point: turns image-plane residuals into
    /// angle residuals (to first order).
    pub angle_from_image: [[f64; 2]; 2],
}

impl Observation {
    /// An observation from an exact (or already aggregated) AOA.
    pub fn new(
        point: impl Into<Arc<str>>,
        point_in_world: Vector3<f64>,
        measured: Aoa,
    ) -> Result<Self, GeometryError> {
        let measured_image = measured.to_image()?;
        Ok(Self {
            point: point.into(),
            point_in_world,
            measured,
            measured_image,
            std_error_rad: [0.0; 2],
            aggregate: None,
            angle_from_image: measured_image.angle_jacobian(),
        })
    }

    /// An observation from a pair aggregate.
    pub fn from_aggregate(
        point: impl Into<Arc<str>>,
        point_in_world: Vector3<f64>,
        aggregate: PairAggregate,
    ) -> Result<Self, GeometryError> {
        let mut obs = Self::new(point, point_in_world, aggregate.aoa)?;
        obs.std_error_rad = aggregate.std_error_rad;
        obs.aggregate = Some(aggregate);
        Ok(obs)
    }
}
