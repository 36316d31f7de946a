//! Where live samples come from, as a value the app keeps and the CLI parses.
//!
//! Text forms ([`CaptureSource::parse`]; [`std::fmt::Display`] writes a form that parses back):
//!
//! | form | source |
//! | --- | --- |
//! | `mqtt://HOST[:PORT][/TOPIC-FILTER]` or `mqtt://HOST:PORT TOPIC-FILTER` | MQTT, port 1883, filter `silabs/aoa/angle/#` by default |
//! | `serial:PATH[@BAUD]` or `serial PATH @ BAUD` | serial port, 115200 baud by default |
//! | `replay:FILE[@SPEED]` or `replay FILE ×SPEED` | a vendor log replayed at SPEED× real time (1 by default) |
//!
//! An IPv6 host is written in brackets (`mqtt://[::1]:1883`).

use std::fmt;
use std::path::PathBuf;

/// The MQTT port when none is given.
pub const DEFAULT_MQTT_PORT: u16 = 1883;

/// The serial baud rate when none is given (u-blox AoA anchors' default).
pub const DEFAULT_SERIAL_BAUD: u32 = 115_200;

/// A source of live angle samples.
#[derive(Debug, Clone, PartialEq)]
pub enum CaptureSource {
    /// Silicon Labs angles from an MQTT broker (topic filter by default
    /// `silabs/aoa/angle/#`, [`CaptureSource::DEFAULT_TOPIC`]; messages of other topics it
    /// covers are ignored).
    Mqtt {
        /// Broker host name or address.
        host: String,
        /// Broker port.
        port: u16,
        /// The topic filter subscribed to.
        topic: String,
    },
    /// u-blox `+UUDF` events from a serial port.
    Serial {
        /// The port (`/dev/ttyACM0`, `COM3`).
        path: PathBuf,
        /// Baud rate.
        baud_rate: u32,
    },
    /// A recorded vendor log (either format, recognised as the file reader does) replayed at
    /// `speed`× real time: u-blox timestamps give the pacing; Silicon Labs logs have no times,
    /// so their messages come at a fixed 50 messages/s × `speed`.
    Replay {
        /// The log.
        path: PathBuf,
        /// Multiple of real time (> 0; infinite: as fast as it reads).
        speed: f64,
    },
}

/// Why a source's text form could not be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("capture source '{text}': {message}")]
pub struct SourceParseError {
    /// The text given.
    pub text: String,
    /// What is wrong.
    pub message: String,
}

impl CaptureSource {
    /// The topic filter of Silicon Labs angles: every locator, every tag.
    pub const DEFAULT_TOPIC: &'static str = "silabs/aoa/angle/#";

    /// An MQTT source with the default topic filter.
    pub fn mqtt(host: impl Into<String>, port: u16) -> Self {
        Self::Mqtt {
            host: host.into(),
            port,
            topic: Self::DEFAULT_TOPIC.to_owned(),
        }
    }

    /// Reads a source from its text form (module docs): `mqtt://host:1883`,
    /// `mqtt://host/silabs/aoa/angle/locator-1/#`, `serial:/dev/ttyUSB0@115200`,
    /// `replay:log.txt@10`, or what [`std::fmt::Display`] writes.
    pub fn parse(text: &str) -> Result<Self, SourceParseError> {
        let fail = |message: &str| SourceParseError {
            text: text.to_owned(),
            message: message.to_owned(),
        };
        let t = text.trim();
        if let Some(rest) = t.strip_prefix("mqtt://") {
            let (authority, topic) = match rest.find(['/', ' ']) {
                Some(at) => (&rest[..at], rest[at + 1..].trim()),
                None => (rest, ""),
            };
            let (host, port) = split_host_port(authority).ok_or_else(|| {
                fail("expected mqtt://HOST[:PORT][/TOPIC] with a port from 1 to 65535")
            })?;
            if host.is_empty() {
                return Err(fail("no host after mqtt://"));
            }
            let topic = if topic.is_empty() {
                Self::DEFAULT_TOPIC
            } else {
                topic
            };
            return Ok(Self::Mqtt {
                host: host.to_owned(),
                port: port.unwrap_or(DEFAULT_MQTT_PORT),
                topic: topic.to_owned(),
            });
        }
        if let Some(rest) = t
            .strip_prefix("serial:")
            .or_else(|| t.strip_prefix("serial "))
        {
            let (path, baud) = match rest.rsplit_once('@') {
                Some((p, b)) if b.trim().parse::<u32>().is_ok() => {
                    (p.trim(), b.trim().parse().ok())
                }
                _ => (rest.trim(), None),
            };
            if path.is_empty() {
                return Err(fail(
                    "no port after serial: (e.g. serial:/dev/ttyACM0@115200)",
                ));
            }
            let baud_rate = baud.unwrap_or(DEFAULT_SERIAL_BAUD);
            if baud_rate == 0 {
                return Err(fail("the baud rate must be positive"));
            }
            return Ok(Self::Serial {
                path: PathBuf::from(path),
                baud_rate,
            });
        }
        if let Some(rest) = t
            .strip_prefix("replay:")
            .or_else(|| t.strip_prefix("replay "))
        {
            let speed_of = |s: &str| s.trim().parse::<f64>().ok();
            let (path, speed) = match rest.rsplit_once('@').or_else(|| rest.rsplit_once(" ×")) {
                Some((p, s)) if speed_of(s).is_some() => (p.trim(), speed_of(s)),
                _ => (rest.trim(), None),
            };
            if path.is_empty() {
                return Err(fail("no file after replay: (e.g. replay:anchors.log@10)"));
            }
            let speed = speed.unwrap_or(1.0);
            if speed.is_nan() || speed <= 0.0 {
                return Err(fail("the replay speed must be positive"));
            }
            return Ok(Self::Replay {
                path: PathBuf::from(path),
                speed,
            });
        }
        Err(fail(
            "expected mqtt://HOST[:PORT][/TOPIC], serial:PORT[@BAUD] or replay:FILE[@SPEED]",
        ))
    }
}

/// `HOST[:PORT]` (IPv6 in brackets) into host and port; `None` when the port is not a port.
fn split_host_port(authority: &str) -> Option<(&str, Option<u16>)> {
    let (host, port) = if let Some(rest) = authority.strip_prefix('[') {
        let (host, after) = rest.split_once(']')?;
        match after.strip_prefix(':') {
            Some(p) => (host, Some(p)),
            None if after.is_empty() => (host, None),
            None => return None,
        }
    } else {
        match authority.split_once(':') {
            Some((h, p)) => (h, Some(p)),
            None => (authority, None),
        }
    };
    match port {
        None => Some((host, None)),
        Some(p) => match p.parse::<u16>() {
            Ok(0) | Err(_) => None,
            Ok(p) => Some((host, Some(p))),
        },
    }
}

impl fmt::Display for CaptureSource {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Mqtt { host, port, topic } if host.contains(':') => {
                write!(f, "mqtt://[{host}]:{port} {topic}")
            }
            Self::Mqtt { host, port, topic } => write!(f, "mqtt://{host}:{port} {topic}"),
            Self::Serial { path, baud_rate } => {
                write!(f, "serial {} @ {baud_rate}", path.display())
            }
            Self::Replay { path, speed } => write!(f, "replay {} ×{speed}", path.display()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_forms_parse_and_display_round_trips() {
        let cases = [
            (
                "mqtt://127.0.0.1:1883",
                CaptureSource::mqtt("127.0.0.1", 1883),
            ),
            ("mqtt://broker", CaptureSource::mqtt("broker", 1883)),
            (
                "mqtt://[::1]:1884/silabs/aoa/angle/loc-1/#",
                CaptureSource::Mqtt {
                    host: "::1".into(),
                    port: 1884,
                    topic: "silabs/aoa/angle/loc-1/#".into(),
                },
            ),
            (
                "serial:/dev/ttyUSB0@9600",
                CaptureSource::Serial {
                    path: "/dev/ttyUSB0".into(),
                    baud_rate: 9600,
                },
            ),
            (
                "serial:/dev/ttyACM0",
                CaptureSource::Serial {
                    path: "/dev/ttyACM0".into(),
                    baud_rate: 115_200,
                },
            ),
            (
                "replay:logs/a b.txt@2.5",
                CaptureSource::Replay {
                    path: "logs/a b.txt".into(),
                    speed: 2.5,
                },
            ),
        ];
        for (text, want) in cases {
            let got = CaptureSource::parse(text).unwrap();
            assert_eq!(got, want, "{text}");
            let shown = got.to_string();
            assert_eq!(CaptureSource::parse(&shown).unwrap(), want, "{shown}");
        }
        assert_eq!(
            CaptureSource::mqtt("127.0.0.1", 1883).to_string(),
            "mqtt://127.0.0.1:1883 silabs/aoa/angle/#"
        );
        for bad in [
            "mqtt://",
            "mqtt://h:0",
            "mqtt://h:99999",
            "serial:",
            "serial:/dev/x@0",
            "replay:x@-1",
            "tcp://x",
        ] {
            let e = CaptureSource::parse(bad).unwrap_err();
            assert_eq!(e.text, bad);
        }
    }
}
