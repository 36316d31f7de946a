//! `cargo bench --bench ui`: the app's CPU cost per frame (egui pass + tessellation; the GPU
//! draw is not included), headless through egui_kittest at 1366 × 768.
#![allow(clippy::unwrap_used)] // a benchmark that cannot set up should stop loudly
//!
//! * `frame/baseline_one_label` — a frame that draws one label: egui's own floor, the
//!   yardstick for the ratios.
//! * `frame/example_idle` — the embedded example, nothing changing.
//! * `frame/example_accuracy_tab` — the example with the Accuracy tab open (percentile table,
//!   XY and 3D CDFs of four methods, 509 fix arrows on the site view).
//! * `frame/real_data_accuracy_tab` — the real BLE use case 1 (runs 1+2 calibrate, 3+4 test)
//!   with the Accuracy tab open: 663 fixes per method, held-out residuals in every view.
//! * `frame/site_200_idle` — the 200-sensor benchmark site (200 × 30 points × 100 samples).
//! * `frame/site_200_drag_yaw` — the same while the user drags a sensor's yaw: each frame
//!   applies one edit (re-solve of that sensor, plot cache rebuild) and redraws.
//!
//! The budget is 16 ms per frame (60 Hz).

use std::hint::black_box;

use boresight::app::{AppCommand, AppOptions, BoresightApp};
use boresight::session::{Document, Edit, MergeKey};
use boresight::sim::{example_project, large_site};
use criterion::{Criterion, criterion_group, criterion_main};
use egui_kittest::Harness;

fn app_harness(doc: Document) -> Harness<'static, BoresightApp> {
    let mut h = Harness::builder()
        .with_size(egui::vec2(1366.0, 768.0))
        .build_eframe(move |cc| {
            BoresightApp::new(
                &cc.egui_ctx,
                doc,
                AppOptions {
                    recovery: None,
                    autosave_interval_s: 1e9,
                    frame_log: None,
                    capture: None,
                },
            )
        });
    h.state_mut().document_mut().finish();
    h.run_steps(4);
    h
}

/// The app with its Accuracy tab open and evaluated (table, two CDF plots, the fixes as arrows
/// on the site view).
fn accuracy_harness(doc: Document) -> Harness<'static, BoresightApp> {
    use egui_kittest::kittest::Queryable;
    let mut h = app_harness(doc);
    h.get_by_label("Accuracy").click();
    h.step();
    h.step();
    h.state_mut().wait_for_accuracy();
    h.run_steps(4);
    assert!(h.state().accuracy().is_some());
    h
}

/// The real BLE data as `scripts/real-data.sh` builds `uc1-a`: runs 1+2 calibrate (positions
/// fixed), runs 3+4 are test points — 663 fixes per method.
/// `None` (and the benchmark is skipped) without the data set beside the repository.
fn real_data_project() -> Option<boresight::model::Project> {
    use boresight::io::{SitePaths, import_run, import_site};
    let dir = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/data/ble-aoa-girolami");
    if !dir.is_dir() {
        eprintln!(
            "{} not found: real_data_accuracy_tab skipped",
            dir.display()
        );
        return None;
    }
    let file = |run: u32, what: &str| dir.join(format!("uc1-run{run}-{what}.csv"));
    let paths = SitePaths {
        points: file(1, "points"),
        sensors: dir.join("sensors-nominal.csv"),
        aoa: file(1, "aoa"),
        visits: Some(file(1, "visits")),
    };
    let mut p = import_site(&paths, "uc1-a").unwrap().project;
    for s in &mut p.sensors {
        s.fixed = boresight::model::FixedParams::POSITION;
    }
    for (run, role) in [
        (2, None),
        (3, Some(boresight::model::Role::Test)),
        (4, Some(boresight::model::Role::Test)),
    ] {
        p = import_run(
            &p,
            &file(run, "points"),
            &file(run, "aoa"),
            Some(&file(run, "visits")),
            role,
        )
        .unwrap()
        .project;
    }
    Some(p)
}

/// One frame: the egui pass and tessellating what it drew.
fn frame<S>(h: &mut Harness<'_, S>) {
    h.step();
    let out = h.output();
    let prims = h.ctx.tessellate(out.shapes.clone(), out.pixels_per_point);
    black_box(prims);
}

fn frames(c: &mut Criterion) {
    let mut g = c.benchmark_group("frame");
    g.sample_size(30);
    let mut baseline = Harness::builder()
        .with_size(egui::vec2(1366.0, 768.0))
        .build_ui(|ui| {
            ui.label("Boresight");
        });
    g.bench_function("baseline_one_label", |b| b.iter(|| frame(&mut baseline)));

    let mut example = app_harness(Document::new(example_project().unwrap(), None));
    g.bench_function("example_idle", |b| b.iter(|| frame(&mut example)));

    let mut accuracy = accuracy_harness(Document::new(example_project().unwrap(), None));
    g.bench_function("example_accuracy_tab", |b| b.iter(|| frame(&mut accuracy)));

    if let Some(project) = real_data_project() {
        let mut real = accuracy_harness(Document::new(project, None));
        g.bench_function("real_data_accuracy_tab", |b| b.iter(|| frame(&mut real)));
    }

    let mut site = app_harness(Document::new(large_site(200, 30, 100, 2), None));
    g.bench_function("site_200_idle", |b| b.iter(|| frame(&mut site)));

    let mut k = 0u64;
    g.bench_function("site_200_drag_yaw", |b| {
        b.iter(|| {
            k += 1;
            let mut s = site.state().document().project().sensors[17].clone();
            s.rough_pose.yaw_rad += if k.is_multiple_of(2) { 0.002 } else { -0.002 };
            let ctx = site.ctx.clone();
            site.state_mut().apply(
                &ctx,
                AppCommand::Edit {
                    edit: Edit::SetSensor {
                        index: 17,
                        sensor: Box::new(s),
                    },
                    label: "drag".into(),
                    merge: Some(MergeKey("drag".into())),
                },
            );
            frame(&mut site);
        })
    });
    g.finish();
}

criterion_group!(benches, frames);
criterion_main!(benches);
