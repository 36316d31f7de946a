//! Live capture at a point, UI-free: the recorder turns a source's events into
//! `Edit::AppendSamples` applied through the document, so a recording is undoable, re-solves
//! live and ends up exactly as an import of the same samples would. Samples are in the
//! CONVENTIONS.md frame (azimuth about +z from the boresight, radians inside).
#![allow(clippy::unwrap_used)] // test helpers fail loudly

use std::time::{Duration, Instant};

use boresight::capture::{CaptureEvent, LiveSample};
use boresight::model::{Project, SampleSeries};
use boresight::session::{Connection, Document, Edit, RecordError, Recorder};
use boresight::sim::example_project;
use boresight::solve::SiteCalibration;

/// The example without its samples at `point`, and those samples.
fn without_point(point: &str) -> (Project, Vec<SampleSeries>) {
    let mut project = example_project().unwrap();
    let (taken, kept): (Vec<_>, Vec<_>) = project.samples.drain(..).partition(|s| s.point == point);
    project.samples = kept;
    (project, taken)
}

/// The samples of `series` as a source would send them, interleaved across sensors.
fn as_live(series: &[SampleSeries], tag: &str) -> Vec<LiveSample> {
    let longest = series.iter().map(SampleSeries::len).max().unwrap_or(0);
    let mut out = Vec::new();
    for k in 0..longest {
        for s in series.iter().filter(|s| k < s.len()) {
            out.push(LiveSample {
                tag: tag.into(),
                sensor: s.sensor.clone(),
                azimuth_rad: s.azimuth_rad()[k],
                elevation_rad: s.elevation_rad()[k],
                time_s: s.time_s().get(k).copied(),
            });
        }
    }
    out
}

/// Feeds `samples` in batches of `batch`, `step` apart, flushing into the document as the app
/// does each frame; returns the time after the last batch.
fn record(
    doc: &mut Document,
    recorder: &mut Recorder,
    samples: Vec<LiveSample>,
    batch: usize,
    mut now: Instant,
    step: Duration,
) -> Instant {
    for chunk in samples.chunks(batch) {
        recorder.feed(CaptureEvent::Samples(chunk.to_vec()), doc.project(), now);
        if let Some((edit, label, key)) = recorder.take_edit(now, false) {
            doc.apply(edit, label, Some(key)).unwrap();
        }
        now += step;
    }
    now
}

fn sorted_samples(p: &Project, point: &str) -> Vec<(String, Vec<f64>, Vec<f64>)> {
    let mut v: Vec<_> = p
        .samples
        .iter()
        .filter(|s| s.point == point)
        .map(|s| {
            (
                s.sensor.clone(),
                s.azimuth_rad().to_vec(),
                s.elevation_rad().to_vec(),
            )
        })
        .collect();
    v.sort_by(|a, b| a.0.cmp(&b.0));
    v
}

#[test]
fn a_recording_at_a_point_equals_importing_its_samples_and_solves_the_same() {
    let original = example_project().unwrap();
    let point = original.points[2].id.clone();
    let (project, taken) = without_point(&point);
    assert!(!taken.is_empty());
    let mut doc = Document::new(project, None);
    let mut recorder = Recorder::connecting();
    let t0 = Instant::now();
    recorder.feed(
        CaptureEvent::Connected {
            description: "test".into(),
        },
        doc.project(),
        t0,
    );
    recorder.start(&point, None, doc.project(), t0).unwrap();
    let live = as_live(&taken, "tag-1");
    let n = live.len();
    let t = record(
        &mut doc,
        &mut recorder,
        live,
        7,
        t0,
        Duration::from_millis(100),
    );
    if let Some((edit, label, key)) = recorder.stop(t) {
        doc.apply(edit, label, Some(key)).unwrap();
    }
    assert!(recorder.recording().is_none());
    assert_eq!(recorder.counts().recorded, n);
    assert_eq!(sorted_samples(doc.project(), &point), {
        let mut p = original.clone();
        p.samples.retain(|s| s.point == point);
        sorted_samples(&p, &point)
    });
    // The live solve of the recorded project is the batch solve of the original.
    doc.finish();
    let batch = SiteCalibration::run(&original);
    for (i, cal) in batch.sensors.iter().enumerate() {
        let live = doc.report(i).unwrap();
        let (a, b) = (live.pose, cal.report.pose);
        assert!(
            (a.position_m - b.position_m).norm() < 1e-9,
            "sensor {i}: {a:?} vs {b:?}"
        );
        assert!((a.yaw_rad - b.yaw_rad).abs() < 1e-9, "sensor {i}");
    }
    // The whole recording (many flushes) is one undo step, and undo/redo are exact.
    let recorded = doc.project().clone();
    let label = format!("record {n} samples at {point}");
    assert_eq!(
        doc.undo_label(),
        Some(label.as_str()),
        "the label counts the whole recording"
    );
    assert_eq!(doc.undo().unwrap(), Some(label));
    assert!(doc.project().samples.iter().all(|s| s.point != point));
    assert_eq!(doc.undo().unwrap(), None);
    doc.redo().unwrap();
    assert!(doc.project().samples == recorded.samples, "redo is exact");
}

#[test]
fn recording_appends_to_what_the_point_had_and_undo_restores_it_exactly() {
    let original = example_project().unwrap();
    let point = original.points[0].id.clone();
    let mut doc = Document::new(original.clone(), None);
    let sensor = original.sensors[1].id.clone();
    let before_len = original
        .samples
        .iter()
        .find(|s| s.point == point && s.sensor == sensor)
        .map_or(0, SampleSeries::len);
    let mut recorder = Recorder::connecting();
    let t0 = Instant::now();
    recorder.start(&point, None, doc.project(), t0).unwrap();
    let extra: Vec<LiveSample> = (0..25)
        .map(|k| LiveSample {
            tag: "t".into(),
            sensor: sensor.clone(),
            azimuth_rad: 0.1 + 1e-3 * k as f64,
            elevation_rad: -0.05,
            time_s: None,
        })
        .collect();
    let t = record(
        &mut doc,
        &mut recorder,
        extra,
        4,
        t0,
        Duration::from_millis(150),
    );
    if let Some((edit, label, key)) = recorder.stop(t) {
        doc.apply(edit, label, Some(key)).unwrap();
    }
    let series = doc
        .project()
        .samples
        .iter()
        .find(|s| s.point == point && s.sensor == sensor)
        .unwrap();
    assert_eq!(series.len(), before_len + 25);
    assert!((series.azimuth_rad()[before_len + 24] - 0.124).abs() < 1e-12);
    doc.undo().unwrap();
    // The samples are the original's again, in the same order (the solve is recomputed).
    assert!(
        doc.project().samples == original.samples,
        "undo restores the samples"
    );
}

#[test]
fn other_tags_unknown_sensors_and_malformed_messages_are_counted_not_recorded() {
    let project = example_project().unwrap();
    let point = project.points[1].id.clone();
    let known = project.sensors[0].id.clone();
    let mut doc = Document::new(project.clone(), None);
    let mut recorder = Recorder::connecting();
    let t0 = Instant::now();
    let s = |tag: &str, sensor: &str| LiveSample {
        tag: tag.into(),
        sensor: sensor.into(),
        azimuth_rad: 0.2,
        elevation_rad: 0.1,
        time_s: Some(1.0),
    };
    // Two tags heard: Record must ask which.
    recorder.feed(
        CaptureEvent::Samples(vec![s("a", &known), s("b", &known)]),
        doc.project(),
        t0,
    );
    assert!(matches!(
        recorder.start(&point, None, doc.project(), t0),
        Err(RecordError::WhichTag(t)) if t == "a, b"
    ));
    assert!(matches!(
        recorder.start("nowhere", None, doc.project(), t0),
        Err(RecordError::NoSuchPoint(_))
    ));
    recorder.tag = Some("a".into());
    recorder.start(&point, None, doc.project(), t0).unwrap();
    recorder.feed(
        CaptureEvent::Samples(vec![s("a", &known), s("b", &known), s("a", "S-unknown")]),
        doc.project(),
        t0,
    );
    recorder.feed(
        CaptureEvent::Malformed {
            error: "line 3: 'azimuth': \"x\" is not a number".into(),
            raw: "+UUDF:...".into(),
        },
        doc.project(),
        t0,
    );
    recorder.feed(
        CaptureEvent::Disconnected {
            reason: "connection refused".into(),
            retrying: true,
        },
        doc.project(),
        t0,
    );
    recorder.feed(
        CaptureEvent::Disconnected {
            reason: "connection refused".into(),
            retrying: true,
        },
        doc.project(),
        t0,
    );
    let c = recorder.counts();
    assert_eq!(
        (c.samples, c.recorded, c.other_tag, c.unknown_sensor),
        (5, 1, 1, 1)
    );
    assert_eq!((c.malformed, c.disconnects), (1, 1));
    assert!(recorder.last_malformed().unwrap().contains("not a number"));
    assert!(!recorder.sensors()["S-unknown"].in_project);
    assert!(matches!(
        recorder.connection(),
        Connection::Disconnected { retrying: true, .. }
    ));
    // What was recorded before the drop is in the project once flushed.
    let (edit, label, key) = recorder.stop(t0 + Duration::from_secs(1)).unwrap();
    doc.apply(edit, label, Some(key)).unwrap();
    let n_after = doc
        .project()
        .samples
        .iter()
        .filter(|x| x.point == point && x.sensor == known)
        .map(SampleSeries::len)
        .sum::<usize>();
    let n_before = project
        .samples
        .iter()
        .filter(|x| x.point == point && x.sensor == known)
        .map(SampleSeries::len)
        .sum::<usize>();
    assert_eq!(n_after, n_before + 1);
}

#[test]
fn a_timed_recording_stops_by_itself_after_its_last_flush() {
    let project = example_project().unwrap();
    let point = project.points[3].id.clone();
    let sensor = project.sensors[2].id.clone();
    let mut doc = Document::new(project, None);
    let mut recorder = Recorder::connecting();
    let t0 = Instant::now();
    recorder
        .start(&point, Some(Duration::from_secs(2)), doc.project(), t0)
        .unwrap();
    let mut t = t0;
    let mut flushes = 0;
    while t < t0 + Duration::from_secs(3) {
        if recorder.recording().is_some() {
            recorder.feed(
                CaptureEvent::Samples(vec![LiveSample {
                    tag: "t".into(),
                    sensor: sensor.clone(),
                    azimuth_rad: 0.0,
                    elevation_rad: 0.0,
                    time_s: None,
                }]),
                doc.project(),
                t,
            );
        }
        if let Some((edit, label, key)) = recorder.take_edit(t, false) {
            doc.apply(edit, label, Some(key)).unwrap();
            flushes += 1;
        }
        t += Duration::from_millis(100);
    }
    assert!(recorder.recording().is_none(), "stopped after 2 s");
    // 2 s at 10 Hz: the sample at t = 2.0 s is the last one (its flush ends the recording).
    assert_eq!(recorder.counts().recorded, 21);
    assert!(flushes >= 4, "{flushes} flushes");
}

#[test]
fn append_samples_refuses_bad_input_and_changes_nothing() {
    let project = example_project().unwrap();
    let point = project.points[0].id.clone();
    let sensor = project.sensors[0].id.clone();
    let series = |sensor: &str, point: &str, az: f64| {
        let mut s = SampleSeries::new(sensor, point);
        s.push(az, 0.0, None);
        s
    };
    for (edit, needle) in [
        (
            Edit::AppendSamples {
                point: "nowhere".into(),
                series: vec![series(&sensor, "nowhere", 0.1)],
            },
            "no point 'nowhere'",
        ),
        (
            Edit::AppendSamples {
                point: point.clone(),
                series: vec![series("S-x", &point, 0.1)],
            },
            "unknown sensor 'S-x'",
        ),
        (
            Edit::AppendSamples {
                point: point.clone(),
                series: vec![series(&sensor, &point, f64::NAN)],
            },
            "not finite",
        ),
        (
            Edit::AppendSamples {
                point: point.clone(),
                series: vec![series(&sensor, &point, 0.1), series(&sensor, "other", 0.1)],
            },
            "not '",
        ),
    ] {
        let mut p = project.clone();
        let e = edit.apply(&mut p).unwrap_err();
        assert!(e.to_string().contains(needle), "{e}");
        assert_eq!(p, project);
    }
}
