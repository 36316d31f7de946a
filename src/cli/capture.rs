//! `boresight capture`: records the tag standing at one point from a live source into a
//! project, as the app's Record does (the same [`Recorder`] and edits), then saves it
//! atomically. Progress goes to stderr once a second; the summary names what was recorded per
//! sensor and what was counted (malformed messages, disconnects, other tags, sensors not in
//! the project).

use std::time::{Duration, Instant};

use crate::capture::{Capture, CaptureEvent, CaptureSource};
use crate::io::{IoError, load_project};
use crate::session::{Document, Recorder};

use super::CaptureArgs;

/// How long to wait for the first sample before giving up.
const FIRST_SAMPLE_TIMEOUT: Duration = Duration::from_secs(30);

/// Runs `capture`; exit code 0 when samples were recorded, 1 when none arrived.
pub fn capture(args: &CaptureArgs) -> Result<u8, IoError> {
    let cli_error = |message: String| IoError::parse("<command line>", 1, 1, message);
    let source = CaptureSource::parse(&args.source).map_err(|e| cli_error(e.to_string()))?;
    if !(args.seconds.is_finite() && args.seconds > 0.0) {
        return Err(cli_error(format!(
            "--seconds {} must be a positive number",
            args.seconds
        )));
    }
    let project = load_project(&args.project)?;
    if project.point_index(&args.at_point).is_none() {
        return Err(cli_error(format!(
            "--at-point: no point '{}' in {}",
            args.at_point,
            args.project.display()
        )));
    }
    let mut doc = Document::new(project, Some(args.project.clone()));
    let mut recorder = Recorder::connecting();
    recorder.tag.clone_from(&args.tag);
    eprintln!("boresight: connecting to {source}");
    let mut capture = Capture::start(source);
    let started = Instant::now();
    let mut last_progress = Instant::now();
    let duration = Duration::from_secs_f64(args.seconds);
    loop {
        let event = capture.recv_timeout(Duration::from_millis(100));
        let now = Instant::now();
        let ended = matches!(event, Some(CaptureEvent::Ended { .. }));
        if matches!(event, Some(CaptureEvent::Samples(_))) && recorder.recording().is_none() {
            // The duration counts from the first sample, not from the connection.
            recorder
                .start(&args.at_point, Some(duration), doc.project(), now)
                .map_err(|e| cli_error(e.to_string()))?;
        }
        if let Some(event) = event {
            match &event {
                CaptureEvent::Malformed { error, .. } => eprintln!("boresight: malformed: {error}"),
                CaptureEvent::Disconnected { reason, retrying } => eprintln!(
                    "boresight: disconnected: {reason}{}",
                    if *retrying { " (retrying)" } else { "" }
                ),
                CaptureEvent::Connected { description } => {
                    eprintln!("boresight: connected: {description}")
                }
                CaptureEvent::Ended { reason } => eprintln!("boresight: source ended: {reason}"),
                CaptureEvent::Samples(_) | CaptureEvent::NoAngle { .. } => {}
            }
            recorder.feed(event, doc.project(), now);
        }
        let was_recording = recorder.recording().is_some();
        if let Some((edit, label, key)) = recorder.take_edit(now, false) {
            doc.apply(edit, label, Some(key))
                .map_err(|e| cli_error(e.to_string()))?;
        }
        if let Some(r) = recorder.recording()
            && now.duration_since(last_progress) >= Duration::from_secs(1)
        {
            last_progress = now;
            eprintln!(
                "boresight: recording at {}: {:.0} of {:.0} s, {} samples",
                r.point,
                r.elapsed_s(now),
                args.seconds,
                r.recorded
            );
        }
        let done = was_recording && recorder.recording().is_none();
        let waited_too_long = !was_recording
            && recorder.counts().recorded == 0
            && now.duration_since(started) > FIRST_SAMPLE_TIMEOUT;
        if done || ended || waited_too_long {
            break;
        }
    }
    if let Some((edit, label, key)) = recorder.stop(Instant::now()) {
        doc.apply(edit, label, Some(key))
            .map_err(|e| cli_error(e.to_string()))?;
    }
    capture.stop();
    let c = recorder.counts();
    for (sensor, feed) in recorder.sensors() {
        let note = if feed.in_project {
            ""
        } else {
            " (not in the project: not recorded)"
        };
        println!("{sensor}: {} samples recorded{note}", feed.recorded);
    }
    println!(
        "{} samples recorded at {}; {} malformed, {} without an angle, {} disconnects, {} of other tags, {} of sensors not in the project",
        c.recorded,
        args.at_point,
        c.malformed,
        c.no_angle,
        c.disconnects,
        c.other_tag,
        c.unknown_sensor
    );
    if c.other_tag > 0 && args.tag.is_none() {
        let tags: Vec<&str> = recorder.tags().keys().map(String::as_str).collect();
        eprintln!(
            "boresight: several tags were heard ({}): only the first was recorded; choose with --tag",
            tags.join(", ")
        );
    }
    if c.recorded == 0 {
        eprintln!("boresight: no samples recorded; the project was not saved");
        return Ok(1);
    }
    let out = args.out.clone().unwrap_or_else(|| args.project.clone());
    doc.save_to(&out)?;
    println!("saved {}", out.display());
    Ok(0)
}
