//! A running capture: its worker threads, the channel of their events, the stop flag.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, Sender, channel};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::{CaptureEvent, CaptureSource};

/// How long [`Drop`] waits for the workers before leaving them to end by themselves (a worker
/// blocked in a TCP connect ends when the connect times out, then sees the stop flag).
const JOIN_WAIT: Duration = Duration::from_secs(1);

/// The stop flag the workers share, with the sleeps that watch it.
#[derive(Clone, Default)]
pub(crate) struct StopFlag(Arc<AtomicBool>);

impl StopFlag {
    pub(crate) fn is_set(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }

    fn set(&self) {
        self.0.store(true, Ordering::Relaxed);
    }

    /// Sleeps `duration` in slices of at most `slice`, calling `tick` after each; `false` when
    /// stopped (or `tick` said to end) before the time was up.
    pub(crate) fn sleep(
        &self,
        duration: Duration,
        slice: Duration,
        tick: &mut dyn FnMut() -> bool,
    ) -> bool {
        let until = Instant::now() + duration;
        loop {
            if self.is_set() || !tick() {
                return false;
            }
            let now = Instant::now();
            if now >= until {
                return true;
            }
            std::thread::sleep(slice.min(until - now));
        }
    }
}

/// What a source's start gives the [`Capture`]: its threads and how to wake a worker that
/// blocks (the MQTT client's disconnect).
pub(crate) struct Workers {
    pub(crate) threads: Vec<JoinHandle<()>>,
    pub(crate) wake: Option<Box<dyn Fn() + Send>>,
}

/// A live capture: started on a [`CaptureSource`], it reports [`CaptureEvent`]s until it
/// ends ([`CaptureEvent::Ended`] is always the last one) or is dropped.
pub struct Capture {
    source: CaptureSource,
    events: Receiver<CaptureEvent>,
    stop: StopFlag,
    workers: Workers,
}

impl Capture {
    /// Starts capturing from `source` on worker threads. Never blocks on the network or the
    /// port: connecting happens on the worker, and failures arrive as events.
    pub fn start(source: CaptureSource) -> Capture {
        let (tx, events) = channel();
        let stop = StopFlag::default();
        let started = match &source {
            CaptureSource::Mqtt { host, port, topic } => super::mqtt::start(
                host.clone(),
                *port,
                topic.clone(),
                source.to_string(),
                tx.clone(),
                stop.clone(),
            ),
            CaptureSource::Serial { path, baud_rate } => super::serial::start(
                path.clone(),
                *baud_rate,
                source.to_string(),
                tx.clone(),
                stop.clone(),
            ),
            CaptureSource::Replay { path, speed } => super::replay::start(
                path.clone(),
                *speed,
                source.to_string(),
                tx.clone(),
                stop.clone(),
            ),
        };
        let workers = started.unwrap_or_else(|e| {
            send_ended(
                &tx,
                format!("cannot start the capture's worker thread: {e}"),
            );
            Workers {
                threads: Vec::new(),
                wake: None,
            }
        });
        Capture {
            source,
            events,
            stop,
            workers,
        }
    }

    /// The source this capture reads.
    pub fn source(&self) -> &CaptureSource {
        &self.source
    }

    /// Every event queued now, oldest first (never blocks).
    pub fn poll(&self) -> Vec<CaptureEvent> {
        self.events.try_iter().collect()
    }

    /// The next event, waiting at most `timeout` (for the CLI and tests); `None` on timeout
    /// or after the last event.
    pub fn recv_timeout(&self, timeout: Duration) -> Option<CaptureEvent> {
        self.events.recv_timeout(timeout).ok()
    }

    /// Asks the workers to end (never blocks): [`CaptureEvent::Ended`] follows shortly.
    pub fn stop(&mut self) {
        self.stop.set();
        if let Some(wake) = &self.workers.wake {
            wake();
        }
    }

    /// Whether the workers have all ended (the events they sent may still be queued).
    pub fn is_finished(&self) -> bool {
        self.workers.threads.iter().all(JoinHandle::is_finished)
    }
}

impl Drop for Capture {
    /// Stops the workers and waits for them about a second at most.
    fn drop(&mut self) {
        self.stop();
        let until = Instant::now() + JOIN_WAIT;
        while !self.is_finished() && Instant::now() < until {
            std::thread::sleep(Duration::from_millis(5));
        }
        for t in std::mem::take(&mut self.workers.threads) {
            if t.is_finished() {
                // A worker that panicked has nothing left to report.
                let _ = t.join();
            }
        }
    }
}

/// Sends the last event.
pub(crate) fn send_ended(tx: &Sender<CaptureEvent>, reason: String) {
    // The receiver may be gone already: nobody to tell.
    let _ = tx.send(CaptureEvent::Ended { reason });
}

/// Spawns a named worker thread.
pub(crate) fn spawn(
    name: &str,
    work: impl FnOnce() + Send + 'static,
) -> std::io::Result<JoinHandle<()>> {
    std::thread::Builder::new()
        .name(name.to_owned())
        .spawn(work)
}
