//! The embedded example project: the thesis's external calibration experiment (ch. 5.2.5,
//! Table 5.3) rebuilt as a simulation, so a new user sees a realistic calibration at once.
//!
//! * Room about 10.4 × 4.7 m. Four sensors near the corners; their **true** poses are the
//!   thesis's "Algorithm" column of Table 5.3 (e.g. S1 at (0.42, 0.33, 1.98) m, yaw 26.2°,
//!   pitch −13.5°, roll 3.4°).
//! * **Rough** poses as an installer would type them: positions rounded and off by 0.1–0.35 m,
//!   yaw and pitch off by 10–18°, roll 0.
//! * 15 calibration points on a 5 × 3 grid (x = 1.2 … 9.2 m, y = 0.9 … 3.8 m) and 5 test
//!   points, all at the tag height 0.91 m; survey σ 5 mm.
//! * Samples: 90–110 per (sensor, point) for every point inside a sensor's ±65° × ±50° field of
//!   view, Gaussian noise 0.01 rad on each angle, 2 % gross outliers (uniform over the field of
//!   view), rounded to 0.001°.
//!
//! `boresight simulate example --seed 20100601 --out projects/thesis-external.ron` regenerates
//! the file exactly; a test checks that it does.

use nalgebra::Vector3;

use crate::geometry::{Aoa, Fov, Pose};
use crate::io::{IoError, parse_project};
use crate::model::{Project, Role, SampleSeries, Sensor, SurveyPoint};

use super::{Rng, simulate_samples};

/// The seed the shipped example was generated with.
pub const EXAMPLE_SEED: u64 = 20_100_601;

/// The shipped example project (`projects/thesis-external.ron`), embedded in the binary.
pub const EXAMPLE_PROJECT_RON: &str = include_str!("../../projects/thesis-external.ron");

/// The embedded example, parsed.
pub fn example_project() -> Result<Project, IoError> {
    parse_project(
        std::path::Path::new("projects/thesis-external.ron"),
        EXAMPLE_PROJECT_RON,
    )
}

/// The true poses (Table 5.3, "Algorithm") and the rough poses an installer typed.
fn sensor_table() -> [(&'static str, Pose, Pose); 4] {
    [
        (
            "S1",
            Pose::from_deg([0.42, 0.33, 1.98], 26.2, -13.5, 3.4),
            Pose::from_deg([0.5, 0.5, 2.3], 40.0, -25.0, 0.0),
        ),
        (
            "S2",
            Pose::from_deg([0.34, 4.40, 2.26], -25.7, -20.3, -1.9),
            Pose::from_deg([0.5, 4.2, 2.3], -40.0, -10.0, 0.0),
        ),
        (
            "S3",
            Pose::from_deg([10.19, 0.73, 2.43], 158.1, -18.1, 0.8),
            Pose::from_deg([10.0, 0.5, 2.3], 145.0, -30.0, 0.0),
        ),
        (
            "S4",
            Pose::from_deg([10.43, 4.73, 2.17], -153.0, -13.8, 0.1),
            Pose::from_deg([10.2, 4.5, 2.5], -135.0, -25.0, 0.0),
        ),
    ]
}

/// The true poses of the example's sensors, by id (for tests and documentation).
pub fn example_true_poses() -> Vec<(String, Pose)> {
    sensor_table()
        .iter()
        .map(|(id, truth, _)| (id.to_string(), *truth))
        .collect()
}

/// Rounds to `decimals` places (dividing, so 5.108 stays the double nearest 5.108).
fn round_to(v: f64, decimals: i32) -> f64 {
    let scale = 10f64.powi(decimals);
    (v * scale).round() / scale
}

/// Generates the example project from `seed` (see the module docs).
pub fn generate_example_project(seed: u64) -> Project {
    let mut rng = Rng::new(seed);
    let fov = Fov::default();
    let mut points = Vec::new();
    let xs = [1.2, 3.2, 5.2, 7.2, 9.2];
    let ys = [0.9, 2.35, 3.8];
    for (i, &x) in xs.iter().enumerate() {
        for (j, &y) in ys.iter().enumerate() {
            points.push(SurveyPoint {
                id: format!("P{:02}", i * ys.len() + j + 1),
                point_in_world: Vector3::new(x, y, 0.91),
                surveyed: true,
                sigma_m: Some(0.005),
                role: Role::Calibration,
            });
        }
    }
    for (k, (x, y)) in [(2.2, 1.6), (4.2, 3.1), (5.2, 1.6), (6.2, 3.1), (8.2, 1.6)]
        .iter()
        .enumerate()
    {
        points.push(SurveyPoint {
            id: format!("T{}", k + 1),
            point_in_world: Vector3::new(*x, *y, 0.91),
            surveyed: true,
            sigma_m: Some(0.005),
            role: Role::Test,
        });
    }
    let mut sensors = Vec::new();
    let mut samples = Vec::new();
    for (id, truth, rough) in sensor_table() {
        let mut sensor = Sensor::new(id, rough);
        sensor.label = Some(format!(
            "{} corner",
            match id {
                "S1" => "south-west",
                "S2" => "north-west",
                "S3" => "south-east",
                _ => "north-east",
            }
        ));
        sensors.push(sensor);
        for p in &points {
            let s = truth.point_in_sensor(&p.point_in_world);
            let in_view = Aoa::from_point_in_sensor(&s)
                .map(|a| s.x > 0.0 && a.within(&fov))
                .unwrap_or(false);
            if !in_view {
                continue;
            }
            let n = 90 + (rng.next_u64() % 21) as usize;
            let Some((az, el)) =
                simulate_samples(&mut rng, &truth, &p.point_in_world, n, 0.01, 0.02, &fov)
            else {
                continue;
            };
            let mut series = SampleSeries::new(id, p.id.clone());
            for (a, e) in az.iter().zip(&el) {
                let a_deg = round_to(a.to_degrees(), 3);
                let e_deg = round_to(e.to_degrees(), 3);
                series.push(a_deg.to_radians(), e_deg.to_radians(), None);
            }
            samples.push(series);
        }
    }
    Project {
        name: "Thesis external experiment (simulated)".into(),
        sensors,
        points,
        samples,
        tdoa: Vec::new(),
        settings: Default::default(),
        correction_maps: Vec::new(),
    }
}
