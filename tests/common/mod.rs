//! Shared helpers for the integration tests: seeded synthetic sites.
#![allow(dead_code, clippy::unwrap_used)]

use boresight::geometry::{Aoa, Pose};
use boresight::sim::Rng;
use boresight::solve::Observation;
use nalgebra::Vector3;

/// `n` points in front of `pose`: directions uniform within ±55° azimuth, ±40° elevation,
/// ranges 2–8 m, so the points are spread in the image and in depth.
pub fn points_in_view(rng: &mut Rng, pose: &Pose, n: usize) -> Vec<Vector3<f64>> {
    let r = pose.world_from_sensor_rotation();
    (0..n)
        .map(|_| {
            let dir =
                Aoa::from_deg(rng.range(-55.0, 55.0), rng.range(-40.0, 40.0)).direction_in_sensor();
            pose.position_m + r * (dir * rng.range(2.0, 8.0))
        })
        .collect()
}

/// Observations of `points` from `true_pose` with Gaussian noise `noise_rad` on each aggregated
/// angle (the standard error is set to `noise_rad`).
pub fn observe(
    rng: &mut Rng,
    true_pose: &Pose,
    points: &[Vector3<f64>],
    noise_rad: f64,
) -> Vec<Observation> {
    points
        .iter()
        .enumerate()
        .map(|(i, q)| {
            let truth = Aoa::from_point_in_sensor(&true_pose.point_in_sensor(q)).unwrap();
            let noisy = Aoa::new(
                truth.azimuth_rad + noise_rad * rng.normal(),
                truth.elevation_rad + noise_rad * rng.normal(),
            );
            let mut o = Observation::new(format!("P{:02}", i + 1), *q, noisy).unwrap();
            o.std_error_rad = [noise_rad; 2];
            o
        })
        .collect()
}

/// `pose` offset by uniform ±`dm` metres per axis and ±`ddeg` degrees per angle.
pub fn perturb(rng: &mut Rng, pose: &Pose, dm: f64, ddeg: f64) -> Pose {
    let mut a = pose.to_array();
    for v in a.iter_mut().take(3) {
        *v += rng.range(-dm, dm);
    }
    for v in a.iter_mut().skip(3) {
        *v += rng.range(-ddeg, ddeg).to_radians();
    }
    Pose::from_array(a)
}

/// Per-parameter error (m, rad), angles wrapped.
pub fn pose_error(estimate: &Pose, truth: &Pose) -> [f64; 6] {
    let (e, t) = (estimate.to_array(), truth.to_array());
    std::array::from_fn(|i| {
        let d = e[i] - t[i];
        if i >= 3 {
            boresight::geometry::wrap_angle_rad(d)
        } else {
            d
        }
    })
}
