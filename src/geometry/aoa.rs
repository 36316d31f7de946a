//! Angle of arrival: `azimuth = atan2(s_y, s_x)`, `elevation = atan2(s_z, hypot(s_x, s_y))`.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::{GeometryError, ImagePoint};

/// An angle-of-arrival pair in the sensor frame (radians).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aoa {
    /// Positive = the tag is to the sensor's left.
    pub azimuth_rad: f64,
    /// Positive = the tag is above the boresight plane.
    pub elevation_rad: f64,
}

impl Aoa {
    /// An AOA pair from radians.
    pub const fn new(azimuth_rad: f64, elevation_rad: f64) -> Self {
        Self {
            azimuth_rad,
            elevation_rad,
        }
    }

    /// An AOA pair from degrees.
    pub fn from_deg(azimuth_deg: f64, elevation_deg: f64) -> Self {
        Self::new(azimuth_deg.to_radians(), elevation_deg.to_radians())
    }

    /// The AOA of a direction (or point) given in the sensor frame.
    pub fn from_point_in_sensor(point_in_sensor: &Vector3<f64>) -> Result<Self, GeometryError> {
        let s = point_in_sensor;
        if !(s.x.is_finite() && s.y.is_finite() && s.z.is_finite()) {
            return Err(GeometryError::NonFinite);
        }
        let horizontal = s.x.hypot(s.y);
        if horizontal == 0.0 && s.z == 0.0 {
            return Err(GeometryError::ZeroDirection);
        }
        Ok(Self::new(s.y.atan2(s.x), s.z.atan2(horizontal)))
    }

    /// The unit bearing in the sensor frame.
    pub fn direction_in_sensor(&self) -> Vector3<f64> {
        let (sa, ca) = self.azimuth_rad.sin_cos();
        let (se, ce) = self.elevation_rad.sin_cos();
        Vector3::new(ce * ca, ce * sa, se)
    }

    /// The image-plane position (eq. 5.29–5.30 with f = 1): `u = tan az`,
    /// `v = sqrt(1 + u²) · tan el`. Fails for |azimuth| ≥ 90° or |elevation| ≥ 90°.
    pub fn to_image(&self) -> Result<ImagePoint, GeometryError> {
        if !(self.azimuth_rad.is_finite() && self.elevation_rad.is_finite()) {
            return Err(GeometryError::NonFinite);
        }
        let (sa, ca) = self.azimuth_rad.sin_cos();
        // cos(π/2) is 6e-17, not 0: within 10⁻⁹ of ±90° is off the image plane too.
        if ca <= 1e-9 {
            return Err(GeometryError::AzimuthBeyondImagePlane {
                azimuth_deg: self.azimuth_rad.to_degrees(),
            });
        }
        let (se, ce) = self.elevation_rad.sin_cos();
        if ce <= 1e-9 {
            return Err(GeometryError::BehindSensor { x_in_sensor_m: 0.0 });
        }
        // u = sin a / cos a; v = sqrt(1+u²) tan e = tan e / cos a.
        Ok(ImagePoint::new(sa / ca, se / (ce * ca)))
    }

    /// True if both angles lie within the field of view (inclusive).
    pub fn within(&self, fov: &Fov) -> bool {
        self.azimuth_rad.abs() <= fov.azimuth_rad && self.elevation_rad.abs() <= fov.elevation_rad
    }
}

/// A symmetric field of view: half-widths in azimuth and elevation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Fov {
    /// |azimuth| limit.
    pub azimuth_rad: f64,
    /// |elevation| limit.
    pub elevation_rad: f64,
}

impl Default for Fov {
    /// ±65° azimuth, ±50° elevation: the Ubisense limits of the thesis (ch. 5.2.3).
    fn default() -> Self {
        Self {
            azimuth_rad: 65f64.to_radians(),
            elevation_rad: 50f64.to_radians(),
        }
    }
}
