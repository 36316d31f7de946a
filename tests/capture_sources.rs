//! Live capture sources on real parts (issue 13): a real MQTT broker (Debian's `mosquitto`,
//! started here on a loopback port) with a publisher replaying a Silicon Labs log, a
//! pseudo-terminal pair standing in for a u-blox anchor's serial port, and the replay of
//! recorded logs. Every sample a live source delivers must equal what the vendor-log file
//! reader reads from the same log (one parser for both); malformed input, dropped connections
//! and reconnects arrive as events. Each test is bounded in time.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers fail loudly

mod common;

use std::fmt::Write as _;
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use boresight::capture::{Capture, CaptureEvent, CaptureSource, LiveSample};
use boresight::geometry::{Aoa, Pose};
use boresight::io::{
    VendorFormat, VendorOptions, boresight_to_silabs, boresight_to_ublox, read_vendor_log,
};
use boresight::model::{Sensor, SurveyPoint};
use common::TempDir;

const POINT: [f64; 3] = [4.0, 5.0, 1.0];

/// Samples per sensor: `(sensor, [(azimuth, elevation, time)])`, sorted by sensor.
type PerSensor = Vec<(String, Vec<(f64, f64, Option<f64>)>)>;

/// Two sensors looking at POINT from different places.
fn sensors(ids: &[&str]) -> Vec<(String, Pose)> {
    let poses = [
        Pose::from_deg([0.2, 0.3, 2.5], 50.0, -10.0, 0.0),
        Pose::from_deg([8.0, 0.5, 2.4], 120.0, -15.0, 5.0),
    ];
    ids.iter()
        .zip(poses)
        .map(|(id, p)| ((*id).to_owned(), p))
        .collect()
}

fn true_aoa(pose: &Pose, q: [f64; 3]) -> Aoa {
    Aoa::from_point_in_sensor(&pose.point_in_sensor(&nalgebra::Vector3::from(q))).unwrap()
}

/// The samples the vendor-log file reader reads from `log`, per sensor, every sample at one
/// point: `(sensor, azimuth, elevation, time)` in file order.
fn file_reader_samples(
    log: &Path,
    format: VendorFormat,
    sensors: &[(String, Pose)],
    tag: &str,
) -> PerSensor {
    let model: Vec<Sensor> = sensors
        .iter()
        .map(|(id, p)| Sensor::new(id.clone(), *p))
        .collect();
    let points = [SurveyPoint::surveyed("P", nalgebra::Vector3::from(POINT))];
    let options = VendorOptions {
        tag: Some(tag),
        point: Some("P"),
    };
    let (series, _) = read_vendor_log(log, format, &model, &points, None, &options).unwrap();
    let mut out: Vec<_> = series
        .iter()
        .map(|s| {
            let times = s.time_s();
            let v = (0..s.len())
                .map(|k| {
                    let t = times.get(k).copied().filter(|t| t.is_finite());
                    (s.azimuth_rad()[k], s.elevation_rad()[k], t)
                })
                .collect();
            (s.sensor.clone(), v)
        })
        .collect();
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

/// Live samples grouped like [`file_reader_samples`].
fn grouped(samples: &[LiveSample]) -> PerSensor {
    let mut out: PerSensor = Vec::new();
    for s in samples {
        let v = (s.azimuth_rad, s.elevation_rad, s.time_s);
        match out.iter_mut().find(|(id, _)| *id == s.sensor) {
            Some((_, list)) => list.push(v),
            None => out.push((s.sensor.clone(), vec![v])),
        }
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

/// Everything a capture reported, gathered until `done` says so or `limit` passes.
#[derive(Default, Debug)]
struct Seen {
    samples: Vec<LiveSample>,
    no_angle: usize,
    malformed: Vec<(String, String)>,
    connected: usize,
    disconnected: Vec<(String, bool)>,
    ended: Option<String>,
    /// Batch sizes, to check the batching.
    batches: Vec<usize>,
}

impl Seen {
    fn add(&mut self, e: CaptureEvent) {
        match e {
            CaptureEvent::Connected { .. } => self.connected += 1,
            CaptureEvent::Samples(s) => {
                assert!(!s.is_empty(), "an empty batch");
                self.batches.push(s.len());
                self.samples.extend(s);
            }
            CaptureEvent::NoAngle { count } => self.no_angle += count,
            CaptureEvent::Malformed { error, raw } => self.malformed.push((error, raw)),
            CaptureEvent::Disconnected { reason, retrying } => {
                self.disconnected.push((reason, retrying))
            }
            CaptureEvent::Ended { reason } => {
                assert!(self.ended.is_none(), "two Ended events");
                self.ended = Some(reason);
            }
        }
    }

    /// Waits for events until `done(self)` (true) or `limit` (false).
    fn until(&mut self, capture: &Capture, limit: Duration, done: impl Fn(&Seen) -> bool) -> bool {
        let until = Instant::now() + limit;
        while !done(self) {
            let now = Instant::now();
            if now >= until {
                return false;
            }
            if let Some(e) = capture.recv_timeout((until - now).min(Duration::from_millis(50))) {
                assert!(self.ended.is_none(), "an event after Ended: {e:?}");
                self.add(e);
            }
        }
        true
    }
}

// ---------------------------------------------------------------------------------------------
// MQTT: a real broker.

/// Debian's mosquitto (in /usr/sbin, often not on a user's PATH), or `None` (the test is
/// skipped) when it is not installed — except on CI, where its absence fails.
fn mosquitto() -> Option<PathBuf> {
    let mut candidates = vec![PathBuf::from("/usr/sbin/mosquitto")];
    if let Some(path) = std::env::var_os("PATH") {
        candidates.extend(std::env::split_paths(&path).map(|d| d.join("mosquitto")));
    }
    if let Some(found) = candidates.into_iter().find(|p| p.is_file()) {
        return Some(found);
    }
    assert!(
        std::env::var_os("CI").is_none(),
        "mosquitto is not installed (CI installs it: .ci/run)"
    );
    eprintln!("skipped: mosquitto is not installed (apt-get install mosquitto)");
    None
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// A mosquitto broker on 127.0.0.1:`port`, killed when dropped.
struct Broker {
    child: Child,
}

impl Broker {
    fn start(exe: &Path, dir: &TempDir, port: u16) -> Broker {
        let conf = dir.file(
            "mosquitto.conf",
            &format!("listener {port} 127.0.0.1\nallow_anonymous true\npersistence false\n"),
        );
        let child = Command::new(exe)
            .arg("-c")
            .arg(&conf)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let mut broker = Broker { child };
        let until = Instant::now() + Duration::from_secs(5);
        while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
            assert!(
                broker.child.try_wait().unwrap().is_none(),
                "mosquitto exited"
            );
            assert!(Instant::now() < until, "mosquitto did not listen in 5 s");
            std::thread::sleep(Duration::from_millis(20));
        }
        broker
    }

    fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for Broker {
    fn drop(&mut self) {
        self.kill();
    }
}

/// Publishes `messages` to the broker on `port` (QoS 1, each acknowledged), bounded in time.
fn publish(port: u16, messages: &[(String, String)]) {
    let options = rumqttc::MqttOptions::new(
        format!("test-publisher-{}", std::process::id()),
        "127.0.0.1",
        port,
    );
    let (client, mut connection) = rumqttc::Client::new(options, 10);
    let owned: Vec<(String, String)> = messages.to_vec();
    let sender = std::thread::spawn(move || {
        for (topic, payload) in owned {
            client
                .publish(
                    topic,
                    rumqttc::QoS::AtLeastOnce,
                    false,
                    payload.into_bytes(),
                )
                .unwrap();
        }
        client
    });
    let until = Instant::now() + Duration::from_secs(10);
    let mut acked = 0;
    while acked < messages.len() {
        assert!(Instant::now() < until, "publishing took over 10 s");
        match connection.recv_timeout(Duration::from_millis(100)) {
            Ok(Ok(rumqttc::Event::Incoming(rumqttc::Packet::PubAck(_)))) => acked += 1,
            Ok(Ok(_)) | Err(_) => {}
            Ok(Err(e)) => panic!("publisher: {e}"),
        }
    }
    let client = sender.join().unwrap();
    client.disconnect().unwrap();
    let _ = connection.recv_timeout(Duration::from_millis(200));
}

/// A Silicon Labs capture at POINT: `(topic, payload)` messages of two locators and one tag in
/// both payload forms (cJSON_Print's one key a line, and compact), other topics between them,
/// and one `null` angle.
fn silabs_messages(sensors: &[(String, Pose)], tag: &str, rounds: usize) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for n in 0..rounds {
        for (k, (id, pose)) in sensors.iter().enumerate() {
            let a = true_aoa(pose, POINT);
            // A little spread, so that samples differ.
            let (az, el) = boresight_to_silabs(
                a.azimuth_rad + 0.001 * n as f64,
                a.elevation_rad - 0.0005 * n as f64,
            );
            let topic = format!("silabs/aoa/angle/{id}/{tag}");
            let payload = if k == 0 {
                format!(
                    "{{\n\t\"azimuth\":\t{az:.12},\n\t\"azimuth_stdev\":\t2.1,\n\t\"elevation\":\t{el:.12},\n\t\"distance\":\tnull,\n\t\"sequence\":\t{n}\n}}"
                )
            } else {
                format!("{{\"azimuth\": {az:.12}, \"elevation\": {el:.12}, \"sequence\": {n}}}")
            };
            out.push((topic, payload));
        }
        out.push((
            format!("silabs/aoa/position/room/{tag}"),
            "{\"x\": 1, \"y\": 2, \"z\": 3}".to_owned(),
        ));
    }
    out.push((
        format!("silabs/aoa/angle/{}/{tag}", sensors[0].0),
        "{\"azimuth\": null, \"elevation\": 3, \"sequence\": 99}".to_owned(),
    ));
    out
}

/// The messages as `mosquitto_sub -v` prints them.
fn as_log(messages: &[(String, String)]) -> String {
    let mut log = String::new();
    for (t, p) in messages {
        writeln!(log, "{t} {p}").unwrap();
    }
    log
}

#[test]
fn mqtt_capture_from_a_real_broker_survives_a_restart() {
    let Some(exe) = mosquitto() else { return };
    let dir = TempDir::new("capture-mqtt");
    let truth = sensors(&["ble-pd-0C4314F46D0A", "ble-pd-0C4314F469A4"]);
    let tag = "ble-pd-588E81A54222";
    let messages = silabs_messages(&truth, tag, 40);
    let log = dir.file("capture.txt", &as_log(&messages));
    let expected = file_reader_samples(&log, VendorFormat::SilabsMqtt, &truth, tag);
    assert_eq!(expected.len(), 2);
    assert!(expected.iter().all(|(_, v)| v.len() == 40));

    let port = free_port();
    let mut broker = Broker::start(&exe, &dir, port);
    let source = CaptureSource::mqtt("127.0.0.1", port);
    let mut capture = Capture::start(source.clone());
    assert_eq!(capture.source(), &source);
    let mut seen = Seen::default();
    assert!(
        seen.until(&capture, Duration::from_secs(5), |s| s.connected == 1),
        "not connected: {seen:?}"
    );

    // The log as published, then two malformed messages.
    let mut all = messages.clone();
    all.push((
        format!("silabs/aoa/angle/{}/{tag}", truth[1].0),
        "{\"azimuth\": 1,, \"elevation\": 2}".to_owned(),
    ));
    all.push((
        format!("silabs/aoa/angle/{}/{tag}", truth[1].0),
        "{\"azimuth\": 400, \"elevation\": 2}".to_owned(),
    ));
    publish(port, &all);
    assert!(
        seen.until(&capture, Duration::from_secs(5), |s| s.malformed.len() == 2),
        "the malformed messages did not arrive: {seen:?}"
    );
    assert_eq!(
        grouped(&seen.samples),
        expected,
        "the live samples differ from the file's"
    );
    assert!(
        seen.samples
            .iter()
            .all(|s| s.tag == tag && s.time_s.is_none())
    );
    assert_eq!(seen.no_angle, 1);
    let (error, raw) = &seen.malformed[0];
    assert!(error.contains(&truth[1].0), "{error}");
    assert!(error.contains("the payload is not JSON"), "{error}");
    assert!(error.contains("payload column 15"), "{error}");
    assert!(raw.contains("\"azimuth\": 1,,"), "{raw}");
    assert!(
        seen.malformed[1].0.contains("is outside [-180, 180]"),
        "{:?}",
        seen.malformed[1]
    );
    assert!(
        seen.batches.len() < seen.samples.len(),
        "no batching: {:?}",
        seen.batches
    );
    assert!(seen.disconnected.is_empty(), "{seen:?}");

    // The broker dies: one Disconnected (retrying), not one a second.
    broker.kill();
    assert!(
        seen.until(&capture, Duration::from_secs(5), |s| !s
            .disconnected
            .is_empty()),
        "no Disconnected after the broker died: {seen:?}"
    );
    let _ = seen.until(&capture, Duration::from_millis(2500), |_| false);
    assert_eq!(seen.disconnected.len(), 1, "{:?}", seen.disconnected);
    assert!(
        seen.disconnected[0].1,
        "not retrying: {:?}",
        seen.disconnected
    );
    assert!(
        seen.disconnected[0].0.contains("closed the connection"),
        "{:?}",
        seen.disconnected
    );

    // It comes back on the same port: Connected again, samples flow again.
    let _broker = Broker::start(&exe, &dir, port);
    assert!(
        seen.until(&capture, Duration::from_secs(5), |s| s.connected == 2),
        "not reconnected: {seen:?}"
    );
    let before = seen.samples.len();
    publish(port, &messages[..6]);
    assert!(
        seen.until(&capture, Duration::from_secs(5), |s| s.samples.len()
            == before + 4),
        "no samples after the reconnect: {seen:?}"
    );

    let t = Instant::now();
    capture.stop();
    assert!(t.elapsed() < Duration::from_millis(100), "stop() blocked");
    assert!(
        seen.until(&capture, Duration::from_secs(2), |s| s.ended.is_some()),
        "no Ended after stop: {seen:?}"
    );
    assert_eq!(seen.ended.as_deref(), Some("stopped"));
    let t = Instant::now();
    drop(capture);
    assert!(
        t.elapsed() < Duration::from_millis(1200),
        "drop took {:?}",
        t.elapsed()
    );
}

#[test]
fn mqtt_capture_with_nothing_listening_reports_and_stops_promptly() {
    let port = free_port();
    let mut capture = Capture::start(CaptureSource::mqtt("127.0.0.1", port));
    let mut seen = Seen::default();
    assert!(
        seen.until(&capture, Duration::from_secs(5), |s| !s
            .disconnected
            .is_empty()),
        "no Disconnected: {seen:?}"
    );
    let (reason, retrying) = &seen.disconnected[0];
    assert!(*retrying);
    assert!(
        reason.contains("refused") && reason.contains(&port.to_string()),
        "{reason}"
    );
    // It keeps trying about once a second, quietly.
    let _ = seen.until(&capture, Duration::from_millis(2500), |_| false);
    assert_eq!(seen.disconnected.len(), 1, "{:?}", seen.disconnected);
    assert_eq!(seen.connected, 0);
    let t = Instant::now();
    capture.stop();
    assert!(
        seen.until(&capture, Duration::from_secs(2), |s| s.ended.is_some()),
        "no Ended: {seen:?}"
    );
    assert!(
        t.elapsed() < Duration::from_millis(1200),
        "stop took {:?}",
        t.elapsed()
    );
}

// ---------------------------------------------------------------------------------------------
// Serial: a pseudo-terminal pair.

/// The master side of a pseudo-terminal and the path of its slave.
#[cfg(target_os = "linux")]
fn pty() -> (std::fs::File, PathBuf) {
    use std::os::fd::FromRawFd;
    // SAFETY: plain libc calls on a descriptor this function owns; the name buffer is large
    // enough and ptsname_r NUL-terminates it.
    unsafe {
        let fd = libc::posix_openpt(libc::O_RDWR | libc::O_NOCTTY);
        assert!(fd >= 0, "posix_openpt failed");
        assert_eq!(libc::grantpt(fd), 0, "grantpt failed");
        assert_eq!(libc::unlockpt(fd), 0, "unlockpt failed");
        let mut name = [0 as libc::c_char; 128];
        assert_eq!(libc::ptsname_r(fd, name.as_mut_ptr(), name.len()), 0);
        let path = std::ffi::CStr::from_ptr(name.as_ptr())
            .to_string_lossy()
            .into_owned();
        (std::fs::File::from_raw_fd(fd), PathBuf::from(path))
    }
}

/// A u-blox anchor's output at POINT: boot lines, then `+UUDF` events of two anchors 50 ms
/// apart (whole degrees, as the anchors print them), CRLF line ends.
fn ublox_log(sensors: &[(String, Pose)], tag: &str, events: usize) -> String {
    let mut log = String::from("+STARTUP\r\nAT+UDFENABLE=1\r\nOK\r\n");
    for n in 0..events {
        for (anchor, pose) in sensors {
            let a = true_aoa(pose, POINT);
            let (az, el) = boresight_to_ublox(a.azimuth_rad, a.elevation_rad);
            let dither = [-1.0, 0.0, 1.0][n % 3];
            write!(
                log,
                "+UUDF:{tag},-42,{:.0},{:.0},-43,37,\"{anchor}\",\"\",{},{n}\r\n",
                (az + dither).round(),
                el.round(),
                10_000 + 50 * n
            )
            .unwrap();
        }
    }
    log
}

#[cfg(target_os = "linux")]
#[test]
fn serial_capture_from_a_pseudo_terminal() {
    use std::io::Write as _;
    let dir = TempDir::new("capture-serial");
    let truth = sensors(&["CCF9578E0D89", "CCF9578E0D8B"]);
    let tag = "6C1DEBA42FC9";
    let text = ublox_log(&truth, tag, 30);
    let log = dir.file("anchors.log", &text);
    let expected = file_reader_samples(&log, VendorFormat::UbloxUudf, &truth, tag);
    assert!(expected.iter().all(|(_, v)| v.len() == 30));

    let (mut master, slave) = pty();
    let source = CaptureSource::Serial {
        path: slave.clone(),
        baud_rate: 115_200,
    };
    assert_eq!(
        source.to_string(),
        format!("serial {} @ 115200", slave.display())
    );
    let mut capture = Capture::start(source);
    let mut seen = Seen::default();
    assert!(
        seen.until(&capture, Duration::from_secs(5), |s| s.connected == 1),
        "not connected: {seen:?}"
    );
    // In chunks of 37 bytes: lines split across reads.
    for chunk in text.as_bytes().chunks(37) {
        master.write_all(chunk).unwrap();
        master.flush().unwrap();
        std::thread::sleep(Duration::from_millis(2));
    }
    // Garbage, then a bad event, then one more good event.
    master.write_all(b"\xff\xfe garbage\r\n").unwrap();
    master
        .write_all(
            format!(
                "+UUDF:{tag},-42,abc,3,-43,37,\"{}\",\"\",1,1\r\n",
                truth[0].0
            )
            .as_bytes(),
        )
        .unwrap();
    master.flush().unwrap();
    let want = expected.iter().map(|(_, v)| v.len()).sum::<usize>();
    assert!(
        seen.until(&capture, Duration::from_secs(5), |s| s.samples.len()
            == want
            && s.malformed.len() == 2),
        "not all arrived: {} samples of {want}, {:?}",
        seen.samples.len(),
        seen.malformed
    );
    assert_eq!(
        grouped(&seen.samples),
        expected,
        "the live samples differ from the file's"
    );
    let (error, raw) = &seen.malformed[0];
    assert!(
        error.contains("not UTF-8") && error.contains(&slave.display().to_string()),
        "{error}"
    );
    assert!(raw.contains("garbage"), "{raw}");
    let (error, _) = &seen.malformed[1];
    assert!(
        error.contains("'azimuth': \"abc\" is not a number"),
        "{error}"
    );
    let lines = text.lines().count();
    assert!(
        error.contains(&format!("line {}, column", lines + 2)),
        "{error}"
    );

    // The anchor goes away.
    drop(master);
    assert!(
        seen.until(&capture, Duration::from_secs(5), |s| !s
            .disconnected
            .is_empty()),
        "no Disconnected after the master closed: {seen:?}"
    );
    assert!(seen.disconnected[0].1);
    let _ = seen.until(&capture, Duration::from_millis(1500), |_| false);
    assert_eq!(seen.disconnected.len(), 1, "{:?}", seen.disconnected);
    capture.stop();
    assert!(
        seen.until(&capture, Duration::from_secs(2), |s| s.ended.is_some()),
        "no Ended: {seen:?}"
    );
}

#[test]
fn serial_capture_of_a_missing_port_retries_quietly() {
    let mut capture = Capture::start(CaptureSource::Serial {
        path: PathBuf::from("/dev/boresight-no-such-port"),
        baud_rate: 115_200,
    });
    let mut seen = Seen::default();
    assert!(seen.until(&capture, Duration::from_secs(3), |s| {
        !s.disconnected.is_empty()
    }));
    assert!(seen.disconnected[0].1);
    assert!(
        seen.disconnected[0]
            .0
            .contains("/dev/boresight-no-such-port")
    );
    let _ = seen.until(&capture, Duration::from_millis(1500), |_| false);
    assert_eq!(seen.disconnected.len(), 1);
    capture.stop();
    assert!(seen.until(&capture, Duration::from_secs(2), |s| s.ended.is_some()));
}

// ---------------------------------------------------------------------------------------------
// Replay.

#[test]
fn replay_paces_a_ublox_log_by_its_timestamps() {
    let dir = TempDir::new("capture-replay-ublox");
    let truth = sensors(&["CCF9578E0D89", "CCF9578E0D8B"]);
    let tag = "6C1DEBA42FC9";
    // 11 events 50 ms apart: 0.5 s of log.
    let mut text = ublox_log(&truth, tag, 11);
    let good = dir.file("good.log", &text);
    let expected = file_reader_samples(&good, VendorFormat::UbloxUudf, &truth, tag);
    // The same with a bad line at the end: reported, the rest replayed.
    text.push_str("+UUDF:bad\r\n");
    let log = dir.file("anchors.log", &text);

    for (speed, at_least, at_most) in [(1.0, 0.35, 3.0), (100.0, 0.0, 1.0)] {
        let source = CaptureSource::Replay {
            path: log.clone(),
            speed,
        };
        let capture = Capture::start(source);
        let t = Instant::now();
        let mut seen = Seen::default();
        assert!(
            seen.until(&capture, Duration::from_secs(5), |s| s.ended.is_some()),
            "the replay did not end: {seen:?}"
        );
        let took = t.elapsed().as_secs_f64();
        assert!(
            (at_least..at_most).contains(&took),
            "speed {speed}: {took} s"
        );
        assert_eq!(seen.connected, 1);
        assert_eq!(grouped(&seen.samples), expected);
        assert_eq!(seen.malformed.len(), 1, "{:?}", seen.malformed);
        let (error, raw) = &seen.malformed[0];
        let line = text.lines().count();
        assert!(error.contains(&format!("anchors.log:{line}:1:")), "{error}");
        assert_eq!(raw, "+UUDF:bad");
        assert!(
            seen.ended
                .as_deref()
                .unwrap()
                .starts_with("end of the log (22 samples)")
        );
    }
}

#[test]
fn replay_of_a_silabs_log_and_stop_midway() {
    let dir = TempDir::new("capture-replay-silabs");
    let truth = sensors(&["ble-pd-0C4314F46D0A", "ble-pd-0C4314F469A4"]);
    let tag = "ble-pd-588E81A54222";
    let messages = silabs_messages(&truth, tag, 10);
    let log = dir.file("capture.txt", &as_log(&messages));
    let expected = file_reader_samples(&log, VendorFormat::SilabsMqtt, &truth, tag);

    // 31 messages at 50/s × 10: about 60 ms.
    let capture = Capture::start(CaptureSource::Replay {
        path: log.clone(),
        speed: 10.0,
    });
    let mut seen = Seen::default();
    assert!(seen.until(&capture, Duration::from_secs(5), |s| s.ended.is_some()));
    assert_eq!(grouped(&seen.samples), expected);
    assert_eq!(seen.no_angle, 1);
    assert!(seen.malformed.is_empty(), "{:?}", seen.malformed);

    // At speed 1 this takes 0.6 s: stopped after the first samples, it ends at once.
    let mut capture = Capture::start(CaptureSource::Replay {
        path: log.clone(),
        speed: 1.0,
    });
    let mut seen = Seen::default();
    assert!(seen.until(&capture, Duration::from_secs(5), |s| !s.samples.is_empty()));
    let t = Instant::now();
    capture.stop();
    assert!(seen.until(&capture, Duration::from_secs(1), |s| s.ended.is_some()));
    assert!(
        t.elapsed() < Duration::from_millis(300),
        "{:?}",
        t.elapsed()
    );
    assert_eq!(seen.ended.as_deref(), Some("stopped"));
    assert!(seen.samples.len() < 20, "{}", seen.samples.len());

    // Not a vendor log: ends with the reason.
    let other = dir.file("other.csv", "sensor,point,azimuth,elevation\n");
    let capture = Capture::start(CaptureSource::Replay {
        path: other,
        speed: 1.0,
    });
    let mut seen = Seen::default();
    assert!(seen.until(&capture, Duration::from_secs(2), |s| s.ended.is_some()));
    assert!(
        seen.ended
            .as_deref()
            .unwrap()
            .contains("is not a vendor log"),
        "{seen:?}"
    );
    assert_eq!(seen.connected, 0);
}
