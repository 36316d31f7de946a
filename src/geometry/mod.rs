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

/// True if every point lies within 10⁻³ (relative to their extent) of one line: the line
/// through the first point and the point farthest from it (also true for no point, one point,
/// or points all at one place). A sensor could turn about such a line unseen.
pub fn points_collinear<I>(points: I) -> bool
where
    I: Iterator<Item = nalgebra::Vector3<f64>> + Clone,
{
    let mut rest = points.clone();
    let Some(first) = rest.next() else {
        return true;
    };
    let Some(far) = rest
        .map(|p| p - first)
        .max_by(|a, b| a.norm_squared().total_cmp(&b.norm_squared()))
    else {
        return true;
    };
    let extent = far.norm();
    if extent == 0.0 {
        return true;
    }
    let dir = far / extent;
    points
        .into_iter()
        .all(|p| (p - first).cross(&dir).norm() < 1e-3 * extent)
}

/// The rotation `Exp([ω]×)` of the rotation vector `ω` (Rodrigues' formula).
pub fn exp_so3(omega: &nalgebra::Vector3<f64>) -> nalgebra::Matrix3<f64> {
    nalgebra::Rotation3::new(*omega).into_inner()
}

/// The rotation vector `ω` with `Exp([ω]×) = R` (the geodesic angle is `‖ω‖`).
///
/// With `v = ½ (R₃₂ − R₂₃, R₁₃ − R₃₁, R₂₁ − R₁₂) = sin θ · axis` and `cos θ = (tr R − 1) / 2`,
/// `θ = atan2(‖v‖, cos θ)` is accurate at every angle (an `acos` of the trace loses half the
/// digits near 0, and gives NaN once rounding puts the trace above 3), and `ω = v · θ / ‖v‖`.
/// Near θ = π, where `v` vanishes, the axis comes from the symmetric part of `R`.
pub fn log_so3(rotation: &nalgebra::Matrix3<f64>) -> nalgebra::Vector3<f64> {
    let r = rotation;
    let v = nalgebra::Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    ) * 0.5;
    let sin = v.norm();
    let cos = ((r.trace() - 1.0) * 0.5).clamp(-1.0, 1.0);
    let angle = sin.atan2(cos);
    if angle < 1e-12 {
        v
    } else if angle < std::f64::consts::PI - 1e-3 {
        v * (angle / sin)
    } else {
        // R + Rᵀ = 2 cos θ I + 2 (1 − cos θ) a aᵀ: the axis is the largest column of a aᵀ,
        // its sign that of v = sin θ · a.
        let aat =
            (r + r.transpose() - nalgebra::Matrix3::identity() * (2.0 * cos)) / (2.0 * (1.0 - cos));
        let k = (0..3).fold(0, |best, i| {
            if aat[(i, i)] > aat[(best, best)] {
                i
            } else {
                best
            }
        });
        let mut axis = aat.column(k).into_owned();
        let norm = axis.norm();
        if norm > 0.0 {
            axis /= norm;
        }
        if axis.dot(&v) < 0.0 {
            axis = -axis;
        }
        axis * angle
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_inverts_exp_at_every_angle() {
        let axis = nalgebra::Vector3::new(0.3, -0.5, 0.8).normalize();
        for angle in [
            0.0,
            1e-15,
            1e-9,
            1e-5,
            0.1,
            1.0,
            3.0,
            std::f64::consts::PI - 1e-4,
            std::f64::consts::PI - 1e-9,
        ] {
            let omega = axis * angle;
            let back = log_so3(&exp_so3(&omega));
            assert!(
                (back - omega).norm() <= 1e-9 * angle.max(1e-6),
                "{angle}: {back:?}"
            );
        }
        // Rounding that puts the trace a hair above 3 is not NaN.
        let mut r = nalgebra::Matrix3::identity();
        r[(0, 0)] += 1e-15;
        r[(1, 1)] += 1e-15;
        assert_eq!(log_so3(&r).norm(), 0.0);
    }

    #[test]
    fn wrap_keeps_range() {
        use std::f64::consts::PI;
        assert!((wrap_angle_rad(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle_rad(-PI) - PI).abs() < 1e-12);
        assert!((wrap_angle_rad(0.5) - 0.5).abs() < 1e-15);
        assert!((wrap_angle_rad(-0.5 - 2.0 * PI) + 0.5).abs() < 1e-12);
    }
}
