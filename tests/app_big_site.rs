//! The app on a 200-sensor site (issue 9, "Nothing blocks the UI thread"): edits, Save through
//! the in-app prompt, autosave, Open and an import, with no frame touching a file; every file
//! job shows its progress and can be cancelled, and a cancelled one changes nothing; autosave
//! writes only what changed.
//!
//! The file worker is held (`hold_file_worker`) to see a job's progress row and press Cancel
//! while it runs; nothing here measures time (frame times are the business of
//! `scripts/frame-times.sh` and `cargo bench --bench ui`).
#![cfg(feature = "gui")]
#![allow(clippy::unwrap_used)] // test helpers fail loudly

mod common;

use std::path::Path;

use boresight::app::{AppCommand, AppOptions, BoresightApp, ImportKind, JobKind, Modal};
use boresight::session::Document;
use boresight::sim::large_site;
use common::TempDir;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;

/// 200 sensors × 5 points × 60 samples: 60 000 samples, above the threshold where aggregation
/// goes to the solve worker, small enough for the test profile.
fn site() -> boresight::model::Project {
    large_site(200, 5, 60, 2)
}

/// No frame since the last call read, wrote or serialised a file.
fn no_file_access(when: &str) {
    let on_ui = boresight::io::take_ui_thread_accesses();
    assert!(
        on_ui.is_empty(),
        "{when}: file work on the UI thread: {on_ui:?}"
    );
}

/// `n` frames, each checked.
fn frames(h: &mut Harness<'_, BoresightApp>, n: usize) {
    for _ in 0..n {
        h.step();
        no_file_access("a frame");
    }
}

/// Lets the solve and the file worker finish and takes their results in, as the next frames
/// would.
fn settle(h: &mut Harness<'_, BoresightApp>) {
    let ctx = h.ctx.clone();
    // Twice: a result's frame may start more work (the autosave tick after a write).
    for _ in 0..2 {
        h.state_mut().document_mut().finish();
        h.state_mut().wait_for_files(&ctx);
        h.run();
        no_file_access("settling");
    }
}

fn command(h: &mut Harness<'_, BoresightApp>, c: AppCommand) {
    let ctx = h.ctx.clone();
    h.state_mut().apply(&ctx, c);
    frames(h, 1);
}

fn edit_yaw(h: &mut Harness<'_, BoresightApp>, deg: f64) {
    h.get_by_label("S000 rough yaw (°)")
        .set_value_accesskit(deg);
    frames(h, 2);
}

fn recovery_file(dir: &Path) -> Option<std::path::PathBuf> {
    std::fs::read_dir(dir)
        .ok()?
        .filter_map(Result::ok)
        .map(|e| e.path())
        .find(|p| p.extension().is_some_and(|x| x == "ron"))
}

#[test]
fn a_big_site_is_edited_saved_autosaved_opened_and_imported_without_a_frame_waiting() {
    let dir = TempDir::new("big-site-app");
    let recovery = dir.path("recovery");
    let site_file = dir.path("big.ron");
    // An AOA file for two existing (sensor, point) pairs, to import.
    let mut aoa = String::from("sensor,point,azimuth,elevation\n");
    for k in 0..40 {
        let d = f64::from(k) * 0.01;
        aoa.push_str(&format!("S000,S000-P00,{:.3},{:.3}\n", 1.0 + d, -5.0 + d));
        aoa.push_str(&format!("S001,S001-P01,{:.3},{:.3}\n", -2.0 + d, -7.0 + d));
    }
    let aoa_file = dir.file("more-aoa.csv", &aoa);

    let options = AppOptions {
        // The autosave tick runs every frame: only a change may cause a write.
        autosave_interval_s: 0.0,
        ..AppOptions::with_recovery_dir(&recovery)
    };
    let doc = Document::new(site(), None);
    let mut h = Harness::builder()
        .with_size(egui::vec2(1366.0, 768.0))
        .with_max_steps(40)
        .build_eframe(move |cc| BoresightApp::new(&cc.egui_ctx, doc, options));
    frames(&mut h, 3);
    settle(&mut h);

    // --- Autosave writes only what changed, and never queues behind its own write.
    assert_eq!(h.state().recovery_writes(), 0, "nothing to recover yet");
    edit_yaw(&mut h, 12.0);
    settle(&mut h);
    assert_eq!(h.state().recovery_writes(), 1);
    let written = recovery_file(&recovery).expect("the recovery file");
    let before = std::fs::metadata(&written).unwrap().modified().unwrap();
    frames(&mut h, 20);
    settle(&mut h);
    assert_eq!(
        h.state().recovery_writes(),
        1,
        "20 autosave ticks with nothing changed wrote nothing"
    );
    assert_eq!(
        std::fs::metadata(&written).unwrap().modified().unwrap(),
        before
    );
    // While a write is in flight (held), further edits and ticks queue no second one.
    h.state().hold_file_worker();
    edit_yaw(&mut h, 13.0);
    let a = h.state().file_activity().expect("the recovery write runs");
    assert_eq!(a.kind, JobKind::Autosave);
    edit_yaw(&mut h, 14.0);
    frames(&mut h, 5);
    let a = h.state().file_activity().unwrap();
    assert_eq!(
        (a.kind, a.queued),
        (JobKind::Autosave, 0),
        "one write, none queued"
    );
    assert!(
        h.query_all_by_label_contains("Writing the recovery file")
            .count()
            >= 1
    );
    h.state().release_file_worker();
    settle(&mut h);
    // The write in flight had state 13°; the next tick wrote 14°.
    assert_eq!(h.state().recovery_writes(), 3);
    frames(&mut h, 5);
    settle(&mut h);
    assert_eq!(h.state().recovery_writes(), 3);

    // --- Save through the in-app prompt; cancelled first, while it runs.
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::S);
    frames(&mut h, 2);
    assert!(
        h.state().path_prompt().is_some(),
        "a new site asks for a path"
    );
    h.get_by_label("Path").focus();
    frames(&mut h, 1);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.get_by_label("Path")
        .type_text(&site_file.display().to_string());
    frames(&mut h, 1);
    h.state().hold_file_worker();
    h.get_by_label("Save").click();
    frames(&mut h, 3);
    let a = h.state().file_activity().expect("the save runs");
    assert_eq!(a.kind, JobKind::Save);
    // The prompt shows the save's progress and its Cancel.
    assert!(h.query_all_by_label_contains("Saving").count() >= 1);
    h.get_by_label("Cancel").click();
    frames(&mut h, 2);
    h.state().release_file_worker();
    settle(&mut h);
    assert!(!site_file.exists(), "a cancelled save writes nothing");
    assert!(
        h.state().document().is_dirty(),
        "and the project is still unsaved"
    );
    assert!(h.state().document().path().is_none());
    h.get_by_label_contains("Cancelled");
    assert!(
        h.state().status().contains("cancelled"),
        "{}",
        h.state().status()
    );
    // Save again: written.
    h.get_by_label("Save").click();
    frames(&mut h, 2);
    settle(&mut h);
    assert!(site_file.exists());
    assert!(!h.state().document().is_dirty());
    assert_eq!(h.state().document().path(), Some(site_file.as_path()));
    assert!(h.state().path_prompt().is_none());
    assert!(
        recovery_file(&recovery).is_none(),
        "a save deletes the recovery file"
    );
    let saved = h.state().document().project().clone();

    // --- Export (on the worker too).
    command(
        &mut h,
        AppCommand::Export {
            path: dir.path("sensors.csv"),
            format: boresight::app::ExportFormat::Csv,
        },
    );
    settle(&mut h);
    assert!(dir.path("sensors.csv").exists());

    // --- Open, cancelled while it reads: the open project (with its unsaved edit) stays.
    edit_yaw(&mut h, 20.0);
    settle(&mut h);
    let edited = h.state().document().project().clone();
    h.state().hold_file_worker();
    command(&mut h, AppCommand::Open(site_file.clone()));
    frames(&mut h, 2);
    h.get_by_label("Discard changes").click();
    frames(&mut h, 3);
    assert!(matches!(h.state().modal(), Some(Modal::Busy(_))));
    let a = h.state().file_activity().expect("the open runs");
    assert_eq!(a.kind, JobKind::Open);
    assert!(a.fraction.is_some(), "the file's size is the total");
    // The progress bar (its text is the percentage) and Cancel, in the opening window.
    assert!(h.query_all_by_label("0 %").count() >= 1);
    assert!(h.query_all_by_label_contains("Opening").count() >= 1);
    h.get_by_label("Cancel").click();
    frames(&mut h, 2);
    h.state().release_file_worker();
    settle(&mut h);
    assert!(h.state().modal().is_none());
    assert!(
        h.state().status().contains("cancelled"),
        "{}",
        h.state().status()
    );
    assert!(h.state().document().project() == &edited, "untouched");
    assert!(
        h.state().document().is_dirty(),
        "still with its unsaved edit"
    );
    // Open for real.
    command(&mut h, AppCommand::Open(site_file.clone()));
    frames(&mut h, 2);
    h.get_by_label("Discard changes").click();
    frames(&mut h, 2);
    settle(&mut h);
    assert_eq!(h.state().document().path(), Some(site_file.as_path()));
    let opened = h.state().document().project();
    assert!(
        opened
            .sensors
            .iter()
            .map(|s| &s.id)
            .eq(saved.sensors.iter().map(|s| &s.id)),
        "the saved sensors"
    );
    let yaw = opened.sensors[0].rough_pose.yaw_rad.to_degrees();
    assert!(
        (yaw - 14.0).abs() < 1e-9,
        "the saved edit, not the discarded one: {yaw}"
    );
    assert_eq!(
        h.state().document().project().sample_count(),
        saved.sample_count()
    );

    // --- Import samples: the read is cancelled once (nothing changes), then previewed and
    // imported.
    let samples_before = h.state().document().project().sample_count();
    h.state().hold_file_worker();
    command(
        &mut h,
        AppCommand::PreviewImport {
            kind: ImportKind::Samples,
            path: aoa_file.clone(),
        },
    );
    frames(&mut h, 2);
    let a = h.state().file_activity().expect("the read runs");
    assert_eq!(a.kind, JobKind::Import);
    assert!(h.query_all_by_label_contains("Reading").count() >= 1);
    h.get_by_label("Cancel").click();
    frames(&mut h, 2);
    h.state().release_file_worker();
    settle(&mut h);
    assert!(
        h.query_all_by_label_contains("cancelled: nothing changed")
            .count()
            >= 1
    );
    assert!(
        h.state().import_dialog().unwrap().note.is_some(),
        "said in the window"
    );
    assert_eq!(
        h.state().document().project().sample_count(),
        samples_before
    );
    assert!(!h.state().document().is_dirty());
    h.get_by_label("Preview").click();
    frames(&mut h, 2);
    settle(&mut h);
    h.get_by_label_contains("80 samples in 2 (sensor, point) pairs added");
    h.get_by_label("Import").click();
    frames(&mut h, 2);
    settle(&mut h);
    assert_eq!(
        h.state().document().project().sample_count(),
        samples_before + 80
    );
    assert!(h.state().import_dialog().is_none());
    no_file_access("the end");
}
