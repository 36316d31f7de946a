use thiserror::Error;

/// Why a geometric quantity could not be formed.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum GeometryError {
    /// The point is not in front of the sensor (`s_x ≤ 0`), so it has no image-plane position.
    #[error("the point is behind the sensor (x in the sensor frame = {x_in_sensor_m:.3} m)")]
    BehindSensor {
        /// The point's boresight coordinate in the sensor frame.
        x_in_sensor_m: f64,
    },
    /// An azimuth of ±90° or more has no image-plane position.
    #[error("azimuth {azimuth_deg:.2}° is at or beyond ±90°: not on the image plane")]
    AzimuthBeyondImagePlane {
        /// The offending azimuth.
        azimuth_deg: f64,
    },
    /// The point coincides with the sensor centre: it has no direction.
    #[error("the point coincides with the sensor centre")]
    ZeroDirection,
    /// A NaN or infinite input.
    #[error("a coordinate or angle is not finite")]
    NonFinite,
}
