//! A file writer that starts the kernel's write-back of what it has written as it goes.
//!
//! An atomic save ends with `fsync` (the new contents must be on disk before the rename makes
//! them the file). Written the usual way, every byte waits in the page cache until that call,
//! which then writes the whole file while the program does nothing: 0.26 s of the 0.87 s
//! import of a 10 M-sample site went there (a 217 MB project file). Here every
//! [`CHUNK_BYTES`] written are handed to the disk at once (`sync_file_range` with
//! `SYNC_FILE_RANGE_WRITE`, Linux: it starts the write and does not wait for it), so the disk
//! works while the rest of the file is being produced and the final `fsync` waits only for
//! the tail. Durability is unchanged: the caller's `fsync` still decides when the file is
//! safe. Elsewhere this is a plain writer.

use std::fs::File;
use std::io::Write;

/// Bytes written between two write-back requests.
pub(crate) const CHUNK_BYTES: u64 = 8 << 20;

/// Writes to a file, asking the kernel to write back every [`CHUNK_BYTES`] (module docs).
pub(crate) struct Writeback<'a> {
    file: &'a File,
    written: u64,
    requested: u64,
}

impl<'a> Writeback<'a> {
    /// A writer appending to `file` from its current start (a new, empty file).
    pub(crate) fn new(file: &'a File) -> Self {
        Self {
            file,
            written: 0,
            requested: 0,
        }
    }

    /// Asks for the write-back of everything written since the last request.
    fn request(&mut self) {
        start_writeback(self.file, self.requested, self.written - self.requested);
        self.requested = self.written;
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

#[cfg(target_os = "linux")]
fn start_writeback(file: &File, offset: u64, len: u64) {
    use std::os::fd::AsRawFd;
    let (Ok(offset), Ok(len)) = (i64::try_from(offset), i64::try_from(len)) else {
        return;
    };
    // SAFETY: `sync_file_range` reads no memory of ours; the descriptor is open for the
    // lifetime of `file`. A failure only means the write-back starts later (at `fsync`).
    unsafe {
        let _ = libc::sync_file_range(file.as_raw_fd(), offset, len, libc::SYNC_FILE_RANGE_WRITE);
    }
}

#[cfg(not(target_os = "linux"))]
fn start_writeback(_file: &File, _offset: u64, _len: u64) {}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::{Read, Seek};

    #[test]
    fn writes_everything_in_order_across_chunks() {
        let mut file = tempfile::tempfile().unwrap();
        let data: Vec<u8> = (0..(CHUNK_BYTES as usize * 2 + 12345))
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
        }
        file.rewind().unwrap();
        let mut back = Vec::new();
        file.read_to_end(&mut back).unwrap();
        assert!(back == data);
    }
}
