//! The worker side of a capture's channel: batches samples (at most every ~50 ms or 1000
//! samples) so a source sending hundreds of messages a second does not flood the receiver,
//! and keeps every other event in order after the samples before it.

use std::sync::mpsc::Sender;
use std::time::{Duration, Instant};

use super::{CaptureEvent, LiveSample};

/// The longest a sample waits in a batch.
pub(crate) const BATCH_AGE: Duration = Duration::from_millis(50);

/// The most samples in one batch.
pub(crate) const BATCH_SIZE: usize = 1000;

/// Batches samples and sends events; every method returns `false` once the receiver is gone
/// (the capture was dropped: the worker should end).
pub(crate) struct Sink {
    tx: Sender<CaptureEvent>,
    samples: Vec<LiveSample>,
    no_angle: usize,
    /// When the oldest sample of the batch arrived.
    since: Instant,
}

impl Sink {
    pub(crate) fn new(tx: Sender<CaptureEvent>) -> Self {
        Self {
            tx,
            samples: Vec::new(),
            no_angle: 0,
            since: Instant::now(),
        }
    }

    fn is_empty(&self) -> bool {
        self.samples.is_empty() && self.no_angle == 0
    }

    fn start_batch(&mut self) {
        if self.is_empty() {
            self.since = Instant::now();
        }
    }

    /// Adds a sample to the batch (sent when full or old enough).
    pub(crate) fn sample(&mut self, s: LiveSample) -> bool {
        self.start_batch();
        self.samples.push(s);
        if self.samples.len() >= BATCH_SIZE {
            return self.flush();
        }
        self.tick()
    }

    /// Counts a message whose angle was `null`.
    pub(crate) fn no_angle(&mut self) -> bool {
        self.start_batch();
        self.no_angle += 1;
        self.tick()
    }

    /// Sends the batch if its oldest sample has waited long enough.
    pub(crate) fn tick(&mut self) -> bool {
        if !self.is_empty() && self.since.elapsed() >= BATCH_AGE {
            return self.flush();
        }
        true
    }

    /// Sends the batch now.
    pub(crate) fn flush(&mut self) -> bool {
        if !self.samples.is_empty() {
            let batch = std::mem::take(&mut self.samples);
            if self.tx.send(CaptureEvent::Samples(batch)).is_err() {
                return false;
            }
        }
        if self.no_angle > 0 {
            let count = std::mem::take(&mut self.no_angle);
            if self.tx.send(CaptureEvent::NoAngle { count }).is_err() {
                return false;
            }
        }
        true
    }

    /// Sends the batch, then `event`.
    pub(crate) fn event(&mut self, event: CaptureEvent) -> bool {
        self.flush() && self.tx.send(event).is_ok()
    }

    /// Sends a [`CaptureEvent::Malformed`] (after the batch).
    pub(crate) fn malformed(&mut self, error: String, raw: &str) -> bool {
        self.event(CaptureEvent::Malformed {
            error,
            raw: super::truncate(raw, super::RAW_CHARS),
        })
    }
}
