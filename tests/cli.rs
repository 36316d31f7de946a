//! The command line as a user or a script runs it: outputs, status words and exit codes are
//! the contract of CONVENTIONS.md ("Solved poses", "Exit codes of the command line").
#![allow(clippy::unwrap_used)] // test helpers fail loudly

mod common;

use std::path::Path;

use common::TempDir;
use common::cli::{boresight, code, stderr, stdout};
use std::process::Output;

/// `boresight calibrate --points P --sensors S --aoa A`, then `extra`.
fn calibrate_csv(points: &str, sensors: &str, aoa: &str, extra: &[&str]) -> Output {
    let mut args = vec![
        "calibrate",
        "--points",
        points,
        "--sensors",
        sensors,
        "--aoa",
        aoa,
    ];
    args.extend_from_slice(extra);
    boresight(&args)
}

fn example_csvs(dir: &TempDir) -> (String, String, String) {
    // The embedded example written out as the three CSV files a surveyor would have.
    let project = boresight::sim::example_project().unwrap();
    let mut points = String::from("point,x,y,z,sigma,role\n");
    for p in &project.points {
        let q = p.point_in_world;
        points.push_str(&format!(
            "{},{},{},{},{},{}\n",
            p.id,
            q.x,
            q.y,
            q.z,
            p.sigma_m.unwrap(),
            p.role.name()
        ));
    }
    let mut sensors = String::from("sensor,x,y,z,yaw,pitch,roll\n");
    for s in &project.sensors {
        let r = s.rough_pose;
        sensors.push_str(&format!(
            "{},{},{},{},{},{},{}\n",
            s.id,
            r.position_m.x,
            r.position_m.y,
            r.position_m.z,
            r.yaw_rad.to_degrees(),
            r.pitch_rad.to_degrees(),
            r.roll_rad.to_degrees()
        ));
    }
    let mut aoa = String::from("sensor,point,azimuth,elevation\n");
    for s in &project.samples {
        for (a, e) in s.azimuth_rad().iter().zip(s.elevation_rad()) {
            aoa.push_str(&format!(
                "{},{},{},{}\n",
                s.sensor,
                s.point,
                a.to_degrees(),
                e.to_degrees()
            ));
        }
    }
    (
        dir.file_arg("points.csv", &points),
        dir.file_arg("sensors.csv", &sensors),
        dir.file_arg("aoa.csv", &aoa),
    )
}

#[test]
fn help_lists_the_commands() {
    let o = boresight(&["--help"]);
    assert_eq!(code(&o), 0);
    assert!(stdout(&o).contains("calibrate") && stdout(&o).contains("Usage"));
}

/// Without the desktop app, no arguments print help (with it, they open the app).
#[cfg(not(feature = "gui"))]
#[test]
fn no_arguments_prints_help_without_the_app() {
    let o = boresight(&[]);
    assert_eq!(code(&o), 0);
    assert!(stdout(&o).contains("calibrate") && stdout(&o).contains("Usage"));
}

/// A project that cannot be read is reported before any window opens.
#[test]
fn opening_a_bad_project_names_the_file_and_exits_2() {
    let dir = TempDir::new("bad-open");
    let bad = dir.file_arg(
        "bad.ron",
        "(format_version: 1, name: \"x\", sensors: [oops])",
    );
    let o = boresight(&[&bad]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains("bad.ron"), "{}", stderr(&o));
}

/// Exit code 0 and the CONVENTIONS CSV columns and status words for a good site.
#[test]
fn calibrate_csv_files_writes_the_solved_pose_contract() {
    let dir = TempDir::new("ok");
    let (points, sensors, aoa) = example_csvs(&dir);
    let out = dir.path_arg("solved.csv");
    let o = calibrate_csv(&points, &sensors, &aoa, &["--out", &out]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(stdout(&o).contains("S4"), "a table is printed");
    let csv = std::fs::read_to_string(&out).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "sensor,x,y,z,yaw,pitch,roll,cable_offset,fixed,status,iterations,rms_deg,sigma_x,sigma_y,sigma_z,sigma_yaw,sigma_pitch,sigma_roll"
    );
    let s1: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(s1[0], "S1");
    assert_eq!(s1[9], "ok");
    // Table 5.3's "Algorithm" pose of sensor 1 (the example's truth): (0.42, 0.33, 1.98), yaw 26.2.
    let x: f64 = s1[1].parse().unwrap();
    let yaw: f64 = s1[4].parse().unwrap();
    assert!(
        (x - 0.42).abs() < 0.01 && (yaw - 26.2).abs() < 0.2,
        "{s1:?}"
    );
    // The solved CSV reads back as a sensors file (it is "also the layout of exported poses").
    let (sensors_back, warnings) = boresight::io::read_sensors(Path::new(&out)).unwrap();
    assert_eq!(sensors_back.len(), 4);
    assert!(warnings.is_empty(), "{warnings:?}");
}

/// `--json` prints the full reports with the fixed keys.
#[test]
fn calibrate_json_has_the_fixed_keys() {
    let o = boresight(&["calibrate", "--example", "--json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let sensors = v["sensors"].as_array().unwrap();
    assert_eq!(sensors.len(), 4);
    for s in sensors {
        for key in [
            "id",
            "status",
            "pose",
            "sigma",
            "iterations",
            "rms_deg",
            "used_points",
            "rejected_points",
        ] {
            assert!(s.get(key).is_some(), "missing {key}");
        }
        for key in ["x", "y", "z", "yaw_deg", "pitch_deg", "roll_deg"] {
            assert!(
                s["pose"][key].is_f64() && s["sigma"][key].is_f64(),
                "pose/sigma {key}"
            );
        }
        assert_eq!(s["status"], "ok");
        assert_eq!(s["used_points"].as_array().unwrap().len(), 15);
        assert!(s["cost_history"].as_array().unwrap().len() >= 2);
        assert!(s["residuals"].as_array().unwrap().len() == 15);
    }
}

/// Exit code 1 with the reason on stderr when a pose is not trustworthy; the CSV says which.
#[test]
fn untrustworthy_result_exits_1() {
    let dir = TempDir::new("one");
    let points = dir.file_arg(
        "points.csv",
        "point,x,y,z\nA,3,0,1\nB,4,1,1\nC,5,2,1\nD,6,3,1\n",
    );
    let sensors = dir.file_arg(
        "sensors.csv",
        "sensor,x,y,z,yaw,pitch,roll\nS1,0,0,2,10,-10,0\nS2,0,0,2,10,-10,0\n",
    );
    // S1 sees four collinear points; S2 sees only two.
    let aoa = dir.file_arg(
        "aoa.csv",
        "sensor,point,azimuth,elevation\nS1,A,0,-18.4\nS1,B,14,-13.3\nS1,C,21.8,-10.5\nS1,D,26.6,-8.5\nS2,A,0,-18.4\nS2,B,14,-13.3\n",
    );
    let out = dir.path_arg("solved.csv");
    let o = calibrate_csv(&points, &sensors, &aoa, &["--out", &out]);
    assert_eq!(code(&o), 1, "{}", stderr(&o));
    assert!(
        stderr(&o).contains("S1: ill_conditioned") && stderr(&o).contains("collinear"),
        "{}",
        stderr(&o)
    );
    assert!(stderr(&o).contains("S2: too_few_points"), "{}", stderr(&o));
    let csv = std::fs::read_to_string(&out).unwrap();
    assert!(
        csv.contains(",ill_conditioned,") && csv.contains(",too_few_points,"),
        "{csv}"
    );
    // Fixing the positions makes both solvable.
    let o = calibrate_csv(&points, &sensors, &aoa, &["--fix", "x y z"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
}

/// Exit code 2 with file:line:column, and nothing written.
#[test]
fn bad_input_exits_2_and_writes_nothing() {
    let dir = TempDir::new("two");
    let (points, sensors, _) = example_csvs(&dir);
    let aoa = dir.file_arg(
        "bad.csv",
        "sensor,point,azimuth,elevation\nS1,P01,1.0,2.0\nS1,P01,1.0,x\n",
    );
    let out = dir.path_arg("solved.csv");
    let o = calibrate_csv(&points, &sensors, &aoa, &["--out", &out]);
    assert_eq!(code(&o), 2);
    assert!(
        stderr(&o).contains("bad.csv:3:12: 'elevation': \"x\" is not a number"),
        "{}",
        stderr(&o)
    );
    assert!(!Path::new(&out).exists(), "nothing is written on bad input");
    // An existing output is left as it was.
    std::fs::write(&out, "keep").unwrap();
    let o = calibrate_csv(&points, &sensors, &aoa, &["--out", &out]);
    assert_eq!(code(&o), 2);
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "keep");
    // Usage errors are 2 too.
    assert_eq!(
        code(&boresight(&["calibrate", "--method", "magic", "--example"])),
        2
    );
    assert_eq!(code(&boresight(&["calibrate", "missing.ron"])), 2);
}

/// `import --dry-run` reads and checks everything, says what the project would hold, and
/// writes nothing; bad input still exits 2 with the file's place.
#[test]
fn import_dry_run_checks_and_writes_nothing() {
    let dir = TempDir::new("dry-run");
    let (points, sensors, aoa) = example_csvs(&dir);
    let ron = dir.path_arg("site.ron");
    let args = [
        "import",
        "--points",
        &points,
        "--sensors",
        &sensors,
        "--aoa",
        &aoa,
    ];
    let o = boresight(&[&args[..], &["--dry-run"]].concat());
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let samples = boresight::sim::example_project().unwrap().sample_count();
    assert!(
        stderr(&o).contains("checked (dry run, nothing written): 4 sensors"),
        "{}",
        stderr(&o)
    );
    assert!(
        stderr(&o).contains(&format!("{samples} samples")),
        "{}",
        stderr(&o)
    );
    let o = boresight(&[&args[..], &["--dry-run", "--out", &ron]].concat());
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(!Path::new(&ron).exists(), "a dry run wrote the project");
    // Into an existing project: the file is left as it was.
    let o = boresight(&[&args[..], &["--out", &ron]].concat());
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let before = std::fs::read(&ron).unwrap();
    let o = boresight(&[
        "import",
        "--into",
        &ron,
        "--points",
        &points,
        "--aoa",
        &aoa,
        "--dry-run",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(
        stderr(&o).contains(&format!("{} samples", 2 * samples)),
        "{}",
        stderr(&o)
    );
    assert!(
        std::fs::read(&ron).unwrap() == before,
        "a dry run changed the project"
    );
    // Bad input is still an error with its place.
    let bad = dir.file("bad.csv", "sensor,point,azimuth,elevation\nS1,P1,1,x\n");
    let bad = bad.to_str().unwrap();
    let o = boresight(&[
        "import",
        "--points",
        &points,
        "--sensors",
        &sensors,
        "--aoa",
        bad,
        "--dry-run",
    ]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("bad.csv:2:"), "{}", stderr(&o));
}

/// import → calibrate --save → export: the project flow.
#[test]
fn import_calibrate_export() {
    let dir = TempDir::new("flow");
    let (points, sensors, aoa) = example_csvs(&dir);
    let ron = dir.path_arg("site.ron");
    let o = boresight(&[
        "import",
        "--points",
        &points,
        "--sensors",
        &sensors,
        "--aoa",
        &aoa,
        "--out",
        &ron,
        "--fix",
        "roll",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let project = boresight::io::load_project(Path::new(&ron)).unwrap();
    assert_eq!(project.name, "site");
    assert_eq!(project.sensors.len(), 4);
    assert!(
        project
            .sensors
            .iter()
            .all(|s| s.fixed.contains(boresight::geometry::PoseParam::Roll))
    );
    assert_eq!(
        project.sample_count(),
        boresight::sim::example_project().unwrap().sample_count()
    );

    let o = boresight(&[
        "calibrate",
        &ron,
        "--save",
        "--method",
        "multi-point-median",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let saved = boresight::io::load_project(Path::new(&ron)).unwrap();
    assert!(saved.sensors.iter().all(|s| {
        s.solved
            .as_ref()
            .is_some_and(|v| v.method == boresight::solve::Method::MultiPointMedian)
    }));

    let json = dir.path_arg("config.json");
    let o = boresight(&["export", &ron, "--format", "json", "--out", &json]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["sensors"][0]["id"], "S1");
    let o = boresight(&["export", &ron, "--format", "csv"]);
    assert_eq!(code(&o), 0);
    assert!(stdout(&o).starts_with("sensor,x,y,z,yaw,pitch,roll,"));
}

/// `simulate example` regenerates the embedded example exactly.
#[test]
fn simulate_example_regenerates_the_shipped_project() {
    let o = boresight(&["simulate", "example"]);
    assert_eq!(code(&o), 0);
    let shipped = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("projects/thesis-external.ron"),
    )
    .unwrap();
    assert!(
        stdout(&o) == shipped,
        "projects/thesis-external.ron is not what `boresight simulate example` generates"
    );
}

/// A failing output makes the whole command fail before anything is replaced: with `--save`
/// and an `--out` that cannot be written, the project file is unchanged.
#[test]
fn failed_output_changes_nothing() {
    let dir = TempDir::new("atomic");
    let ron = dir.path_arg("site.ron");
    std::fs::write(&ron, boresight::sim::EXAMPLE_PROJECT_RON).unwrap();
    let out = dir.path_arg("missing-dir/solved.csv");
    let o = boresight(&["calibrate", &ron, "--save", "--out", &out]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains("missing-dir"), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(&ron).unwrap(),
        boresight::sim::EXAMPLE_PROJECT_RON
    );
    let names: Vec<_> = std::fs::read_dir(&dir.0)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 1, "no temporary files left: {names:?}");
    // And with a writable --out both are written.
    let out = dir.path_arg("solved.csv");
    let o = boresight(&["calibrate", &ron, "--save", "--out", &out]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(
        boresight::io::load_project(Path::new(&ron))
            .unwrap()
            .sensors
            .iter()
            .all(|s| s.solved.is_some())
    );
    assert!(Path::new(&out).exists());
}

/// `evaluate` prints every method's percentiles; `--json` gives the CONVENTIONS report.
#[test]
fn evaluate_reports_every_method_and_saved_pose_sets() {
    let dir = TempDir::new("evaluate");
    let solved = dir.path_arg("mine.csv");
    let o = boresight(&["calibrate", "--example", "--out", &solved]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let o = boresight(&["evaluate", "--example"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    for m in ["flexible", "single-point", "multi-point-median", "manual"] {
        assert!(stdout(&o).contains(m), "{}", stdout(&o));
    }
    let o = boresight(&["evaluate", "--example", "--poses", &solved, "--json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    // The single-sample rows (window_s null) come first; windows and dwells follow.
    let all = v["methods"].as_array().unwrap();
    assert!(all.iter().any(|m| m["window_s"] == "dwell"), "{all:?}");
    let methods: Vec<&serde_json::Value> = all.iter().filter(|m| m["window_s"].is_null()).collect();
    let names: Vec<&str> = methods
        .iter()
        .map(|m| m["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "flexible",
            "single-point",
            "multi-point-median",
            "manual",
            "mine"
        ]
    );
    let flexible = &methods[0];
    // Only the few degenerate fixes fail (docs/accuracy.md); then the max is "failed" (null).
    let failed = flexible["failed"].as_u64().unwrap();
    assert!(
        failed * 100 <= flexible["fixes"].as_u64().unwrap(),
        "{failed}"
    );
    assert_eq!(flexible["xyz_max_m"].is_null(), failed > 0);
    let p90 = flexible["xyz_m"]["p90"].as_f64().unwrap();
    assert!(p90 > 0.0 && p90 < 0.3, "{p90}");
    // The saved set is the flexible solution itself (rounded in the CSV): the same errors.
    for q in ["p50", "p90", "p95"] {
        let (a, b) = (
            methods[4]["xyz_m"][q].as_f64().unwrap(),
            flexible["xyz_m"][q].as_f64().unwrap(),
        );
        assert!((a - b).abs() < 1e-3, "{q}: {a} vs {b}");
    }
    let fix = &v["fixes"][0];
    for key in [
        "method",
        "point",
        "time",
        "true",
        "estimate",
        "sensors_used",
        "window_s",
    ] {
        assert!(fix.get(key).is_some(), "{key} in {fix}");
    }
}

#[test]
fn evaluate_rejects_a_pose_file_with_unknown_sensors() {
    let dir = TempDir::new("evaluate-bad");
    let bad = dir.file_arg("other.csv", "sensor,x,y,z,yaw,pitch,roll\nZ9,0,0,2,0,0,0\n");
    let o = boresight(&["evaluate", "--example", "--poses", &bad]);
    assert_eq!(code(&o), 2);
    assert!(
        stderr(&o).contains("other.csv") && stderr(&o).contains("Z9"),
        "{}",
        stderr(&o)
    );
}

/// A second recording joins a project with `import --into`, as test points with `--role test`;
/// `evaluate` then locates the tag at those points only (the plumbing: the "walk" here repeats
/// the calibration samples under new ids, so its verdict is in-sample).
#[test]
fn import_into_adds_a_test_run_and_evaluate_uses_it() {
    let dir = TempDir::new("import-into");
    let (points, sensors, aoa) = example_csvs(&dir);
    let site = dir.path_arg("site.ron");
    let o = boresight(&[
        "import",
        "--points",
        &points,
        "--sensors",
        &sensors,
        "--aoa",
        &aoa,
        "--out",
        &site,
        "--role",
        "calibration",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(stderr(&o).contains("(0 test)"), "{}", stderr(&o));
    // The calibration points again under new ids (Pnn → Qnn), as a test walk.
    let text = std::fs::read_to_string(&points).unwrap();
    let renamed = |t: &str| {
        t.lines()
            .filter(|l| !l.starts_with('T') && !l.contains(",T"))
            .map(|l| l.replacen("P", "Q", 1).replace(",P", ",Q") + "\n")
            .collect::<String>()
    };
    let test_points = dir.file_arg("test-points.csv", &renamed(&text));
    let test_aoa = dir.file_arg(
        "test-aoa.csv",
        &renamed(&std::fs::read_to_string(&aoa).unwrap()),
    );
    let before = std::fs::read_to_string(&site).unwrap();
    // A bad run (unknown point) changes nothing.
    let bad_aoa = dir.file_arg(
        "bad-aoa.csv",
        "sensor,point,azimuth,elevation\nS1,NOPE,1,2\n",
    );
    let o = boresight(&[
        "import",
        "--into",
        &site,
        "--points",
        &test_points,
        "--aoa",
        &bad_aoa,
        "--role",
        "test",
    ]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("bad-aoa.csv"), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&site).unwrap(), before);
    let o = boresight(&[
        "import",
        "--into",
        &site,
        "--points",
        &test_points,
        "--aoa",
        &test_aoa,
        "--role",
        "test",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(stderr(&o).contains("(15 test)"), "{}", stderr(&o));
    let project = boresight::io::load_project(std::path::Path::new(&site)).unwrap();
    let tests = project
        .points
        .iter()
        .filter(|p| p.role == boresight::model::Role::Test)
        .count();
    // 15 P points and 5 T points, all calibration now, and the 15 Q test points.
    assert_eq!((tests, project.points.len()), (15, 35));
    let o = boresight(&["evaluate", &site, "--json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["holdout"], "test_points");
    assert!(
        v["fixes"]
            .as_array()
            .unwrap()
            .iter()
            .all(|f| f["point"].as_str().unwrap().starts_with('Q'))
    );
    let versus = v["versus_manual"].as_array().unwrap();
    assert_eq!(versus[0]["name"], "flexible");
    assert_eq!(versus[0]["verdict"], "better");
    assert_eq!(v["recommended"], "flexible");
    let o = boresight(&["evaluate", &site]);
    assert!(
        stdout(&o).contains("recommended: flexible"),
        "{}",
        stdout(&o)
    );
}

/// `import --into` keeps the project's sensors (no --sensors/--fix/--name), and a walk that
/// would turn calibration points with samples into test points is refused, changing nothing.
#[test]
fn import_into_refuses_conflicting_options_and_re_roling_calibration_points() {
    let dir = TempDir::new("import-into-bad");
    let (points, sensors, aoa) = example_csvs(&dir);
    let site = dir.path_arg("site.ron");
    let o = boresight(&[
        "import",
        "--points",
        &points,
        "--sensors",
        &sensors,
        "--aoa",
        &aoa,
        "--out",
        &site,
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let before = std::fs::read_to_string(&site).unwrap();
    for extra in [
        ["--sensors", sensors.as_str()],
        ["--fix", "x y z"],
        ["--name", "n"],
    ] {
        let o = boresight(&[
            "import", "--into", &site, "--points", &points, "--aoa", &aoa, extra[0], extra[1],
        ]);
        assert_eq!(code(&o), 2, "{extra:?}: {}", stderr(&o));
    }
    let o = boresight(&[
        "import", "--into", &site, "--points", &points, "--aoa", &aoa, "--role", "test",
    ]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(
        stderr(&o).contains("points.csv:2:1") && stderr(&o).contains("needs ids of its own"),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read_to_string(&site).unwrap(), before);
}

/// `simulate site --csv-dir` writes the site as CONVENTIONS CSV files, and `import` of those
/// gives back the generated project's points exactly and its samples to the last bit or so
/// (degrees in the file, radians in the project).
#[test]
fn simulate_site_as_csv_imports_back() {
    for shared in [false, true] {
        let dir = TempDir::new(if shared {
            "site-csv-shared"
        } else {
            "site-csv"
        });
        let csv_dir = dir.path_arg("csv");
        let ron = dir.path_arg("generated.ron");
        let mut args = vec![
            "simulate",
            "site",
            "--sensors",
            "4",
            "--points",
            "3",
            "--samples",
            "7",
        ];
        if shared {
            args.push("--shared");
        }
        let mut to_csv = args.clone();
        to_csv.extend(["--csv-dir", &csv_dir]);
        let o = boresight(&to_csv);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        let mut to_ron = args.clone();
        to_ron.extend(["--out", &ron]);
        assert_eq!(code(&boresight(&to_ron)), 0);
        let imported = dir.path_arg("imported.ron");
        let csv = |name: &str| format!("{csv_dir}/{name}");
        let o = boresight(&[
            "import",
            "--points",
            &csv("points.csv"),
            "--sensors",
            &csv("sensors.csv"),
            "--aoa",
            &csv("aoa.csv"),
            "--out",
            &imported,
        ]);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        let want = boresight::io::load_project(Path::new(&ron)).unwrap();
        let got = boresight::io::load_project(Path::new(&imported)).unwrap();
        assert_eq!(got.points, want.points);
        assert_eq!(got.sensors.len(), want.sensors.len());
        for (g, w) in got.sensors.iter().zip(&want.sensors) {
            assert_eq!(g.id, w.id);
            let (g, w) = (g.rough_pose.to_array(), w.rough_pose.to_array());
            assert_eq!(g[..3], w[..3]);
            for k in 3..6 {
                let d = boresight::geometry::wrap_angle_rad(g[k] - w[k]);
                assert!(d.abs() < 1e-12, "{g:?} vs {w:?}");
            }
        }
        assert!(want.sample_count() > 0);
        assert_eq!(got.samples.len(), want.samples.len());
        for (g, w) in got.samples.iter().zip(&want.samples) {
            assert_eq!(
                (&g.sensor, &g.point, g.len()),
                (&w.sensor, &w.point, w.len())
            );
            for (a, b) in g
                .azimuth_rad()
                .iter()
                .zip(w.azimuth_rad())
                .chain(g.elevation_rad().iter().zip(w.elevation_rad()))
            {
                assert!((a - b).abs() <= 1e-15 * b.abs().max(1.0), "{a} vs {b}");
            }
        }
    }
}
