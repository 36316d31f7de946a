//! A file writer that makes what it has written durable as it goes, on a helper thread.
//!
//! An atomic save ends with `fsync`: the new contents must be on disk before the rename makes
//! them the file. Written the usual way, every byte waits in the page cache until that call,
//! which then writes and flushes the whole file while the program waits: 0.2–0.26 s for a
//! 217 MB project on this machine's disk, whatever the program did meanwhile. Asking the
//! kernel only to start the write-back (`sync_file_range`) did not help here: the final
//! `fsync` still took 0.17–0.21 s, since it is the device's cache flush that costs, and that
//! comes only with a sync.
//!
//! So every [`CHUNK_BYTES`] (8 MB) written, a helper thread is asked to `fdatasync` the file (asks
//! that come while it is syncing are merged into one). Each sync writes and flushes only what
//! came since the last, while the writer goes on producing the rest; the caller's final
//! `fsync` then waits for the tail alone. Measured with a writer producing 216 MB over
//! 0.68 s (the pace of an import writing as it reads): the final `fsync` took 15 ms with the
//! helper, 0.27 s without. Durability is unchanged: the caller's `fsync` still decides when the
//! file is safe, and a failed early sync only leaves the work to it. This was measured on
//! Linux, and only there is the helper used; elsewhere this is a plain writer.

use std::fs::File;
use std::io::Write;
use std::sync::mpsc::{Sender, channel};
use std::thread::JoinHandle;

/// Bytes written between two sync requests.
pub(crate) const CHUNK_BYTES: u64 = 8 << 20;

/// Writes to a file, having it synced every [`CHUNK_BYTES`] by a helper (module docs).
pub(crate) struct Writeback<'a> {
    file: &'a File,
    written: u64,
    requested: u64,
    syncer: Option<Syncer>,
    /// No helper could be started: the final `fsync` does all the work.
    no_helper: bool,
}

/// The helper thread and the way to ask it for a sync.
struct Syncer {
    ask: Sender<()>,
    thread: JoinHandle<usize>,
}

impl Syncer {
    /// A helper syncing its own handle on `file`, or `None` when there cannot be one (the
    /// final `fsync` then does all the work).
    fn start(file: &File) -> Option<Self> {
        let handle = file.try_clone().ok()?;
        let (ask, asked) = channel::<()>();
        let thread = std::thread::Builder::new()
            .name("boresight-sync".into())
            .spawn(move || {
                let mut syncs = 0;
                while asked.recv().is_ok() {
                    // Asks that came meanwhile are served by this one sync.
                    while asked.try_recv().is_ok() {}
                    // An error only leaves the work to the caller's final fsync.
                    let _ = handle.sync_data();
                    syncs += 1;
                }
                syncs
            })
            .ok()?;
        Some(Self { ask, thread })
    }

    /// Stops the helper once its current sync is done; the number of syncs it made.
    fn stop(self) -> usize {
        drop(self.ask);
        self.thread.join().unwrap_or(0)
    }
}

impl<'a> Writeback<'a> {
    /// A writer appending to `file` from its current start (a new, empty file).
    pub(crate) fn new(file: &'a File) -> Self {
        Self {
            file,
            written: 0,
            requested: 0,
            syncer: None,
            // Measured on Linux only: elsewhere (on macOS `sync_data` is a full flush of the
            // device's cache) the writer stays plain, as before.
            no_helper: !cfg!(target_os = "linux"),
        }
    }

    /// Asks for a sync of everything written so far.
    fn request(&mut self) {
        self.requested = self.written;
        if self.no_helper {
            return;
        }
        if self.syncer.is_none() {
            self.syncer = Syncer::start(self.file);
            self.no_helper = self.syncer.is_none();
        }
        if let Some(s) = &self.syncer
            && s.ask.send(()).is_err()
        {
            self.syncer = None;
            self.no_helper = true;
        }
    }

    /// Waits for the helper to finish (the caller's `fsync` follows); the number of syncs it
    /// made.
    pub(crate) fn finish(&mut self) -> usize {
        self.syncer.take().map_or(0, Syncer::stop)
    }
}

impl Drop for Writeback<'_> {
    fn drop(&mut self) {
        self.finish();
    }
}

impl Write for Writeback<'_> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = (&*self.file).write(buf)?;
        self.written += n as u64;
        if self.written - self.requested >= CHUNK_BYTES {
            self.request();
        }
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        (&*self.file).flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::{Read, Seek};

    #[test]
    fn writes_everything_in_order_across_chunks_and_syncs_as_it_goes() {
        let mut file = tempfile::tempfile().unwrap();
        let data: Vec<u8> = (0..(CHUNK_BYTES as usize * 3 + 12345))
            .map(|i| (i * 7 % 251) as u8)
            .collect();
        {
            let mut w = std::io::BufWriter::with_capacity(1 << 16, Writeback::new(&file));
            for piece in data.chunks(100_003) {
                w.write_all(piece).unwrap();
            }
            w.flush().unwrap();
            assert_eq!(w.get_ref().written, data.len() as u64);
            assert!(w.get_ref().requested >= 2 * CHUNK_BYTES);
            let syncs = w.get_mut().finish();
            if cfg!(target_os = "linux") {
                assert!((1..=3).contains(&syncs), "{syncs} syncs");
            } else {
                assert_eq!(syncs, 0);
            }
        }
        file.rewind().unwrap();
        let mut back = Vec::new();
        file.read_to_end(&mut back).unwrap();
        assert!(back == data);
    }

    #[test]
    fn a_small_file_needs_no_helper() {
        let file = tempfile::tempfile().unwrap();
        let mut w = Writeback::new(&file);
        w.write_all(b"small").unwrap();
        assert!(w.syncer.is_none());
        assert_eq!(w.finish(), 0);
    }
}
