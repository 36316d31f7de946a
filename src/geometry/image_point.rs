//! The pinhole image plane one unit in front of the sensor: `u = s_y / s_x`, `v = s_z / s_x`.

use nalgebra::Vector3;

use super::{Aoa, GeometryError};

/// A position on the sensor's image plane (dimensionless, focal length 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImagePoint {
    /// Horizontal image coordinate, `tan(azimuth)`; positive = left.
    pub u: f64,
    /// Vertical image coordinate, `sqrt(1 + u²) · tan(elevation)`; positive = up.
    pub v: f64,
}

impl ImagePoint {
    /// An image point from its coordinates.
    pub const fn new(u: f64, v: f64) -> Self {
        Self { u, v }
    }

    /// Projects a point given in the sensor frame. Points with `s_x ≤ 0` are an error.
    pub fn from_point_in_sensor(point_in_sensor: &Vector3<f64>) -> Result<Self, GeometryError> {
        let s = point_in_sensor;
        if !(s.x.is_finite() && s.y.is_finite() && s.z.is_finite()) {
            return Err(GeometryError::NonFinite);
        }
        if s.x <= 0.0 {
            return Err(GeometryError::BehindSensor { x_in_sensor_m: s.x });
        }
        Ok(Self::new(s.y / s.x, s.z / s.x))
    }

    /// The AOA of this image point: `az = atan u`, `el = atan(v / sqrt(1 + u²))`.
    pub fn to_aoa(&self) -> Aoa {
        Aoa::new(self.u.atan(), self.v.atan2((1.0 + self.u * self.u).sqrt()))
    }
}
