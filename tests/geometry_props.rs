//! Property tests of the CONVENTIONS.md geometry: AOA ↔ bearing ↔ image plane, pose inverse,
//! rotation order, and the behind-sensor rule.
#![allow(clippy::unwrap_used)] // test helpers fail loudly

use boresight::geometry::{Aoa, GeometryError, ImagePoint, Pose, wrap_angle_rad};
use nalgebra::{Point3, Rotation3, Vector3};
use proptest::prelude::*;

fn pose_strategy() -> impl Strategy<Value = Pose> {
    (
        -10.0..10.0f64,
        -10.0..10.0f64,
        0.0..5.0f64,
        -180.0..180.0f64,
        -89.0..89.0f64,
        -180.0..180.0f64,
    )
        .prop_map(|(x, y, z, yaw, pitch, roll)| Pose::from_deg([x, y, z], yaw, pitch, roll))
}

proptest! {
    /// bearing → image plane → bearing is the identity in front of the sensor.
    #[test]
    fn aoa_image_round_trip(az in -89.0..89.0f64, el in -89.0..89.0f64) {
        let aoa = Aoa::from_deg(az, el);
        let back = aoa.to_image().unwrap().to_aoa();
        prop_assert!((back.azimuth_rad - aoa.azimuth_rad).abs() < 1e-12);
        prop_assert!((back.elevation_rad - aoa.elevation_rad).abs() < 1e-12);
    }

    /// The image plane is the pinhole projection `u = s_y/s_x, v = s_z/s_x` of the bearing, and
    /// the AOA of the bearing is the AOA (CONVENTIONS "Image plane").
    #[test]
    fn image_is_pinhole_projection(az in -89.0..89.0f64, el in -89.0..89.0f64, range in 0.1..100.0f64) {
        let aoa = Aoa::from_deg(az, el);
        let s = aoa.direction_in_sensor() * range;
        let image = ImagePoint::from_point_in_sensor(&s).unwrap();
        let from_aoa = aoa.to_image().unwrap();
        prop_assert!((image.u - from_aoa.u).abs() < 1e-9 * (1.0 + image.u.abs()));
        prop_assert!((image.v - from_aoa.v).abs() < 1e-9 * (1.0 + image.v.abs()));
        let again = Aoa::from_point_in_sensor(&s).unwrap();
        prop_assert!((again.azimuth_rad - aoa.azimuth_rad).abs() < 1e-12);
        prop_assert!((again.elevation_rad - aoa.elevation_rad).abs() < 1e-12);
    }

    /// Points with s_x ≤ 0 are an error value, never NaN.
    #[test]
    fn behind_is_an_error(x in -100.0..=0.0f64, y in -10.0..10.0f64, z in -10.0..10.0f64) {
        let r = ImagePoint::from_point_in_sensor(&Vector3::new(x, y, z));
        prop_assert!(matches!(r, Err(GeometryError::BehindSensor { .. })), "{r:?}");
    }

    /// world_from_sensor and point_in_sensor are inverses; the isometry agrees with them.
    #[test]
    fn pose_inverse(pose in pose_strategy(), qx in -20.0..20.0f64, qy in -20.0..20.0f64, qz in -5.0..5.0f64) {
        let q = Vector3::new(qx, qy, qz);
        let s = pose.point_in_sensor(&q);
        let back = pose.world_from_sensor() * Point3::from(s);
        prop_assert!((back.coords - q).norm() < 1e-9);
        let inv = pose.world_from_sensor().inverse() * Point3::from(q);
        prop_assert!((inv.coords - s).norm() < 1e-9);
    }

    /// R = Rz(yaw) · Ry(−pitch) · Rx(roll), and the angles come back from R.
    #[test]
    fn rotation_order_and_angles(pose in pose_strategy()) {
        let expected = Rotation3::from_axis_angle(&Vector3::z_axis(), pose.yaw_rad)
            * Rotation3::from_axis_angle(&Vector3::y_axis(), -pose.pitch_rad)
            * Rotation3::from_axis_angle(&Vector3::x_axis(), pose.roll_rad);
        let r = pose.world_from_sensor_rotation();
        prop_assert!((r - expected.matrix()).abs().max() < 1e-12);
        let back = Pose::from_rotation(pose.position_m, &r);
        prop_assert!(wrap_angle_rad(back.yaw_rad - pose.yaw_rad).abs() < 1e-9);
        prop_assert!((back.pitch_rad - pose.pitch_rad).abs() < 1e-9);
        prop_assert!(wrap_angle_rad(back.roll_rad - pose.roll_rad).abs() < 1e-9);
    }

    /// Sign conventions: a tag to the sensor's left has positive azimuth, above it positive
    /// elevation; negative pitch points the boresight below the horizon.
    #[test]
    fn sign_conventions(yaw in -180.0..180.0f64, pitch in -80.0..80.0f64) {
        let pose = Pose::from_deg([0.0; 3], yaw, pitch, 0.0);
        let r = pose.world_from_sensor_rotation();
        let left = pose.position_m + r * Vector3::new(5.0, 1.0, 0.0);
        let up = pose.position_m + r * Vector3::new(5.0, 0.0, 1.0);
        prop_assert!(Aoa::from_point_in_sensor(&pose.point_in_sensor(&left)).unwrap().azimuth_rad > 0.0);
        prop_assert!(Aoa::from_point_in_sensor(&pose.point_in_sensor(&up)).unwrap().elevation_rad > 0.0);
        prop_assert_eq!(pose.boresight_in_world().z < 0.0, pitch < 0.0);
    }
}

#[test]
fn non_finite_and_zero_inputs_are_errors() {
    assert_eq!(
        Aoa::from_point_in_sensor(&Vector3::zeros()),
        Err(GeometryError::ZeroDirection)
    );
    assert_eq!(
        Aoa::from_point_in_sensor(&Vector3::new(f64::NAN, 0.0, 0.0)),
        Err(GeometryError::NonFinite)
    );
    assert_eq!(
        Aoa::new(f64::INFINITY, 0.0).to_image(),
        Err(GeometryError::NonFinite)
    );
    assert!(matches!(
        Aoa::from_deg(95.0, 0.0).to_image(),
        Err(GeometryError::AzimuthBeyondImagePlane { .. })
    ));
}
