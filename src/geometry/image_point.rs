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

    /// `∂(azimuth, elevation)/∂(u, v)` at this point, rows `[az, el]`: with `w = √(1 + u²)`,
    /// `[[1/w², 0], [−u v / (w (w² + v²)), w / (w² + v²)]]`. It turns small image-plane errors
    /// into angle errors.
    #[inline]
    pub fn angle_jacobian(&self) -> [[f64; 2]; 2] {
        let (u, v) = (self.u, self.v);
        let w2 = 1.0 + u * u;
        let w = w2.sqrt();
        let d = w2 + v * v;
        [[1.0 / w2, 0.0], [-u * v / (w * d), w / d]]
    }

    /// The AOA of this image point: `az = atan u`, `el = atan(v / sqrt(1 + u²))`.
    pub fn to_aoa(&self) -> Aoa {
        Aoa::new(self.u.atan(), self.v.atan2((1.0 + self.u * self.u).sqrt()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angle_jacobian_matches_finite_differences() {
        let p = ImagePoint::new(0.7, -0.4);
        let j = p.angle_jacobian();
        let h = 1e-7;
        for (col, (du, dv)) in [(h, 0.0), (0.0, h)].into_iter().enumerate() {
            let plus = ImagePoint::new(p.u + du, p.v + dv).to_aoa();
            let minus = ImagePoint::new(p.u - du, p.v - dv).to_aoa();
            let d_az = (plus.azimuth_rad - minus.azimuth_rad) / (2.0 * h);
            let d_el = (plus.elevation_rad - minus.elevation_rad) / (2.0 * h);
            assert!((d_az - j[0][col]).abs() < 1e-8, "az col {col}");
            assert!((d_el - j[1][col]).abs() < 1e-8, "el col {col}");
        }
    }
}
