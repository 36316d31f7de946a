//! The byte source under the streaming CSV reader: it remembers how many bytes it handed on
//! and the last of them (so the reader can tell a last line without a line break from one with
//! it), and hands on the first three bytes on their own, so that `csv_core` (which drops a
//! UTF-8 byte order mark only when it sees all of it in its first input) always drops a BOM.

use std::io::Read;

/// A reader that counts what it delivers and delivers a possible BOM whole.
#[derive(Debug)]
pub(crate) struct Source<R> {
    inner: R,
    /// Bytes read ahead while looking for the BOM, not yet delivered.
    head: Vec<u8>,
    started: bool,
    /// Bytes delivered so far.
    pub delivered: u64,
    /// The last byte delivered.
    pub last: Option<u8>,
}

impl<R: Read> Source<R> {
    /// Wraps `inner`.
    pub fn new(inner: R) -> Self {
        Self {
            inner,
            head: Vec::new(),
            started: false,
            delivered: 0,
            last: None,
        }
    }

    fn start(&mut self) -> std::io::Result<()> {
        self.started = true;
        let mut head = [0u8; 3];
        let mut n = 0;
        while n < head.len() {
            match self.inner.read(&mut head[n..]) {
                Ok(0) => break,
                Ok(k) => n += k,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(e),
            }
        }
        self.head = head[..n].to_vec();
        Ok(())
    }
}

impl<R: Read> Read for Source<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if !self.started {
            self.start()?;
        }
        let n = if self.head.is_empty() {
            self.inner.read(buf)?
        } else if buf.len() > self.head.len() {
            // The head and more in one piece: `csv_core` takes input that is empty once the BOM
            // is dropped for the end of the file.
            let h = self.head.len();
            let more = self.inner.read(&mut buf[h..])?;
            buf[..h].copy_from_slice(&self.head);
            self.head.clear();
            h + more
        } else {
            let n = self.head.len().min(buf.len());
            buf[..n].copy_from_slice(&self.head[..n]);
            self.head.drain(..n);
            n
        };
        if n > 0 {
            self.delivered += n as u64;
            self.last = Some(buf[n - 1]);
        }
        Ok(n)
    }
}
