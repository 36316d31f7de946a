//! A sensor pose: position and yaw/pitch/roll, `R = Rz(yaw) · Ry(−pitch) · Rx(roll)`.
//!
//! Writing `β = −pitch` (the usual z-y-x "pitch" of aeronautics, positive nose down here),
//! the rotation is the standard z-y-x Euler product, so
//! `pitch = asin(R₂₀)`, `yaw = atan2(R₁₀, R₀₀)`, `roll = atan2(R₂₁, R₂₂)` recover the angles
//! (unique for |pitch| < 90°).
//!
//! A small change of the angles moves the rotation on its right, `R(θ + dθ) ≈ R · Exp([E dθ]×)`,
//! with the body-rate matrix `E` of [`Pose::body_rates_from_angle_rates`]; the solver uses it to
//! turn incremental-rotation derivatives into Euler-angle derivatives when an angle is locked.

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

use super::wrap_angle_rad;

/// One of the six pose parameters, in the order of reports and CSV files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PoseParam {
    /// World x of the sensor centre (m).
    X,
    /// World y of the sensor centre (m).
    Y,
    /// World z of the sensor centre (m).
    Z,
    /// Heading of the boresight, counter-clockwise from world +x.
    Yaw,
    /// Elevation of the boresight, negative = pointing down.
    Pitch,
    /// Right-handed turn about the boresight.
    Roll,
}

impl PoseParam {
    /// All six, in `x, y, z, yaw, pitch, roll` order.
    pub const ALL: [PoseParam; 6] = [
        Self::X,
        Self::Y,
        Self::Z,
        Self::Yaw,
        Self::Pitch,
        Self::Roll,
    ];

    /// The name used in CSV columns and `fixed` lists.
    pub const fn name(self) -> &'static str {
        match self {
            Self::X => "x",
            Self::Y => "y",
            Self::Z => "z",
            Self::Yaw => "yaw",
            Self::Pitch => "pitch",
            Self::Roll => "roll",
        }
    }

    /// Parses a CSV/`fixed` name (case-insensitive).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL
            .into_iter()
            .find(|p| p.name().eq_ignore_ascii_case(name))
    }

    /// Index in the `x, y, z, yaw, pitch, roll` order.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// True for the three angles.
    pub const fn is_angle(self) -> bool {
        matches!(self, Self::Yaw | Self::Pitch | Self::Roll)
    }
}

/// Position and orientation of a sensor in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// The sensor centre in world coordinates.
    pub position_m: Vector3<f64>,
    /// Yaw, radians.
    pub yaw_rad: f64,
    /// Pitch, radians (negative = boresight down).
    pub pitch_rad: f64,
    /// Roll, radians.
    pub roll_rad: f64,
}

impl Pose {
    /// A pose from position (m) and angles (rad).
    pub fn new(position_m: Vector3<f64>, yaw_rad: f64, pitch_rad: f64, roll_rad: f64) -> Self {
        Self {
            position_m,
            yaw_rad,
            pitch_rad,
            roll_rad,
        }
    }

    /// A pose from `x, y, z` (m) and `yaw, pitch, roll` in degrees.
    pub fn from_deg(xyz_m: [f64; 3], yaw_deg: f64, pitch_deg: f64, roll_deg: f64) -> Self {
        Self::new(
            Vector3::from(xyz_m),
            yaw_deg.to_radians(),
            pitch_deg.to_radians(),
            roll_deg.to_radians(),
        )
    }

    /// `[x, y, z, yaw, pitch, roll]` in metres and radians.
    pub fn to_array(&self) -> [f64; 6] {
        let p = &self.position_m;
        [p.x, p.y, p.z, self.yaw_rad, self.pitch_rad, self.roll_rad]
    }

    /// The inverse of [`Pose::to_array`].
    pub fn from_array(a: [f64; 6]) -> Self {
        Self::new(Vector3::new(a[0], a[1], a[2]), a[3], a[4], a[5])
    }

    /// One parameter (m or rad).
    pub fn get(&self, param: PoseParam) -> f64 {
        self.to_array()[param.index()]
    }

    /// True if all six numbers are finite.
    pub fn is_finite(&self) -> bool {
        self.to_array().iter().all(|v| v.is_finite())
    }

    /// The rotation taking sensor vectors to world vectors, `Rz(yaw) · Ry(−pitch) · Rx(roll)`.
    pub fn world_from_sensor_rotation(&self) -> Matrix3<f64> {
        let (sy, cy) = self.yaw_rad.sin_cos();
        // β = −pitch is the angle of the standard Ry.
        let (sb, cb) = (-self.pitch_rad).sin_cos();
        let (sr, cr) = self.roll_rad.sin_cos();
        Matrix3::new(
            cy * cb,
            cy * sb * sr - sy * cr,
            cy * sb * cr + sy * sr,
            sy * cb,
            sy * sb * sr + cy * cr,
            sy * sb * cr - cy * sr,
            -sb,
            cb * sr,
            cb * cr,
        )
    }

    /// The rigid transform `point_in_world = world_from_sensor * point_in_sensor`.
    pub fn world_from_sensor(&self) -> Isometry3<f64> {
        let rotation = UnitQuaternion::from_matrix(&self.world_from_sensor_rotation());
        Isometry3::from_parts(Translation3::from(self.position_m), rotation)
    }

    /// `Rᵀ (point_in_world − p)`.
    pub fn point_in_sensor(&self, point_in_world: &Vector3<f64>) -> Vector3<f64> {
        self.world_from_sensor_rotation().transpose() * (point_in_world - self.position_m)
    }

    /// The pose with the given position and rotation matrix; angles recovered as in the module
    /// docs (yaw and roll wrapped to (−π, π]).
    pub fn from_rotation(position_m: Vector3<f64>, world_from_sensor: &Matrix3<f64>) -> Self {
        let r = world_from_sensor;
        let pitch = r[(2, 0)].clamp(-1.0, 1.0).asin();
        let yaw = r[(1, 0)].atan2(r[(0, 0)]);
        let roll = r[(2, 1)].atan2(r[(2, 2)]);
        Self::new(position_m, wrap_angle_rad(yaw), pitch, wrap_angle_rad(roll))
    }

    /// The boresight (+x of the sensor) as a world unit vector.
    pub fn boresight_in_world(&self) -> Vector3<f64> {
        self.world_from_sensor_rotation().column(0).into_owned()
    }

    /// The matrix `E` whose columns are the body-frame rotation vectors produced by unit
    /// changes of yaw, pitch and roll: `R(θ + dθ) ≈ R · Exp([E dθ]×)`.
    ///
    /// With `β = −pitch`: `E = [Rxᵀ Ryᵀ e_z, −Rxᵀ e_y, e_x]`. Singular at pitch = ±90°.
    pub fn body_rates_from_angle_rates(&self) -> Matrix3<f64> {
        let (sb, cb) = (-self.pitch_rad).sin_cos();
        let (sr, cr) = self.roll_rad.sin_cos();
        Matrix3::new(-sb, 0.0, 1.0, sr * cb, -cr, 0.0, cr * cb, sr, 0.0)
    }

    /// The same pose with yaw and roll wrapped to (−π, π].
    pub fn wrapped(&self) -> Self {
        Self::new(
            self.position_m,
            wrap_angle_rad(self.yaw_rad),
            self.pitch_rad,
            wrap_angle_rad(self.roll_rad),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    fn close(a: &Matrix3<f64>, b: &Matrix3<f64>, tol: f64) -> bool {
        (a - b).abs().max() < tol
    }

    #[test]
    fn rotation_is_rz_ry_minus_pitch_rx() {
        // CONVENTIONS.md: R = Rz(yaw) · Ry(−pitch) · Rx(roll), built here from nalgebra's
        // right-handed axis rotations.
        let pose = Pose::from_deg([0.0; 3], 33.0, -21.0, 7.0);
        let expected = Rotation3::from_axis_angle(&Vector3::z_axis(), 33f64.to_radians())
            * Rotation3::from_axis_angle(&Vector3::y_axis(), 21f64.to_radians())
            * Rotation3::from_axis_angle(&Vector3::x_axis(), 7f64.to_radians());
        assert!(close(
            &pose.world_from_sensor_rotation(),
            expected.matrix(),
            1e-14
        ));
    }

    #[test]
    fn conventions_examples() {
        // All zero: boresight world +x. Yaw 90°: world +y. Pitch −20°: 20° down.
        let b = Pose::from_deg([0.0; 3], 0.0, 0.0, 0.0).boresight_in_world();
        assert!((b - Vector3::x()).norm() < 1e-15);
        let b = Pose::from_deg([0.0; 3], 90.0, 0.0, 0.0).boresight_in_world();
        assert!((b - Vector3::y()).norm() < 1e-15);
        let b = Pose::from_deg([0.0; 3], 0.0, -20.0, 0.0).boresight_in_world();
        assert!((b.z - (-20f64).to_radians().sin()).abs() < 1e-15 && b.z < 0.0);
        // Roll is right-handed about the boresight: roll 90° turns the sensor's left (+y)
        // into world up.
        let r = Pose::from_deg([0.0; 3], 0.0, 0.0, 90.0).world_from_sensor_rotation();
        assert!((r * Vector3::y() - Vector3::z()).norm() < 1e-15);
    }

    #[test]
    fn angles_round_trip_through_rotation() {
        for &(y, p, r) in &[
            (10.0, -20.0, 3.0),
            (-170.0, 60.0, 90.0),
            (179.0, -85.0, -120.0),
        ] {
            let pose = Pose::from_deg([1.0, 2.0, 3.0], y, p, r);
            let back = Pose::from_rotation(pose.position_m, &pose.world_from_sensor_rotation());
            assert!((back.yaw_rad - pose.yaw_rad).abs() < 1e-12);
            assert!((back.pitch_rad - pose.pitch_rad).abs() < 1e-12);
            assert!((back.roll_rad - pose.roll_rad).abs() < 1e-12);
        }
    }

    #[test]
    fn body_rates_match_finite_differences() {
        // d/dθ (R₀ᵀ R(θ)) at θ₀ is [E column]×; central differences, read off the skew part.
        let pose = Pose::from_deg([0.0; 3], 40.0, -30.0, 25.0);
        let e = pose.body_rates_from_angle_rates();
        let r0 = pose.world_from_sensor_rotation();
        let h = 1e-6;
        for k in 0..3 {
            let mut a = pose.to_array();
            a[3 + k] += h;
            let rp = Pose::from_array(a).world_from_sensor_rotation();
            a[3 + k] -= 2.0 * h;
            let rm = Pose::from_array(a).world_from_sensor_rotation();
            let d = r0.transpose() * (rp - rm) / (2.0 * h);
            let omega = Vector3::new(d[(2, 1)], d[(0, 2)], d[(1, 0)]);
            assert!(
                (omega - e.column(k)).norm() < 1e-8,
                "column {k}: {omega} vs {}",
                e.column(k)
            );
        }
    }

    #[test]
    fn isometry_agrees_with_point_in_sensor() {
        let pose = Pose::from_deg([0.5, 0.4, 2.3], 25.0, -15.0, 2.0);
        let q = Vector3::new(3.0, 2.0, 0.91);
        let s = pose.point_in_sensor(&q);
        let back = pose.world_from_sensor() * nalgebra::Point3::from(s);
        assert!((back.coords - q).norm() < 1e-12);
    }
}
