//! `evaluate` with TDOA: fixes from the angles, the time differences and both, per pose set
//! (docs/accuracy.md, "Time differences"). On the simulated 6-sensor hall (`sim::hall_site`)
//! whose sensors' stored solutions are the truth (poses and cable offsets).
#![allow(clippy::unwrap_used)] // test helpers fail loudly

use boresight::locate::{
    EvalOptions, Evaluation, FixOptions, Granularity, LocatorSensor, PoseSet, Term, Terms,
    cable_offsets_m, evaluate,
};
use boresight::model::{Method, Project, Role, SolvedPose, Status};
use boresight::sim::{HallConfig, HallTruth, Rng, TdoaNoise, hall_site};
use boresight::solve::SiteData;
use nalgebra::{Matrix3, Vector3};

/// TDOA noise of the hall (m of range).
const SIGMA_M: f64 = 0.05;

/// The hall (6 sensors, 6 surveyed points as test points, `walk` unsurveyed ones, 30 AOA and 30
/// TDOA samples per pair) with every sensor's `solved` the truth: pose and cable offset.
fn hall(seed: u64, walk: usize) -> (Project, HallTruth) {
    let (mut project, truth) = hall_site(&HallConfig {
        walk_points: walk,
        surveyed_points: 6,
        aoa_samples: 30,
        tdoa: Some(TdoaNoise {
            sigma_m: SIGMA_M,
            samples: 30,
            ..TdoaNoise::default()
        }),
        seed,
        ..HallConfig::default()
    });
    for (k, s) in project.sensors.iter_mut().enumerate() {
        s.solved = Some(SolvedPose {
            pose: truth.poses[k],
            status: Status::Ok,
            method: Method::Flexible,
            sigma: [0.0; 6],
            rms_rad: 0.0,
            iterations: 0,
            cable_offset_m: Some(truth.cable_offsets_m[k]),
            sigma_cable_offset_m: None,
        });
    }
    (project, truth)
}

/// The stored solutions as a pose set ("the solved one").
fn solved_set(project: &Project) -> PoseSet {
    PoseSet {
        name: "truth".into(),
        poses: project
            .sensors
            .iter()
            .map(|s| s.solved.as_ref().map(|v| v.pose))
            .collect(),
    }
}

fn with_test_points(mut project: Project) -> Project {
    for p in &mut project.points {
        if p.surveyed {
            p.role = Role::Test;
        }
    }
    project
}

fn row<'a>(
    e: &'a Evaluation,
    name: &str,
    g: Granularity,
    terms: Terms,
) -> &'a boresight::locate::MethodAccuracy {
    e.rows_at(g, terms).find(|m| m.name == name).unwrap()
}

fn evaluate_hall(project: &Project, granularities: Vec<Granularity>) -> Evaluation {
    let data = SiteData::aggregate(project);
    let options = EvalOptions {
        granularities,
        ..EvalOptions::default()
    };
    evaluate(project, &data, &[solved_set(project)], &options)
}

/// The 95 % quantile of the 3D error that the fix covariance predicts: at each surveyed point
/// the covariance of the TDOA-only fix with σ = 5 cm (from `locate` on exact differences), the
/// errors `e ~ N(0, Σ)` drawn 20 000 times per point and pooled (every point has as many fixes).
fn predicted_tdoa_p95(project: &Project, truth: &HallTruth) -> f64 {
    let locators: Vec<LocatorSensor> = project
        .sensors
        .iter()
        .zip(&truth.poses)
        .map(|(s, pose)| LocatorSensor {
            id: s.id.clone(),
            pose: *pose,
            sigma_rad: 0.01,
            fov: s.fov,
        })
        .collect();
    let index = |id: &str| project.sensor_index(id).unwrap();
    let mut rng = Rng::new(77);
    let mut errors = Vec::new();
    for (k, p) in project
        .points
        .iter()
        .enumerate()
        .filter(|(_, p)| p.surveyed)
    {
        let q = truth.points_m[k];
        let range = |i: usize| (q - truth.poses[i].position_m).norm();
        let terms: Vec<Term> = project
            .tdoa
            .iter()
            .filter(|t| t.point == p.id)
            .map(|t| {
                let (s, r) = (index(&t.sensor), index(&t.reference));
                Term::Tdoa {
                    sensor: s,
                    reference: r,
                    measured_m: range(s) - range(r),
                    offset_m: 0.0,
                    sigma_m: SIGMA_M,
                }
            })
            .collect();
        let fix = boresight::locate::locate(&locators, &terms, &FixOptions::default());
        let cov: Matrix3<f64> = fix.covariance_m2.unwrap();
        let l = cov.cholesky().unwrap().l();
        for _ in 0..20_000 {
            let z = Vector3::new(rng.normal(), rng.normal(), rng.normal());
            errors.push((l * z).norm());
        }
    }
    boresight::stats::quantile(&mut errors, 0.95).unwrap()
}

/// With the true poses and cable offsets, TDOA-only per-sample fixes have the 3D error p95 the
/// fix covariance predicts for 5 cm noise (within 0.75–1.35: 180 fixes, and the σ the
/// evaluation weighs with is each series' own 1.4826·MAD), none fails, and the dwell fix (30
/// samples) is several times better.
#[test]
fn tdoa_only_fixes_have_the_error_their_covariance_predicts() {
    let (project, truth) = hall(3, 0);
    let project = with_test_points(project);
    let e = evaluate_hall(&project, vec![Granularity::Sample, Granularity::Dwell]);
    let tdoa = row(&e, "truth", Granularity::Sample, Terms::Tdoa);
    let predicted = predicted_tdoa_p95(&project, &truth);
    eprintln!(
        "tdoa per sample: {} fixes, {} failed, 3D p50 {:.4} p95 {:.4} m, predicted p95 {predicted:.4} m",
        tdoa.fixes, tdoa.failed, tdoa.xyz_m[0], tdoa.xyz_m[2]
    );
    assert_eq!(tdoa.fixes, 6 * 30);
    assert_eq!(tdoa.failed, 0);
    let ratio = tdoa.xyz_m[2] / predicted;
    assert!((0.75..1.35).contains(&ratio), "p95 / predicted = {ratio}");
    let dwell = row(&e, "truth", Granularity::Dwell, Terms::Tdoa);
    eprintln!(
        "tdoa per dwell: {} fixes, 3D p50 {:.4} p95 {:.4} m",
        dwell.fixes, dwell.xyz_m[0], dwell.xyz_m[2]
    );
    assert_eq!((dwell.fixes, dwell.failed), (6, 0));
    assert!(dwell.xyz_m[2] < 0.5 * tdoa.xyz_m[2]);
    // The TDOA-only fixes use the reference too.
    let fix = e
        .fixes_with("truth", Granularity::Sample, Terms::Tdoa)
        .next()
        .unwrap();
    assert!(fix.sensors_used.len() >= 4, "{:?}", fix.sensors_used);
}

/// Angles and time differences in one fix are no worse than the better of the two alone (at
/// p50 and p95; per sample strictly, per dwell within 2 %); the angle rows are those of the same
/// project without TDOA, fix for fix.
#[test]
fn both_together_are_no_worse_than_the_better_alone() {
    let (project, _) = hall(5, 0);
    let project = with_test_points(project);
    let gs = vec![Granularity::Sample, Granularity::Dwell];
    let e = evaluate_hall(&project, gs.clone());
    for g in gs.iter().copied() {
        let [aoa, tdoa, both] = Terms::ALL.map(|t| row(&e, "truth", g, t));
        eprintln!(
            "{}: 3D p50/p95 aoa {:.4}/{:.4}, tdoa {:.4}/{:.4}, aoa+tdoa {:.4}/{:.4} m",
            g.label(),
            aoa.xyz_m[0],
            aoa.xyz_m[2],
            tdoa.xyz_m[0],
            tdoa.xyz_m[2],
            both.xyz_m[0],
            both.xyz_m[2]
        );
        assert_eq!(both.failed, 0);
        // Per dwell there are 6 fixes (p95 is nearly the largest of them), and the angles keep
        // their per-sample σ while the differences take the aggregate's standard error: 2 %.
        let margin = if g == Granularity::Sample { 1.0 } else { 1.02 };
        for k in [0, 2] {
            let better = aoa.xyz_m[k].min(tdoa.xyz_m[k]);
            assert!(both.xyz_m[k] <= margin * better, "{g:?} quantile {k}");
        }
    }
    let mut plain = project.clone();
    plain.tdoa.clear();
    let without = evaluate_hall(&plain, gs);
    assert!(!without.with_tdoa && e.with_tdoa);
    assert!(without.methods.iter().all(|m| m.terms == Terms::Aoa));
    let aoa_rows: Vec<_> = e
        .methods
        .iter()
        .filter(|m| m.terms == Terms::Aoa)
        .cloned()
        .collect();
    assert_eq!(aoa_rows, without.methods);
    let aoa_fixes: Vec<_> = e
        .fixes
        .iter()
        .filter(|f| f.terms == Terms::Aoa)
        .cloned()
        .collect();
    assert_eq!(aoa_fixes, without.fixes);
    assert_eq!(e.versus_manual, without.versus_manual);
}

/// One sensor's solved cable offset 1 m off moves the TDOA fixes visibly (p50 more than twice,
/// p95 more than 3 times the true offsets'); the angle fixes do not change. The offsets are those of
/// the pose set: the solved one takes the solved offsets, the rough poses the given ones (0).
#[test]
fn a_wrong_cable_offset_degrades_the_tdoa_fixes() {
    let (project, truth) = hall(7, 0);
    let project = with_test_points(project);
    assert_eq!(
        cable_offsets_m(&project, &solved_set(&project)),
        truth.cable_offsets_m
    );
    let manual = PoseSet {
        name: "manual".into(),
        poses: project.sensors.iter().map(|s| Some(s.rough_pose)).collect(),
    };
    assert_eq!(cable_offsets_m(&project, &manual), vec![0.0; 6]);
    let good = evaluate_hall(&project, vec![Granularity::Sample]);
    let mut wrong = project.clone();
    if let Some(v) = wrong.sensors[2].solved.as_mut() {
        v.cable_offset_m = v.cable_offset_m.map(|c| c + 1.0);
    }
    let bad = evaluate_hall(&wrong, vec![Granularity::Sample]);
    let g = Granularity::Sample;
    for t in Terms::ALL {
        let (a, b) = (row(&good, "truth", g, t), row(&bad, "truth", g, t));
        eprintln!(
            "{}: 3D p50/p95 true offsets {:.4}/{:.4} m, S3 +1 m {:.4}/{:.4} m ({} failed)",
            t.name(),
            a.xyz_m[0],
            a.xyz_m[2],
            b.xyz_m[0],
            b.xyz_m[2],
            b.failed
        );
    }
    let (a, b) = (
        row(&good, "truth", g, Terms::Tdoa),
        row(&bad, "truth", g, Terms::Tdoa),
    );
    assert!(b.xyz_m[0] > 2.0 * a.xyz_m[0] && b.xyz_m[0] > 0.3, "p50");
    assert!(b.xyz_m[2] > 3.0 * a.xyz_m[2] && b.xyz_m[2] > 2.0, "p95");
    assert_eq!(
        row(&good, "truth", g, Terms::Aoa),
        row(&bad, "truth", g, Terms::Aoa)
    );
}

/// A directory removed when the test ends (passed or not).
fn temp_dir(name: &str) -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix(&format!("boresight-eval-tdoa-{name}-"))
        .tempdir()
        .unwrap()
}

/// `boresight evaluate site.ron --json` on a saved hall project (leave-one-out over the
/// surveyed points; the 10 walk points are not surveyed and never located): every pose set has
/// an `aoa`, a `tdoa` and an `aoa+tdoa` row, every fix says its terms, and the table has a
/// `terms` column. The example project (no TDOA) has no `terms` anywhere, as before.
#[test]
fn the_cli_evaluates_a_project_with_tdoa() {
    let (project, _) = hall(11, 10);
    let dir = temp_dir("cli");
    let path = dir.path().join("hall.ron");
    boresight::io::save_project(&path, &project).unwrap();
    let run = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_boresight"))
            .args(args)
            .output()
            .unwrap()
    };
    let site = path.to_str().unwrap();
    let out = run(&["evaluate", site, "--json", "--windows", "0,dwell"]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["holdout"], "leave_one_out");
    let methods = json["methods"].as_array().unwrap();
    for name in ["flexible", "single-point", "multi-point-median", "manual"] {
        for window in [serde_json::Value::Null, serde_json::json!("dwell")] {
            let terms: Vec<&str> = methods
                .iter()
                .filter(|m| m["name"] == name && m["window_s"] == window)
                .map(|m| m["terms"].as_str().unwrap())
                .collect();
            assert_eq!(terms, ["aoa", "tdoa", "aoa+tdoa"], "{name} {window}");
        }
    }
    let fixes = json["fixes"].as_array().unwrap();
    assert!(!fixes.is_empty());
    assert!(fixes.iter().all(|f| f["terms"].is_string()));
    assert!(
        fixes
            .iter()
            .all(|f| f["point"].as_str().unwrap().starts_with('P')),
        "only surveyed points are located"
    );
    let located = |terms: &str| {
        fixes
            .iter()
            .filter(|f| f["terms"] == terms && !f["estimate"].is_null())
            .count()
    };
    eprintln!(
        "cli: {} fixes; located aoa {}, tdoa {}, aoa+tdoa {}",
        fixes.len(),
        located("aoa"),
        located("tdoa"),
        located("aoa+tdoa")
    );
    assert!(located("tdoa") > 0 && located("aoa+tdoa") > 0);
    let table = run(&["evaluate", site, "--windows", "0"]);
    let text = String::from_utf8_lossy(&table.stdout);
    eprintln!("{text}");
    let header = text.lines().find(|l| l.starts_with("method")).unwrap();
    assert!(header.contains("terms"), "{text}");
    assert!(
        text.lines()
            .any(|l| l.starts_with("flexible") && l.contains("aoa+tdoa"))
    );
    // Without TDOA: no `terms`, in the JSON or the table.
    let example = run(&["evaluate", "--example", "--json", "--windows", "0"]);
    assert_eq!(example.status.code(), Some(0));
    assert!(!String::from_utf8_lossy(&example.stdout).contains("terms"));
    let example = run(&["evaluate", "--example", "--windows", "0"]);
    assert!(!String::from_utf8_lossy(&example.stdout).contains("terms"));
}
