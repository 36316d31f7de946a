//! The streaming CSV reader: records one at a time from any byte source, with the rules of
//! [`super`] (the reference tokenizer's, exactly) and without holding the file.
//!
//! The `csv` crate splits the input at LF with quoting off, so every byte record is one
//! physical line split at commas (its fields joined with `,` give the line back). A line
//! without `"` and without a CR before its end is a plain row: blank lines and comments are
//! skipped, the fields are used in place. A line with a quote or a lone CR (rare) goes to the
//! reference tokenizer, with following lines pulled in while a quoted field is open.
//!
//! Errors come in the reference's order, whatever the order of the lines: invalid UTF-8
//! anywhere first (reading the file as text failed before anything was parsed), then a
//! tokenizer error (unterminated quote, text after a closing quote). So before a tokenizer
//! error is returned the rest of the input is checked for invalid UTF-8, and callers with an
//! error of their own (a wrong field count, a bad value) keep reading to the end (see
//! [`super::Pending`]).

use std::collections::VecDeque;
use std::io::Read;
use std::path::{Path, PathBuf};

use csv::ByteRecord;

use super::CsvRecord;
use super::row::Row;
use super::source::Source;
use super::tokenizer::{Chunk, invalid_utf8, physical_place, tokenize};
use crate::io::{IoError, Progress};

/// How often (bytes) progress is reported and cancellation checked.
const REPORT_EVERY: u64 = 1 << 20;

/// What one physical line (LF-terminated) is.
#[derive(Debug, Clone, Copy)]
struct Segment {
    /// Its number counting LFs only (1-based).
    lf_line: usize,
    /// Whether an LF ended it (only the last line of a file may lack one).
    terminated: bool,
}

/// What [`CsvStream::next_row`] found, before it is borrowed.
enum Found {
    Plain(usize),
    Tokenized,
    End,
}

/// Records of a CSV source, one at a time.
pub(crate) struct CsvStream<R: Read> {
    file: PathBuf,
    reader: csv::Reader<Source<R>>,
    record: ByteRecord,
    /// The reference tokenizer's line minus the LF line (differs after a lone CR in quotes).
    ref_offset: isize,
    /// The physical line (LF, CRLF, lone CR) minus the LF line.
    phys_offset: isize,
    queue: VecDeque<CsvRecord>,
    current: CsvRecord,
    progress: Option<Progress>,
    next_report: u64,
}

fn offset(line: usize, by: isize) -> usize {
    line.saturating_add_signed(by)
}

impl<R: Read> CsvStream<R> {
    /// A stream over `input`; `file` names it in messages. With `progress`, bytes read are
    /// reported every megabyte and a cancellation stops the stream with
    /// [`IoError::Cancelled`].
    pub fn new(file: &Path, input: R, progress: Option<Progress>) -> Self {
        let reader = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .quoting(false)
            .double_quote(false)
            .terminator(csv::Terminator::Any(b'\n'))
            .buffer_capacity(1 << 18)
            .from_reader(Source::new(input));
        Self {
            file: file.to_path_buf(),
            reader,
            record: ByteRecord::new(),
            ref_offset: 0,
            phys_offset: 0,
            queue: VecDeque::new(),
            current: CsvRecord {
                line: 0,
                fields: Vec::new(),
            },
            progress,
            next_report: REPORT_EVERY,
        }
    }

    /// The file name used in messages.
    pub fn file(&self) -> &Path {
        &self.file
    }

    /// Bytes consumed so far.
    pub fn bytes_read(&self) -> u64 {
        self.reader.position().byte()
    }

    /// The next line into `self.record`, or `None` at the end.
    fn read_segment(&mut self) -> Result<Option<Segment>, IoError> {
        let more = self
            .reader
            .read_byte_record(&mut self.record)
            .map_err(|e| IoError::io(&self.file, std::io::Error::from(e)))?;
        if !more {
            return Ok(None);
        }
        let position = self.reader.position();
        let (byte, line) = (position.byte(), position.line() as usize);
        let source = self.reader.get_ref();
        let terminated = !(byte == source.delivered && source.last != Some(b'\n'));
        if let Some(p) = &self.progress
            && byte >= self.next_report
        {
            p.set_done(byte);
            self.next_report = byte + REPORT_EVERY;
            if p.is_cancelled() {
                return Err(IoError::Cancelled {
                    file: self.file.clone(),
                });
            }
        }
        Ok(Some(Segment {
            lf_line: line - usize::from(terminated),
            terminated,
        }))
    }

    /// The current line's bytes (fields joined with commas).
    fn raw(&self) -> Vec<u8> {
        let mut raw = Vec::with_capacity(self.record.as_slice().len() + self.record.len());
        for (i, f) in self.record.iter().enumerate() {
            if i > 0 {
                raw.push(b',');
            }
            raw.extend_from_slice(f);
        }
        raw
    }

    /// The current line as text (checked), counting its lone CRs into the physical lines.
    fn raw_text(&mut self, segment: Segment) -> Result<String, IoError> {
        let raw = self.raw();
        let text = match String::from_utf8(raw) {
            Ok(t) => t,
            Err(e) => {
                let at = e.utf8_error().valid_up_to();
                let bytes = e.into_bytes();
                let (dl, column) = physical_place(&bytes, at);
                let line = offset(segment.lf_line, self.phys_offset) + dl - 1;
                return Err(invalid_utf8(&self.file, line, column, bytes[at]));
            }
        };
        let body = text.as_bytes();
        let lone = body[..body.len().saturating_sub(1)]
            .iter()
            .filter(|&&b| b == b'\r')
            .count();
        self.phys_offset += lone as isize;
        Ok(text)
    }

    /// `error`, unless the rest of the input holds invalid UTF-8 (which comes first).
    fn finish_with(&mut self, error: IoError) -> IoError {
        loop {
            match self.read_segment() {
                Ok(None) => return error,
                Ok(Some(segment)) => {
                    if let Err(e) = self.raw_text(segment) {
                        return e;
                    }
                }
                Err(e) => return e,
            }
        }
    }

    /// Hands a line with quotes (and the lines its quoted fields span) to the reference
    /// tokenizer; its records go to the queue.
    fn tokenize_from(&mut self, first: Segment) -> Result<(), IoError> {
        let start_line = offset(first.lf_line, self.ref_offset);
        let mut text = self.raw_text(first)?;
        let mut at_end = !first.terminated;
        if first.terminated {
            text.push('\n');
        }
        let mut lf_after = first.lf_line + usize::from(first.terminated);
        loop {
            let chars: Vec<char> = text.chars().collect();
            match tokenize(&self.file, &chars, start_line, at_end) {
                Err(e) => return Err(self.finish_with(e)),
                Ok(Chunk::Records { records, next_line }) => {
                    self.queue.extend(records);
                    self.ref_offset = next_line as isize - lf_after as isize;
                    return Ok(());
                }
                Ok(Chunk::Open) => {
                    // Twice as much text each time: linear even for a quote left open.
                    let target = text.len() * 2;
                    while text.len() < target && !at_end {
                        match self.read_segment()? {
                            None => at_end = true,
                            Some(segment) => {
                                for _ in lf_after..segment.lf_line {
                                    text.push('\n');
                                }
                                text.push_str(&self.raw_text(segment)?);
                                if segment.terminated {
                                    text.push('\n');
                                } else {
                                    at_end = true;
                                }
                                lf_after = segment.lf_line + usize::from(segment.terminated);
                            }
                        }
                    }
                }
            }
        }
    }

    /// The next record, or `None` at the end of the input.
    pub fn next_row(&mut self) -> Result<Option<Row<'_>>, IoError> {
        let found = loop {
            if let Some(r) = self.queue.pop_front() {
                self.current = r;
                break Found::Tokenized;
            }
            let Some(segment) = self.read_segment()? else {
                break Found::End;
            };
            let bytes = self.record.as_slice();
            let last_nonempty = self.record.range(self.record.len().saturating_sub(1));
            let plain = match memchr::memchr2(b'"', b'\r', bytes) {
                None => true,
                Some(k) => {
                    bytes[k] == b'\r'
                        && k + 1 == bytes.len()
                        && last_nonempty.is_some_and(|r| !r.is_empty())
                }
            };
            if !plain {
                self.tokenize_from(segment)?;
                continue;
            }
            // Blank lines and comments: the first byte that is not a space or tab.
            let first = self.record.get(0).unwrap_or_default();
            let skip = match first.iter().find(|&&b| b != b' ' && b != b'\t') {
                Some(b) => matches!(b, b'#' | b'\r'),
                None => self.record.len() == 1,
            };
            if !skip {
                break Found::Plain(segment.lf_line);
            }
            // A skipped line must be UTF-8 too.
            if plain_text(&self.record).is_none() {
                return Err(self.plain_utf8_error(segment.lf_line));
            }
        };
        match found {
            Found::End => Ok(None),
            Found::Tokenized => Ok(Some(Row::Tokenized(&self.current))),
            Found::Plain(lf_line) => match plain_text(&self.record) {
                Some(text) => Ok(Some(Row::Plain {
                    record: &self.record,
                    text,
                    line: offset(lf_line, self.ref_offset),
                })),
                None => Err(self.plain_utf8_error(lf_line)),
            },
        }
    }

    /// The invalid UTF-8 of a plain line (reported at once: it comes before every other
    /// error).
    fn plain_utf8_error(&self, lf_line: usize) -> IoError {
        let raw = self.raw();
        let at = std::str::from_utf8(&raw)
            .err()
            .map_or(0, |e| e.valid_up_to());
        let (_, column) = physical_place(&raw, at);
        let line = offset(lf_line, self.phys_offset);
        invalid_utf8(&self.file, line, column, raw.get(at).copied().unwrap_or(0))
    }
}

/// The fields' bytes of `record` as text, if the line is UTF-8 (every field on its own: two
/// halves of a character on either side of a comma are not).
fn plain_text(record: &ByteRecord) -> Option<&str> {
    let text = std::str::from_utf8(record.as_slice()).ok()?;
    (1..record.len())
        .all(|i| {
            record
                .range(i)
                .is_some_and(|r| text.is_char_boundary(r.start))
        })
        .then_some(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(text: &[u8]) -> Result<Vec<CsvRecord>, IoError> {
        let mut s = CsvStream::new(Path::new("t.csv"), text, None);
        let mut out = Vec::new();
        while let Some(r) = s.next_row()? {
            out.push(r.owned());
        }
        Ok(out)
    }

    #[test]
    fn lines_follow_the_reference_after_quotes_and_blank_lines() {
        let r = rows(b"\xef\xbb\xbfa,b\r\n\n\"x\n\ny\",\"p\rq\"\n\n c ,d\r\n# e\n").unwrap();
        assert_eq!(r.len(), 3);
        assert_eq!((r[0].line, r[0].fields[0].column), (1, 1));
        assert_eq!(r[1].line, 3);
        assert_eq!(r[1].fields[0].text, "x\n\ny");
        assert_eq!(r[1].fields[1].text, "p\rq");
        // The lone CR in quotes is no line break for the tokenizer: line 7, not 8.
        assert_eq!((r[2].line, r[2].fields[0].column), (7, 2));
        assert_eq!(r[2].fields[0].text, "c");
        assert_eq!(r[2].fields[1].text, "d");
    }

    #[test]
    fn a_bad_byte_is_placed_on_its_physical_line() {
        // Lines: `a,"b` (lone CR), `c"`, `d` (lone CR), then the bad byte.
        let e = rows(b"a,\"b\rc\"\nd\r\xff\n").unwrap_err().to_string();
        assert_eq!(
            e,
            "t.csv:4:1: invalid UTF-8 (byte 0xff): the file must be UTF-8 text"
        );
        // It wins over an earlier broken quote.
        let e = rows(b"a,\"b\"x\nc\nd,\xe9\n").unwrap_err().to_string();
        assert!(e.starts_with("t.csv:3:3: invalid UTF-8"), "{e}");
    }

    #[test]
    fn cancelling_stops_the_stream() {
        let text = "a,b\n1,2\n".repeat(300_000);
        let p = Progress::new();
        p.cancel();
        let mut s = CsvStream::new(Path::new("t.csv"), text.as_bytes(), Some(p));
        let e = loop {
            match s.next_row() {
                Ok(Some(_)) => {}
                Ok(None) => panic!("not cancelled"),
                Err(e) => break e,
            }
        };
        assert!(matches!(e, IoError::Cancelled { .. }));
    }
}
