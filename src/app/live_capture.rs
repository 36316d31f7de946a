//! Live capture in the app: the running source ([`crate::capture::Capture`], its own worker
//! threads) and the [`Recorder`] between it and the document.
//!
//! Every frame [`BoresightApp::poll_capture`] takes what the source queued (never waiting),
//! feeds it to the recorder and applies the recorder's flush — an [`crate::session::Edit`]
//! like any other — through [`BoresightApp::edit`], so a recording re-solves live, is one undo
//! step and is autosaved with the project. The capture window and the shortcuts send
//! [`CaptureCommand`]s, carried out in [`BoresightApp::capture_command`].

use std::time::{Duration, Instant};

use crate::capture::{Capture, CaptureSource};
use crate::session::Recorder;

use super::{BoresightApp, Selection};

/// What the capture window and the shortcuts ask for.
#[derive(Debug, Clone, PartialEq)]
pub enum CaptureCommand {
    /// Show or hide the capture window.
    ShowWindow(bool),
    /// Start this source (stopping the one running).
    Connect(CaptureSource),
    /// Stop the source (a recording in progress is stopped first, keeping its samples).
    Disconnect,
    /// Record the tag's samples at this point, for `duration_s` seconds or until Stop.
    Record {
        /// The point's id.
        point: String,
        /// Stop by itself after this many seconds.
        duration_s: Option<f64>,
    },
    /// Stop recording (what was recorded stays).
    Stop,
    /// Stop, and record at the point after the current one (the tag was moved there).
    RecordNext,
    /// Record, at the selected point (or the window's), or stop if recording.
    Toggle,
    /// Record this tag (`None`: the only one heard).
    SetTag(Option<String>),
}

/// The running source and its recorder.
#[derive(Default)]
pub struct LiveCapture {
    capture: Option<Capture>,
    recorder: Recorder,
    /// The last recording's duration, reused by Next point and the shortcut.
    pub duration_s: Option<f64>,
}

impl LiveCapture {
    /// The recorder (connection state, per-sensor feed, counts).
    pub fn recorder(&self) -> &Recorder {
        &self.recorder
    }

    /// The running source, if any.
    pub fn source(&self) -> Option<&CaptureSource> {
        self.capture.as_ref().map(Capture::source)
    }

    /// Ends a recording without flushing it (its project is being replaced).
    pub(super) fn abandon_recording(&mut self, why: &str) {
        if self.recorder.recording().is_some() {
            self.recorder.abandon(why);
        }
    }

    /// True while a source runs.
    pub fn is_running(&self) -> bool {
        self.capture.is_some()
    }
}

impl std::fmt::Debug for LiveCapture {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveCapture")
            .field("source", &self.source())
            .field("recorder", &self.recorder)
            .field("duration_s", &self.duration_s)
            .finish()
    }
}

fn duration(seconds: Option<f64>) -> Option<Duration> {
    seconds
        .filter(|s| s.is_finite() && *s > 0.0)
        .map(Duration::from_secs_f64)
}

impl BoresightApp {
    /// The live capture (tests, the capture window).
    pub fn live_capture(&self) -> &LiveCapture {
        &self.capture
    }

    /// Takes what the source queued, records it and applies the recorder's flush; called
    /// every frame (cheap when nothing runs).
    pub(super) fn poll_capture(&mut self, ctx: &egui::Context) {
        let Some(capture) = &self.capture.capture else {
            return;
        };
        let now = Instant::now();
        for event in capture.poll() {
            self.capture.recorder.feed(event, self.doc.project(), now);
        }
        self.flush_capture(now, false);
        // Samples arrive without any input event: keep drawing them while the source runs, and
        // while a recording is open (a timed one stops itself on a frame). A replay that ended
        // (or a source that gave up) with nothing recording leaves the window idle.
        let ended = matches!(
            self.capture.recorder.connection(),
            crate::session::Connection::Ended(_)
                | crate::session::Connection::Disconnected {
                    retrying: false,
                    ..
                }
        );
        if !ended || self.capture.recorder.recording().is_some() {
            ctx.request_repaint_after(Duration::from_millis(100));
        }
    }

    fn flush_capture(&mut self, now: Instant, force: bool) {
        let flushed = if force {
            self.capture.recorder.stop(now)
        } else {
            self.capture.recorder.take_edit(now, false)
        };
        let Some((edit, label, key)) = flushed else {
            return;
        };
        if let Err(e) = self.try_edit(edit, label, Some(key)) {
            // Refused (the point was deleted while recording): say so, stop.
            let why = e.to_string();
            self.capture.recorder.abandon(&why);
            self.status = format!("Recording stopped: {why}");
        }
    }

    /// Carries out a capture command.
    pub(super) fn capture_command(&mut self, command: CaptureCommand) {
        let now = Instant::now();
        match command {
            CaptureCommand::ShowWindow(show) => self.views.capture.open = show,
            CaptureCommand::Connect(source) => {
                self.stop_capture(now);
                self.status = format!("Connecting to {source}");
                self.views.capture.show_source(&source);
                self.capture.recorder = Recorder::connecting();
                self.capture.capture = Some(Capture::start(source));
            }
            CaptureCommand::Disconnect => {
                self.stop_capture(now);
                self.status = "Live capture stopped".into();
            }
            CaptureCommand::Record { point, duration_s } => {
                self.capture.duration_s = duration_s;
                self.start_recording(&point, now);
            }
            CaptureCommand::Stop => {
                self.flush_capture(now, true);
                self.doc.end_gesture();
            }
            CaptureCommand::RecordNext => {
                let current = self
                    .capture
                    .recorder
                    .recording()
                    .map(|r| r.point.clone())
                    .or_else(|| self.views.capture.point.clone());
                self.flush_capture(now, true);
                self.doc.end_gesture();
                let points = &self.doc.project().points;
                let next = match current.and_then(|id| points.iter().position(|p| p.id == id)) {
                    Some(k) if k + 1 < points.len() => Some(points[k + 1].id.clone()),
                    Some(_) => None,
                    None => points.first().map(|p| p.id.clone()),
                };
                match next {
                    Some(id) => self.start_recording(&id, now),
                    None => self.status = "That was the last point".into(),
                }
            }
            CaptureCommand::Toggle => {
                if self.capture.recorder.recording().is_some() {
                    self.capture_command(CaptureCommand::Stop);
                } else {
                    let point = match &self.selection {
                        Selection::Point(id) => Some(id.clone()),
                        _ => self.views.capture.point.clone(),
                    };
                    match point {
                        Some(id) => self.start_recording(&id, now),
                        None => self.status = "Select a point to record at".into(),
                    }
                }
            }
            CaptureCommand::SetTag(tag) => self.capture.recorder.tag = tag,
        }
    }

    fn start_recording(&mut self, point: &str, now: Instant) {
        if self.capture.capture.is_none() {
            self.status = "Connect to a source first (File > Live capture)".into();
            self.views.capture.open = true;
            return;
        }
        let d = duration(self.capture.duration_s);
        match self
            .capture
            .recorder
            .start(point, d, self.doc.project(), now)
        {
            Ok(()) => {
                // The selection stays (a sensor's image plane shows the samples arriving).
                self.views.capture.point = Some(point.to_owned());
                self.status = match d {
                    Some(d) => format!("Recording at {point} for {:.0} s", d.as_secs_f64()),
                    None => format!("Recording at {point} until Stop"),
                };
            }
            Err(e) => self.status = format!("Not recording: {e}"),
        }
    }

    /// Stops the source, keeping what was recorded (another project is opened, or Disconnect).
    pub(super) fn stop_capture(&mut self, now: Instant) {
        self.flush_capture(now, true);
        if let Some(mut c) = self.capture.capture.take() {
            c.stop();
        }
    }
}
