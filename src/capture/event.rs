//! What a [`super::Capture`] reports: one enum, in arrival order.

use super::LiveSample;

/// One thing that happened to a live source, in the order it happened.
#[derive(Debug, Clone, PartialEq)]
pub enum CaptureEvent {
    /// Connected (or reconnected): a description such as
    /// `mqtt://127.0.0.1:1883 silabs/aoa/angle/#`.
    Connected {
        /// Where from.
        description: String,
    },
    /// Samples that arrived since the last event (batched: at most every ~50 ms or 1000
    /// samples).
    Samples(Vec<LiveSample>),
    /// Silicon Labs angle messages whose angle was `null` (the locator could not compute one)
    /// since the last event: not malformed, not samples; counted so the UI can show them.
    NoAngle {
        /// How many such messages.
        count: usize,
    },
    /// A message or line that could not be read: the error with where (topic, or port/file and
    /// line number, and column), and its raw text truncated to ~200 characters.
    Malformed {
        /// What is wrong and where.
        error: String,
        /// The message or line as it arrived (lossy UTF-8, truncated).
        raw: String,
    },
    /// The connection dropped or was refused; `retrying` when the source will try again by
    /// itself (reported once per drop, not once per attempt).
    Disconnected {
        /// Why, in words.
        reason: String,
        /// Whether the source keeps trying (until stopped).
        retrying: bool,
    },
    /// The source ended for good (stopped, the end of a replayed log, a broker that refused
    /// the subscription, a source that cannot work at all): no more events follow.
    Ended {
        /// Why, in words.
        reason: String,
    },
}
