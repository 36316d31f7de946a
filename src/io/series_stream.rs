//! Series handed, in order, from a reader that is still reading to a writer that is already
//! writing: how `import` writes the project file while the CSV is read
//! ([`super::import_site_to_file`]).
//!
//! The project file lists the sample series in the order of their first sample in the CSV.
//! A reader cannot know that a series is complete before the end of the file, so the hand-off
//! is a guess: the fast reader hands a series over once a whole block of the file has passed
//! without a sample of it (a file grouped by point or by sensor and point, as recordings and
//! `boresight simulate` are, completes its series as it goes). The guess is checked, never
//! trusted:
//!
//! - the stream keeps a handle on every series it handed over, which shares the columns the
//!   writer reads ([`SampleSeries`] columns are shared and copied on write). A sample added to
//!   a handed series afterwards copies its columns, so at the end [`SeriesStream::finish`]
//!   compares the reader's final series with the handed ones by identity: the file written is
//!   the final project's exactly when every handed series is still the very same columns, in
//!   the same place;
//! - a reader that sees a handed series grow abandons the stream at once
//!   ([`SeriesStream::abandon`]) so the writer stops early.
//!
//! An abandoned stream makes the writer fail; the caller then discards what it wrote and
//! saves the finished project the ordinary way. Results never depend on the guess; only the
//! time does.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, Sender, channel};
use std::sync::{Arc, Mutex, PoisonError};

use crate::model::SampleSeries;

/// The reader's end: series handed over so far, and the channel to the writer.
#[derive(Debug)]
pub(crate) struct SeriesStream {
    state: Mutex<State>,
    abandoned: Arc<AtomicBool>,
}

#[derive(Debug)]
struct State {
    /// Every series handed over, in order (each shares its columns with the writer's copy).
    handed: Vec<SampleSeries>,
    /// `None` once finished or abandoned. Series go in batches (all those a block
    /// completed), so that the writer is woken once a block, not once a series.
    to_writer: Option<Sender<Vec<SampleSeries>>>,
}

/// The writer's end: series in file order until the reader finishes (or abandons).
#[derive(Debug)]
pub(crate) struct SeriesReceiver {
    from_reader: Mutex<Batches>,
    abandoned: Arc<AtomicBool>,
}

/// The channel and what is left of the batch being written.
#[derive(Debug)]
struct Batches {
    channel: Receiver<Vec<SampleSeries>>,
    current: std::vec::IntoIter<SampleSeries>,
}

/// What the writer got from [`SeriesReceiver::next`].
#[derive(Debug)]
pub(crate) enum Next {
    /// The next series in file order.
    Series(SampleSeries),
    /// Every series was handed over.
    End,
    /// The reader abandoned the stream: what was written is not the project.
    Abandoned,
}

impl SeriesStream {
    /// A stream and the writer's end of it.
    pub(crate) fn new() -> (Self, SeriesReceiver) {
        let (tx, rx) = channel();
        let abandoned = Arc::new(AtomicBool::new(false));
        (
            Self {
                state: Mutex::new(State {
                    handed: Vec::new(),
                    to_writer: Some(tx),
                }),
                abandoned: Arc::clone(&abandoned),
            },
            SeriesReceiver {
                from_reader: Mutex::new(Batches {
                    channel: rx,
                    current: Vec::new().into_iter(),
                }),
                abandoned,
            },
        )
    }

    fn state(&self) -> std::sync::MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// How many series were handed over.
    pub(crate) fn handed(&self) -> usize {
        self.state().handed.len()
    }

    /// True once abandoned.
    pub(crate) fn is_abandoned(&self) -> bool {
        self.abandoned.load(Ordering::Acquire)
    }

    /// Hands `batch` over as the next series in file order (ignored once finished or
    /// abandoned).
    pub(crate) fn hand(&self, batch: &[SampleSeries]) {
        if batch.is_empty() {
            return;
        }
        let mut state = self.state();
        if let Some(tx) = &state.to_writer {
            if tx.send(batch.to_vec()).is_err() {
                // The writer stopped (a write error): nothing more to hand.
                state.to_writer = None;
                return;
            }
            state.handed.extend_from_slice(batch);
        }
    }

    /// Gives up: the writer fails at its next series.
    pub(crate) fn abandon(&self) {
        self.abandoned.store(true, Ordering::Release);
        let mut state = self.state();
        state.to_writer = None;
        state.handed.clear();
    }

    /// Ends the stream with the reader's final series: true when every series handed over is
    /// the final one in its place (same ids, the very same columns), and then the rest is
    /// handed over and the writer's list ends; false (and the stream abandoned) otherwise, or
    /// when there is nothing to write.
    pub(crate) fn finish(&self, all: &[SampleSeries]) -> bool {
        if self.is_abandoned() {
            return false;
        }
        let same_prefix = {
            let state = self.state();
            state.to_writer.is_some()
                && state.handed.len() <= all.len()
                && state.handed.iter().zip(all).all(|(h, f)| {
                    h.sensor == f.sensor && h.point == f.point && h.shares_samples_with(f)
                })
        };
        if !same_prefix || all.is_empty() {
            self.abandon();
            return false;
        }
        let from = self.handed();
        self.hand(&all[from..]);
        let complete = self.handed() == all.len();
        if complete {
            // Dropping the sender ends the writer's list.
            self.state().to_writer = None;
        } else {
            // The writer stopped early: it must not take what it has for the whole list.
            self.abandon();
        }
        complete
    }
}

impl Drop for SeriesStream {
    /// A stream dropped before it finished (a reader that failed or panicked) is abandoned,
    /// so that the writer can only ever see the end of its list after [`SeriesStream::finish`].
    fn drop(&mut self) {
        if self.state().to_writer.is_some() {
            self.abandon();
        }
    }
}

impl SeriesReceiver {
    /// The next series, waiting for the reader.
    pub(crate) fn next(&self) -> Next {
        let mut batches = self
            .from_reader
            .lock()
            .unwrap_or_else(PoisonError::into_inner);
        let got = match batches.current.next() {
            Some(series) => Some(series),
            None => match batches.channel.recv() {
                Ok(batch) => {
                    batches.current = batch.into_iter();
                    batches.current.next()
                }
                Err(_) => None,
            },
        };
        if self.abandoned.load(Ordering::Acquire) {
            return Next::Abandoned;
        }
        match got {
            Some(series) => Next::Series(series),
            None => Next::End,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(sensor: &str, point: &str, n: usize) -> SampleSeries {
        let mut s = SampleSeries::new(sensor, point);
        for k in 0..n {
            s.push(k as f64 * 1e-3, -(k as f64) * 1e-3, None);
        }
        s
    }

    fn drain(rx: &SeriesReceiver) -> (Vec<SampleSeries>, bool) {
        let mut got = Vec::new();
        loop {
            match rx.next() {
                Next::Series(s) => got.push(s),
                Next::End => return (got, true),
                Next::Abandoned => return (got, false),
            }
        }
    }

    #[test]
    fn handed_series_that_did_not_change_finish_the_list() {
        let (stream, rx) = SeriesStream::new();
        let all = vec![
            series("S1", "P1", 3),
            series("S2", "P1", 2),
            series("S1", "P2", 1),
        ];
        stream.hand(&all[..1]);
        assert_eq!(stream.handed(), 1);
        assert!(stream.finish(&all));
        let (got, ended) = drain(&rx);
        assert!(ended);
        assert_eq!(got, all);
        assert!(got.iter().zip(&all).all(|(g, a)| g.shares_samples_with(a)));
    }

    #[test]
    fn a_handed_series_that_grew_afterwards_abandons_the_stream() {
        let (stream, rx) = SeriesStream::new();
        let mut all = vec![series("S1", "P1", 3), series("S2", "P1", 2)];
        stream.hand(&all[..1]);
        // A sample after the hand-off copies the columns (they are shared with the writer).
        all[0].push(0.5, 0.5, None);
        assert!(!stream.finish(&all));
        assert!(stream.is_abandoned());
        let (got, ended) = drain(&rx);
        assert!(
            !ended,
            "the writer must learn that its list is not the project"
        );
        assert!(got.len() <= 1);
    }

    #[test]
    fn handed_series_out_of_place_or_missing_abandon_the_stream() {
        let all = vec![series("S1", "P1", 3), series("S2", "P1", 2)];
        let (stream, rx) = SeriesStream::new();
        stream.hand(&all[1..2]);
        assert!(!stream.finish(&all));
        assert!(!drain(&rx).1);

        let (stream, rx) = SeriesStream::new();
        stream.hand(&all[..1]);
        stream.hand(&all[1..2]);
        assert!(!stream.finish(&all[..1]));
        assert!(!drain(&rx).1);

        let (stream, rx) = SeriesStream::new();
        assert!(!stream.finish(&[]), "an empty list is never streamed");
        assert!(!drain(&rx).1);
    }

    #[test]
    fn a_stream_dropped_before_it_finished_is_abandoned() {
        let all = vec![series("S1", "P1", 3)];
        let (stream, rx) = SeriesStream::new();
        stream.hand(&all);
        drop(stream);
        assert!(!drain(&rx).1, "a dropped stream must not end the list");
    }

    #[test]
    fn an_abandoned_stream_stays_abandoned() {
        let all = vec![series("S1", "P1", 3)];
        let (stream, rx) = SeriesStream::new();
        stream.hand(&all[..1]);
        stream.abandon();
        stream.hand(&all[..1]);
        assert_eq!(stream.handed(), 0);
        assert!(!stream.finish(&all));
        assert!(!drain(&rx).1);
    }
}
