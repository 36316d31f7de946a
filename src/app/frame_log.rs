//! The frame-time log (`boresight --frame-log FILE`): how long each frame's app code took
//! (`App::logic` + `App::ui`, wall time), kept in memory — the last [`FrameLog::CAPACITY`]
//! frames, plus the longest of all — and written as CSV by the file worker: every
//! [`FrameLog::WRITE_EVERY_S`] seconds while frames come (so a window that dies still leaves
//! its log) and at exit, once the window is gone. Nothing of it is shown in the window.

use std::collections::VecDeque;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use crate::io::IoError;

/// One frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameTime {
    /// The frame's number, from 0.
    pub frame: u64,
    /// When it started, seconds after the app started.
    pub start_s: f64,
    /// How long the app's code took, ms.
    pub duration_ms: f64,
    /// A file job was in flight (or a save waited for the solve).
    pub busy: bool,
}

/// Frame times in memory, written at exit.
#[derive(Debug, Clone)]
pub struct FrameLog {
    path: PathBuf,
    started: Instant,
    frames: VecDeque<FrameTime>,
    count: u64,
    longest: Option<FrameTime>,
    written_at: Instant,
    written_count: u64,
}

impl FrameLog {
    /// The frames kept (about 30 minutes at 60 frames a second; older ones are dropped, the
    /// longest is kept anyway).
    pub const CAPACITY: usize = 100_000;

    /// An empty log to be written to `path`.
    pub fn new(path: PathBuf) -> Self {
        Self {
            path,
            started: Instant::now(),
            frames: VecDeque::new(),
            count: 0,
            longest: None,
            written_at: Instant::now(),
            written_count: 0,
        }
    }

    /// Seconds between writes while frames come.
    pub const WRITE_EVERY_S: f64 = 5.0;

    /// A copy to write, if new frames came since the last one and it is time (the caller
    /// hands it to the file worker).
    pub fn due(&mut self) -> Option<Self> {
        if self.count == self.written_count
            || self.written_at.elapsed().as_secs_f64() < Self::WRITE_EVERY_S
        {
            return None;
        }
        self.written_at = Instant::now();
        self.written_count = self.count;
        Some(self.clone())
    }

    /// Records a frame that started at `start` and ends now.
    pub fn record(&mut self, start: Instant, busy: bool) {
        let t = FrameTime {
            frame: self.count,
            start_s: start.saturating_duration_since(self.started).as_secs_f64(),
            duration_ms: start.elapsed().as_secs_f64() * 1e3,
            busy,
        };
        self.count += 1;
        if self.longest.is_none_or(|l| t.duration_ms > l.duration_ms) {
            self.longest = Some(t);
        }
        if self.frames.len() == Self::CAPACITY {
            self.frames.pop_front();
        }
        self.frames.push_back(t);
    }

    /// The frames kept, oldest first.
    pub fn frames(&self) -> impl Iterator<Item = &FrameTime> {
        self.frames.iter()
    }

    /// Frames recorded in all.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// The longest frame of all.
    pub fn longest(&self) -> Option<FrameTime> {
        self.longest
    }

    /// The log as CSV: `frame,start_s,duration_ms,busy` (busy 1 or 0), one row per frame kept.
    pub fn to_csv(&self) -> String {
        let mut out = String::with_capacity(32 * (self.frames.len() + 1));
        out.push_str("frame,start_s,duration_ms,busy\n");
        for f in &self.frames {
            let _ = writeln!(
                out,
                "{},{:.6},{:.4},{}",
                f.frame,
                f.start_s,
                f.duration_ms,
                u8::from(f.busy)
            );
        }
        out
    }

    /// Writes the CSV file (atomically); call it off the UI thread.
    pub fn write(&self) -> Result<(), IoError> {
        crate::io::write_atomic(&self.path, self.to_csv().as_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_frames_and_the_longest() {
        let mut log = FrameLog::new(PathBuf::from("/nonexistent/frames.csv"));
        for k in 0..5 {
            log.record(Instant::now(), k == 2);
        }
        assert_eq!(log.count(), 5);
        let csv = log.to_csv();
        assert_eq!(csv.lines().count(), 6);
        assert!(csv.starts_with("frame,start_s,duration_ms,busy\n0,"));
        assert_eq!(csv.lines().nth(3).unwrap().rsplit(',').next(), Some("1"));
        assert!(log.longest().is_some());
    }
}
