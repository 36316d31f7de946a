//! The CSV reader: it keeps the line and column of every field, so errors can point at the exact
//! character. Comma-separated, one header row, a line whose first non-blank character is `#` is
//! a comment, blank lines are skipped, fields may be quoted (`"a, b"`, `""` for a quote), spaces
//! around unquoted fields are trimmed, CRLF, a lone CR and a UTF-8 BOM are accepted, invalid
//! UTF-8 is an error at its line and column.
//!
//! Files are streamed ([`CsvStream`], on the `csv` crate: a file is never held as text);
//! [`parse_csv`] and [`CsvTable`] are the table API on top of it for the small files (points,
//! sensors, visits, pose sets). The character-level tokenizer the reader started as is kept as
//! the reference ([`parse_csv_reference`]); the tests compare the two.

mod row;
mod source;
mod stream;
mod tokenizer;

use std::path::{Path, PathBuf};

pub(crate) use row::Row;
pub(crate) use stream::CsvStream;
pub use tokenizer::{parse_csv_bytes_reference, parse_csv_reference};

use super::{IoError, Located, Progress};

/// One field and where it starts.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CsvField {
    /// The text, unquoted and trimmed.
    pub text: String,
    /// 1-based line.
    pub line: usize,
    /// 1-based column (characters).
    pub column: usize,
}

/// One row.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CsvRecord {
    /// Line where the row starts.
    pub line: usize,
    /// The fields.
    pub fields: Vec<CsvField>,
}

/// A parsed file: header and data rows.
#[derive(Debug, Clone, PartialEq)]
pub struct CsvTable {
    /// The file name used in messages.
    pub file: PathBuf,
    /// Header row.
    pub header: CsvRecord,
    /// Data rows (at least one).
    pub rows: Vec<CsvRecord>,
}

/// Parses CSV text; `file` is used in messages. An empty file, or one with no data rows, is an
/// error, as is a row with more fields than the header.
pub fn parse_csv(file: &Path, text: &str) -> Result<CsvTable, IoError> {
    table_from_stream(CsvStream::new(file, text.as_bytes(), None))
}

/// [`parse_csv`] on bytes: invalid UTF-8 is an error at its line and column.
pub fn parse_csv_bytes(file: &Path, bytes: &[u8]) -> Result<CsvTable, IoError> {
    table_from_stream(CsvStream::new(file, bytes, None))
}

/// Reads and parses a CSV file, streaming (noted as a file access); invalid UTF-8 is an error at
/// its line and column.
pub(crate) fn read_table(path: &Path) -> Result<CsvTable, IoError> {
    table_from_stream(open(path, None)?)
}

/// Opens `path` as a CSV stream (noted as a file access); with `progress`, its total is set to
/// the file's size.
pub(crate) fn open(
    path: &Path,
    progress: Option<&Progress>,
) -> Result<CsvStream<std::fs::File>, IoError> {
    super::note_file_access("read", path);
    let file = std::fs::File::open(path).map_err(|e| IoError::io(path, e))?;
    if let Some(p) = progress {
        let size = file.metadata().map_err(|e| IoError::io(path, e))?.len();
        p.set_total(size);
    }
    Ok(CsvStream::new(path, file, progress.cloned()))
}

fn table_from_stream<R: std::io::Read>(mut stream: CsvStream<R>) -> Result<CsvTable, IoError> {
    let mut records = Vec::new();
    while let Some(row) = stream.next_row()? {
        records.push(row.owned());
    }
    build_table(stream.file(), records)
}

/// The table of tokenized records: the header, at least one data row, no row longer than the
/// header.
pub(crate) fn build_table(file: &Path, records: Vec<CsvRecord>) -> Result<CsvTable, IoError> {
    let err = |line: usize, column: usize, msg: &str| IoError::parse(file, line, column, msg);
    let mut records = records.into_iter();
    let Some(header) = records.next() else {
        return Err(err(1, 1, "the file is empty: expected a header row"));
    };
    let rows: Vec<CsvRecord> = records.collect();
    if rows.is_empty() {
        return Err(no_data_rows(file, &header));
    }
    for row in &rows {
        if row.fields.len() > header.fields.len() {
            let extra = &row.fields[header.fields.len()];
            return Err(too_many_fields(
                file,
                (extra.line, extra.column),
                row.fields.len(),
                header.fields.len(),
            ));
        }
    }
    Ok(CsvTable {
        file: file.to_path_buf(),
        header,
        rows,
    })
}

/// The error for a file with a header and nothing else.
pub(crate) fn no_data_rows(file: &Path, header: &CsvRecord) -> IoError {
    IoError::parse(
        file,
        header.line,
        1,
        "the file has a header but no data rows",
    )
}

/// The error for a row of `fields` fields under a header of `header` (at the first extra).
pub(crate) fn too_many_fields(
    file: &Path,
    (line, column): (usize, usize),
    fields: usize,
    header: usize,
) -> IoError {
    IoError::parse(
        file,
        line,
        column,
        format!("{fields} fields, but the header has {header}"),
    )
}

impl CsvTable {
    /// The location of a field.
    pub fn at(&self, field: &CsvField) -> Located {
        Located {
            file: self.file.clone(),
            line: field.line,
            column: field.column,
        }
    }

    /// The index of a header column (case-insensitive), if present.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header
            .fields
            .iter()
            .position(|f| f.text.eq_ignore_ascii_case(name))
    }

    /// Where the first row whose `column` holds `value` has it: `(line, column)` of that field.
    /// Columns are found by name, so their order in the file does not matter (CONVENTIONS).
    pub fn locate(&self, column: &str, value: &str) -> Option<(usize, usize)> {
        let c = self.column(column)?;
        self.rows.iter().find_map(|row| {
            let f = self.field(row, c);
            (f.text.trim() == value).then_some((f.line, f.column))
        })
    }

    /// The index of a required column, or an error at the header.
    pub fn required(&self, name: &str) -> Result<usize, IoError> {
        self.column(name).ok_or_else(|| {
            IoError::parse(
                &self.file,
                self.header.line,
                1,
                format!("missing column '{name}'"),
            )
        })
    }

    /// The field `index` of `row`, or an empty field placed just after the row's last field.
    pub fn field<'a>(&self, row: &'a CsvRecord, index: usize) -> std::borrow::Cow<'a, CsvField> {
        match row.fields.get(index) {
            Some(f) => std::borrow::Cow::Borrowed(f),
            None => {
                let last = row.fields.last();
                std::borrow::Cow::Owned(CsvField {
                    text: String::new(),
                    line: last.map_or(row.line, |f| f.line),
                    column: last.map_or(1, |f| f.column + f.text.chars().count() + 1),
                })
            }
        }
    }

    /// A parse error at a field.
    pub fn error(&self, field: &CsvField, message: impl Into<String>) -> IoError {
        IoError::Parse {
            at: self.at(field),
            message: message.into(),
        }
    }

    /// A required finite number.
    pub fn number(&self, row: &CsvRecord, index: usize, name: &str) -> Result<f64, IoError> {
        let f = self.field(row, index);
        if f.text.is_empty() {
            return Err(self.error(&f, format!("'{name}' is empty")));
        }
        parse_number(&f.text).map_err(|m| self.error(&f, format!("'{name}': {m}")))
    }

    /// An optional finite number (empty = `None`).
    pub fn optional_number(
        &self,
        row: &CsvRecord,
        index: Option<usize>,
        name: &str,
    ) -> Result<Option<f64>, IoError> {
        match index {
            Some(i) if !self.field(row, i).text.is_empty() => self.number(row, i, name).map(Some),
            _ => Ok(None),
        }
    }

    /// A number within `[lo, hi]`.
    pub fn number_in(
        &self,
        row: &CsvRecord,
        index: usize,
        name: &str,
        lo: f64,
        hi: f64,
    ) -> Result<f64, IoError> {
        let v = self.number(row, index, name)?;
        if v < lo || v > hi {
            let f = self.field(row, index);
            return Err(self.error(&f, format!("'{name}' = {v} is outside [{lo}, {hi}]")));
        }
        Ok(v)
    }

    /// Columns of the header that are not in `known`, as warnings.
    pub fn unknown_columns(&self, known: &[&str]) -> Vec<super::Warning> {
        self.header
            .fields
            .iter()
            .filter(|f| !known.iter().any(|k| k.eq_ignore_ascii_case(&f.text)))
            .map(|f| super::Warning {
                at: self.at(f),
                message: format!("unknown column '{}' ignored", f.text),
            })
            .collect()
    }
}

pub(crate) fn parse_number(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(format!("\"{text}\" is not a finite number")),
        Err(_) => Err(format!("\"{text}\" is not a number")),
    }
}

/// A text as a CSV field (the ids in every file Boresight writes): quoted when it holds a
/// comma, a quote, a line break, a leading or trailing blank or a leading `#`.
pub fn csv_field(id: &str) -> std::borrow::Cow<'_, str> {
    let plain = !id.contains([',', '"', '\n', '\r']) && id.trim() == id && !id.starts_with('#');
    if plain {
        id.into()
    } else {
        format!("\"{}\"", id.replace('"', "\"\"")).into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<CsvTable, IoError> {
        parse_csv(Path::new("t.csv"), text)
    }

    #[test]
    fn fields_know_their_place() {
        let t =
            parse("\u{feff}# comment\npoint, x ,y\r\n\n P1,\"1,5\" , 2\n\"a\"\"b\",3,\n").unwrap();
        assert_eq!(t.header.line, 2);
        assert_eq!(t.rows.len(), 2);
        let r = &t.rows[0];
        assert_eq!(r.line, 4);
        assert_eq!((r.fields[0].text.as_str(), r.fields[0].column), ("P1", 2));
        assert_eq!((r.fields[1].text.as_str(), r.fields[1].column), ("1,5", 5));
        assert_eq!((r.fields[2].text.as_str(), r.fields[2].column), ("2", 13));
        assert_eq!(t.rows[1].fields[0].text, "a\"b");
        assert_eq!(t.rows[1].fields[2].text, "");
        assert_eq!(t.column("X"), Some(1));
    }

    #[test]
    fn errors_have_line_and_column() {
        let e = parse("a,b\n1,\"2\n").unwrap_err().to_string();
        assert_eq!(e, "t.csv:2:3: unterminated quoted field");
        let e = parse("a,b\n1,2,3\n").unwrap_err().to_string();
        assert_eq!(e, "t.csv:2:5: 3 fields, but the header has 2");
        assert!(parse("").unwrap_err().to_string().contains("empty"));
        assert!(
            parse("# only\na,b\n")
                .unwrap_err()
                .to_string()
                .contains("t.csv:2:1: the file has a header but no data rows")
        );
        let t = parse("a,b\n1,nan\n").unwrap();
        let e = t.number(&t.rows[0], 1, "b").unwrap_err().to_string();
        assert_eq!(e, "t.csv:2:3: 'b': \"nan\" is not a finite number");
    }
}
