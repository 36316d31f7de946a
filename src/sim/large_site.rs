//! The large synthetic sites: the benchmarks' and the app's load test ([`large_site`], each
//! point seen by one sensor) and one whose points are seen by several sensors at once
//! ([`large_site_shared`], where fixes, and so an accuracy evaluation, are possible).

use nalgebra::Vector3;

use crate::geometry::{Aoa, Fov, Pose};
use crate::model::{Project, SampleColumns, SampleSeries, Sensor, SurveyPoint};

use crate::correction::Distortion;

use super::{Rng, simulate_samples_distorted};

/// A large synthetic site (the benchmark site): `sensors` sensors on a grid 20 wide, 6 m apart
/// at 3 m height, pitched 25° down, each seeing `points` points of its own at 2–10 m with
/// `samples` samples of 0.01 rad noise; rough poses off by 0.2 m in x and 0.1 rad in yaw and
/// pitch. `large_site(200, 30, 100, 2)` is the site of the benchmarks and the app's load test.
pub fn large_site(sensors: usize, points: usize, samples: usize, seed: u64) -> Project {
    large_site_distorted(sensors, points, samples, seed, &Distortion::None)
}

/// [`large_site`] with every sensor's angles distorted by `distortion` (before the noise).
pub fn large_site_distorted(
    sensors: usize,
    points: usize,
    samples: usize,
    seed: u64,
    distortion: &Distortion,
) -> Project {
    let mut rng = Rng::new(seed);
    let mut project = Project {
        name: format!("synthetic site {sensors}x{points}x{samples}"),
        ..Project::default()
    };
    for k in 0..sensors {
        let (truth, rough) = grid_pose(k);
        let id = format!("S{k:03}");
        project.sensors.push(Sensor::new(id.clone(), rough));
        let r = truth.world_from_sensor_rotation();
        for p in 0..points {
            let dir =
                Aoa::from_deg(rng.range(-55.0, 55.0), rng.range(-40.0, 10.0)).direction_in_sensor();
            let q: Vector3<f64> = truth.position_m + r * (dir * rng.range(2.0, 10.0));
            let pid = format!("{id}-P{p:02}");
            project.points.push(SurveyPoint {
                id: pid.clone(),
                point_in_world: q,
                surveyed: true,
                sigma_m: None,
                role: Default::default(),
            });
            let (az, el) = match simulate_samples_distorted(
                &mut rng,
                &truth,
                &q,
                samples,
                0.01,
                0.01,
                &Fov::default(),
                distortion,
            ) {
                Some(s) => s,
                None => continue,
            };
            project.samples.push(SampleSeries::with_columns(
                id.clone(),
                pid,
                SampleColumns {
                    azimuth_rad: az,
                    elevation_rad: el,
                    time_s: Vec::new(),
                },
            ));
        }
    }
    project
}

/// Sensor `k` of the grid: its true pose and its rough pose.
/// The true poses of the first `sensors` sensors of [`large_site`] / [`large_site_shared`].
pub fn large_site_poses(sensors: usize) -> Vec<Pose> {
    (0..sensors).map(|k| grid_pose(k).0).collect()
}

fn grid_pose(k: usize) -> (Pose, Pose) {
    let truth = Pose::from_deg(
        [(k % 20) as f64 * 6.0, (k / 20) as f64 * 6.0, 3.0],
        (k * 37 % 360) as f64 - 180.0,
        -25.0,
        0.0,
    );
    let rough = Pose::from_array({
        let mut a = truth.to_array();
        a[0] += 0.2;
        a[3] += 0.1;
        a[4] -= 0.1;
        a
    });
    (truth, rough)
}

/// A sensor of the shared site sees a point within this range (m).
pub const SHARED_RANGE_M: f64 = 10.0;

/// The grid of [`large_site`] (same sensors, poses and rough poses), but every point is
/// observed by each sensor that sees it: within [`SHARED_RANGE_M`], in front and inside the
/// default field of view. Sensor `k` places `points` points in its own view at 2–8 m, as in
/// `large_site`; its neighbours that see a point observe it too (`samples` samples of 0.01 rad
/// noise each, the k-th samples of all sensors at a point taken at one instant), so most points
/// are seen by two or more sensors and a 3D fix can be formed there.
pub fn large_site_shared(sensors: usize, points: usize, samples: usize, seed: u64) -> Project {
    large_site_shared_distorted(sensors, points, samples, seed, &Distortion::None)
}

/// [`large_site_shared`] with every sensor's angles distorted by `distortion`.
pub fn large_site_shared_distorted(
    sensors: usize,
    points: usize,
    samples: usize,
    seed: u64,
    distortion: &Distortion,
) -> Project {
    let mut rng = Rng::new(seed);
    let mut project = Project {
        name: format!("synthetic shared site {sensors}x{points}x{samples}"),
        ..Project::default()
    };
    let poses: Vec<(Pose, Pose)> = (0..sensors).map(grid_pose).collect();
    let fov = Fov::default();
    for (k, (_, rough)) in poses.iter().enumerate() {
        project
            .sensors
            .push(Sensor::new(format!("S{k:03}"), *rough));
    }
    for (k, (truth, _)) in poses.iter().enumerate() {
        let r = truth.world_from_sensor_rotation();
        for p in 0..points {
            let dir =
                Aoa::from_deg(rng.range(-55.0, 55.0), rng.range(-40.0, 10.0)).direction_in_sensor();
            let q: Vector3<f64> = truth.position_m + r * (dir * rng.range(2.0, 8.0));
            let pid = format!("S{k:03}-P{p:02}");
            project.points.push(SurveyPoint {
                id: pid.clone(),
                point_in_world: q,
                surveyed: true,
                sigma_m: None,
                role: Default::default(),
            });
            for (j, (pose, _)) in poses.iter().enumerate() {
                let s = pose.point_in_sensor(&q);
                let seen = s.norm() <= SHARED_RANGE_M
                    && Aoa::from_point_in_sensor(&s).is_ok_and(|a| s.x > 0.0 && a.within(&fov));
                if !seen {
                    continue;
                }
                let Some((az, el)) = simulate_samples_distorted(
                    &mut rng, pose, &q, samples, 0.01, 0.01, &fov, distortion,
                ) else {
                    continue;
                };
                project.samples.push(SampleSeries::with_columns(
                    format!("S{j:03}"),
                    pid.clone(),
                    SampleColumns {
                        azimuth_rad: az,
                        elevation_rad: el,
                        time_s: Vec::new(),
                    },
                ));
            }
        }
    }
    project
}
