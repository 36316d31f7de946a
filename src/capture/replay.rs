//! Replays a recorded vendor log as if it arrived live, at `speed`× real time.
//!
//! A u-blox log is paced by its timestamps: the sample stamped `t` is sent at
//! `start + (t − t₀) / speed` (a timestamp going backwards — an anchor rebooted — starts the
//! pacing again from that sample). A Silicon Labs log has no times: message `k` is sent at
//! `start + k / (50 · speed)`. Lines and messages that cannot be read are reported as
//! [`CaptureEvent::Malformed`] (file:line:column) and skipped; the end of the log is
//! [`CaptureEvent::Ended`].

use std::io::Read;
use std::path::PathBuf;
use std::sync::mpsc::Sender;
use std::time::{Duration, Instant};

use crate::io::{IoError, VendorFormat, VendorMessage, sniff_vendor_format, stream_log};

use super::running::{StopFlag, Workers, send_ended, spawn};
use super::sink::{BATCH_AGE, Sink};
use super::{CaptureEvent, LiveSample};

/// Messages per second of a replayed Silicon Labs log at speed 1.
pub(crate) const SILABS_REPLAY_RATE_HZ: f64 = 50.0;

pub(crate) fn start(
    path: PathBuf,
    speed: f64,
    description: String,
    tx: Sender<CaptureEvent>,
    stop: StopFlag,
) -> std::io::Result<Workers> {
    let thread = spawn("capture-replay", move || {
        let reason = run(&path, speed, description, &tx, &stop);
        send_ended(&tx, reason);
    })?;
    Ok(Workers {
        threads: vec![thread],
        wake: None,
    })
}

/// The instant `seconds` after `start` (a wait longer than a day is taken as a day: a
/// replay that slow is stopped by hand, not awaited).
fn after(start: Instant, seconds: f64) -> Instant {
    let wait = Duration::try_from_secs_f64(seconds.clamp(0.0, 86_400.0)).unwrap_or(Duration::ZERO);
    start.checked_add(wait).unwrap_or(start)
}

/// Replays the log; the reason it ended.
fn run(
    path: &std::path::Path,
    speed: f64,
    description: String,
    tx: &Sender<CaptureEvent>,
    stop: &StopFlag,
) -> String {
    if speed.is_nan() || speed <= 0.0 {
        return format!("the replay speed must be positive (it is {speed})");
    }
    let mut head = Vec::with_capacity(8192);
    let opened = std::fs::File::open(path)
        .and_then(|f| f.take(8192).read_to_end(&mut head))
        .and_then(|_| std::fs::File::open(path));
    let file = match opened {
        Ok(f) => f,
        Err(e) => return format!("cannot read {}: {e}", path.display()),
    };
    let Some(format) = sniff_vendor_format(&head) else {
        return format!(
            "{} is not a vendor log (a u-blox +UUDF log or a Silicon Labs angle log)",
            path.display()
        );
    };
    let mut sink = Sink::new(tx.clone());
    if !sink.event(CaptureEvent::Connected { description }) {
        return "the capture was dropped".into();
    }
    let started = Instant::now();
    // The pacing: (log time, wall time) of the sample the pacing started from.
    let mut origin: Option<(f64, Instant)> = None;
    let mut messages = 0usize;
    let mut samples = 0usize;
    let mut reader = std::io::BufReader::new(file);
    let slice = BATCH_AGE / 2;
    let result = stream_log(path, format, &mut reader, &mut |item| {
        let cancelled = || IoError::Cancelled {
            file: path.to_path_buf(),
        };
        let item = match item {
            Ok(item) => item,
            Err(e) => {
                return if sink.malformed(e.error.to_string(), &e.raw) {
                    Ok(())
                } else {
                    Err(cancelled())
                };
            }
        };
        let due = match (format, &item.message) {
            (_, VendorMessage::Other) => return Ok(()),
            (VendorFormat::SilabsMqtt, _) => {
                messages += 1;
                after(
                    started,
                    (messages - 1) as f64 / (SILABS_REPLAY_RATE_HZ * speed),
                )
            }
            (VendorFormat::UbloxUudf, VendorMessage::Angle(s)) => match (s.time_s, origin) {
                (Some(t), Some((t0, w0))) if t >= t0 => after(w0, (t - t0) / speed),
                (Some(t), _) => {
                    let now = Instant::now();
                    origin = Some((t, now));
                    now
                }
                (None, _) => Instant::now(),
            },
            (VendorFormat::UbloxUudf, VendorMessage::NoAngle) => Instant::now(),
        };
        let wait = due.saturating_duration_since(Instant::now());
        if !wait.is_zero() && !stop.sleep(wait, slice, &mut || sink.tick()) {
            return Err(cancelled());
        }
        if stop.is_set() {
            return Err(cancelled());
        }
        let alive = match item.message {
            VendorMessage::Angle(s) => {
                samples += 1;
                sink.sample(LiveSample::from_vendor(&s))
            }
            VendorMessage::NoAngle => sink.no_angle(),
            VendorMessage::Other => true,
        };
        if alive { Ok(()) } else { Err(cancelled()) }
    });
    let reason = match result {
        Ok(()) => format!("end of the log ({samples} samples)"),
        Err(IoError::Cancelled { .. }) => "stopped".into(),
        Err(e) => {
            sink.malformed(e.to_string(), "");
            format!("the log cannot be read further ({samples} samples replayed)")
        }
    };
    sink.flush();
    reason
}
