//! CSV tables: a header row, then one numeric row per sample. Comma, semicolon or tab
//! delimited (detected from the header when not given), quoted fields, blank lines and CRLF.
//! Non-numeric cells, NaN/Inf, ragged rows and duplicate column names are errors naming the
//! file, line and column: a calibration must never silently read a zero.

use super::units::{angle_span_warning, AngleUnit, ANGLE_COLUMN_NAMES};
use crate::error::{Error, Result};

/// How to read a CSV file: delimiter and angle units per column.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CsvOptions {
    /// `None`: detect from the header line.
    pub delimiter: Option<u8>,
    /// Unit per column name (converted to radians); columns not listed are read as they are.
    pub units: Vec<(String, AngleUnit)>,
    /// Unit for every column not listed in `units`.
    pub default_unit: Option<AngleUnit>,
}

/// A parsed table, column-major.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// Column names from the header, in file order.
    pub columns: Vec<String>,
    /// One vector per column (`data[c][r]`), angles converted to radians.
    pub data: Vec<Vec<f64>>,
    /// Number of data rows.
    pub rows: usize,
    /// Probable unit mistakes, one per column: an angle column (a declared unit, or one of
    /// [`ANGLE_COLUMN_NAMES`](super::units::ANGLE_COLUMN_NAMES)) spanning more than
    /// [`MAX_ANGLE_SPAN`](super::units::MAX_ANGLE_SPAN) = 4π rad (see
    /// [`angle_span_warning`](super::units::angle_span_warning)). The values are kept as read.
    pub warnings: Vec<String>,
}

impl Table {
    /// The column called `name`, if present.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns.iter().position(|c| c == name).map(|i| self.data[i].as_slice())
    }
}

fn detect_delimiter(text: &str) -> u8 {
    let header = text.lines().find(|l| !l.trim().is_empty()).unwrap_or("");
    let count = |c: char| header.chars().filter(|&h| h == c).count();
    [(b'\t', count('\t')), (b';', count(';')), (b',', count(','))]
        .into_iter()
        .max_by_key(|&(_, n)| n)
        .filter(|&(_, n)| n > 0)
        .map_or(b',', |(d, _)| d)
}

/// Parse `text`; `source` (a file name) prefixes every error.
/// Line numbers of byte offsets, counted incrementally: records come in increasing offset
/// order, so each newline is counted once (a fresh count from the start per record made
/// parsing quadratic in the number of rows).
struct LineCounter<'a> {
    bytes: &'a [u8],
    /// Offset up to which newlines have been counted, and their count.
    at: usize,
    newlines: u64,
}

impl LineCounter<'_> {
    /// 1-based line of the first non-blank byte at or after `offset`.
    fn line_at(&mut self, offset: usize) -> u64 {
        let mut at = offset.min(self.bytes.len());
        while at < self.bytes.len() && (self.bytes[at] == b'\n' || self.bytes[at] == b'\r') {
            at += 1;
        }
        if at < self.at {
            self.at = 0;
            self.newlines = 0;
        }
        self.newlines += self.bytes[self.at..at].iter().filter(|&&b| b == b'\n').count() as u64;
        self.at = at;
        1 + self.newlines
    }
}

/// Parse a CSV text (header line, numeric cells) into a [`Table`]; `source` names the file in errors.
pub fn parse_csv(text: &str, source: &str, options: &CsvOptions) -> Result<Table> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let delimiter = options.delimiter.unwrap_or_else(|| detect_delimiter(text));
    let mut reader = ::csv::ReaderBuilder::new()
        .delimiter(delimiter)
        .has_headers(true)
        .flexible(true)
        .trim(::csv::Trim::All)
        .from_reader(text.as_bytes());
    let err = |line: u64, column: usize, message: String| Error::Csv {
        source: source.to_string(),
        line: line as usize,
        column,
        message,
    };
    // The csv crate's own line counter skips blank lines; count newlines up to the record's
    // byte offset instead so the line matches what an editor shows.
    // A record's offset can point at blank lines before it, so skip those first.
    let mut lines = LineCounter { bytes: text.as_bytes(), at: 0, newlines: 0 };
    let mut line_at =
        |pos: Option<&::csv::Position>| pos.map_or(0, |p| lines.line_at(p.byte() as usize));
    let headers = reader
        .headers()
        .map_err(|e| {
            err(line_at(e.position()).max(1), 0, format!("cannot read the header row: {e}"))
        })?
        .clone();
    let header_line = line_at(headers.position()).max(1);
    let columns: Vec<String> = headers.iter().map(str::to_string).collect();
    check_columns(&columns, header_line, options, source, &err)?;
    let unit_of: Vec<Option<AngleUnit>> = columns
        .iter()
        .map(|c| {
            options.units.iter().find(|(n, _)| n == c).map(|(_, u)| *u).or(options.default_unit)
        })
        .collect();
    let scale: Vec<f64> = unit_of.iter().map(|u| u.map_or(1.0, AngleUnit::to_rad)).collect();
    let mut data: Vec<Vec<f64>> = vec![Vec::new(); columns.len()];
    let mut record = ::csv::StringRecord::new();
    loop {
        match reader.read_record(&mut record) {
            Ok(false) => break,
            Ok(true) => {}
            Err(e) => return Err(err(line_at(e.position()), 0, format!("malformed CSV: {e}"))),
        }
        let line = line_at(record.position());
        if record.len() == 1 && record[0].is_empty() {
            continue; // a line holding only whitespace
        }
        if record.len() != columns.len() {
            return Err(err(
                line,
                0,
                format!(
                    "expected {} fields like the header, found {}",
                    columns.len(),
                    record.len()
                ),
            ));
        }
        for (j, cell) in record.iter().enumerate() {
            let v = parse_cell(cell, &columns[j], line, j, &err)?;
            data[j].push(v * scale[j]);
        }
    }
    let rows = data[0].len();
    if rows == 0 {
        return Err(err(header_line, 0, "expected at least one data row after the header".into()));
    }
    let warnings = columns
        .iter()
        .zip(&data)
        .zip(&unit_of)
        .filter(|((c, _), u)| u.is_some() || ANGLE_COLUMN_NAMES.contains(&c.as_str()))
        .filter_map(|((c, values), u)| angle_span_warning(c, values, *u))
        .collect();
    Ok(Table { columns, data, rows, warnings })
}

/// The header's checks: a name in every cell, each name once, and every column `options`
/// gives a unit for present.
fn check_columns(
    columns: &[String],
    header_line: u64,
    options: &CsvOptions,
    source: &str,
    err: &impl Fn(u64, usize, String) -> Error,
) -> Result<()> {
    if columns.is_empty() || columns.iter().all(|c| c.is_empty()) {
        return Err(err(header_line, 0, "expected a header row naming the columns".into()));
    }
    for (j, c) in columns.iter().enumerate() {
        if c.is_empty() {
            return Err(err(
                header_line,
                j + 1,
                "expected a column name, found an empty header cell".into(),
            ));
        }
        if let Some(k) = columns[..j].iter().position(|p| p == c) {
            return Err(err(
                header_line,
                j + 1,
                format!("column name \"{c}\" repeats column {}", k + 1),
            ));
        }
    }
    for (name, _) in &options.units {
        if !columns.contains(name) {
            return Err(Error::field(
                format!("units.{name}"),
                format!("a column of {source} (columns: {})", columns.join(", ")),
            ));
        }
    }
    Ok(())
}

/// The number in `cell` (column `j`, 0-based, named `column`, on `line`): finite, else an
/// error naming the cell.
fn parse_cell(
    cell: &str,
    column: &str,
    line: u64,
    j: usize,
    err: &impl Fn(u64, usize, String) -> Error,
) -> Result<f64> {
    let v: f64 = cell.parse().map_err(|_| {
        let shown =
            if cell.is_empty() { "an empty cell".to_string() } else { format!("\"{cell}\"") };
        err(line, j + 1, format!("column \"{column}\": expected a number, found {shown}"))
    })?;
    if !v.is_finite() {
        return Err(err(
            line,
            j + 1,
            format!("column \"{column}\": expected a finite number, found \"{cell}\""),
        ));
    }
    Ok(v)
}
