//! A small CSV reader that keeps the line and column of every field, so errors can point at
//! the exact character. Comma-separated, one header row, `#` at the start of a line begins a
//! comment, blank lines are skipped, fields may be quoted (`"a, b"`, `""` for a quote), spaces
//! around unquoted fields are trimmed, CRLF and a UTF-8 BOM are accepted.

use std::path::{Path, PathBuf};

use super::{IoError, Located};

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
    let err = |line: usize, column: usize, msg: &str| IoError::parse(file, line, column, msg);
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let chars: Vec<char> = text.chars().collect();
    let mut records = Vec::new();
    let (mut i, mut line, mut col) = (0usize, 1usize, 1usize);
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
    let mut records = records.into_iter();
    let Some(header) = records.next() else {
        return Err(err(1, 1, "the file is empty: expected a header row"));
    };
    let rows: Vec<CsvRecord> = records.collect();
    if rows.is_empty() {
        return Err(err(
            header.line,
            1,
            "the file has a header but no data rows",
        ));
    }
    for row in &rows {
        if row.fields.len() > header.fields.len() {
            let extra = &row.fields[header.fields.len()];
            return Err(err(
                extra.line,
                extra.column,
                &format!(
                    "{} fields, but the header has {}",
                    row.fields.len(),
                    header.fields.len()
                ),
            ));
        }
    }
    Ok(CsvTable {
        file: file.to_path_buf(),
        header,
        rows,
    })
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

fn parse_number(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(format!("\"{text}\" is not a finite number")),
        Err(_) => Err(format!("\"{text}\" is not a number")),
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
