//! Automatic initialisation as a user meets it (issue 10): sensors.csv with empty pose cells
//! (CONVENTIONS "Unknown values"), rough poses that fail or land in a wrong minimum, the
//! report's `initialised` and `initialisation`, ambiguity, and the bad-input cases (exit 1
//! with the reason, never a pose presented as good). The convergence study's cells are
//! checked on the thesis scenario; the real BLE data (positions fixed) must give the same
//! pose from no orientation as from the typed nominal one.
#![allow(clippy::unwrap_used)] // test helpers fail loudly

mod common;

use boresight::geometry::{Aoa, Pose};
use boresight::io::{SitePaths, import_site, load_project, save_project, write_site_csv};
use boresight::model::{FixedParams, Project, RoughKnown, Sensor};
use boresight::sim::{
    ConvergenceConfig, StartOffset, example_project, example_true_poses, run_convergence,
};
use boresight::solve::{
    Degeneracy, InitReason, Observation, SiteCalibration, SiteData, SolverSettings, Status,
    Termination, solve_flexible, solve_flexible_auto,
};
use common::TempDir;
use common::cli::boresight;
use nalgebra::Vector3;
use serde_json::Value;

/// The angle between two poses' rotations (deg) and their distance (m).
fn pose_gap(a: &Pose, b: &Pose) -> (f64, f64) {
    let r = a.world_from_sensor_rotation().transpose() * b.world_from_sensor_rotation();
    (
        boresight::geometry::log_so3(&r).norm().to_degrees(),
        (a.position_m - b.position_m).norm(),
    )
}

/// The example's CSV files with every pose cell of `blank` sensors emptied.
fn example_csv_with_blank_sensors(dir: &TempDir, blank: &[&str]) -> (String, String, String) {
    let project = example_project().unwrap();
    write_site_csv(&project, &dir.0).unwrap();
    let sensors_path = dir.path("sensors.csv");
    let text = std::fs::read_to_string(&sensors_path).unwrap();
    let edited: Vec<String> = text
        .lines()
        .map(|line| {
            let id = line.split(',').next().unwrap();
            if blank.contains(&id) {
                format!("{id},,,,,,")
            } else {
                line.to_string()
            }
        })
        .collect();
    std::fs::write(&sensors_path, edited.join("\n") + "\n").unwrap();
    (
        dir.path_arg("points.csv"),
        dir.path_arg("sensors.csv"),
        dir.path_arg("aoa.csv"),
    )
}

#[test]
fn sensors_with_empty_pose_cells_are_initialised_and_solved_like_typed_ones() {
    let dir = TempDir::new("auto-empty");
    let (points, sensors, aoa) = example_csv_with_blank_sensors(&dir, &["S1", "S3"]);
    let out = boresight(&[
        "calibrate",
        "--points",
        &points,
        "--sensors",
        &sensors,
        "--aoa",
        &aoa,
        "--json",
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: Value = serde_json::from_slice(&out.stdout).unwrap();
    // The same sensors solved from their typed rough poses (the example project).
    let typed = SiteCalibration::run(&example_project().unwrap());
    for (sensor, reference) in json["sensors"]
        .as_array()
        .unwrap()
        .iter()
        .zip(&typed.sensors)
    {
        let id = sensor["id"].as_str().unwrap();
        let blank = id == "S1" || id == "S3";
        assert_eq!(sensor["status"], "ok", "{id}");
        assert_eq!(
            sensor["initialised"],
            if blank { "automatic" } else { "rough" },
            "{id}"
        );
        let p = &sensor["pose"];
        let pose = Pose::from_deg(
            [
                p["x"].as_f64().unwrap(),
                p["y"].as_f64().unwrap(),
                p["z"].as_f64().unwrap(),
            ],
            p["yaw_deg"].as_f64().unwrap(),
            p["pitch_deg"].as_f64().unwrap(),
            p["roll_deg"].as_f64().unwrap(),
        );
        let (angle_deg, dist_m) = pose_gap(&pose, &reference.report.pose);
        assert!(
            angle_deg < 0.01 && dist_m < 1e-3,
            "{id}: {angle_deg}° {dist_m} m"
        );
        if blank {
            let init = &sensor["initialisation"];
            assert_eq!(init["reason"], "no_rough_pose");
            assert_eq!(init["used"], true);
            assert_eq!(init["rotation_only"], false);
            assert!(init["hypotheses"].as_u64().unwrap() >= 1);
            let (inliers, usable) = (
                init["inliers"].as_u64().unwrap(),
                init["usable_points"].as_u64().unwrap(),
            );
            assert!(inliers >= init["needed_inliers"].as_u64().unwrap() && inliers <= usable);
            assert_eq!(sensor["rough_pose_unknown"], "position orientation");
        } else {
            assert!(
                sensor["initialisation"].is_null(),
                "{id}: {}",
                sensor["initialisation"]
            );
        }
    }
    let table = boresight(&[
        "calibrate",
        "--points",
        &points,
        "--sensors",
        &sensors,
        "--aoa",
        &aoa,
    ]);
    let text = String::from_utf8_lossy(&table.stdout);
    assert!(text.contains("S1: initialised: automatic"), "{text}");
}

#[test]
fn unknown_parts_survive_the_project_file_and_the_csv_export() {
    let dir = TempDir::new("auto-file");
    let (points, sensors, aoa) = example_csv_with_blank_sensors(&dir, &["S2"]);
    let project_path = dir.path_arg("p.ron");
    let out = boresight(&[
        "import",
        "--points",
        &points,
        "--sensors",
        &sensors,
        "--aoa",
        &aoa,
        "--out",
        &project_path,
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let project = load_project(dir.path("p.ron").as_path()).unwrap();
    let s2 = project.sensors.iter().find(|s| s.id == "S2").unwrap();
    assert_eq!(s2.rough_known, RoughKnown::NONE);
    assert!(
        std::fs::read_to_string(dir.path("p.ron"))
            .unwrap()
            .contains("unknown: \"position orientation\"")
    );
    save_project(dir.path("q.ron").as_path(), &project).unwrap();
    assert_eq!(load_project(dir.path("q.ron").as_path()).unwrap(), project);
    let csv_dir = TempDir::new("auto-file-csv");
    write_site_csv(&project, &csv_dir.0).unwrap();
    let text = std::fs::read_to_string(csv_dir.path("sensors.csv")).unwrap();
    assert!(text.lines().any(|l| l == "S2,,,,,,"), "{text}");
}

#[test]
fn half_a_group_or_a_fixed_empty_value_is_an_error_at_its_cell() {
    let dir = TempDir::new("auto-bad");
    let points = dir.file_arg("points.csv", "point,x,y,z\nP1,1,1,1\nP2,2,1,1\nP3,1,2,1\n");
    let aoa = dir.file_arg("aoa.csv", "sensor,point,azimuth,elevation\nS1,P1,1,1\n");
    let half = dir.file_arg("half.csv", "sensor,x,y,z,yaw,pitch,roll\nS1,0,,0,,,\n");
    let out = boresight(&[
        "calibrate",
        "--points",
        &points,
        "--sensors",
        &half,
        "--aoa",
        &aoa,
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("half.csv:2:6") && err.contains("'y' is empty but"),
        "{err}"
    );
    let fixed = dir.file_arg(
        "fixed.csv",
        "sensor,x,y,z,yaw,pitch,roll,fixed\nS1,0,0,0,,,,roll\n",
    );
    let out = boresight(&[
        "calibrate",
        "--points",
        &points,
        "--sensors",
        &fixed,
        "--aoa",
        &aoa,
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("fixed.csv:2:") && err.contains("roll at its given value, but it is empty"),
        "{err}"
    );
}

/// Observations of `points` seen exactly from `truth`.
fn exact_observations(truth: &Pose, points: &[Vector3<f64>]) -> Vec<Observation> {
    points
        .iter()
        .enumerate()
        .map(|(i, q)| {
            let aoa = Aoa::from_point_in_sensor(&truth.point_in_sensor(q)).unwrap();
            Observation::new(format!("P{i}"), *q, aoa).unwrap()
        })
        .collect()
}

fn unknown_sensor() -> Sensor {
    let mut s = Sensor::new("S", Pose::from_array([0.0; 6]));
    s.rough_known = RoughKnown::NONE;
    s
}

#[test]
fn too_few_or_collinear_points_or_no_consensus_are_reported_never_ok() {
    let truth = Pose::from_deg([0.0, 0.0, 2.0], 10.0, -15.0, 0.0);
    let settings = SolverSettings::default();
    let sensor = unknown_sensor();
    let two = exact_observations(
        &truth,
        &[Vector3::new(4.0, 1.0, 1.0), Vector3::new(5.0, -1.0, 0.5)],
    );
    let r = solve_flexible_auto(&sensor, &two, &settings);
    assert_eq!(r.status(), Status::TooFewPoints);
    assert!(matches!(
        r.termination,
        Termination::TooFewPoints { needed: 3, have: 2 }
    ));
    assert_eq!(r.initialised(), "rough");
    assert!(r.initialisation.as_ref().unwrap().failure.is_some());

    let line: Vec<_> = (0..5)
        .map(|i| Vector3::new(3.0 + i as f64, 1.0 + 0.5 * i as f64, 1.0))
        .collect();
    let r = solve_flexible_auto(&sensor, &exact_observations(&truth, &line), &settings);
    assert_eq!(r.status(), Status::IllConditioned);
    assert_eq!(
        r.termination,
        Termination::DegenerateGeometry(Degeneracy::CollinearPoints)
    );

    // Bearings that no single pose explains: each point measured from a different pose.
    let mut rng = boresight::sim::Rng::new(5);
    let scattered: Vec<Observation> = (0..12)
        .map(|i| {
            let q = Vector3::new(
                rng.range(2.0, 8.0),
                rng.range(-3.0, 3.0),
                rng.range(0.0, 2.0),
            );
            let aoa = Aoa::from_deg(rng.range(-60.0, 60.0), rng.range(-40.0, 40.0));
            Observation::new(format!("P{i}"), q, aoa).unwrap()
        })
        .collect();
    let r = solve_flexible_auto(&sensor, &scattered, &settings);
    assert_ne!(
        r.status(),
        Status::Ok,
        "{:?} {} rms {}",
        r.termination,
        r.initialisation.as_ref().unwrap().summary(),
        r.rms_rad().to_degrees()
    );
    assert!(
        matches!(r.termination, Termination::NoConsensus { .. }),
        "{:?}",
        r.termination
    );
    assert!(
        r.termination
            .explain()
            .contains("no pose explains enough points")
    );
}

#[test]
fn the_command_line_exits_1_with_the_reason_when_it_cannot_initialise() {
    let dir = TempDir::new("auto-exit");
    let points = dir.file_arg("points.csv", "point,x,y,z\nP1,4,1,1\nP2,5,-1,0.5\n");
    let sensors = dir.file_arg("sensors.csv", "sensor,x,y,z,yaw,pitch,roll\nS1,,,,,,\n");
    let aoa = dir.file_arg(
        "aoa.csv",
        "sensor,point,azimuth,elevation\nS1,P1,10,-5\nS1,P2,-8,-9\n",
    );
    let out = boresight(&[
        "calibrate",
        "--points",
        &points,
        "--sensors",
        &sensors,
        "--aoa",
        &aoa,
    ]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("S1: too_few_points"), "{err}");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("too_few_points"), "{text}");
}

#[test]
fn a_rough_pose_turned_round_is_replaced_by_the_automatic_one_with_both_costs() {
    let mut project: Project = example_project().unwrap();
    let truth: Vec<(String, Pose)> = example_true_poses();
    let reference = SiteCalibration::run(&project);
    // S2's installer typed the yaw 180° off (a mirrored plan).
    let i = project.sensors.iter().position(|s| s.id == "S2").unwrap();
    project.sensors[i].rough_pose.yaw_rad += std::f64::consts::PI;
    let data = SiteData::aggregate(&project);
    let obs = &data.sensors[i].observations;
    let from_rough = solve_flexible(
        &project.sensors[i].rough_pose,
        FixedParams::NONE,
        obs,
        &project.settings,
    );
    assert_ne!(
        from_rough.status(),
        Status::Ok,
        "the test needs a rough pose that fails alone"
    );
    let r = solve_flexible_auto(&project.sensors[i], obs, &project.settings);
    assert_eq!(r.status(), Status::Ok, "{}", r.termination.explain());
    assert_eq!(r.initialised(), "automatic");
    let init = r.initialisation.as_ref().unwrap();
    assert_eq!(init.reason, InitReason::RoughPoseFailed);
    assert!(init.rough.is_some() && init.automatic.is_some());
    let (angle_deg, dist_m) = pose_gap(&r.pose, &reference.sensors[i].report.pose);
    assert!(angle_deg < 0.01 && dist_m < 1e-3, "{angle_deg}° {dist_m} m");
    let (angle_deg, dist_m) = pose_gap(&r.pose, &truth[i].1);
    assert!(
        angle_deg < 2.0 && dist_m < 0.2,
        "truth: {angle_deg}° {dist_m} m"
    );
}

#[test]
fn three_points_with_several_exact_poses_are_ambiguous_not_ok() {
    // A triple whose P3P has several solutions in front of the sensor: searched over seeded
    // random layouts; the first found is used (the search is deterministic).
    let mut rng = boresight::sim::Rng::new(17);
    let sensor = unknown_sensor();
    let settings = SolverSettings::default();
    for _ in 0..200 {
        let truth = Pose::from_deg(
            [0.0, 0.0, 2.0],
            rng.range(-30.0, 30.0),
            rng.range(-20.0, 0.0),
            0.0,
        );
        let points: Vec<Vector3<f64>> = (0..3)
            .map(|_| {
                let dir_in_sensor = Aoa::from_deg(rng.range(-50.0, 50.0), rng.range(-35.0, 35.0))
                    .direction_in_sensor();
                truth.world_from_sensor()
                    * nalgebra::Point3::from(dir_in_sensor * rng.range(3.0, 8.0))
            })
            .map(|p| p.coords)
            .collect();
        let r = solve_flexible_auto(&sensor, &exact_observations(&truth, &points), &settings);
        if let Termination::DegenerateGeometry(Degeneracy::AmbiguousPose { poses, costs }) =
            &r.termination
        {
            assert_eq!(r.status(), Status::IllConditioned);
            assert!(poses.len() >= 2 && poses.len() == costs.len());
            // The true pose is one of the candidates.
            let found = poses.iter().any(|p| {
                let (a, d) = pose_gap(&Pose::from_array(*p), &truth);
                a < 1e-3 && d < 1e-4
            });
            assert!(found, "{poses:?}");
            assert!(
                r.termination
                    .explain()
                    .contains("poses explain the points about equally well")
            );
            assert_eq!(
                r.initialisation.as_ref().unwrap().rivals.len(),
                poses.len() - 1
            );
            return;
        }
    }
    panic!("no ambiguous triple in 200 layouts");
}

#[test]
fn every_convergence_cell_reaches_the_right_pose_with_the_automatic_initialisation() {
    let config = ConvergenceConfig {
        runs: 60,
        ..ConvergenceConfig::default()
    };
    let rows = run_convergence(&config);
    assert_eq!(rows.len(), 6);
    assert!(rows.last().unwrap().offset.is_none());
    for row in &rows {
        assert_eq!(
            row.automatic.right, config.runs,
            "{:?}: {:?}",
            row.offset, row.automatic
        );
    }
    // The rough starts alone do fail far off (so the study measures something).
    let far = rows
        .iter()
        .find(|r| {
            r.offset
                == Some(StartOffset {
                    offset_m: 3.0,
                    offset_deg: 180.0,
                })
        })
        .unwrap();
    assert!(
        far.rough_only.right < config.runs * 3 / 4,
        "{:?}",
        far.rough_only
    );
}

#[test]
fn real_data_without_orientations_gives_the_typed_poses_result() {
    let dir = common::real_data_dir();
    let tmp = TempDir::new("auto-real");
    let nominal = std::fs::read_to_string(dir.join("sensors-nominal.csv")).unwrap();
    // Positions kept, orientations emptied.
    let blank: Vec<String> = nominal
        .lines()
        .map(|l| {
            if l.starts_with('#') || l.starts_with("sensor") {
                l.to_string()
            } else {
                let cells: Vec<&str> = l.split(',').collect();
                format!("{},{},{},{},,,", cells[0], cells[1], cells[2], cells[3])
            }
        })
        .collect();
    let sensors_blank = tmp.file("sensors.csv", &(blank.join("\n") + "\n"));
    for name in ["uc1-run1", "uc2-run2"] {
        let solve = |sensors: std::path::PathBuf| {
            let paths = SitePaths {
                points: dir.join(format!("{name}-points.csv")),
                sensors,
                aoa: dir.join(format!("{name}-aoa.csv")),
                visits: Some(dir.join(format!("{name}-visits.csv"))),
            };
            let mut project = import_site(&paths, name).unwrap().project;
            for s in &mut project.sensors {
                s.fixed = FixedParams::POSITION;
            }
            SiteCalibration::run(&project)
        };
        let typed = solve(dir.join("sensors-nominal.csv"));
        let auto = solve(sensors_blank.clone());
        for (t, a) in typed.sensors.iter().zip(&auto.sensors) {
            assert_eq!(a.report.status(), Status::Ok, "{name} {}", a.sensor);
            assert_eq!(a.report.initialised(), "automatic");
            assert!(a.report.initialisation.as_ref().unwrap().rotation_only);
            let (angle_deg, dist_m) = pose_gap(&t.report.pose, &a.report.pose);
            // Same minimum: the difference is the solver's stopping rule (1 % of σ, which is
            // several degrees on this data), far below the σ of the pose.
            let sigma_deg = t.report.sigma()[3..]
                .iter()
                .fold(0.0f64, |m, s| m.max(s.to_degrees()));
            assert!(
                dist_m == 0.0 && angle_deg < 0.05 * sigma_deg,
                "{name} {}: {angle_deg}° (σ {sigma_deg}°)",
                a.sensor
            );
        }
    }
}
