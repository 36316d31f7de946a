//! Frames, poses and angle-of-arrival geometry, exactly as `CONVENTIONS.md` fixes them.
//!
//! * World frame: right-handed, metres, z up.
//! * Sensor frame: origin at the antenna array centre, +x boresight, +y the sensor's left,
//!   +z its top.
//! * A pose is a position `p` and a rotation `R = Rz(yaw) · Ry(−pitch) · Rx(roll)` with
//!   `point_in_world = R · point_in_sensor + p` (so negative pitch points the boresight down).
//! * A tag at `q` is seen at `s = Rᵀ (q − p)`, azimuth `atan2(s_y, s_x)` (positive = left),
//!   elevation `atan2(s_z, hypot(s_x, s_y))` (positive = up), and on the pinhole image plane
//!   one unit in front of the sensor at `u = s_y / s_x`, `v = s_z / s_x`
//!   (thesis eq. 5.27–5.30 with f = 1). Points with `s_x ≤ 0` have no image position and are
//!   reported as [`GeometryError::BehindSensor`], never as NaN.

mod aoa;
mod error;
mod image_point;
mod pose;

pub use aoa::{Aoa, Fov};
pub use error::GeometryError;
pub use image_point::ImagePoint;
pub use pose::{Pose, PoseParam};

/// Wraps an angle to (−π, π].
pub fn wrap_angle_rad(angle_rad: f64) -> f64 {
    if angle_rad > -std::f64::consts::PI && angle_rad <= std::f64::consts::PI {
        return angle_rad;
    }
    let two_pi = std::f64::consts::TAU;
    let mut a = angle_rad.rem_euclid(two_pi);
    if a > std::f64::consts::PI {
        a -= two_pi;
    }
    a
}

/// The rotation `Exp([ω]×)` of the rotation vector `ω` (Rodrigues' formula).
pub fn exp_so3(omega: &nalgebra::Vector3<f64>) -> nalgebra::Matrix3<f64> {
    nalgebra::Rotation3::new(*omega).into_inner()
}

/// The rotation vector `ω` with `Exp([ω]×) = R` (the geodesic angle is `‖ω‖`).
pub fn log_so3(rotation: &nalgebra::Matrix3<f64>) -> nalgebra::Vector3<f64> {
    nalgebra::Rotation3::from_matrix_unchecked(*rotation).scaled_axis()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_keeps_range() {
        use std::f64::consts::PI;
        assert!((wrap_angle_rad(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle_rad(-PI) - PI).abs() < 1e-12);
        assert!((wrap_angle_rad(0.5) - 0.5).abs() < 1e-15);
        assert!((wrap_angle_rad(-0.5 - 2.0 * PI) + 0.5).abs() < 1e-12);
    }
}
