//! Live capture at a point: turns a source's [`CaptureEvent`]s into edits of the project.
//!
//! The installer stands the tag on a point and presses Record; every sample of the chosen tag
//! that arrives until Stop (or until the set duration has passed) is a sample *at that point*
//! — the visit is made for them, no `visits.csv`, no stopwatch. The samples are kept in the
//! recorder only until the next flush ([`Recorder::take_edit`], a few times a second): each
//! flush is an [`Edit::AppendSamples`] applied through the document like any other edit, so
//! the live solve re-aggregates the sensors that got samples and the image plane, residuals
//! and pose follow the recording; the project (with what was recorded) is autosaved like any
//! other change, and a dropped connection loses nothing already flushed. All flushes of one
//! recording share one [`MergeKey`], so the whole recording is one undo step.
//!
//! Besides, the recorder keeps what the capture window shows: the connection's state, per
//! sensor the samples received, the rate over the last [`RATE_WINDOW`] and the last angles,
//! the tags seen, and counts of malformed messages, disconnects, samples of other tags and of
//! sensors not in the project (never recorded: a sensor must be in the project first).
//!
//! Time comes in as an argument (`now`), so tests drive it without sleeping.

use std::collections::{BTreeMap, VecDeque};
use std::time::{Duration, Instant};

use crate::capture::{CaptureEvent, LiveSample};
use crate::model::{Project, SampleColumns, SampleSeries};

use super::{Edit, MergeKey};

/// The window over which per-sensor rates are counted.
pub const RATE_WINDOW: Duration = Duration::from_secs(2);

/// How often the samples recorded so far become an edit.
pub const FLUSH_INTERVAL: Duration = Duration::from_millis(400);

/// How many recent messages [`Recorder::log`] keeps.
const LOG_LINES: usize = 50;

/// The state of the connection, as the source last said.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Connection {
    /// No source.
    #[default]
    Idle,
    /// Started, nothing heard yet.
    Connecting,
    /// Connected (the source's description).
    Connected(String),
    /// Dropped or refused; `retrying` when the source tries again by itself.
    Disconnected {
        /// Why.
        reason: String,
        /// The source will try again.
        retrying: bool,
    },
    /// The source ended for good.
    Ended(String),
}

/// What one sensor has sent since the source started.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorFeed {
    /// Samples received of the recorded tag (or of any tag while none is chosen).
    pub received: usize,
    /// Samples recorded in the current recording.
    pub recorded: usize,
    /// The last sample's azimuth and elevation.
    pub last_rad: (f64, f64),
    /// When the last sample arrived.
    pub last_at: Instant,
    /// False for a sensor that is not in the project (its samples are not recorded).
    pub in_project: bool,
    recent: VecDeque<Instant>,
}

impl SensorFeed {
    /// Samples per second over the last [`RATE_WINDOW`] before `now`.
    pub fn rate_hz(&self, now: Instant) -> f64 {
        let n = self
            .recent
            .iter()
            .filter(|t| now.saturating_duration_since(**t) <= RATE_WINDOW)
            .count();
        n as f64 / RATE_WINDOW.as_secs_f64()
    }
}

/// Counts over the whole capture.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FeedCounts {
    /// Samples received (all tags, all sensors).
    pub samples: usize,
    /// Samples recorded into the project.
    pub recorded: usize,
    /// Messages that could not be read.
    pub malformed: usize,
    /// Times the connection dropped or was refused.
    pub disconnects: usize,
    /// Samples of another tag than the recorded one.
    pub other_tag: usize,
    /// Samples of sensors not in the project.
    pub unknown_sensor: usize,
    /// Messages without an angle (the locator could not compute one).
    pub no_angle: usize,
}

/// The recording in progress.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// The point the tag stands on.
    pub point: String,
    /// When Record was pressed.
    pub started: Instant,
    /// Stop by itself after this long.
    pub duration: Option<Duration>,
    /// Samples recorded so far.
    pub recorded: usize,
    key: MergeKey,
}

impl Recording {
    /// Seconds since it started.
    pub fn elapsed_s(&self, now: Instant) -> f64 {
        now.saturating_duration_since(self.started).as_secs_f64()
    }
}

/// Why Record was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RecordError {
    /// No such point.
    #[error("no point '{0}' in the project")]
    NoSuchPoint(String),
    /// Several tags are sending and none is chosen.
    #[error("several tags are sending ({0}): choose the one standing on the point")]
    WhichTag(String),
    /// A recording is already running.
    #[error("already recording at '{0}': stop it first")]
    AlreadyRecording(String),
}

/// Live capture state between a source and the document (module docs).
#[derive(Debug, Clone, Default)]
pub struct Recorder {
    /// The tag to record; `None` until chosen or until the only tag seen is locked in.
    pub tag: Option<String>,
    connection: Connection,
    recording: Option<Recording>,
    sensors: BTreeMap<String, SensorFeed>,
    tags: BTreeMap<String, usize>,
    counts: FeedCounts,
    last_malformed: Option<String>,
    log: VecDeque<String>,
    pending: BTreeMap<String, SampleColumns>,
    last_flush: Option<Instant>,
    recordings: usize,
}

impl Recorder {
    /// A recorder for a source just started.
    pub fn connecting() -> Self {
        Self {
            connection: Connection::Connecting,
            ..Self::default()
        }
    }

    /// The connection's state.
    pub fn connection(&self) -> &Connection {
        &self.connection
    }

    /// The recording in progress.
    pub fn recording(&self) -> Option<&Recording> {
        self.recording.as_ref()
    }

    /// Per sensor id: what it sent.
    pub fn sensors(&self) -> &BTreeMap<String, SensorFeed> {
        &self.sensors
    }

    /// The tags seen, with their sample counts.
    pub fn tags(&self) -> &BTreeMap<String, usize> {
        &self.tags
    }

    /// Counts over the whole capture.
    pub fn counts(&self) -> FeedCounts {
        self.counts
    }

    /// The last malformed message's error.
    pub fn last_malformed(&self) -> Option<&str> {
        self.last_malformed.as_deref()
    }

    /// Recent connection events and errors, oldest first.
    pub fn log(&self) -> impl Iterator<Item = &str> {
        self.log.iter().map(String::as_str)
    }

    fn note(&mut self, line: String) {
        if self.log.len() == LOG_LINES {
            self.log.pop_front();
        }
        self.log.push_back(line);
    }

    /// Takes in what the source reported.
    pub fn feed(&mut self, event: CaptureEvent, project: &Project, now: Instant) {
        match event {
            CaptureEvent::Connected { description } => {
                self.note(format!("connected: {description}"));
                self.connection = Connection::Connected(description);
            }
            CaptureEvent::Samples(samples) => {
                for s in &samples {
                    self.sample(s, project, now);
                }
            }
            CaptureEvent::NoAngle { count } => self.counts.no_angle += count,
            CaptureEvent::Malformed { error, raw } => {
                self.counts.malformed += 1;
                self.note(format!("malformed: {error} ({raw})"));
                self.last_malformed = Some(error);
            }
            CaptureEvent::Disconnected { reason, retrying } => {
                // A source says so once per drop; a refused reconnect repeats it, counted once
                // per change of state.
                if !matches!(self.connection, Connection::Disconnected { .. }) {
                    self.counts.disconnects += 1;
                }
                self.note(format!(
                    "disconnected: {reason}{}",
                    if retrying { " (retrying)" } else { "" }
                ));
                self.connection = Connection::Disconnected { reason, retrying };
            }
            CaptureEvent::Ended { reason } => {
                self.note(format!("ended: {reason}"));
                self.connection = Connection::Ended(reason);
            }
        }
    }

    fn sample(&mut self, s: &LiveSample, project: &Project, now: Instant) {
        self.counts.samples += 1;
        *self.tags.entry(s.tag.clone()).or_default() += 1;
        if self.tag.is_none() && self.recording.is_some() {
            // Recording started before any tag was heard: the first one is the one.
            self.tag = Some(s.tag.clone());
        }
        if self.tag.as_ref().is_some_and(|t| *t != s.tag) {
            self.counts.other_tag += 1;
            return;
        }
        let in_project = project.sensor_index(&s.sensor).is_some();
        let feed = self
            .sensors
            .entry(s.sensor.clone())
            .or_insert_with(|| SensorFeed {
                received: 0,
                recorded: 0,
                last_rad: (0.0, 0.0),
                last_at: now,
                in_project,
                recent: VecDeque::new(),
            });
        feed.in_project = in_project;
        feed.received += 1;
        feed.last_rad = (s.azimuth_rad, s.elevation_rad);
        feed.last_at = now;
        feed.recent.push_back(now);
        while feed
            .recent
            .front()
            .is_some_and(|t| now.saturating_duration_since(*t) > RATE_WINDOW)
        {
            feed.recent.pop_front();
        }
        if !in_project {
            self.counts.unknown_sensor += 1;
            return;
        }
        let Some(recording) = &mut self.recording else {
            return;
        };
        if self.tag.is_none() {
            return;
        }
        feed.recorded += 1;
        recording.recorded += 1;
        self.counts.recorded += 1;
        let c = self.pending.entry(s.sensor.clone()).or_default();
        match s.time_s {
            Some(t) if c.time_s.len() == c.azimuth_rad.len() => c.time_s.push(t),
            _ => c.time_s.clear(),
        }
        c.azimuth_rad.push(s.azimuth_rad);
        c.elevation_rad.push(s.elevation_rad);
    }

    /// Starts recording at `point` (for `duration`, or until [`Recorder::stop`]).
    pub fn start(
        &mut self,
        point: &str,
        duration: Option<Duration>,
        project: &Project,
        now: Instant,
    ) -> Result<(), RecordError> {
        if let Some(r) = &self.recording {
            return Err(RecordError::AlreadyRecording(r.point.clone()));
        }
        if project.point_index(point).is_none() {
            return Err(RecordError::NoSuchPoint(point.to_owned()));
        }
        if self.tag.is_none() {
            match self.tags.len() {
                0 => {}
                1 => self.tag = self.tags.keys().next().cloned(),
                _ => {
                    let names: Vec<&str> = self.tags.keys().map(String::as_str).collect();
                    return Err(RecordError::WhichTag(names.join(", ")));
                }
            }
        }
        self.recordings += 1;
        for feed in self.sensors.values_mut() {
            feed.recorded = 0;
        }
        self.recording = Some(Recording {
            point: point.to_owned(),
            started: now,
            duration,
            recorded: 0,
            key: MergeKey(format!("record-{}-{point}", self.recordings)),
        });
        self.last_flush = Some(now);
        self.note(format!("recording at {point}"));
        Ok(())
    }

    /// The samples recorded since the last flush as one edit, with its undo label and merge
    /// key, when [`FLUSH_INTERVAL`] has passed (or `force`). A recording whose duration is up
    /// stops here, after its last flush.
    pub fn take_edit(&mut self, now: Instant, force: bool) -> Option<(Edit, String, MergeKey)> {
        let recording = self.recording.as_ref()?;
        let due = self
            .last_flush
            .is_none_or(|t| now.saturating_duration_since(t) >= FLUSH_INTERVAL);
        let over = recording
            .duration
            .is_some_and(|d| now.saturating_duration_since(recording.started) >= d);
        if !(due || force || over) {
            return None;
        }
        self.last_flush = Some(now);
        let point = recording.point.clone();
        let label = format!("record {} samples at {point}", recording.recorded);
        let key = recording.key.clone();
        if over {
            self.finish_recording();
        }
        let series: Vec<SampleSeries> = std::mem::take(&mut self.pending)
            .into_iter()
            .map(|(sensor, columns)| SampleSeries::with_columns(sensor, point.clone(), columns))
            .collect();
        if series.is_empty() {
            return None;
        }
        Some((Edit::AppendSamples { point, series }, label, key))
    }

    /// Stops the recording; returns its last samples as an edit (as [`Recorder::take_edit`]).
    pub fn stop(&mut self, now: Instant) -> Option<(Edit, String, MergeKey)> {
        let edit = self.take_edit(now, true);
        self.finish_recording();
        edit
    }

    fn finish_recording(&mut self) {
        if let Some(r) = self.recording.take() {
            self.note(format!("recorded {} samples at {}", r.recorded, r.point));
        }
    }

    /// Forgets a recording whose edit was refused (its point was deleted meanwhile).
    pub fn abandon(&mut self, why: &str) {
        self.pending.clear();
        if let Some(r) = self.recording.take() {
            self.note(format!("recording at {} stopped: {why}", r.point));
        }
    }
}
