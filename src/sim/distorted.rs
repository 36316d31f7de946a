//! Distorted sites and meshes with a known truth: the thesis-like scenario seen by sensors
//! whose angles carry a systematic [`Distortion`], and the wall mesh of an internal calibration
//! (CONVENTIONS `mesh.csv`) measured through one.

use crate::correction::Distortion;
use crate::geometry::{Aoa, Fov, Pose};
use crate::model::{FixedParams, Project, SampleColumns, SampleSeries, Sensor, SurveyPoint};

use super::{Rng, simulate_samples_distorted, thesis_scenario};

/// A thesis-like distorted site (see [`distorted_site`]).
#[derive(Debug, Clone, PartialEq)]
pub struct DistortedSite {
    /// Sensors (1–4): the thesis's corner sensor, then the other three corners of the area.
    pub sensors: usize,
    /// Points of the thesis scenario (15, 7, 4 or 3).
    pub points: usize,
    /// Samples per (sensor, point).
    pub samples: usize,
    /// Angle noise σ (rad) per sample.
    pub noise_rad: f64,
    /// The sensors' distortion (true → measured), applied before the noise.
    pub distortion: Distortion,
    /// Parameters every sensor holds fixed (at the true value).
    pub fixed: FixedParams,
    /// Seed.
    pub seed: u64,
}

impl Default for DistortedSite {
    fn default() -> Self {
        Self {
            sensors: 1,
            points: 15,
            samples: 20,
            noise_rad: 0.01,
            distortion: Distortion::None,
            fixed: FixedParams::NONE,
            seed: 1,
        }
    }
}

/// The true poses of the distorted site's sensors: the thesis's corner sensor at (0, 0, 2.3) m
/// (pitch −20°, yaw towards the area's centre), then the corners (11, 5), (11, 0), (0, 5) of the
/// 11 × 5 m area, each looking at the centre with pitch −20° and a small roll.
pub fn distorted_site_poses(sensors: usize) -> Vec<Pose> {
    let centre: (f64, f64) = (5.5, 2.5);
    let corners: [(f64, f64, f64); 4] = [
        (0.0, 0.0, 0.0),
        (11.0, 5.0, 2.0),
        (11.0, 0.0, -1.5),
        (0.0, 5.0, 1.0),
    ];
    corners
        .iter()
        .take(sensors.clamp(1, 4))
        .map(|&(x, y, roll)| {
            let yaw = (centre.1 - y).atan2(centre.0 - x);
            Pose::from_deg([x, y, 2.3], yaw.to_degrees(), -20.0, roll)
        })
        .collect()
}

/// The distorted site as a project (rough poses: the true ones with yaw +2°, pitch −1.5°,
/// roll +1° and, where free, the position 0.1 m off in x) and its true poses.
pub fn distorted_site(config: &DistortedSite) -> (Project, Vec<Pose>) {
    let mut rng = Rng::new(config.seed);
    let scenario = thesis_scenario(config.points);
    let truth = distorted_site_poses(config.sensors);
    let mut project = Project {
        name: format!(
            "distorted site, {} sensors, {} points",
            truth.len(),
            scenario.points.len()
        ),
        ..Project::default()
    };
    for (i, q) in scenario.points.iter().enumerate() {
        project.points.push(SurveyPoint {
            id: format!("P{:02}", i + 1),
            point_in_world: *q,
            surveyed: true,
            sigma_m: None,
            role: Default::default(),
        });
    }
    let fov = Fov::default();
    for (k, pose) in truth.iter().enumerate() {
        let id = format!("S{}", k + 1);
        let mut rough = pose.to_array();
        rough[3] += 2f64.to_radians();
        rough[4] -= 1.5f64.to_radians();
        rough[5] += 1f64.to_radians();
        if config.fixed.position_free() {
            rough[0] += 0.1;
        }
        let mut sensor = Sensor::new(id.clone(), Pose::from_array(rough));
        sensor.fixed = config.fixed;
        project.sensors.push(sensor);
        for (i, q) in scenario.points.iter().enumerate() {
            let Some((az, el)) = simulate_samples_distorted(
                &mut rng,
                pose,
                q,
                config.samples,
                config.noise_rad,
                0.0,
                &fov,
                &config.distortion,
            ) else {
                continue;
            };
            project.samples.push(SampleSeries::with_columns(
                id.clone(),
                format!("P{:02}", i + 1),
                SampleColumns {
                    azimuth_rad: az,
                    elevation_rad: el,
                    time_s: Vec::new(),
                },
            ));
        }
    }
    (project, truth)
}

/// One row of a simulated `mesh.csv`: a true direction and one measured sample of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshSample {
    /// The surveyed (true) direction.
    pub truth: Aoa,
    /// What the sensor measured.
    pub measured: Aoa,
}

/// The wall mesh of an internal calibration (thesis 5.2.4): a grid of true directions over
/// `±half_width_rad[0]` (azimuth) × `±half_width_rad[1]` (elevation), `nodes[0] × nodes[1]`
/// nodes (at least 2 each), each measured `samples` times through `distortion` with Gaussian
/// noise `noise_rad` per angle.
pub fn simulate_mesh(
    distortion: &Distortion,
    half_width_rad: [f64; 2],
    nodes: [usize; 2],
    samples: usize,
    noise_rad: f64,
    seed: u64,
) -> Vec<MeshSample> {
    let mut rng = Rng::new(seed);
    let [na, ne] = [nodes[0].max(2), nodes[1].max(2)];
    let mut out = Vec::with_capacity(na * ne * samples);
    for j in 0..ne {
        let el = -half_width_rad[1] + 2.0 * half_width_rad[1] * j as f64 / (ne - 1) as f64;
        for i in 0..na {
            let az = -half_width_rad[0] + 2.0 * half_width_rad[0] * i as f64 / (na - 1) as f64;
            let truth = Aoa::new(az, el);
            let d = distortion.distort(truth);
            for _ in 0..samples {
                out.push(MeshSample {
                    truth,
                    measured: Aoa::new(
                        d.azimuth_rad + noise_rad * rng.normal(),
                        d.elevation_rad + noise_rad * rng.normal(),
                    ),
                });
            }
        }
    }
    out
}

/// The CONVENTIONS `mesh.csv` text of `rows` (degrees), with a `sensor` column when given.
pub fn mesh_csv(rows: &[MeshSample], sensor: Option<&str>) -> String {
    let mut out = String::from("azimuth_true,elevation_true,azimuth,elevation");
    if sensor.is_some() {
        out.push_str(",sensor");
    }
    out.push('\n');
    for r in rows {
        out.push_str(&format!(
            "{:.6},{:.6},{:.6},{:.6}",
            r.truth.azimuth_rad.to_degrees(),
            r.truth.elevation_rad.to_degrees(),
            r.measured.azimuth_rad.to_degrees(),
            r.measured.elevation_rad.to_degrees()
        ));
        if let Some(s) = sensor {
            out.push(',');
            out.push_str(s);
        }
        out.push('\n');
    }
    out
}
