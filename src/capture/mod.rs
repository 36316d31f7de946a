//! PLACEHOLDER (replaced by the capture branch): the live-capture API the session builds on.

use std::path::PathBuf;
use std::time::Duration;

/// One angle sample as it arrived, in the Boresight convention.
#[derive(Debug, Clone, PartialEq)]
pub struct LiveSample {
    /// Tag id.
    pub tag: String,
    /// Sensor id.
    pub sensor: String,
    /// Azimuth.
    pub azimuth_rad: f64,
    /// Elevation.
    pub elevation_rad: f64,
    /// Time (s), when the source gives one.
    pub time_s: Option<f64>,
}

/// Where samples come from.
#[derive(Debug, Clone, PartialEq)]
pub enum CaptureSource {
    /// MQTT.
    Mqtt {
        /// Host.
        host: String,
        /// Port.
        port: u16,
        /// Topic filter.
        topic: String,
    },
    /// Serial.
    Serial {
        /// Port path.
        path: PathBuf,
        /// Baud.
        baud_rate: u32,
    },
    /// Replay.
    Replay {
        /// Log.
        path: PathBuf,
        /// Speed.
        speed: f64,
    },
}

impl std::fmt::Display for CaptureSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Mqtt { host, port, topic } => write!(f, "mqtt://{host}:{port} {topic}"),
            Self::Serial { path, baud_rate } => {
                write!(f, "serial {} @ {baud_rate}", path.display())
            }
            Self::Replay { path, speed } => write!(f, "replay {} x{speed}", path.display()),
        }
    }
}

/// What a source reports.
#[derive(Debug, Clone, PartialEq)]
pub enum CaptureEvent {
    /// Connected.
    Connected {
        /// Description.
        description: String,
    },
    /// Samples.
    Samples(Vec<LiveSample>),
    /// Malformed.
    Malformed {
        /// Error.
        error: String,
        /// Raw text.
        raw: String,
    },
    /// Disconnected.
    Disconnected {
        /// Why.
        reason: String,
        /// Retrying.
        retrying: bool,
    },
    /// Ended.
    Ended {
        /// Why.
        reason: String,
    },
}

/// A running source.
#[derive(Debug)]
pub struct Capture {
    source: CaptureSource,
    events: std::sync::Mutex<Vec<CaptureEvent>>,
}

impl Capture {
    /// Starts.
    pub fn start(source: CaptureSource) -> Capture {
        Capture {
            source,
            events: std::sync::Mutex::new(vec![CaptureEvent::Ended {
                reason: "placeholder".into(),
            }]),
        }
    }
    /// The source.
    pub fn source(&self) -> &CaptureSource {
        &self.source
    }
    /// Queued events.
    pub fn poll(&self) -> Vec<CaptureEvent> {
        self.events
            .lock()
            .map(|mut e| std::mem::take(&mut *e))
            .unwrap_or_default()
    }
    /// One event.
    pub fn recv_timeout(&self, _t: Duration) -> Option<CaptureEvent> {
        self.poll().into_iter().next()
    }
    /// Stops.
    pub fn stop(&mut self) {}
}
