//! The character-level CSV tokenizer: the reference implementation of the CSV rules of
//! [`super`]. It works on characters and keeps a `String` per field, so it is slow on big files;
//! the streaming reader ([`super::stream`]) hands it only the rare lines that hold a quote or a
//! lone carriage return, and the tests compare the two on everything.

use std::path::Path;

use super::{CsvField, CsvRecord, CsvTable, build_table};
use crate::io::IoError;

/// What tokenizing a run of whole lines gave.
#[derive(Debug)]
pub(crate) enum Chunk {
    /// Every record of the run, and the line number after it.
    Records {
        /// The records (blank lines and comments skipped).
        records: Vec<CsvRecord>,
        /// The line the next run starts on.
        next_line: usize,
    },
    /// A quoted field is still open at the end of the run: give it more lines.
    Open,
}

/// Tokenizes `chars`, a run of whole lines (ending with a line break unless `at_end`) that
/// starts on line `first_line`, column 1. When a quoted field is open at the end and `at_end`
/// is false the answer is [`Chunk::Open`]; at the end it is an error.
pub(crate) fn tokenize(
    file: &Path,
    chars: &[char],
    first_line: usize,
    at_end: bool,
) -> Result<Chunk, IoError> {
    let err = |line: usize, column: usize, msg: &str| IoError::parse(file, line, column, msg);
    let mut records = Vec::new();
    let (mut i, mut line, mut col) = (0usize, first_line, 1usize);
    while i < chars.len() {
        // Start of a line: skip blank lines and comments.
        let mut j = i;
        while j < chars.len() && (chars[j] == ' ' || chars[j] == '\t') {
            j += 1;
        }
        if j >= chars.len() {
            break;
        }
        if chars[j] == '\n' || chars[j] == '\r' || chars[j] == '#' {
            // Skip to the end of the line: LF, CRLF or a lone CR.
            while j < chars.len() && chars[j] != '\n' && chars[j] != '\r' {
                j += 1;
            }
            if j < chars.len() && chars[j] == '\r' && chars.get(j + 1) == Some(&'\n') {
                j += 1;
            }
            i = j + 1;
            line += 1;
            col = 1;
            continue;
        }
        let record_line = line;
        let mut fields = Vec::new();
        loop {
            // One field starting at i.
            while i < chars.len() && (chars[i] == ' ' || chars[i] == '\t') {
                i += 1;
                col += 1;
            }
            let (f_line, f_col) = (line, col);
            let mut value = String::new();
            if i < chars.len() && chars[i] == '"' {
                i += 1;
                col += 1;
                loop {
                    if i >= chars.len() {
                        if !at_end {
                            return Ok(Chunk::Open);
                        }
                        return Err(err(f_line, f_col, "unterminated quoted field"));
                    }
                    let c = chars[i];
                    if c == '"' {
                        if i + 1 < chars.len() && chars[i + 1] == '"' {
                            value.push('"');
                            i += 2;
                            col += 2;
                            continue;
                        }
                        i += 1;
                        col += 1;
                        break;
                    }
                    if c == '\n' {
                        line += 1;
                        col = 1;
                    } else {
                        col += 1;
                    }
                    value.push(c);
                    i += 1;
                }
                while i < chars.len() && (chars[i] == ' ' || chars[i] == '\t') {
                    i += 1;
                    col += 1;
                }
                if i < chars.len() && !matches!(chars[i], ',' | '\n' | '\r') {
                    return Err(err(line, col, "unexpected character after a closing quote"));
                }
            } else {
                while i < chars.len() && !matches!(chars[i], ',' | '\n' | '\r') {
                    value.push(chars[i]);
                    i += 1;
                    col += 1;
                }
                let trimmed = value.trim_end().len();
                value.truncate(trimmed);
            }
            fields.push(CsvField {
                text: value,
                line: f_line,
                column: f_col,
            });
            if i < chars.len() && chars[i] == ',' {
                i += 1;
                col += 1;
                continue;
            }
            // End of record.
            if i < chars.len() && chars[i] == '\r' {
                i += 1;
            }
            if i < chars.len() && chars[i] == '\n' {
                i += 1;
            }
            line += 1;
            col = 1;
            break;
        }
        records.push(CsvRecord {
            line: record_line,
            fields,
        });
    }
    Ok(Chunk::Records {
        records,
        next_line: line,
    })
}

/// The UTF-8 byte order mark.
pub(crate) const BOM: &[u8] = b"\xef\xbb\xbf";

/// Parses CSV text with the reference tokenizer (the whole text at once); the same table and
/// errors as [`super::parse_csv`].
pub fn parse_csv_reference(file: &Path, text: &str) -> Result<CsvTable, IoError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    table_of(file, text)
}

/// [`parse_csv_reference`] on bytes: invalid UTF-8 anywhere is the error, at its line and
/// column (lines end at LF, CRLF or a lone CR; columns count characters, the BOM excluded).
pub fn parse_csv_bytes_reference(file: &Path, bytes: &[u8]) -> Result<CsvTable, IoError> {
    let bytes = bytes.strip_prefix(BOM).unwrap_or(bytes);
    match std::str::from_utf8(bytes) {
        Ok(text) => table_of(file, text),
        Err(e) => {
            let (line, column) = physical_place(bytes, e.valid_up_to());
            Err(invalid_utf8(file, line, column, bytes[e.valid_up_to()]))
        }
    }
}

fn table_of(file: &Path, text: &str) -> Result<CsvTable, IoError> {
    let chars: Vec<char> = text.chars().collect();
    match tokenize(file, &chars, 1, true)? {
        Chunk::Records { records, .. } => build_table(file, records),
        Chunk::Open => Err(IoError::parse(file, 1, 1, "unterminated quoted field")),
    }
}

/// The 1-based line and column of byte `at` of `bytes` (valid UTF-8 before `at`): lines end at
/// LF, CRLF or a lone CR, columns count characters.
pub(crate) fn physical_place(bytes: &[u8], at: usize) -> (usize, usize) {
    let (mut line, mut column) = (1usize, 1usize);
    let mut k = 0;
    while k < at.min(bytes.len()) {
        match bytes[k] {
            b'\n' => (line, column) = (line + 1, 1),
            b'\r' if bytes.get(k + 1) != Some(&b'\n') => (line, column) = (line + 1, 1),
            b'\r' => {}
            b if b & 0xc0 != 0x80 => column += 1,
            _ => {}
        }
        k += 1;
    }
    (line, column)
}

/// The error for invalid UTF-8 at `line:column`, `byte` being the first bad byte.
pub(crate) fn invalid_utf8(file: &Path, line: usize, column: usize, byte: u8) -> IoError {
    IoError::parse(
        file,
        line,
        column,
        format!("invalid UTF-8 (byte 0x{byte:02x}): the file must be UTF-8 text"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_with_an_open_quote_asks_for_more() {
        let chars: Vec<char> = "a,\"b\n".chars().collect();
        assert!(matches!(
            tokenize(Path::new("t.csv"), &chars, 7, false).unwrap(),
            Chunk::Open
        ));
        let chars: Vec<char> = "a,\"b\nc\"\n# x\n".chars().collect();
        match tokenize(Path::new("t.csv"), &chars, 7, false).unwrap() {
            Chunk::Records { records, next_line } => {
                assert_eq!(records.len(), 1);
                assert_eq!(records[0].line, 7);
                assert_eq!(records[0].fields[1].text, "b\nc");
                assert_eq!(next_line, 10);
            }
            Chunk::Open => panic!("closed"),
        }
    }

    #[test]
    fn invalid_utf8_has_a_place() {
        assert_eq!(physical_place(b"ab\r\ncd\ref", 9), (3, 3));
        assert_eq!(physical_place("é\n\u{e9}x".as_bytes(), 6), (2, 3));
        let e = parse_csv_bytes_reference(Path::new("t.csv"), b"\xef\xbb\xbfa,b\n1,\xff\n")
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "t.csv:2:3: invalid UTF-8 (byte 0xff): the file must be UTF-8 text"
        );
    }
}
