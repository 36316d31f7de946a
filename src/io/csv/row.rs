//! One record of the streaming CSV reader, borrowed: either a plain line straight from the
//! `csv` crate's byte record (no `String` per field; places are computed only when asked) or a
//! record the reference tokenizer made (a line with quotes).

use csv::ByteRecord;

use super::{CsvField, CsvRecord};

/// A record of [`super::stream::CsvStream`].
#[derive(Debug, Clone, Copy)]
pub(crate) enum Row<'a> {
    /// A line without quotes: its fields are the byte record's, split at commas.
    Plain {
        /// The fields (raw: untrimmed; the last may end with the CR of a CRLF).
        record: &'a ByteRecord,
        /// All the fields' bytes, checked to be UTF-8.
        text: &'a str,
        /// The line.
        line: usize,
    },
    /// A record the reference tokenizer made.
    Tokenized(&'a CsvRecord),
}

fn chars(s: &str) -> usize {
    s.bytes().filter(|b| b & 0xc0 != 0x80).count()
}

impl<'a> Row<'a> {
    /// The number of fields.
    pub fn len(&self) -> usize {
        match self {
            Row::Plain { record, .. } => record.len(),
            Row::Tokenized(r) => r.fields.len(),
        }
    }

    /// The line where the record starts.
    pub fn line(&self) -> usize {
        match self {
            Row::Plain { line, .. } => *line,
            Row::Tokenized(r) => r.line,
        }
    }

    fn raw(&self, i: usize) -> &'a str {
        match self {
            Row::Plain { record, text, .. } => record.range(i).map_or("", |r| &text[r]),
            Row::Tokenized(_) => "",
        }
    }

    /// The text of field `i` (unquoted and trimmed), empty when the record is shorter.
    pub fn text(&self, i: usize) -> &'a str {
        match self {
            Row::Plain { .. } => self.raw(i).trim_start_matches([' ', '\t']).trim_end(),
            Row::Tokenized(r) => r.fields.get(i).map_or("", |f| f.text.as_str()),
        }
    }

    /// Where field `i` starts: `(line, column)`. A field past the end is placed just after
    /// the last one, as [`super::CsvTable::field`] does.
    pub fn place(&self, i: usize) -> (usize, usize) {
        let n = self.len();
        if i >= n {
            return match n.checked_sub(1) {
                Some(last) => {
                    let (line, column) = self.place(last);
                    (line, column + chars(self.text(last)) + 1)
                }
                None => (self.line(), 1),
            };
        }
        match self {
            Row::Plain { line, .. } => {
                let before: usize = (0..i).map(|j| chars(self.raw(j)) + 1).sum();
                let raw = self.raw(i);
                let lead = raw.len() - raw.trim_start_matches([' ', '\t']).len();
                (*line, 1 + before + lead)
            }
            Row::Tokenized(r) => (r.fields[i].line, r.fields[i].column),
        }
    }

    /// The record as an owned [`CsvRecord`].
    pub fn owned(&self) -> CsvRecord {
        match self {
            Row::Tokenized(r) => (*r).clone(),
            Row::Plain { line, .. } => {
                let mut column = 1;
                let fields = (0..self.len())
                    .map(|i| {
                        let raw = self.raw(i);
                        let lead = raw.len() - raw.trim_start_matches([' ', '\t']).len();
                        let field = CsvField {
                            text: self.text(i).to_owned(),
                            line: *line,
                            column: column + lead,
                        };
                        column += chars(raw) + 1;
                        field
                    })
                    .collect();
                CsvRecord {
                    line: *line,
                    fields,
                }
            }
        }
    }
}
