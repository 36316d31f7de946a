//! Progress and cancellation of long file work (opening, importing, saving), shared between
//! the thread doing the work and whoever watches it (the app's status bar, a CLI).
//!
//! The worker calls [`Progress::set_total`] once it knows how much there is (bytes of a file),
//! [`Progress::advance`] as it goes, and checks [`Progress::is_cancelled`] between pieces; a
//! cancelled read returns [`super::IoError::Cancelled`] and changes nothing. All counters are
//! relaxed atomics: they are advisory, read for display.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

#[derive(Debug, Default)]
struct Counters {
    done: AtomicU64,
    total: AtomicU64,
    cancel: AtomicBool,
}

/// A handle on one piece of work's progress; clones share the same counters.
#[derive(Debug, Clone, Default)]
pub struct Progress(Arc<Counters>);

impl Progress {
    /// A fresh handle: nothing done, total unknown (0), not cancelled.
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets how much work there is (e.g. bytes); 0 means not known yet.
    pub fn set_total(&self, total: u64) {
        self.0.total.store(total, Ordering::Relaxed);
    }

    /// Adds `amount` to the work done.
    pub fn advance(&self, amount: u64) {
        self.0.done.fetch_add(amount, Ordering::Relaxed);
    }

    /// Sets the work done.
    pub fn set_done(&self, done: u64) {
        self.0.done.store(done, Ordering::Relaxed);
    }

    /// `(done, total)`; total 0 when not known.
    pub fn get(&self) -> (u64, u64) {
        (
            self.0.done.load(Ordering::Relaxed),
            self.0.total.load(Ordering::Relaxed),
        )
    }

    /// The fraction done in [0, 1], if the total is known.
    pub fn fraction(&self) -> Option<f32> {
        let (done, total) = self.get();
        (total > 0).then(|| (done.min(total) as f64 / total as f64) as f32)
    }

    /// Asks the work to stop at its next check.
    pub fn cancel(&self) {
        self.0.cancel.store(true, Ordering::Relaxed);
    }

    /// True once [`Progress::cancel`] was called on any clone.
    pub fn is_cancelled(&self) -> bool {
        self.0.cancel.load(Ordering::Relaxed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clones_share_counters() {
        let p = Progress::new();
        assert_eq!(p.fraction(), None);
        let q = p.clone();
        q.set_total(200);
        q.advance(50);
        assert_eq!(p.get(), (50, 200));
        assert_eq!(p.fraction(), Some(0.25));
        q.advance(500);
        assert_eq!(p.fraction(), Some(1.0));
        assert!(!p.is_cancelled());
        q.cancel();
        assert!(p.is_cancelled());
    }
}
