//! Live capture: angle samples as they arrive from the sensors, for recording at a point
//! (issue 13). UI-free: the app polls a [`Capture`] from its frame loop, the CLI and the tests
//! wait on it.
//!
//! A [`CaptureSource`] is one of
//!
//! * an **MQTT broker** that Silicon Labs locators publish their angles to
//!   (`silabs/aoa/angle/<locator>/<tag>`, JSON payload) — client: `rumqttc`, no TLS;
//! * a **serial port** of a u-blox anchor printing `+UUDF` events — `serialport`, no libudev;
//! * a **recorded vendor log** replayed at a multiple of real time (demos, tests, a CLI dry run).
//!
//! Every source parses with the same functions as the vendor-log file reader
//! ([`crate::io::parse_ublox_line`], [`crate::io::parse_silabs_message`]), so a live sample is
//! exactly the sample the same line in a log file gives: already in the Boresight convention
//! (CONVENTIONS "Vendor logs": azimuth positive to the sensor's left, elevation up, radians).
//!
//! [`Capture::start`] never blocks: connecting, reading and reconnecting happen on worker
//! threads, and everything that happens — connected, samples (batched, at most every ~50 ms or
//! 1000 samples), a malformed message, a dropped connection, the end — arrives as a
//! [`CaptureEvent`] on a channel. A network source that drops retries by itself (about once a
//! second) until stopped; see docs/live-capture.md.

mod event;
mod mqtt;
mod replay;
mod running;
mod serial;
mod sink;
mod source;

pub use event::CaptureEvent;
pub use running::Capture;
pub use source::{CaptureSource, DEFAULT_MQTT_PORT, DEFAULT_SERIAL_BAUD, SourceParseError};

/// One angle sample as it arrived, already in the Boresight convention (the same mapping as the
/// vendor-log reader: [`crate::io::ublox_to_boresight`], [`crate::io::silabs_to_boresight`]).
#[derive(Debug, Clone, PartialEq)]
pub struct LiveSample {
    /// The tag id.
    pub tag: String,
    /// The sensor id (u-blox anchor id, Silicon Labs locator id).
    pub sensor: String,
    /// Azimuth (rad): positive to the sensor's left.
    pub azimuth_rad: f64,
    /// Elevation (rad): positive up.
    pub elevation_rad: f64,
    /// The sensor's own time of the sample (s): u-blox `timestamp_ms / 1000`; none for
    /// Silicon Labs (their angle messages carry no time).
    pub time_s: Option<f64>,
}

impl LiveSample {
    /// The owned copy of a sample parsed from a vendor line or message.
    pub fn from_vendor(s: &crate::io::VendorSample<'_>) -> Self {
        Self {
            tag: s.tag.to_owned(),
            sensor: s.sensor.to_owned(),
            azimuth_rad: s.azimuth_rad,
            elevation_rad: s.elevation_rad,
            time_s: s.time_s,
        }
    }
}

/// `text` cut to at most `max` characters (with "…" when cut), for the raw text of messages.
pub(crate) fn truncate(text: &str, max: usize) -> String {
    match text.char_indices().nth(max) {
        Some((at, _)) => format!("{}…", &text[..at]),
        None => text.to_owned(),
    }
}

/// How much of a malformed message's text a [`CaptureEvent::Malformed`] keeps.
pub(crate) const RAW_CHARS: usize = 200;
