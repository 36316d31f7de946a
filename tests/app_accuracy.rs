//! The Accuracy tab headless (egui_kittest): it says when it cannot evaluate and why (never a
//! verdict from zero fixes), shows progress with counts and can cancel, has a max column, and a
//! fix arrow on the site view names its point, epoch and error when hovered, and a granularity
//! selector switches the table and the CDFs between per-sample and per-dwell fixes.
#![cfg(feature = "gui")]
#![allow(clippy::unwrap_used)] // test helpers fail loudly

mod common;

use boresight::app::{AppOptions, BoresightApp};
use boresight::model::Project;
use boresight::session::Document;
use boresight::sim::{example_project, large_site, large_site_shared};
use common::TempDir;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;

fn harness(project: Project, dir: &TempDir) -> Harness<'static, BoresightApp> {
    let options = AppOptions::with_recovery_dir(dir.path("recovery"));
    let doc = Document::new(project, None);
    let mut h = Harness::builder()
        .with_size(egui::vec2(1366.0, 768.0))
        .with_max_steps(40)
        .build_eframe(move |cc| BoresightApp::new(&cc.egui_ctx, doc, options));
    h.run();
    h
}

/// Lets the evaluation start on its worker, waits for it, and settles.
fn settle(h: &mut Harness<'_, BoresightApp>) {
    h.step();
    h.step();
    h.state_mut().wait_for_accuracy();
    h.run();
}

/// A site where every point is seen by one sensor (as `simulate site`): the tab and the status
/// bar say it could not evaluate and why, and nothing is recommended — the issue saw 0 fixes,
/// "keep the rough poses" in red and an orange status bar.
#[test]
fn a_site_without_shared_points_says_it_cannot_evaluate() {
    let dir = TempDir::new("ui-acc-none");
    let mut h = harness(large_site(6, 3, 5, 1), &dir);
    h.get_by_label("Accuracy").click();
    settle(&mut h);
    let e = h.state().accuracy().unwrap();
    assert!(e.not_evaluated.is_some());
    h.get_by_label_contains(
        "Could not evaluate: none of the 18 held-out points was seen by 2 or more sensors at once",
    );
    h.get_by_label_contains("held-out fixes: could not evaluate");
    for verdict in [
        "keep the rough poses",
        "no calibration beats",
        "Recommended",
    ] {
        assert!(
            h.query_by_label_contains(verdict).is_none(),
            "no verdict from zero fixes: {verdict}"
        );
    }
    assert!(
        h.query_by_label("3D max").is_none(),
        "no table without fixes"
    );
}

/// While it runs, the tab shows points done / total and the fixes so far, and Cancel stops the
/// worker: the result says it was cancelled and judges nothing.
#[test]
fn a_running_evaluation_shows_counts_and_can_be_cancelled() {
    let dir = TempDir::new("ui-acc-cancel");
    // Above the automatic limit (50 000 samples): evaluated only on request.
    let mut h = harness(large_site_shared(200, 6, 25, 3), &dir);
    assert!(h.state().document().project().sample_count() > 50_000);
    // The site aggregates and solves on its worker first.
    h.state_mut().document_mut().finish();
    h.run();
    h.get_by_label("Accuracy").click();
    h.run();
    h.get_by_label("Evaluate").click();
    h.step();
    h.step();
    h.get_by_label_contains("fixes so far");
    h.get_by_label_contains("evaluating accuracy:");
    h.get_by_label("Cancel").click();
    h.step();
    h.state_mut().wait_for_accuracy();
    h.run();
    let e = h.state().accuracy().unwrap();
    assert!(
        matches!(
            e.not_evaluated,
            Some(boresight::locate::NotEvaluated::Cancelled { .. })
        ),
        "{:?}",
        e.not_evaluated
    );
    assert!(e.recommended().is_none());
    h.get_by_label_contains("Not evaluated: cancelled after");
    assert!(h.query_by_label("Cancel").is_none());
}

/// On the example the table has a "3D max" column, and hovering a fix arrow's head on the site
/// view names the point, the epoch and the error.
#[test]
fn hovering_a_fix_arrow_names_its_point_epoch_and_error() {
    let dir = TempDir::new("ui-acc-hover");
    let mut h = harness(example_project().unwrap(), &dir);
    h.get_by_label("Accuracy").click();
    settle(&mut h);
    h.get_by_label("3D max");
    // The plan view's transform, per axis from the two sensors farthest apart along it.
    let known: Vec<([f64; 2], egui::Pos2)> = {
        let app = h.state();
        app.plots()
            .sensors
            .iter()
            .map(|s| {
                (
                    s.rough[0].at,
                    app.site_view_position_of_sensor(&s.id).unwrap(),
                )
            })
            .collect()
    };
    let axis = |k: usize| {
        let screen = move |p: egui::Pos2| if k == 0 { p.x } else { p.y };
        let lo = known
            .iter()
            .min_by(|a, b| a.0[k].total_cmp(&b.0[k]))
            .unwrap();
        let hi = known
            .iter()
            .max_by(|a, b| a.0[k].total_cmp(&b.0[k]))
            .unwrap();
        let scale = (screen(hi.1) - screen(lo.1)) / (hi.0[k] - lo.0[k]) as f32;
        move |v: f64| screen(lo.1) + scale * (v - lo.0[k]) as f32
    };
    let (sx, sy) = (axis(0), axis(1));
    let to_screen = |x: f64, y: f64| egui::pos2(sx(x), sy(y));
    // The flexible fix with the largest error: its head stands out from the cluster.
    let (point, head) = {
        let e = h.state().accuracy().unwrap();
        let f = e
            .fixes
            .iter()
            .filter(|f| f.method == "flexible" && f.estimate.is_some())
            .max_by(|a, b| a.error_xyz_m().total_cmp(&b.error_xyz_m()))
            .unwrap();
        let x = f.estimate.unwrap();
        (f.point.clone(), to_screen(x.x, x.y))
    };
    assert!(h.query_by_label_contains("fix at ").is_none());
    for _ in 0..3 {
        h.hover_at(head);
        h.step();
    }
    h.run();
    let wanted = format!("fix at {point}, epoch ");
    // The tooltip (its label and the tooltip's own node carry the text).
    let tip = h.get_all_by_label_contains(&wanted).next().unwrap();
    let text = format!("{tip:?}");
    assert!(text.contains("3D error") && text.contains(" cm"), "{text}");
}

/// The tab shows one granularity at a time (issue 11): a "granularity" selector offers per
/// sample and per dwell on the untimed example (no time windows without times, and the tab
/// says so), a line per calibrated method gives its verdict at every granularity, and the CDF
/// follows the selection (five dwell fixes instead of hundreds of single-sample ones).
#[test]
fn the_granularity_selector_switches_the_table_and_the_cdf() {
    use boresight::locate::Granularity;
    let dir = TempDir::new("ui-acc-granularity");
    let mut h = harness(example_project().unwrap(), &dir);
    h.get_by_label("Accuracy").click();
    settle(&mut h);
    let (sample_fixes, dwell_fixes) = {
        let e = h.state().accuracy().unwrap();
        assert_eq!(
            e.granularities,
            vec![Granularity::Sample, Granularity::Dwell]
        );
        let fixes = |g| e.methods_at(g).next().unwrap().fixes;
        (fixes(Granularity::Sample), fixes(Granularity::Dwell))
    };
    assert_eq!(dwell_fixes, 5);
    assert_eq!(h.state().accuracy_granularity(), Granularity::Sample);
    let per_sample = h.state().accuracy_curve("flexible", 1).unwrap().len();
    h.get_by_label_contains("flexible vs manual:");
    assert!(
        h.get_all_by_label_contains("per dwell").count() >= 3,
        "a verdict per method"
    );
    h.get_by_label_contains("No 1 s windows: the samples have no times");
    h.get_by_label("granularity").click();
    h.run();
    assert!(
        h.query_by_label("1 s windows").is_none(),
        "no time windows offered"
    );
    h.get_by_label("per dwell").click();
    h.run();
    assert_eq!(h.state().accuracy_granularity(), Granularity::Dwell);
    let per_dwell = h.state().accuracy_curve("flexible", 1).unwrap().len();
    assert!(
        per_dwell < per_sample && per_dwell > 0,
        "the CDF follows: {per_dwell} points per dwell vs {per_sample} per sample ({dwell_fixes} vs {sample_fixes} fixes)"
    );
    // Switching back is a lookup of what the worker made, not a new evaluation.
    h.get_by_label("granularity").click();
    h.run();
    h.get_by_label("per sample").click();
    h.run();
    assert_eq!(
        h.state().accuracy_curve("flexible", 1).unwrap().len(),
        per_sample
    );
}
