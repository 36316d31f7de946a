//! The thesis's correction map (ch. 5.2.4) end to end: a wall mesh measured through a known
//! distortion (CONVENTIONS "mesh.csv", degrees) is read, triangulated and applied to the raw
//! samples (CONVENTIONS frames and image plane) before aggregation.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use boresight::correction::{Distortion, MeshMap};
use boresight::geometry::{Aoa, Pose};
use boresight::io::{load_project, read_mesh, save_project};
use boresight::model::{Project, SampleSeries, Sensor, SurveyPoint};
use boresight::sim::{Crlb, Rng, mesh_csv as sim_mesh_csv, simulate_mesh, thesis_scenario};
use boresight::solve::{CorrectionUse, SiteCalibration, SiteData, Status};
use common::TempDir;

const RADIAL: Distortion = Distortion::Radial { k1: 0.05, k2: 0.0 };

/// mesh.csv text (degrees) of a grid of true directions seen through `d` (the simulator's
/// `simulate mesh`), `samples` noisy samples per node.
fn mesh_csv(
    d: Distortion,
    half_deg: [f64; 2],
    step_deg: f64,
    samples: usize,
    noise_deg: f64,
    rng: &mut Rng,
) -> String {
    let nodes = half_deg.map(|h| (2.0 * h / step_deg).round() as usize + 1);
    let rows = simulate_mesh(
        &d,
        half_deg.map(f64::to_radians),
        nodes,
        samples,
        noise_deg.to_radians(),
        rng.next_u64(),
    );
    sim_mesh_csv(&rows, None)
}

fn one_sensor_project(
    pose: &Pose,
    points: &[nalgebra::Vector3<f64>],
    d: Distortion,
    noise_rad: f64,
    samples: usize,
    rng: &mut Rng,
) -> Project {
    let mut sensor = Sensor::new("S1", *pose);
    // A rough pose a few degrees and decimetres off, as an installer would type it.
    sensor.rough_pose = Pose::new(
        pose.position_m + nalgebra::Vector3::new(0.2, -0.15, 0.1),
        pose.yaw_rad + 0.05,
        pose.pitch_rad - 0.04,
        pose.roll_rad + 0.03,
    );
    let mut project = Project {
        name: "distorted".into(),
        sensors: vec![sensor],
        ..Default::default()
    };
    for (k, q) in points.iter().enumerate() {
        let id = format!("P{k:02}");
        project.points.push(SurveyPoint {
            id: id.clone(),
            point_in_world: *q,
            surveyed: true,
            sigma_m: None,
            role: Default::default(),
        });
        let truth = Aoa::from_point_in_sensor(&pose.point_in_sensor(q)).unwrap();
        let m = d.distort(truth);
        let mut series = SampleSeries::new("S1", id);
        for _ in 0..samples {
            series.push(
                m.azimuth_rad + noise_rad * rng.normal(),
                m.elevation_rad + noise_rad * rng.normal(),
                None,
            );
        }
        project.samples.push(series);
    }
    project
}

fn with_map(project: &Project, dir: &TempDir, csv: &str) -> Project {
    let path = dir.file("mesh.csv", csv);
    read_mesh(&path, "antenna", project)
        .unwrap()
        .applied_to(project)
}

#[test]
fn the_map_removes_a_known_distortion_to_the_level_of_the_mesh_noise() {
    let dir = TempDir::new("mesh-noise");
    let mut rng = Rng::new(11);
    let (samples, noise_deg) = (16, 0.2);
    let csv = mesh_csv(RADIAL, [60.0, 45.0], 5.0, samples, noise_deg, &mut rng);
    let project = with_map(&Project::default(), &dir, &csv);
    let map = MeshMap::build(&project.correction_maps[0]).unwrap();
    // Each node's measured direction is a median of 16 samples: σ ≈ 1.25 · 0.2° / 4.
    let node_sigma_deg = 1.2533 * noise_deg / (samples as f64).sqrt();
    let (mut raw, mut corrected) = (Vec::new(), Vec::new());
    for _ in 0..2000 {
        let t = Aoa::from_deg(rng.range(-55.0, 55.0), rng.range(-40.0, 40.0));
        let m = RADIAL.distort(t);
        let c = map.correct(m.azimuth_rad, m.elevation_rad);
        assert!(!c.extrapolated);
        raw.push(
            (m.azimuth_rad - t.azimuth_rad)
                .to_degrees()
                .hypot((m.elevation_rad - t.elevation_rad).to_degrees()),
        );
        corrected.push(
            (c.azimuth_rad - t.azimuth_rad)
                .to_degrees()
                .hypot((c.elevation_rad - t.elevation_rad).to_degrees()),
        );
    }
    let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    println!(
        "raw {:.3}°, corrected {:.4}°, node σ {:.4}° per angle",
        rms(&raw),
        rms(&corrected),
        node_sigma_deg
    );
    assert!(rms(&raw) > 1.0, "the distortion is large: {}", rms(&raw));
    // Interpolating between three nodes averages their noise: the corrected error is at or
    // below the nodes' own noise (two angles: √2 · σ), not at the distortion's level.
    assert!(
        rms(&corrected) < 1.5 * std::f64::consts::SQRT_2 * node_sigma_deg,
        "{}",
        rms(&corrected)
    );
}

/// How a run is corrected.
#[derive(Debug, Clone, Copy)]
enum Fix {
    /// A fresh noisy mesh map of this distortion.
    Map(Distortion),
    /// No correction.
    None,
    /// The in-situ correction (k1, per sensor).
    InSitu,
}

/// p95 of position and orientation errors over `runs` seeded runs, and for in-situ the mean
/// held-out angle error with / without it and how often it was used.
fn pose_errors(truth: Distortion, fix: Fix, runs: usize) -> (f64, f64, [f64; 2], usize) {
    let dir = TempDir::new(
        &format!("mesh-crlb-{fix:?}").replace([' ', '{', '}', ':', ',', '.', '(', ')', '-'], ""),
    );
    let scenario = thesis_scenario(15);
    let (noise_rad, samples) = (1f64.to_radians(), 30);
    let mut rng = Rng::new(2024);
    let (mut dp, mut dr) = (Vec::new(), Vec::new());
    let (mut loo, mut used) = ([0.0; 2], 0);
    for _ in 0..runs {
        let mut project = one_sensor_project(
            &scenario.true_pose,
            &scenario.points,
            truth,
            noise_rad,
            samples,
            &mut rng,
        );
        if let Fix::Map(m) = fix {
            let csv = mesh_csv(m, [60.0, 45.0], 5.0, 16, 0.2, &mut rng);
            project = with_map(&project, &dir, &csv);
        }
        let data = SiteData::aggregate(&project);
        let mut cal = SiteCalibration::from_data(&project, &data);
        if let Fix::InSitu = fix {
            project.settings.in_situ = boresight::model::InSitu::PerSensor;
            let groups = boresight::solve::in_situ::calibrate_in_situ(&project, &data, &mut cal, 1);
            let r = groups[0].outcome.as_ref().unwrap();
            loo[0] += r.loo_with_deg().unwrap() / runs as f64;
            loo[1] += r.loo_without_deg().unwrap() / runs as f64;
            used += usize::from(r.used);
        }
        let r = &cal.sensors[0].report;
        assert_eq!(r.status(), Status::Ok);
        dp.push((r.pose.position_m - scenario.true_pose.position_m).norm());
        let rel = r.pose.world_from_sensor_rotation().transpose()
            * scenario.true_pose.world_from_sensor_rotation();
        dr.push(boresight::geometry::log_so3(&rel).norm());
    }
    let p95 = |v: &mut Vec<f64>| boresight::stats::quantile(v, 0.95).unwrap();
    (p95(&mut dp), p95(&mut dr), loo, used)
}

#[test]
fn pose_errors_with_the_map_sit_on_the_bound_and_without_it_or_with_the_wrong_one_do_not() {
    let scenario = thesis_scenario(15);
    let bound = Crlb::new(&scenario.true_pose, &scenario.points, 1f64.to_radians(), 30).unwrap();
    let (bp, br) = (bound.position_p95_m(), bound.orientation_p95_rad());
    let runs = 120;
    let (mp, mr, _, _) = pose_errors(RADIAL, Fix::Map(RADIAL), runs);
    let (np, nr, _, _) = pose_errors(RADIAL, Fix::None, runs);
    let (wp, wr, _, _) = pose_errors(
        RADIAL,
        Fix::Map(Distortion::Radial { k1: -0.05, k2: 0.0 }),
        runs,
    );
    let (ip, ir, loo, used) = pose_errors(RADIAL, Fix::InSitu, runs);
    println!(
        "p95 / bound: mesh {:.2} {:.2}, none {:.2} {:.2}, wrong map {:.2} {:.2}, in-situ {:.2} {:.2} (used {used}/{runs}, held-out {:.3}° with / {:.3}° without)",
        mp / bp,
        mr / br,
        np / bp,
        nr / br,
        wp / bp,
        wr / br,
        ip / bp,
        ir / br,
        loo[0],
        loo[1]
    );
    // In-situ is never worse than none on held-out points: where it would be, it is off.
    assert!(loo[0] <= loo[1], "{loo:?}");
    // With the right map: the undistorted problem's bound (Monte Carlo p95 of 120 runs scatters
    // by about ±15 %; Huber aggregation costs 5 % of variance).
    assert!(mp / bp < 1.3 && mr / br < 1.3, "{} {}", mp / bp, mr / br);
    assert!(mp / bp > 0.7 && mr / br > 0.7, "{} {}", mp / bp, mr / br);
    // Without, or with a map of another antenna: the distortion's bias dominates.
    assert!(np / bp > 2.0 || nr / br > 2.0, "{} {}", np / bp, nr / br);
    assert!(wp / bp > 2.0 || wr / br > 2.0, "{} {}", wp / bp, wr / br);
}

#[test]
fn samples_outside_the_mesh_are_counted_and_named() {
    // The thesis's mesh covered about 85° × 45°; the scenario's points reach further out.
    let dir = TempDir::new("mesh-outside");
    let mut rng = Rng::new(5);
    let scenario = thesis_scenario(15);
    let project = one_sensor_project(
        &scenario.true_pose,
        &scenario.points,
        RADIAL,
        0.5f64.to_radians(),
        20,
        &mut rng,
    );
    let project = with_map(
        &project,
        &dir,
        &mesh_csv(RADIAL, [42.5, 22.5], 5.0, 4, 0.1, &mut rng),
    );
    let data = SiteData::aggregate(&project);
    let CorrectionUse::Mesh {
        samples,
        extrapolated,
        extrapolated_points,
        ..
    } = &data.sensors[0].correction
    else {
        panic!("not corrected: {:?}", data.sensors[0].correction)
    };
    assert_eq!(*samples, 15 * 20);
    assert!(*extrapolated > 0 && *extrapolated < *samples);
    let counted: usize = extrapolated_points.iter().map(|(_, n)| n).sum();
    assert_eq!(counted, *extrapolated);
    // Each named point is indeed outside the mesh's measured hull.
    let map = MeshMap::build(&project.correction_maps[0]).unwrap();
    for (p, _) in extrapolated_points {
        let series = project.samples.iter().find(|s| &s.point == p).unwrap();
        assert!(
            series
                .azimuth_rad()
                .iter()
                .zip(series.elevation_rad())
                .any(|(&a, &e)| !map.covers(a, e)),
            "{p} is named but none of its samples is outside the mesh"
        );
    }
    // Corrections off: raw angles, nothing counted.
    let mut off = project.clone();
    off.settings.apply_corrections = false;
    assert_eq!(
        SiteData::aggregate(&off).sensors[0].correction,
        CorrectionUse::None
    );
}

#[test]
fn maps_are_saved_in_the_project_and_a_missing_map_is_a_validation_error() {
    let dir = TempDir::new("mesh-project");
    let mut rng = Rng::new(3);
    let scenario = thesis_scenario(7);
    let project = one_sensor_project(
        &scenario.true_pose,
        &scenario.points,
        RADIAL,
        0.01,
        5,
        &mut rng,
    );
    let project = with_map(
        &project,
        &dir,
        &mesh_csv(RADIAL, [60.0, 45.0], 15.0, 3, 0.1, &mut rng),
    );
    assert_eq!(project.sensors[0].correction.as_deref(), Some("antenna"));
    let path = dir.path("p.ron");
    save_project(&path, &project).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(
        text.contains("correction_maps:") && text.contains("correction: Some(\"antenna\")"),
        "{text:.2000}"
    );
    let back = load_project(&path).unwrap();
    assert_eq!(back.correction_maps.len(), 1);
    assert_eq!(
        back.correction_maps[0].nodes.len(),
        project.correction_maps[0].nodes.len()
    );
    for (a, b) in back.correction_maps[0]
        .nodes
        .iter()
        .zip(&project.correction_maps[0].nodes)
    {
        for k in 0..2 {
            assert!((a.measured_rad[k] - b.measured_rad[k]).abs() < 1e-15);
            assert!((a.true_rad[k] - b.true_rad[k]).abs() < 1e-15);
        }
    }
    // The same solve after the round trip.
    let r0 = SiteCalibration::run(&project).sensors[0].report.pose;
    let r1 = SiteCalibration::run(&back).sensors[0].report.pose;
    assert!((r0.position_m - r1.position_m).norm() < 1e-9);
    // A sensor naming a map the project does not have.
    let mut bad = project.clone();
    bad.sensors[0].correction = Some("other antenna".into());
    let e = bad.validate().unwrap_err().to_string();
    assert!(e.contains("other antenna") && e.contains("S1"), "{e}");
    let text = text.replace(
        "correction: Some(\"antenna\")",
        "correction: Some(\"missing\")",
    );
    let p2 = dir.file("bad.ron", &text);
    let e = load_project(&p2).unwrap_err().to_string();
    assert!(e.contains("bad.ron:") && e.contains("missing"), "{e}");
}

#[test]
fn bad_meshes_are_refused_with_file_line_and_why() {
    let dir = TempDir::new("mesh-bad");
    let mut project = Project::default();
    project.sensors.push(Sensor::new(
        "S1",
        Pose::from_deg([0.0, 0.0, 2.0], 0.0, 0.0, 0.0),
    ));
    let header = "azimuth_true,elevation_true,azimuth,elevation\n";
    let cases: [(&str, String, &[&str]); 6] = [
        (
            "few",
            format!("{header}0,0,0.1,0\n10,0,10.2,0\n"),
            &["at least 3 nodes"],
        ),
        (
            "collinear",
            format!("{header}0,0,0,0\n10,10,10,10\n20,20,20,20\n"),
            &["collinear"],
        ),
        (
            "dup",
            format!("{header}0,0,0,0\n10,0,10,0\n0,10,0,10\n12,0,10,0\n"),
            &["mesh.csv:3:", "lines 3, 5", "same direction"],
        ),
        (
            "fold",
            format!("{header}0,0,0,0\n10,0,10,0\n0,10,0,10\n10,10,10,10\n15,5,5,5\n"),
            &["folds over"],
        ),
        (
            "range",
            format!("{header}0,0,0,0\n0,95,0,10\n"),
            &["mesh.csv:3:3", "outside [-90, 90]"],
        ),
        (
            "number",
            format!("{header}0,0,0,0\n0,x,0,10\n"),
            &["mesh.csv:3:3", "elevation_true"],
        ),
    ];
    for (name, text, expected) in cases {
        let path = dir.file("mesh.csv", &text);
        let e = read_mesh(&path, "m", &project).unwrap_err().to_string();
        for x in expected {
            assert!(e.contains(x), "{name}: '{e}' lacks '{x}'");
        }
    }
    // A sensor column naming a sensor the project does not have.
    let path = dir.file(
        "mesh.csv",
        "sensor,azimuth_true,elevation_true,azimuth,elevation\nS9,0,0,0,0\n",
    );
    let e = read_mesh(&path, "m", &project).unwrap_err().to_string();
    assert!(e.contains("mesh.csv:2:1") && e.contains("S9"), "{e}");
}

#[test]
fn calibrate_takes_a_mesh_on_the_command_line() {
    let dir = TempDir::new("mesh-cli");
    let mut rng = Rng::new(8);
    let mesh = dir.file_arg(
        "antenna.csv",
        &mesh_csv(RADIAL, [60.0, 45.0], 10.0, 3, 0.05, &mut rng),
    );
    let run = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_boresight"))
            .args(args)
            .output()
            .unwrap()
    };
    let out = run(&[
        "calibrate",
        "--example",
        "--correction-mesh",
        &mesh,
        "--json",
    ]);
    assert!(
        out.status.code().is_some_and(|c| c <= 1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for s in v["sensors"].as_array().unwrap() {
        assert_eq!(s["correction"]["kind"], "mesh", "{s}");
        assert_eq!(s["correction"]["map"], "antenna");
        assert!(s["correction"]["samples"].as_u64().unwrap() > 0);
    }
    let table = run(&["calibrate", "--example", "--correction-mesh", &mesh]);
    let text = String::from_utf8_lossy(&table.stdout);
    assert!(text.contains("corrected with map 'antenna'"), "{text}");
    // Mesh and in-situ together: the in-situ report is in the same key, the map's beside it.
    let out = run(&[
        "calibrate",
        "--example",
        "--correction-mesh",
        &mesh,
        "--correction",
        "in-situ",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for s in v["sensors"].as_array().unwrap() {
        let c = &s["correction"];
        match c["kind"].as_str().unwrap() {
            "mesh" => assert_eq!(c["in_situ"]["kind"], "in_situ", "{c}"),
            "in_situ" => assert_eq!(c["mesh"]["map"], "antenna", "{c}"),
            other => panic!("{other}: {c}"),
        }
    }
    // Without a mesh the same key says none.
    let out = run(&["calibrate", "--example", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["sensors"][0]["correction"]["kind"], "none");
    // A bad mesh: exit 2, file:line, nothing written.
    let bad = dir.file_arg(
        "bad.csv",
        "azimuth_true,elevation_true,azimuth,elevation\n0,0,0,0\n1,1,1,1\n",
    );
    let solved = dir.path("solved.csv");
    let out = run(&[
        "calibrate",
        "--example",
        "--correction-mesh",
        &bad,
        "--out",
        &solved.display().to_string(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.csv:") && err.contains("at least 3 nodes"),
        "{err}"
    );
    assert!(!solved.exists());
}

#[test]
fn importing_a_mesh_is_one_undoable_edit_and_a_bad_one_changes_nothing() {
    use boresight::session::Edit;
    let dir = TempDir::new("mesh-edit");
    let mut rng = Rng::new(9);
    let scenario = thesis_scenario(7);
    let mut project = one_sensor_project(
        &scenario.true_pose,
        &scenario.points,
        RADIAL,
        0.01,
        5,
        &mut rng,
    );
    let before = project.clone();
    let imported = read_mesh(
        &dir.file(
            "m.csv",
            &mesh_csv(RADIAL, [60.0, 45.0], 15.0, 2, 0.1, &mut rng),
        ),
        "lens",
        &project,
    )
    .unwrap();
    let (undo, _) = Edit::corrections_of(&imported.applied_to(&project))
        .apply(&mut project)
        .unwrap();
    assert_eq!(project.sensors[0].correction.as_deref(), Some("lens"));
    assert_eq!(project.correction_maps.len(), 1);
    undo.apply(&mut project).unwrap();
    assert_eq!(project, before);
    // A map that folds is refused and the project is untouched.
    let mut folded = imported.applied_to(&project);
    folded.correction_maps[0].nodes[3].true_rad[0] += 0.8;
    let e = Edit::corrections_of(&folded).apply(&mut project);
    assert!(e.is_err(), "{e:?}");
    assert_eq!(project, before);
    // A sensor cannot name a map that does not exist.
    let mut s = project.sensors[0].clone();
    s.correction = Some("nope".into());
    let e = Edit::SetSensor {
        index: 0,
        sensor: Box::new(s),
    }
    .apply(&mut project)
    .unwrap_err();
    assert!(e.to_string().contains("nope"), "{e}");
    assert_eq!(project, before);
}

#[test]
fn positioning_sees_the_corrected_angles_too() {
    use boresight::locate::{EvalOptions, evaluate};
    use boresight::sim::{DistortedSite, distorted_site};
    let dir = TempDir::new("mesh-evaluate");
    let (project, _) = distorted_site(&DistortedSite {
        sensors: 4,
        points: 15,
        samples: 20,
        noise_rad: 0.2f64.to_radians(),
        distortion: RADIAL,
        seed: 4,
        ..Default::default()
    });
    let mut rng = Rng::new(4);
    let corrected = with_map(
        &project,
        &dir,
        &mesh_csv(RADIAL, [60.0, 45.0], 5.0, 16, 0.1, &mut rng),
    );
    let p50 = |p: &Project| {
        let e = evaluate(p, &SiteData::aggregate(p), &[], &EvalOptions::default());
        let m = e.methods.iter().find(|m| m.name == "flexible").unwrap();
        m.xyz_m[0]
    };
    let (raw, with_map) = (p50(&project), p50(&corrected));
    println!("flexible 3D p50: raw {raw:.4} m, with the map {with_map:.4} m");
    assert!(with_map < 0.7 * raw, "{with_map} vs {raw}");
}
