//! The accuracy evaluation on big sites, and honest fixes (issue 14 items 2 and 4, issue 8
//! items 1 and 2): it says when it cannot evaluate and why, leave-one-out solves only what a
//! left-out point changes (counted, not timed), it can be cancelled or bounded in time, and a
//! degenerate or implausible fix is a failed fix, never a number in the percentiles.
#![allow(clippy::unwrap_used)] // test helpers fail loudly

mod common;

use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::time::Duration;

use boresight::locate::{
    EvalOptions, EvalProgress, Evaluation, FixTermination, NotEvaluated, evaluate, evaluate_with,
    pose_sets,
};
use boresight::model::{Project, Role};
use boresight::sim::{example_project, large_site, large_site_shared};
use boresight::solve::SiteData;

/// Held-out points of a leave-one-out evaluation that form epochs (seen by ≥ 2 sensors), and
/// the sensors that observed each: what the cheap leave-one-out must solve.
fn expected_solves(project: &Project, data: &SiteData) -> (usize, usize) {
    let mut points = 0;
    let mut observers = 0;
    for p in project
        .points
        .iter()
        .filter(|p| p.role == Role::Calibration)
    {
        let seen_by = project
            .samples
            .iter()
            .filter(|s| s.point == p.id && !s.is_empty())
            .count();
        if seen_by >= 2 {
            points += 1;
            observers += data
                .sensors
                .iter()
                .filter(|d| d.observations.iter().any(|o| *o.point == *p.id))
                .count();
        }
    }
    (points, 3 * (project.sensors.len() + observers))
}

/// The 200-sensor site of the issue (`simulate site --sensors 200 --points 30 --samples 100`):
/// every point is seen by one sensor only, so no 3D fix can be formed. The evaluation says so
/// and why — without one sensor solve (it used to re-solve 3 × 200 sensors for each of 6000
/// points, 3.6 million solves, for nothing) — and recommends nothing.
#[test]
fn a_site_where_no_point_is_seen_twice_cannot_be_evaluated_and_says_why() {
    let project = large_site(200, 30, 100, 2);
    let data = SiteData::aggregate(&project);
    let progress = EvalProgress::default();
    let e = evaluate_with(&project, &data, &[], &EvalOptions::default(), &progress);
    assert_eq!(
        e.not_evaluated,
        Some(NotEvaluated::NoEpochs {
            points: 6000,
            needed: 2
        })
    );
    assert_eq!(progress.solves.load(Ordering::Relaxed), 0);
    assert!(e.fixes.is_empty());
    assert!(e.comparisons().is_empty());
    assert_eq!(
        e.recommended(),
        None,
        "no fixes are no evidence for any pose set"
    );
    assert_eq!(e.too_few_places(), None);
    let why = e.not_evaluated.unwrap().explain();
    assert!(why.starts_with("could not evaluate"), "{why}");
    assert!(why.contains("2 or more sensors at once"), "{why}");
}

/// A big site whose points are shared by neighbouring sensors: leave-one-out solves each
/// sensor once, then again only for the points it saw — far fewer solves than re-solving every
/// sensor per point — and the evaluation yields fixes and a verdict.
#[test]
fn a_big_shared_site_is_evaluated_solving_only_the_observers_of_each_point() {
    let project = large_site_shared(200, 4, 8, 2);
    let data = SiteData::aggregate(&project);
    let (points, solves) = expected_solves(&project, &data);
    assert!(
        points > project.points.len() / 2,
        "most points are shared: {points} of {}",
        project.points.len()
    );
    let progress = EvalProgress::default();
    let e = evaluate_with(&project, &data, &[], &EvalOptions::per_sample(), &progress);
    assert_eq!(e.not_evaluated, None);
    let counted = progress.solves.load(Ordering::Relaxed);
    eprintln!(
        "{} points, {points} with epochs: {counted} solves (re-solving every sensor per point: {})",
        project.points.len(),
        3 * project.sensors.len() * (points + 1)
    );
    assert_eq!(counted, solves);
    assert!(counted * 20 < 3 * project.sensors.len() * points);
    assert_eq!(progress.counts(), (points, points, 8 * points));
    let flexible = &e.methods[0];
    assert_eq!(flexible.name, "flexible");
    assert!(flexible.fixes >= 8 * points && flexible.failed < flexible.fixes / 10);
    assert_eq!(e.comparisons().len(), 3);
    let best = e.recommended().unwrap();
    assert_ne!(best.name, "manual", "{:?}", e.comparisons());
    // Leaving a point out by re-solving its observers only equals calibrating from scratch
    // without it.
    let q = &project.points[7].id;
    let mut without = project.clone();
    without.samples.retain(|s| &s.point != q);
    assert_eq!(
        pose_sets(&project, &data, Some(q)),
        pose_sets(&without, &SiteData::aggregate(&without), None)
    );
}

/// Cancelled, or out of its time budget, the evaluation stops, tells how far it got and judges
/// nothing.
#[test]
fn a_cancelled_or_overdue_evaluation_judges_nothing() {
    let project = large_site_shared(40, 3, 5, 4);
    let data = SiteData::aggregate(&project);
    let cancelled = EvalProgress::default();
    cancelled.cancel();
    let e = evaluate_with(&project, &data, &[], &EvalOptions::default(), &cancelled);
    let total = cancelled.counts().1;
    assert!(total > 0);
    assert_eq!(
        e.not_evaluated,
        Some(NotEvaluated::Cancelled { done: 0, total })
    );
    assert!(e.comparisons().is_empty() && e.recommended().is_none());
    let overdue = EvalProgress::with_budget(Duration::ZERO);
    let e = evaluate_with(&project, &data, &[], &EvalOptions::default(), &overdue);
    assert!(
        matches!(
            e.not_evaluated,
            Some(NotEvaluated::OutOfTime { done: 0, .. })
        ),
        "{:?}",
        e.not_evaluated
    );
    assert!(e.recommended().is_none());
    // Without either, the same site is judged.
    let e = evaluate(&project, &data, &[], &EvalOptions::default());
    assert_eq!(e.not_evaluated, None);
}

/// Every fix of every method, and its error, as the table reads them.
fn check_max(e: &Evaluation) {
    for m in &e.methods {
        let own = e.fixes_of(&m.name, m.granularity);
        let max = own.clone().map(|f| f.error_xyz_m()).fold(0.0, f64::max);
        assert_eq!(m.xyz_max_m, max, "{}", m.name);
        if m.failed > 0 {
            assert_eq!(m.xyz_max_m, f64::INFINITY);
        }
    }
}

/// On the example no fix ends at (within 0.3 m of) a sensor — the issue saw 6–7 m arrows ending
/// exactly on S2 and S3 — and the largest error is reported honestly.
#[test]
fn no_fix_of_the_example_collapses_onto_a_sensor() {
    let project = example_project().unwrap();
    let data = SiteData::aggregate(&project);
    let e = evaluate(&project, &data, &[], &EvalOptions::default());
    let sensors: Vec<_> = boresight::sim::example_true_poses()
        .into_iter()
        .map(|(_, p)| p.position_m)
        .chain(project.sensors.iter().map(|s| s.rough_pose.position_m))
        .collect();
    for f in &e.fixes {
        if let Some(x) = f.estimate {
            for s in &sensors {
                assert!(
                    (x - s).norm() >= 0.3,
                    "{} fix at {} ends at a sensor: {x:?}",
                    f.method,
                    f.point
                );
            }
        }
    }
    check_max(&e);
    for m in &e.methods {
        eprintln!(
            "{:<20} fixes {:>4} failed {:>3} 3D p50/p90/p95/max {:.3} {:.3} {:.3} {:.3} m",
            m.name, m.fixes, m.failed, m.xyz_m[0], m.xyz_m[1], m.xyz_m[2], m.xyz_max_m
        );
    }
    let flexible = &e.methods[0];
    // The degenerate ones are failed fixes now: counted, and the max says so.
    assert!(flexible.xyz_m[2] < 0.2, "{flexible:?}");
    assert_eq!(e.recommended().unwrap().name, "flexible");
}

fn data_dir() -> PathBuf {
    common::real_data_dir()
}

/// Real BLE data with the tag height known (`evaluate --height 1.1`, anchors fixed,
/// leave-one-out over run 1 of each use case): single-anchor fixes whose near-horizontal ray
/// meets the tag plane tens of metres (or 10⁹ m) away are failed fixes, so every fix that is
/// counted lies in the room's neighbourhood and is determined.
#[test]
fn far_single_anchor_fixes_on_real_data_are_failed_fixes() {
    use boresight::io::{SitePaths, import_site};
    use boresight::model::FixedParams;
    let dir = data_dir();
    assert!(
        dir.is_dir(),
        "the real data set is expected at {}",
        dir.display()
    );
    for run in ["uc1-run1", "uc2-run2"] {
        let paths = SitePaths {
            points: dir.join(format!("{run}-points.csv")),
            sensors: dir.join("sensors-nominal.csv"),
            aoa: dir.join(format!("{run}-aoa.csv")),
            visits: Some(dir.join(format!("{run}-visits.csv"))),
        };
        let mut project = import_site(&paths, run).unwrap().project;
        for s in &mut project.sensors {
            s.fixed = FixedParams::POSITION;
        }
        let data = SiteData::aggregate(&project);
        // Single-sample fixes (a dwell's aggregate has no such far fixes: it fails none here).
        let mut options = EvalOptions::per_sample();
        options.fix.known_z_m = Some(1.1);
        let e = evaluate(&project, &data, &[], &options);
        let [lo, hi] = boresight::locate::site_bounds_m(&project).unwrap();
        for m in &e.methods {
            let own: Vec<_> = e.fixes_of(&m.name, m.granularity).collect();
            let far = own
                .iter()
                .filter(|f| f.estimate.is_some() && f.error_xy_m() > 20.0)
                .count();
            let finite_max = own
                .iter()
                .map(|f| f.error_xy_m())
                .filter(|v| v.is_finite())
                .fold(0.0, f64::max);
            eprintln!(
                "{run} {:<20} fixes {:>4} failed {:>3} XY p50/p90/p95 {:.2} {:.2} {:.2} m, \
                 largest counted {finite_max:.2} m",
                m.name, m.fixes, m.failed, m.xy_m[0], m.xy_m[1], m.xy_m[2]
            );
            assert_eq!(far, 0, "{run} {}: fixes > 20 m off still counted", m.name);
            for f in &own {
                if let Some(x) = f.estimate {
                    assert!((0..3).all(|i| x[i] >= lo[i] && x[i] <= hi[i]), "{x:?}");
                }
            }
            assert!(m.failed > 0, "{run} {}", m.name);
            assert!(m.xy_m[2].is_finite(), "{run} {}: p95 {}", m.name, m.xy_m[2]);
        }
        check_max(&e);
    }
}

/// `boresight evaluate` on a site with no shared point prints why it could not evaluate, no
/// table and no recommendation; the JSON says it in `not_evaluated`; the exit code is 1.
#[test]
fn the_cli_says_it_could_not_evaluate() {
    // Removed when the test ends, passed or not.
    let temp = tempfile::Builder::new()
        .prefix("boresight-eval-big-")
        .tempdir()
        .unwrap();
    let dir = temp.path().to_path_buf();
    let path = dir.join("plain.ron");
    let text = boresight::io::project_to_string(&large_site(6, 3, 5, 1)).unwrap();
    std::fs::write(&path, text).unwrap();
    let run = |json: bool| {
        let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_boresight"));
        c.arg("evaluate").arg(&path);
        if json {
            c.arg("--json");
        }
        c.output().unwrap()
    };
    let table = run(false);
    let out = String::from_utf8_lossy(&table.stdout);
    assert_eq!(table.status.code(), Some(1), "{out}");
    assert!(
        out.contains("could not evaluate: none of the 18 held-out points was seen by 2 or more"),
        "{out}"
    );
    assert!(
        !out.contains("recommended") && !out.contains("3d50"),
        "{out}"
    );
    let json: serde_json::Value = serde_json::from_slice(&run(true).stdout).unwrap();
    assert!(
        json["not_evaluated"]
            .as_str()
            .unwrap()
            .starts_with("could not evaluate")
    );
    assert!(json["recommended"].is_null());
    assert_eq!(json["versus_manual"].as_array().unwrap().len(), 0);
}

/// Issue 8 item 2: a fix whose iteration does not descend ends "no descent", not "converged",
/// and is a failed fix; every fix with a position converged or reached the iteration limit.
/// The example had two fixes whose step-halving line search stalled (two of the four sensors
/// rejected as 30–60 σ outliers, the fit of the other two collapsing onto S3, within a
/// millimetre of it; before issue 8 they ended as converged with their positions counted).
/// On the least-squares core (Levenberg–Marquardt damping when halving fails) they descend the
/// rest of the way (to 0.15 mm and 6 µm) and fail at the sensor (rule 2), the degenerate
/// solution that satisfies its angles trivially: failed fixes either way, none without descent.
#[test]
fn a_fix_whose_line_search_accepts_no_step_is_a_failed_fix() {
    use boresight::locate::Implausible;
    let project = example_project().unwrap();
    let data = SiteData::aggregate(&project);
    let e = evaluate(&project, &data, &[], &EvalOptions::default());
    let stalled: Vec<_> = e
        .fixes
        .iter()
        .filter(|f| f.termination == FixTermination::NoDescent)
        .collect();
    let collapsed: Vec<_> = e
        .fixes
        .iter()
        .filter(|f| {
            matches!(
                f.termination,
                FixTermination::Implausible(Implausible::AtSensor { range_m, .. }) if range_m < 1e-3
            )
        })
        .collect();
    assert!(stalled.is_empty(), "{stalled:?}");
    assert_eq!(
        collapsed.len(),
        2,
        "the formerly stalled fixes: {collapsed:?}"
    );
    assert!(
        collapsed.iter().all(|f| f.estimate.is_none()),
        "{collapsed:?}"
    );

    // And every fix with a position ended converged (or at the iteration limit).
    assert!(
        e.fixes
            .iter()
            .filter(|f| f.estimate.is_some())
            .all(|f| matches!(
                f.termination,
                FixTermination::Converged | FixTermination::MaxIterations
            ))
    );
}
