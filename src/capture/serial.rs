//! u-blox `+UUDF` events from a serial port (a u-blox AoA anchor on USB: `/dev/ttyACM0`).
//!
//! The port is read with a short timeout; bytes are split into lines (a line may come in
//! pieces over several reads; `\r\n` or `\n` ends it), each line read by
//! [`crate::io::parse_ublox_line`]. A line that is not UTF-8, too long, or not a valid event
//! is a [`CaptureEvent::Malformed`] naming the port and line number. When the port goes away
//! (unplugged: an error or end of data) the capture reports [`CaptureEvent::Disconnected`]
//! once and tries to open it again every second until stopped, so a re-plugged anchor comes
//! back by itself.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::mpsc::Sender;
use std::time::Duration;

use crate::io::{VendorMessage, parse_ublox_line};

use super::running::{StopFlag, Workers, send_ended, spawn};
use super::sink::{BATCH_AGE, Sink};
use super::{CaptureEvent, LiveSample};

/// How long one read waits for data (bounds how late a stop or a batch is).
const READ_TIMEOUT: Duration = Duration::from_millis(25);

/// How long between attempts to open the port again.
const RETRY: Duration = Duration::from_secs(1);

/// The longest line kept: a line longer than this is malformed (garbage with no line end).
pub(crate) const MAX_LINE_BYTES: usize = 4096;

pub(crate) fn start(
    path: PathBuf,
    baud_rate: u32,
    description: String,
    tx: Sender<CaptureEvent>,
    stop: StopFlag,
) -> std::io::Result<Workers> {
    let thread = spawn("capture-serial", move || {
        let reason = run(&path, baud_rate, description, &tx, &stop);
        send_ended(&tx, reason);
    })?;
    Ok(Workers {
        threads: vec![thread],
        wake: None,
    })
}

/// Splits bytes into lines across reads.
#[derive(Default)]
pub(crate) struct Lines {
    buffer: Vec<u8>,
    /// Dropping the rest of a line that was too long.
    skipping: bool,
}

/// One complete line, or the news that one was too long.
#[derive(Debug, PartialEq, Eq)]
pub(crate) enum Line {
    /// The bytes of a line without its line end.
    Bytes(Vec<u8>),
    /// A line longer than [`MAX_LINE_BYTES`] (its start).
    TooLong(Vec<u8>),
}

impl Lines {
    /// Adds `bytes` and hands every line they complete to `each`.
    pub(crate) fn push(&mut self, bytes: &[u8], each: &mut dyn FnMut(Line) -> bool) -> bool {
        for piece in bytes.split_inclusive(|b| *b == b'\n') {
            let ends = piece.last() == Some(&b'\n');
            if !self.skipping {
                self.buffer.extend_from_slice(piece);
            }
            if ends {
                let mut line = std::mem::take(&mut self.buffer);
                let was_skipping = std::mem::replace(&mut self.skipping, false);
                if was_skipping {
                    continue;
                }
                while line.last().is_some_and(|b| *b == b'\n' || *b == b'\r') {
                    line.pop();
                }
                if !each(Line::Bytes(line)) {
                    return false;
                }
            } else if !self.skipping && self.buffer.len() > MAX_LINE_BYTES {
                let start = std::mem::take(&mut self.buffer);
                self.skipping = true;
                if !each(Line::TooLong(start)) {
                    return false;
                }
            }
        }
        true
    }

    /// Forgets a partial line (the port went away mid-line).
    pub(crate) fn clear(&mut self) {
        self.buffer.clear();
        self.skipping = false;
    }
}

/// Reads the port until stopped; the reason it ended.
fn run(
    path: &Path,
    baud_rate: u32,
    description: String,
    tx: &Sender<CaptureEvent>,
    stop: &StopFlag,
) -> String {
    let mut sink = Sink::new(tx.clone());
    let mut lines = Lines::default();
    let mut number = 0usize;
    let name = path.display().to_string();
    // Whether the last attempt failed (report a drop once, not once a second).
    let mut down = false;
    let mut buf = vec![0u8; 4096];
    while !stop.is_set() {
        let opened = serialport::new(path.to_string_lossy(), baud_rate)
            .timeout(READ_TIMEOUT)
            .open();
        let mut port = match opened {
            Ok(p) => p,
            Err(e) => {
                if !down {
                    down = true;
                    let reason = format!("cannot open {name}: {e}");
                    if !sink.event(CaptureEvent::Disconnected {
                        reason,
                        retrying: true,
                    }) {
                        return "the capture was dropped".into();
                    }
                }
                if !stop.sleep(RETRY, BATCH_AGE, &mut || sink.tick()) {
                    break;
                }
                continue;
            }
        };
        if !sink.event(CaptureEvent::Connected {
            description: description.clone(),
        }) {
            return "the capture was dropped".into();
        }
        lines.clear();
        let reason = loop {
            if stop.is_set() {
                break None;
            }
            match port.read(&mut buf) {
                Ok(0) => break Some(format!("{name}: end of data (the port closed)")),
                Ok(n) => {
                    let alive = lines.push(&buf[..n], &mut |line| {
                        number += 1;
                        handle_line(&mut sink, &name, number, line)
                    });
                    if !alive {
                        return "the capture was dropped".into();
                    }
                }
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::TimedOut
                            | std::io::ErrorKind::Interrupted
                            | std::io::ErrorKind::WouldBlock
                    ) => {}
                Err(e) => break Some(format!("{name}: {e} (the port went away)")),
            }
            if !sink.tick() {
                return "the capture was dropped".into();
            }
        };
        drop(port);
        let Some(reason) = reason else { break };
        down = true;
        if !sink.event(CaptureEvent::Disconnected {
            reason,
            retrying: true,
        }) {
            return "the capture was dropped".into();
        }
        if !stop.sleep(RETRY, BATCH_AGE, &mut || sink.tick()) {
            break;
        }
    }
    sink.flush();
    "stopped".into()
}

/// Reads one line of the port into the sink; `false` when the receiver is gone.
fn handle_line(sink: &mut Sink, name: &str, number: usize, line: Line) -> bool {
    let bytes = match line {
        Line::Bytes(b) => b,
        Line::TooLong(start) => {
            return sink.malformed(
                format!(
                    "{name} line {number}: longer than {MAX_LINE_BYTES} bytes with no line end"
                ),
                &String::from_utf8_lossy(&start),
            );
        }
    };
    let text = match std::str::from_utf8(&bytes) {
        Ok(t) => t,
        Err(e) => {
            let column = String::from_utf8_lossy(&bytes[..e.valid_up_to()])
                .chars()
                .count()
                + 1;
            return sink.malformed(
                format!("{name} line {number}, column {column}: not UTF-8 text"),
                &String::from_utf8_lossy(&bytes),
            );
        }
    };
    let trimmed = text.trim_start();
    if trimmed.is_empty() || trimmed.starts_with('#') {
        return true;
    }
    match parse_ublox_line(trimmed) {
        Ok(VendorMessage::Angle(s)) => sink.sample(LiveSample::from_vendor(&s)),
        Ok(VendorMessage::NoAngle) => sink.no_angle(),
        Ok(VendorMessage::Other) => true,
        Err(e) => sink.malformed(format!("{name} line {number}, {e}"), text),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn split(chunks: &[&[u8]]) -> Vec<Line> {
        let mut lines = Lines::default();
        let mut out = Vec::new();
        for c in chunks {
            lines.push(c, &mut |l| {
                out.push(l);
                true
            });
        }
        out
    }

    #[test]
    fn lines_are_joined_across_reads_and_lose_their_line_ends() {
        let got = split(&[b"+UU", b"DF:1\r", b"\nOK\n\n", b"x\r\n", b"partial"]);
        let want: Vec<Line> = [&b"+UUDF:1"[..], b"OK", b"", b"x"]
            .iter()
            .map(|b| Line::Bytes(b.to_vec()))
            .collect();
        assert_eq!(got, want);
    }

    #[test]
    fn a_line_too_long_is_reported_once_and_skipped_to_its_end() {
        let long = vec![b'a'; MAX_LINE_BYTES + 10];
        let got = split(&[&long, &long, b"\nnext\n"]);
        assert_eq!(got.len(), 2);
        assert!(matches!(&got[0], Line::TooLong(b) if b.len() == MAX_LINE_BYTES + 10));
        assert_eq!(got[1], Line::Bytes(b"next".to_vec()));
    }
}
