//! Shared helpers for the integration tests: seeded synthetic sites.
#![allow(dead_code, clippy::unwrap_used)]

use boresight::geometry::{Aoa, Pose};
use boresight::sim::Rng;
use boresight::solve::Observation;
use nalgebra::Vector3;
use std::path::PathBuf;

/// The real BLE AoA data set (`../shared/data/ble-aoa-girolami`, beside the repository);
/// fails the test with the expected place when it is missing.
pub fn real_data_dir() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/ble-aoa-girolami");
    assert!(
        dir.is_dir(),
        "the real data set is expected at {}",
        dir.display()
    );
    dir
}

/// A scratch directory, removed when dropped.
pub struct TempDir(pub PathBuf);

impl TempDir {
    /// A fresh directory named after the test and the process.
    pub fn new(name: &str) -> Self {
        let d = std::env::temp_dir().join(format!("boresight-test-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        Self(d)
    }

    /// A path inside the directory.
    pub fn path(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }

    /// Writes a file and returns its path.
    pub fn file(&self, name: &str, text: &str) -> PathBuf {
        let p = self.path(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    /// [`TempDir::path`] as a command-line argument.
    pub fn path_arg(&self, name: &str) -> String {
        self.path(name).display().to_string()
    }

    /// [`TempDir::file`] as a command-line argument.
    pub fn file_arg(&self, name: &str, text: &str) -> String {
        self.file(name, text).display().to_string()
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The 15 calibration points of the thesis-like room (5 × 3 grid at tag height 0.91 m).
pub fn thesis_room_points() -> Vec<Vector3<f64>> {
    [1.2, 3.2, 5.2, 7.2, 9.2]
        .iter()
        .flat_map(|&x| [0.9, 2.35, 3.8].map(|y| Vector3::new(x, y, 0.91)))
        .collect()
}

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

pub mod cli;

#[cfg(feature = "gui")]
pub mod gui;
