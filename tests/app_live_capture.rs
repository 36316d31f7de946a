//! Live capture in the app, headless (egui_kittest), as an installer uses it: File > Live
//! capture, a source, select a point, Record, watch samples arrive, Stop, Next point. The
//! source here is a recorded Silicon Labs log replayed through the capture's real Replay
//! source (the MQTT and serial sources have their real-part tests in capture_sources.rs).
//! Angles are written in Silicon Labs' convention and mapped to CONVENTIONS.md's
//! (`boresight_to_silabs`), so the recording must give back the original samples.
#![cfg(feature = "gui")]
#![allow(clippy::unwrap_used)] // test helpers fail loudly

mod common;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use boresight::app::{AppCommand, BoresightApp, CaptureCommand};
use boresight::io::boresight_to_silabs;
use boresight::model::{Project, SampleSeries};
use boresight::sim::example_project;
use common::gui::{click, every_input_labelled, harness, solved};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;

/// The example without its samples at `point`, and a Silicon Labs log of those samples
/// (one tag, interleaved across locators, as they arrive), with one malformed message.
fn project_and_log(point: &str, dir: &Path) -> (Project, Vec<SampleSeries>, PathBuf) {
    let mut project = example_project().unwrap();
    let (taken, kept): (Vec<_>, Vec<_>) = project.samples.drain(..).partition(|s| s.point == point);
    project.samples = kept;
    let path = dir.join("capture.log");
    let mut log = std::fs::File::create(&path).unwrap();
    let longest = taken.iter().map(SampleSeries::len).max().unwrap();
    for k in 0..longest {
        for s in taken.iter().filter(|s| k < s.len()) {
            let (az, el) = boresight_to_silabs(s.azimuth_rad()[k], s.elevation_rad()[k]);
            writeln!(
                log,
                "silabs/aoa/angle/{}/ble-pd-tag1 {{\"azimuth\": {az:.12}, \"elevation\": {el:.12}, \"sequence\": {k}}}",
                s.sensor
            )
            .unwrap();
        }
        if k == 3 {
            writeln!(
                log,
                "silabs/aoa/angle/{}/ble-pd-tag1 {{\"azimuth\": \"x\", \"elevation\": 1}}",
                taken[0].sensor
            )
            .unwrap();
        }
    }
    (project, taken, path)
}

/// Steps the app (real time passes: the source runs on its own threads) until `done`.
fn run_until(h: &mut Harness<'_, BoresightApp>, what: &str, done: impl Fn(&BoresightApp) -> bool) {
    let start = Instant::now();
    while !done(h.state()) {
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "timed out waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(20));
        h.step();
    }
    h.run();
}

/// Connects to a replay of `log` at `speed`× real time, selects `point` and presses Record
/// (the shortcut path: connect and record in one go).
fn connect_and_record(h: &mut Harness<'_, BoresightApp>, log: &Path, point: &str, speed: f64) {
    let ctx = h.ctx.clone();
    h.state_mut().apply(
        &ctx,
        AppCommand::Capture(CaptureCommand::Connect(
            boresight::capture::CaptureSource::Replay {
                path: log.to_path_buf(),
                speed,
            },
        )),
    );
    h.state_mut().apply(
        &ctx,
        AppCommand::Select(boresight::app::Selection::Point(point.to_string())),
    );
    h.state_mut()
        .apply(&ctx, AppCommand::Capture(CaptureCommand::Toggle));
}

fn samples_at(p: &Project, point: &str) -> usize {
    p.samples
        .iter()
        .filter(|s| s.point == point)
        .map(SampleSeries::len)
        .sum()
}

#[test]
fn record_a_replayed_silabs_capture_at_a_point_and_it_solves_as_the_original() {
    let dir = tempfile::tempdir().unwrap();
    let original = example_project().unwrap();
    let point = original.points[4].id.clone();
    let (project, taken, log) = project_and_log(&point, dir.path());
    let expected: usize = taken.iter().map(SampleSeries::len).sum();
    let mut h = harness(project, dir.path());
    // File > Live capture…
    click(&mut h, "File");
    click(&mut h, "Live capture…");
    assert!(h.query_by_label("Connect").is_some(), "the window is open");
    click(&mut h, "Replay a log");
    h.get_by_label("Log file").click();
    h.run();
    h.get_by_label("Log file")
        .type_text(&log.display().to_string());
    h.run();
    every_input_labelled(&h);
    // Select the point (as in the Points table), then Record before connecting is refused
    // with a hint; after Connect it records.
    let ctx = h.ctx.clone();
    h.state_mut().apply(
        &ctx,
        AppCommand::Select(boresight::app::Selection::Point(point.clone())),
    );
    h.run();
    // At real time (×1), so Record is pressed while samples still arrive.
    click(&mut h, "Connect");
    run_until(&mut h, "the replay to start", |a| {
        a.live_capture().recorder().counts().samples > 0
    });
    click(&mut h, "Record");
    assert!(h.state().live_capture().recorder().recording().is_some());
    run_until(&mut h, "the replay to end", |a| {
        matches!(
            a.live_capture().recorder().connection(),
            boresight::session::Connection::Ended(_)
        )
    });
    click(&mut h, "Stop");
    let rec = h.state().live_capture().recorder();
    let c = rec.counts();
    assert_eq!(c.malformed, 1, "the bad payload is counted");
    assert!(rec.last_malformed().unwrap().contains("azimuth"));
    // Samples that came before Record are not at the point; every one after is.
    let recorded = samples_at(h.state().document().project(), &point);
    assert_eq!(recorded, c.recorded);
    assert_eq!(c.samples, expected);
    assert!(recorded > 0 && recorded <= expected);
    assert!(h.state().document().is_dirty());
    // Recorded at real time over seconds: many additions, one undo step, labelled with all.
    let label = format!("record {recorded} samples at {point}");
    assert_eq!(h.state().document().undo_label(), Some(label.as_str()));
    solved(&mut h);
    assert!(h.state().document().report(0).is_some());
    let ctx = h.ctx.clone();
    h.state_mut().apply(&ctx, AppCommand::Undo);
    assert_eq!(samples_at(h.state().document().project(), &point), 0);
}

#[test]
fn a_whole_replay_recorded_gives_the_original_samples_and_poses() {
    let dir = tempfile::tempdir().unwrap();
    let original = example_project().unwrap();
    let point = original.points[2].id.clone();
    let (project, taken, log) = project_and_log(&point, dir.path());
    let expected: usize = taken.iter().map(SampleSeries::len).sum();
    let mut h = harness(project, dir.path());
    let ctx = h.ctx.clone();
    // Record from the first sample: connect and record in one go (the shortcut path).
    connect_and_record(&mut h, &log, &point, 20.0);
    assert!(h.state().live_capture().recorder().recording().is_some());
    run_until(&mut h, "the replay to end", |a| {
        matches!(
            a.live_capture().recorder().connection(),
            boresight::session::Connection::Ended(_)
        )
    });
    h.state_mut()
        .apply(&ctx, AppCommand::Capture(CaptureCommand::Toggle));
    assert!(h.state().live_capture().recorder().recording().is_none());
    let p = h.state().document().project().clone();
    assert_eq!(samples_at(&p, &point), expected);
    for s in &taken {
        let got = p
            .samples
            .iter()
            .find(|x| x.point == point && x.sensor == s.sensor)
            .unwrap();
        for (a, b) in got.azimuth_rad().iter().zip(s.azimuth_rad()) {
            assert!((a - b).abs() < 1e-9, "{a} vs {b}");
        }
        for (a, b) in got.elevation_rad().iter().zip(s.elevation_rad()) {
            assert!((a - b).abs() < 1e-9, "{a} vs {b}");
        }
    }
    solved(&mut h);
    let batch = boresight::solve::SiteCalibration::run(&original);
    for (i, cal) in batch.sensors.iter().enumerate() {
        let live = h.state().document().report(i).unwrap();
        assert!(
            (live.pose.position_m - cal.report.pose.position_m).norm() < 1e-6,
            "sensor {i}"
        );
    }
    // Next point: stops and records at the point after it.
    h.state_mut()
        .apply(&ctx, AppCommand::Capture(CaptureCommand::RecordNext));
    let next = &original.points[3].id;
    assert_eq!(
        h.state()
            .live_capture()
            .recorder()
            .recording()
            .map(|r| r.point.clone()),
        Some(next.clone())
    );
    // One undo takes the whole first recording back.
    h.state_mut()
        .apply(&ctx, AppCommand::Capture(CaptureCommand::Stop));
    let ctx = h.ctx.clone();
    h.state_mut().apply(&ctx, AppCommand::Undo);
    assert_eq!(samples_at(h.state().document().project(), &point), 0);
}

/// The point being recorded at is deleted: the next addition is refused, the recording stops
/// and the status bar says why; what was recorded before went out with the point, and one
/// Undo brings the point back with it.
#[test]
fn deleting_the_point_being_recorded_at_stops_the_recording_and_says_why() {
    let dir = tempfile::tempdir().unwrap();
    let original = example_project().unwrap();
    let point = original.points[4].id.clone();
    let (project, _, log) = project_and_log(&point, dir.path());
    let index = project.points.iter().position(|p| p.id == point).unwrap();
    let mut h = harness(project, dir.path());
    let ctx = h.ctx.clone();
    connect_and_record(&mut h, &log, &point, 1.0);
    run_until(&mut h, "a first addition", |a| {
        samples_at(a.document().project(), &point) > 0
    });
    h.state_mut().apply(&ctx, AppCommand::DeletePoint(index));
    run_until(&mut h, "the recording to stop", |a| {
        a.live_capture().recorder().recording().is_none()
    });
    let status = h.state().status().to_string();
    assert!(status.starts_with("Recording stopped: "), "{status}");
    assert!(status.contains(&point), "{status}");
    let p = h.state().document().project();
    assert!(p.points.iter().all(|q| q.id != point));
    assert_eq!(samples_at(p, &point), 0);
    h.state_mut().apply(&ctx, AppCommand::Undo);
    assert!(samples_at(h.state().document().project(), &point) > 0);
}
