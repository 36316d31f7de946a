use std::sync::Arc;

use nalgebra::Vector3;

use crate::solve::Observation;

/// One surveyed point and the direction a sensor measured it in: the input of
/// [`super::initialise`].
#[derive(Debug, Clone, PartialEq)]
pub struct BearingPair {
    /// Point id.
    pub point: Arc<str>,
    /// Surveyed position (world frame, m).
    pub point_in_world: Vector3<f64>,
    /// Unit bearing in the sensor frame, `(cos el cos az, cos el sin az, sin el)`; anywhere on
    /// the sphere (behind the sensor too). Normalised again where it is used.
    pub bearing_in_sensor: Vector3<f64>,
}

impl BearingPair {
    /// A pair from a point and a bearing (normalised here; a zero bearing stays zero and the
    /// pair is then skipped as unusable).
    pub fn new(
        point: impl Into<Arc<str>>,
        point_in_world: Vector3<f64>,
        bearing_in_sensor: Vector3<f64>,
    ) -> Self {
        let n = bearing_in_sensor.norm();
        let bearing_in_sensor = if n > 0.0 && n.is_finite() {
            bearing_in_sensor / n
        } else {
            bearing_in_sensor
        };
        Self {
            point: point.into(),
            point_in_world,
            bearing_in_sensor,
        }
    }

    /// The pair of an observation: its point and the bearing of its measured AOA
    /// ([`crate::geometry::Aoa::direction_in_sensor`]).
    pub fn from_observation(observation: &Observation) -> Self {
        Self {
            point: observation.point.clone(),
            point_in_world: observation.point_in_world,
            bearing_in_sensor: observation.measured.direction_in_sensor(),
        }
    }

    /// [`BearingPair::from_observation`] for each observation, in order.
    pub fn from_observations(observations: &[Observation]) -> Vec<Self> {
        observations.iter().map(Self::from_observation).collect()
    }

    /// True if the point and bearing are finite and the bearing is not zero.
    pub fn is_usable(&self) -> bool {
        self.point_in_world.iter().all(|v| v.is_finite())
            && self.bearing_in_sensor.iter().all(|v| v.is_finite())
            && self.bearing_in_sensor.norm() > 0.0
    }
}
