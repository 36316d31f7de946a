//! Silicon Labs angles from an MQTT broker (rumqttc's synchronous client, MQTT 3.1.1, no TLS).
//!
//! Two threads: the *network* thread runs rumqttc's connection (it blocks until the broker
//! sends something) and passes every message on; the *reader* thread parses the messages with
//! [`crate::io::parse_silabs_message`] and batches the samples on a timer. After an error the
//! network thread reports [`CaptureEvent::Disconnected`] once (retrying), waits about a second
//! and lets rumqttc connect again. Every connection subscribes again (the session is clean: the
//! broker forgets subscriptions with the connection) and is reported as
//! [`CaptureEvent::Connected`] once the broker has acknowledged the subscription, so every
//! message published after `Connected` arrives.

use std::sync::mpsc::{Receiver, RecvTimeoutError, Sender, channel};
use std::time::Duration;

use rumqttc::{Client, ConnectionError, Event, MqttOptions, NetworkOptions, Packet, QoS};

use crate::io::{VendorMessage, parse_silabs_message};

use super::running::{StopFlag, Workers, spawn};
use super::sink::{BATCH_AGE, Sink};
use super::{CaptureEvent, LiveSample};

/// How long after an error before connecting again.
const RETRY: Duration = Duration::from_secs(1);

/// How long a connect (TCP and the broker's acknowledgement) may take.
const CONNECT_TIMEOUT_S: u64 = 5;

/// Keep-alive: a broker that silently went away is noticed after about 1.5 × this.
const KEEP_ALIVE: Duration = Duration::from_secs(10);

/// The largest message accepted (Silicon Labs angle payloads are a few hundred bytes).
const MAX_PACKET_BYTES: usize = 256 * 1024;

/// What the network thread passes to the reader thread.
enum Raw {
    /// A message as published.
    Message { topic: String, payload: Vec<u8> },
    /// An event to send as it is (after the samples before it).
    Event(CaptureEvent),
}

/// A client id unique to this process and capture (a broker drops the older of two
/// connections with one id).
fn client_id() -> String {
    use std::sync::atomic::{AtomicU64, Ordering};
    static NEXT: AtomicU64 = AtomicU64::new(0);
    format!(
        "boresight-{}-{}",
        std::process::id(),
        NEXT.fetch_add(1, Ordering::Relaxed)
    )
}

pub(crate) fn start(
    host: String,
    port: u16,
    topic: String,
    description: String,
    tx: Sender<CaptureEvent>,
    stop: StopFlag,
) -> std::io::Result<Workers> {
    let mut options = MqttOptions::new(client_id(), host.clone(), port);
    options
        .set_keep_alive(KEEP_ALIVE)
        .set_clean_session(true)
        .set_max_packet_size(MAX_PACKET_BYTES, MAX_PACKET_BYTES);
    let (client, mut connection) = Client::new(options, 16);
    let mut network = NetworkOptions::new();
    network.set_connection_timeout(CONNECT_TIMEOUT_S);
    connection.eventloop.set_network_options(network);
    let (raw_tx, raw_rx) = channel();
    let reader = spawn("capture-mqtt-reader", move || read(&raw_rx, &tx))?;
    let waker = client.clone();
    let net_stop = stop.clone();
    let network = spawn("capture-mqtt", move || {
        let reason = run(
            &client,
            &mut connection,
            &host,
            port,
            &topic,
            &description,
            &raw_tx,
            &net_stop,
        );
        // The reader sends it after everything before it, then ends (the channel closes).
        let _ = raw_tx.send(Raw::Event(CaptureEvent::Ended { reason }));
    })?; // On failure the closure and its sender are dropped: the reader ends too.
    Ok(Workers {
        threads: vec![network, reader],
        wake: Some(Box::new(move || {
            // Wakes the network thread if it waits on the broker; harmless otherwise.
            let _ = waker.try_disconnect();
        })),
    })
}

/// Why a connection failed, in words.
fn describe(e: &ConnectionError, host: &str, port: u16) -> String {
    match e {
        ConnectionError::Io(io) if io.kind() == std::io::ErrorKind::ConnectionRefused => {
            format!("connection to {host}:{port} refused (is the broker running?)")
        }
        ConnectionError::Io(io) if io.kind() == std::io::ErrorKind::UnexpectedEof => {
            format!("the broker at {host}:{port} closed the connection")
        }
        ConnectionError::MqttState(rumqttc::StateError::ConnectionAborted) => {
            format!("the broker at {host}:{port} closed the connection")
        }
        ConnectionError::MqttState(rumqttc::StateError::AwaitPingResp) => {
            format!("the broker at {host}:{port} stopped answering (no keep-alive reply)")
        }
        ConnectionError::Io(io) => format!("{host}:{port}: {io}"),
        ConnectionError::ConnectionRefused(code) => {
            format!("the broker at {host}:{port} refused the connection ({code:?})")
        }
        ConnectionError::NetworkTimeout => {
            format!("no answer from {host}:{port} within {CONNECT_TIMEOUT_S} s")
        }
        other => format!("{host}:{port}: {other}"),
    }
}

/// The network thread: connects, subscribes, passes messages on, reconnects; the reason it
/// ended.
#[allow(clippy::too_many_arguments)]
fn run(
    client: &Client,
    connection: &mut rumqttc::Connection,
    host: &str,
    port: u16,
    topic: &str,
    description: &str,
    raw: &Sender<Raw>,
    stop: &StopFlag,
) -> String {
    let dropped = || "the capture was dropped".to_owned();
    // Whether the last connection attempt failed (report a drop once, not once a second).
    let mut down = false;
    // Connected, waiting for the broker to acknowledge the subscription.
    let mut subscribing = false;
    while !stop.is_set() {
        let event = match connection.recv() {
            Ok(e) => e,
            // All clients gone: cannot happen while this thread holds one.
            Err(_) => return "the MQTT client closed".into(),
        };
        if stop.is_set() {
            break;
        }
        match event {
            Ok(Event::Incoming(Packet::ConnAck(_))) => {
                down = false;
                if client.try_subscribe(topic, QoS::AtMostOnce).is_err() {
                    return "the MQTT client closed".into();
                }
                subscribing = true;
            }
            Ok(Event::Incoming(Packet::SubAck(ack))) => {
                let refused = ack
                    .return_codes
                    .iter()
                    .any(|c| matches!(c, rumqttc::SubscribeReasonCode::Failure));
                if refused {
                    return format!(
                        "the broker at {host}:{port} refused the subscription to '{topic}'"
                    );
                }
                // Connected once subscribed: from now on every message published arrives.
                if std::mem::replace(&mut subscribing, false) {
                    let connected = CaptureEvent::Connected {
                        description: description.to_owned(),
                    };
                    if raw.send(Raw::Event(connected)).is_err() {
                        return dropped();
                    }
                }
            }
            Ok(Event::Incoming(Packet::Publish(p))) => {
                let message = Raw::Message {
                    topic: p.topic,
                    payload: p.payload.to_vec(),
                };
                if raw.send(message).is_err() {
                    return dropped();
                }
            }
            Ok(_) => {}
            Err(e) => {
                subscribing = false;
                if !down {
                    down = true;
                    let event = CaptureEvent::Disconnected {
                        reason: describe(&e, host, port),
                        retrying: true,
                    };
                    if raw.send(Raw::Event(event)).is_err() {
                        return dropped();
                    }
                }
                if !stop.sleep(RETRY, BATCH_AGE, &mut || true) {
                    break;
                }
            }
        }
    }
    "stopped".into()
}

/// The reader thread: parses the messages and batches the samples until the network thread
/// ends.
fn read(raw: &Receiver<Raw>, tx: &Sender<CaptureEvent>) {
    let mut sink = Sink::new(tx.clone());
    loop {
        let alive = match raw.recv_timeout(BATCH_AGE / 2) {
            Ok(Raw::Message { topic, payload }) => message(&mut sink, &topic, &payload),
            Ok(Raw::Event(e)) => sink.event(e),
            Err(RecvTimeoutError::Timeout) => sink.tick(),
            Err(RecvTimeoutError::Disconnected) => break,
        };
        if !alive {
            return;
        }
    }
    sink.flush();
}

/// One message into the sink; `false` when the receiver is gone.
fn message(sink: &mut Sink, topic: &str, payload: &[u8]) -> bool {
    let Ok(text) = std::str::from_utf8(payload) else {
        return sink.malformed(
            format!("{topic}: the payload is not UTF-8 text"),
            &String::from_utf8_lossy(payload),
        );
    };
    match parse_silabs_message(topic, text) {
        Ok(VendorMessage::Angle(s)) => sink.sample(LiveSample::from_vendor(&s)),
        Ok(VendorMessage::NoAngle) => sink.no_angle(),
        Ok(VendorMessage::Other) => true,
        Err(e) => sink.malformed(format!("{topic}: {e}"), &format!("{topic} {text}")),
    }
}
