//! Accuracy evaluation: fixes at points with known positions, per calibration method
//! (CONVENTIONS "Accuracy reports": method names, failed fixes count as the largest errors).
#![allow(clippy::unwrap_used)] // test helpers fail loudly

use boresight::geometry::Pose;
// Single-sample fixes throughout (windowed ones: tests/evaluate_windows.rs).
use boresight::locate::{EvalOptions, Holdout, PoseSet, evaluate, pose_sets};
use boresight::model::Role;
use boresight::sim::{example_project, example_true_poses};
use boresight::solve::SiteData;

fn names(e: &boresight::locate::Evaluation) -> Vec<&str> {
    e.methods.iter().map(|m| m.name.as_str()).collect()
}

#[test]
fn the_example_is_evaluated_on_its_test_points_for_every_method() {
    let project = example_project().unwrap();
    let data = SiteData::aggregate(&project);
    let truth = PoseSet {
        name: "truth".into(),
        poses: example_true_poses()
            .into_iter()
            .map(|(_, p)| Some(p))
            .collect(),
    };
    let e = evaluate(&project, &data, &[truth], &EvalOptions::per_sample());
    assert_eq!(e.holdout, Holdout::TestPoints);
    assert_eq!(
        names(&e),
        [
            "flexible",
            "single-point",
            "multi-point-median",
            "manual",
            "truth"
        ]
    );
    for m in &e.methods {
        eprintln!(
            "{:<20} fixes {:>4} failed {:>3}  xy p50/p90/p95 {:.3} {:.3} {:.3} m  3D {:.3} {:.3} {:.3} m",
            m.name,
            m.fixes,
            m.failed,
            m.xy_m[0],
            m.xy_m[1],
            m.xy_m[2],
            m.xyz_m[0],
            m.xyz_m[1],
            m.xyz_m[2]
        );
    }
    let get = |n: &str| e.methods.iter().find(|m| m.name == n).unwrap();
    let (flexible, manual, truth) = (get("flexible"), get("manual"), get("truth"));
    let tests = project
        .points
        .iter()
        .filter(|p| p.role == Role::Test)
        .count();
    assert!(
        flexible.fixes >= 100 * tests,
        "one fix per epoch: {}",
        flexible.fixes
    );
    // Only the few degenerate fixes fail (a multipath epoch whose fit collapses onto a sensor:
    // the fix rule of docs/accuracy.md; the true poses lose the same ones).
    assert!(flexible.failed * 100 <= flexible.fixes, "{flexible:?}");
    assert_eq!(flexible.failed, truth.failed);
    // The calibrated poses locate as well as the true ones (within 10 %), and far better than
    // the rough poses as typed.
    assert!(
        flexible.xyz_m[1] < 1.1 * truth.xyz_m[1],
        "{flexible:?} vs {truth:?}"
    );
    assert!(
        manual.xyz_m[1] > 3.0 * flexible.xyz_m[1],
        "{manual:?} vs {flexible:?}"
    );
    assert!(flexible.xy_m[1] <= flexible.xyz_m[1]);
    for f in e.fixes.iter().filter(|f| f.method == "flexible") {
        assert!(
            project
                .points
                .iter()
                .any(|p| p.id == f.point && p.role == Role::Test)
        );
    }
}

#[test]
fn perturbed_poses_shift_the_cdf_the_right_way() {
    let project = example_project().unwrap();
    let data = SiteData::aggregate(&project);
    let truth: Vec<Pose> = example_true_poses().into_iter().map(|(_, p)| p).collect();
    let turned = |deg: f64| PoseSet {
        name: format!("yaw+{deg}"),
        poses: truth
            .iter()
            .map(|p| {
                let mut p = *p;
                p.yaw_rad += deg.to_radians();
                Some(p)
            })
            .collect(),
    };
    let e = evaluate(
        &project,
        &data,
        &[turned(0.0), turned(2.0), turned(5.0)],
        &EvalOptions::per_sample(),
    );
    let p90: Vec<f64> = e.methods[4..].iter().map(|m| m.xyz_m[1]).collect();
    assert!(p90[0] < p90[1] && p90[1] < p90[2], "{p90:?}");
}

/// Leave-one-out: the point left out never influences the poses that locate it.
#[test]
fn leave_one_out_is_honest() {
    let mut project = example_project().unwrap();
    // No test points: every point is a calibration point, so each is left out in turn.
    for p in &mut project.points {
        p.role = Role::Calibration;
    }
    let data = SiteData::aggregate(&project);
    let e = evaluate(&project, &data, &[], &EvalOptions::per_sample());
    assert_eq!(e.holdout, Holdout::LeaveOneOut);
    let q = project.points[4].id.clone();
    // The poses that locate q equal those calibrated from a project that never had q's samples.
    let held_out = pose_sets(&project, &data, Some(&q));
    let mut without = project.clone();
    without.samples.retain(|s| s.point != q);
    let from_scratch = pose_sets(&without, &SiteData::aggregate(&without), None);
    assert_eq!(held_out, from_scratch);
    // And they differ from the poses calibrated with q (so the test can fail).
    assert_ne!(pose_sets(&project, &data, None)[0], held_out[0]);
    let flexible = &e.methods[0];
    // Only the few degenerate fixes fail (the fix rule of docs/accuracy.md).
    assert!(flexible.failed * 100 <= flexible.fixes, "{flexible:?}");
    assert!(flexible.fixes >= 100 * project.points.len());
}

/// With fewer than five held-out places the verdict says it cannot tell, rather than
/// recommending anything — even where the calibration is in fact far better.
#[test]
fn too_few_held_out_places_cannot_decide() {
    use boresight::locate::{MIN_POINTS, Verdict};
    let mut project = example_project().unwrap();
    for id in ["T4", "T5"] {
        let i = project.point_index(id).unwrap();
        project.points[i].role = Role::Calibration;
    }
    let data = SiteData::aggregate(&project);
    let e = evaluate(&project, &data, &[], &EvalOptions::per_sample());
    const { assert!(3 < MIN_POINTS) };
    assert_eq!(e.too_few_places(), Some(3));
    assert!(
        e.comparisons()
            .iter()
            .all(|c| c.verdict == Verdict::TooFewPlaces && c.difference_interval_m[0][0].is_nan())
    );
    // The full example (5 test places) does decide.
    let full = example_project().unwrap();
    let e = evaluate(
        &full,
        &SiteData::aggregate(&full),
        &[],
        &EvalOptions::per_sample(),
    );
    assert_eq!(e.too_few_places(), None);
    assert_eq!(e.recommended().unwrap().name, "flexible");
}

/// In leave-one-out a saved pose set was calibrated with every point: it is reported, but
/// never compared with the rough poses or recommended.
#[test]
fn saved_pose_sets_are_not_judged_as_held_out_in_leave_one_out() {
    let mut project = example_project().unwrap();
    for p in &mut project.points {
        p.role = Role::Calibration;
    }
    let data = SiteData::aggregate(&project);
    let truth = PoseSet {
        name: "surveyed".into(),
        poses: example_true_poses()
            .into_iter()
            .map(|(_, p)| Some(p))
            .collect(),
    };
    let e = evaluate(&project, &data, &[truth], &EvalOptions::per_sample());
    assert_eq!(e.holdout, Holdout::LeaveOneOut);
    assert!(names(&e).contains(&"surveyed"));
    assert_eq!(e.not_held_out, ["surveyed"]);
    assert!(e.comparisons().iter().all(|c| c.name != "surveyed"));
    assert_ne!(e.recommended().unwrap().name, "surveyed");
}
