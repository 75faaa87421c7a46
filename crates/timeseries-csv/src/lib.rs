//! The one CSV reader and writer of the workspace: time-series tables, read and written with the
//! [`csv`] crate, under one column convention.
//!
//! Drive-cycle files (`drive-cycles`) and `run-fmu`'s input and output tables (`fmi2-loader`) are
//! all tables with a header line, one time column and one row per sample. This crate reads them
//! (quoting, a UTF-8 byte-order mark, CRLF line ends and whitespace around fields are the `csv`
//! crate's business) and keeps what the users need to give good errors: the file's name and the
//! 1-based line of every row. What a column *means* is the caller's: it checks the header against
//! the names it accepts ([`Table::check_columns`], which names them and suggests the close ones) and
//! parses the fields ([`Row::real`] for numbers).
//!
//! # The column convention
//! - time: [`TIME_COLUMNS`], `time` or `time_s` (seconds). Tables are written with `time`.
//! - speed: the column's name says the unit, [`SpeedUnit::column`]: `speed_kmh`, `speed_mps`,
//!   `speed_mph`.
//!
//! # Separators
//! Commas, tabs or semicolons ([`sniff_delimiter`]: the first line that holds any of them says
//! which: a tab, else a semicolon, else a comma), so that a spreadsheet's export in a locale that
//! writes `;`, or a tab-separated schedule, reads as it is.
//!
//! # Lines
//! Blank lines before the header and after the last row are accepted; a blank line between two
//! rows is refused (it usually means two files were pasted together). A row's line is the line
//! where it starts (a quoted field may span lines).
//!
//! # Writing
//! [`TableWriter`] writes Reals in Rust's shortest round-trip form (`{:?}`: `0.1`, `1e-7`,
//! `2.0`), which reads back bit-exactly with `str::parse::<f64>`, and quotes a field only where
//! CSV needs it.

use std::fmt;
use std::io;
use std::path::Path;

use serde::Serialize;
use thiserror::Error;

/// The accepted names of the time column, in seconds. A table has exactly one of them.
pub const TIME_COLUMNS: [&str; 2] = ["time", "time_s"];

/// The time column's name in the tables this crate writes (the name fmusim and fmpy use).
pub const WRITTEN_TIME_COLUMN: &str = "time";

/// The unit of a speed column, named by its header.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum SpeedUnit {
    /// `speed_kmh`, km/h.
    Kmh,
    /// `speed_mps`, m/s.
    Mps,
    /// `speed_mph`, international mile per hour (exactly 0.44704 m/s).
    Mph,
}

impl SpeedUnit {
    /// All units, in the order of preference when a table has several speed columns: km/h is the
    /// unit drive-cycle statistics are published in.
    pub const PREFERENCE: [SpeedUnit; 3] = [SpeedUnit::Kmh, SpeedUnit::Mps, SpeedUnit::Mph];

    /// The column header that carries this unit.
    pub fn column(self) -> &'static str {
        match self {
            SpeedUnit::Kmh => "speed_kmh",
            SpeedUnit::Mps => "speed_mps",
            SpeedUnit::Mph => "speed_mph",
        }
    }

    /// The unit a column's name says, if it is a speed column.
    pub fn from_column(name: &str) -> Option<SpeedUnit> {
        SpeedUnit::PREFERENCE
            .into_iter()
            .find(|u| u.column() == name)
    }

    /// Metres per second in one of this unit.
    pub fn mps_per_unit(self) -> f64 {
        match self {
            SpeedUnit::Kmh => 1.0 / 3.6,
            SpeedUnit::Mps => 1.0,
            SpeedUnit::Mph => 0.44704,
        }
    }

    /// Converts a speed in this unit to m/s.
    pub fn to_mps(self, x: f64) -> f64 {
        match self {
            // Divide rather than multiply by 1/3.6, so that km/h values round-trip exactly.
            SpeedUnit::Kmh => x / 3.6,
            SpeedUnit::Mps => x,
            SpeedUnit::Mph => x * 0.44704,
        }
    }
}

/// What is wrong at one line of a table. Wrapped in a [`ParseError`] that says where.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum Problem {
    /// No header line at all.
    #[error("the file is empty; expected a header line such as `time_s,speed_kmh`")]
    Empty,
    /// An empty line between rows.
    #[error("blank line between data rows")]
    BlankLine,
    /// A row with a different number of fields than the header.
    #[error("{got} field{}, but the header has {expected} columns", if *.got == 1 { "" } else { "s" })]
    Ragged {
        /// Columns in the header.
        expected: usize,
        /// Fields in this row.
        got: usize,
    },
    /// Header columns that are not accepted.
    #[error(
        "unknown column{} {} (columns found: {}; accepted: {})",
        if .unknown.len() == 1 { "" } else { "s" },
        with_hints(.unknown),
        .found.join(", "),
        .accepted.join(", ")
    )]
    UnknownColumns {
        /// The offending names, in header order, each with the accepted names close to it.
        unknown: Vec<(String, Suggestions)>,
        /// The whole header.
        found: Vec<String>,
        /// Every name the reader accepts.
        accepted: Vec<String>,
    },
    /// A column named twice, or two names for the time column.
    #[error("column \"{0}\" appears more than once")]
    DuplicateColumn(String),
    /// Neither `time` nor `time_s`.
    #[error(
        "no time column: expected {} (columns found: {})",
        TIME_COLUMNS.join(" or "),
        .found.join(", ")
    )]
    NoTimeColumn {
        /// The whole header.
        found: Vec<String>,
    },
    /// An empty field.
    #[error("{column} is missing (empty field)")]
    Missing {
        /// The column.
        column: String,
    },
    /// A field that does not parse as a number.
    #[error("{column} is \"{value}\", not a number")]
    NotANumber {
        /// The column.
        column: String,
        /// The field as written.
        value: String,
    },
    /// `inf`, `NaN` and the like.
    #[error("{column} is \"{value}\", not a finite number")]
    NotFinite {
        /// The column.
        column: String,
        /// The field as written.
        value: String,
    },
    /// What the `csv` crate could not read (e.g. invalid UTF-8).
    #[error("{0}")]
    Syntax(String),
}

fn with_hints(unknown: &[(String, Suggestions)]) -> String {
    unknown
        .iter()
        .map(|(name, hint)| match hint.question() {
            Some(q) => format!("\"{name}\" ({q})"),
            None => format!("\"{name}\""),
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// A table that could not be read: the file, the line and the problem.
#[derive(Clone, Debug, PartialEq, Error)]
#[error("{file}:{line}: {problem}")]
pub struct ParseError {
    /// The file (or the name given to [`Table::parse`]).
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// What is wrong.
    pub problem: Problem,
}

/// A file could not be read.
#[derive(Debug, Error)]
#[error("{file}: cannot read: {source}")]
pub struct ReadError {
    /// The path, as given.
    pub file: String,
    /// The cause.
    #[source]
    pub source: io::Error,
}

/// The path as given (what the errors of the text's reader name) and the text of the file.
pub fn read_text(path: &Path) -> Result<(String, String), ReadError> {
    let file = path.display().to_string();
    match std::fs::read_to_string(path) {
        Ok(text) => Ok((file, text)),
        Err(source) => Err(ReadError { file, source }),
    }
}

/// Reading a table failed.
#[derive(Debug, Error)]
pub enum TableError {
    /// The file could not be read.
    #[error(transparent)]
    Io(#[from] ReadError),
    /// The text is not a valid table.
    #[error(transparent)]
    Parse(#[from] ParseError),
}

/// One data row: its line and its fields (trimmed).
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    line: usize,
    fields: Vec<String>,
}

impl Row {
    /// The 1-based line the row starts on.
    pub fn line(&self) -> usize {
        self.line
    }

    /// The fields, one per header column (the table checked the count).
    pub fn fields(&self) -> &[String] {
        &self.fields
    }

    /// Field `i`.
    pub fn field(&self, i: usize) -> &str {
        &self.fields[i]
    }

    /// Field `i` as a finite number; `column` names it in the problem.
    pub fn real(&self, i: usize, column: &str) -> Result<f64, Problem> {
        Row::parse_real(self.field(i), column)
    }

    /// A field's text as a finite number; `column` names it in the problem.
    pub fn parse_real(field: &str, column: &str) -> Result<f64, Problem> {
        if field.is_empty() {
            return Err(Problem::Missing {
                column: column.to_owned(),
            });
        }
        match field.parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            Ok(_) => Err(Problem::NotFinite {
                column: column.to_owned(),
                value: field.to_owned(),
            }),
            Err(_) => Err(Problem::NotANumber {
                column: column.to_owned(),
                value: field.to_owned(),
            }),
        }
    }
}

/// A table read from CSV: a header and the rows up to the first malformed one.
///
/// The rows are checked for blank lines between them and for their field count, but lazily, in
/// file order, through [`Table::rows`]: a caller that checks its header first and then each row
/// reports the first problem of the file, whatever its kind.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    file: String,
    header_line: usize,
    header: Vec<String>,
    rows: Vec<Row>,
    /// The first blank line, ragged row or unreadable record after the header; `rows` ends
    /// before it.
    stop: Option<ParseError>,
    /// The field separator, [`sniff_delimiter`]'s.
    delimiter: u8,
}

/// The field separator of a table's text, from its first five lines that hold a tab, a
/// semicolon or a comma: a tab if any of them has one (EPA's schedules put a comma inside their
/// tab-separated header, `Test Time, secs<TAB>Target, mph`, and a title line above it may hold
/// a comma too), else a semicolon if the first of them has one, else a comma. A text with none
/// is read with commas (one column).
pub fn sniff_delimiter(text: &str) -> u8 {
    let lines: Vec<&[u8]> = text
        .lines()
        .map(str::as_bytes)
        .filter(|l| l.iter().any(|b| matches!(b, b'\t' | b';' | b',')))
        .take(5)
        .collect();
    if lines.iter().any(|l| l.contains(&b'\t')) {
        b'\t'
    } else if lines.first().is_some_and(|l| l.contains(&b';')) {
        b';'
    } else {
        b','
    }
}

/// A separator's name for messages: `comma`, `tab`, `semicolon` or the character.
pub fn delimiter_name(d: u8) -> String {
    match d {
        b',' => "comma".into(),
        b'\t' => "tab".into(),
        b';' => "semicolon".into(),
        d => format!("{:?}", d as char),
    }
}

impl Table {
    /// Reads a file; errors name the path as given.
    pub fn read(path: impl AsRef<Path>) -> Result<Table, TableError> {
        let (file, text) = read_text(path.as_ref())?;
        Ok(Table::parse(&file, &text)?)
    }

    /// Reads CSV text; `file` names it in errors.
    pub fn parse(file: &str, text: &str) -> Result<Table, ParseError> {
        // Stripped here, so that the csv reader's byte offsets are offsets into `text`.
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let err = |line: usize, problem: Problem| ParseError {
            file: file.to_owned(),
            line,
            problem,
        };
        let delimiter = sniff_delimiter(text);
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(false)
            .delimiter(delimiter)
            .flexible(true)
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let mut header: Option<(usize, Vec<String>)> = None;
        let mut rows = Vec::new();
        let mut stop = None;
        // A blank line seen after the header and not yet followed by a row.
        let mut blank: Option<usize> = None;
        let mut record = csv::StringRecord::new();
        let mut lines = Lines::default();
        loop {
            match reader.read_record(&mut record) {
                Ok(true) => {}
                Ok(false) => break,
                Err(e) => {
                    let line = e.position().map_or(1, |p| line_at(text, p.byte() as usize));
                    let e = err(line, Problem::Syntax(e.to_string()));
                    if header.is_none() {
                        return Err(e);
                    }
                    stop = Some(e);
                    break;
                }
            }
            let (line, skipped_blank) = start_of(text, &record, &mut lines);
            let is_blank = record.len() == 1 && record[0].is_empty();
            if header.is_none() {
                if !is_blank {
                    header = Some((line, record.iter().map(str::to_owned).collect()));
                }
                continue;
            }
            if is_blank {
                blank.get_or_insert(line);
                continue;
            }
            if let Some(b) = blank.or(skipped_blank) {
                stop = Some(err(b, Problem::BlankLine));
                break;
            }
            let expected = header.as_ref().map_or(0, |(_, h)| h.len());
            if record.len() != expected {
                let got = record.len();
                stop = Some(err(line, Problem::Ragged { expected, got }));
                break;
            }
            rows.push(Row {
                line,
                fields: record.iter().map(str::to_owned).collect(),
            });
        }
        let Some((header_line, header)) = header else {
            return Err(err(1, Problem::Empty));
        };
        Ok(Table {
            file: file.to_owned(),
            header_line,
            header,
            rows,
            stop,
            delimiter,
        })
    }

    /// The field separator the text was read with ([`sniff_delimiter`]).
    pub fn delimiter(&self) -> u8 {
        self.delimiter
    }

    /// The file's name, as given.
    pub fn file(&self) -> &str {
        &self.file
    }

    /// The header's line (1 unless blank lines precede it).
    pub fn header_line(&self) -> usize {
        self.header_line
    }

    /// The column names, trimmed.
    pub fn header(&self) -> &[String] {
        &self.header
    }

    /// The position of column `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|c| c == name)
    }

    /// The rows in file order; after the last good one, the table's first blank line, ragged
    /// row or unreadable record, if any.
    pub fn rows(&self) -> impl Iterator<Item = Result<&Row, ParseError>> {
        self.rows
            .iter()
            .map(Ok)
            .chain(self.stop.iter().map(|e| Err(e.clone())))
    }

    /// The line after the last row (or the header's, without rows), for problems of the table as
    /// a whole.
    pub fn last_line(&self) -> usize {
        self.rows.last().map_or(self.header_line, Row::line)
    }

    /// A problem at `line` of this table.
    pub fn error(&self, line: usize, problem: Problem) -> ParseError {
        ParseError {
            file: self.file.clone(),
            line,
            problem,
        }
    }

    /// Refuses a header with a name that is not in `accepted` (naming them all, and the ones close
    /// to each unknown one) or with a name twice.
    pub fn check_columns(&self, accepted: &[&str]) -> Result<(), ParseError> {
        let unknown: Vec<(String, Suggestions)> = self
            .header
            .iter()
            .filter(|c| !accepted.contains(&c.as_str()))
            .map(|c| {
                (
                    c.clone(),
                    Suggestions::for_name(c, accepted.iter().copied()),
                )
            })
            .collect();
        if !unknown.is_empty() {
            return Err(self.error(
                self.header_line,
                Problem::UnknownColumns {
                    unknown,
                    found: self.header.clone(),
                    accepted: accepted.iter().map(|s| s.to_string()).collect(),
                },
            ));
        }
        for (i, c) in self.header.iter().enumerate() {
            if self.header[..i].contains(c) {
                return Err(self.error(self.header_line, Problem::DuplicateColumn(c.clone())));
            }
        }
        Ok(())
    }

    /// The position of the time column ([`TIME_COLUMNS`]); refuses a table with none or both.
    pub fn time_column(&self) -> Result<usize, ParseError> {
        let mut found = TIME_COLUMNS.iter().filter_map(|n| self.column(n));
        match (found.next(), found.next()) {
            (Some(i), None) => Ok(i),
            (Some(_), Some(j)) => Err(self.error(
                self.header_line,
                Problem::DuplicateColumn(self.header[j].clone()),
            )),
            (None, _) => Err(self.error(
                self.header_line,
                Problem::NoTimeColumn {
                    found: self.header.clone(),
                },
            )),
        }
    }
}

/// The 1-based line of byte `at` of `text`.
fn line_at(text: &str, at: usize) -> usize {
    Lines::default().at(text, at)
}

/// [`line_at`] for positions that mostly move forward, as the reader's records do: it counts the
/// line ends from the last position asked, not from the start, so reading a file is linear in
/// its length (counting from the start for every row made a 10^5-row file take seconds).
#[derive(Clone, Copy, Debug, Default)]
struct Lines {
    /// The last position asked, and the number of line ends before it.
    at: usize,
    ends: usize,
}

impl Lines {
    fn at(&mut self, text: &str, at: usize) -> usize {
        let at = at.min(text.len());
        if at < self.at {
            *self = Lines::default();
        }
        let count = |from: usize| {
            text.as_bytes()[from..at]
                .iter()
                .filter(|&&b| b == b'\n')
                .count()
        };
        self.ends += count(self.at);
        self.at = at;
        1 + self.ends
    }
}

/// The line a record starts on, and the first blank line the csv reader skipped before it.
///
/// The reader's position of a record is where it started looking for it: just after the previous
/// record's terminator (for CRLF, at its `\n`), so the line ends between there and the record's
/// first character are the skipped blank lines.
fn start_of(text: &str, record: &csv::StringRecord, lines: &mut Lines) -> (usize, Option<usize>) {
    let bytes = text.as_bytes();
    let raw = record.position().map_or(0, |p| p.byte() as usize);
    let mut at = raw;
    // The `\n` of the previous record's CRLF is not a blank line.
    if at > 0 && bytes.get(at - 1) == Some(&b'\r') && bytes.get(at) == Some(&b'\n') {
        at += 1;
    }
    let mut line_ends = 0;
    let mut start = at;
    while let Some(&b) = bytes.get(start) {
        match b {
            b'\n' => line_ends += 1,
            b'\r' => {}
            _ => break,
        }
        start += 1;
    }
    let line = lines.at(text, start);
    // Text before `raw` ended with a line end only if a record precedes this one.
    let skipped = (line_ends > 0 && raw > 0).then(|| line - line_ends);
    (line, skipped)
}

/// The names a user may have meant by an unknown `name`, for "did you mean": the workspace's one
/// did-you-mean. The nearest candidates, every one of them when several are as near (`vv` →
/// `v0` and `v`), in the candidates' order. Nearness is the edit distance with case and
/// underscores ignored, so one that differs only in those (`Cd` → `C_d`) is nearer than any
/// typo (`Cr`); a candidate is a typo only within a third of the longer name's length, rounded
/// up. Empty when nothing is close.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Suggestions(pub Vec<String>);

impl Suggestions {
    /// The candidates close to `name`.
    pub fn for_name<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Suggestions {
        let norm = |s: &str| s.to_lowercase().replace('_', "");
        let lower = norm(name);
        let mut close: Vec<(usize, &str)> = candidates
            .into_iter()
            .filter_map(|c| {
                let d = strsim::levenshtein(&lower, &norm(c));
                let limit = lower.chars().count().max(c.chars().count()).div_ceil(3);
                (d <= limit).then_some((d, c))
            })
            .collect();
        let nearest = close.iter().map(|(d, _)| *d).min();
        close.retain(|(d, _)| Some(*d) == nearest);
        let mut names: Vec<String> = Vec::new();
        for (_, c) in close {
            if !names.iter().any(|n| n == c) {
                names.push(c.to_owned());
            }
        }
        Suggestions(names)
    }

    /// Nothing close.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// `did you mean "a", "b" or "c"?`, or `None` when nothing is close.
    pub fn question(&self) -> Option<String> {
        let quoted: Vec<String> = self.0.iter().map(|n| format!("\"{n}\"")).collect();
        let (last, rest) = quoted.split_last()?;
        Some(if rest.is_empty() {
            format!("did you mean {last}?")
        } else {
            format!("did you mean {} or {last}?", rest.join(", "))
        })
    }
}

/// `; did you mean "a" or "b"?` after a message, or nothing when nothing is close.
impl fmt::Display for Suggestions {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.question() {
            Some(q) => write!(f, "; {q}"),
            None => Ok(()),
        }
    }
}

/// One field to write.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Cell<'a> {
    /// Written in the shortest form that reads back bit-exactly.
    Real(f64),
    /// Written in decimal.
    Integer(i64),
    /// Written as 1 or 0.
    Boolean(bool),
    /// Written as is, quoted where CSV needs it.
    Text(&'a str),
}

/// `x` in the shortest form that `str::parse::<f64>` reads back to the same bits (Rust's `{:?}`:
/// `0.0`, `0.05`, `1e-7`, `NaN`, `inf`).
pub fn format_real(x: f64) -> String {
    format!("{x:?}")
}

/// Writes a table: a header, then rows of [`Cell`]s.
pub struct TableWriter<W: io::Write> {
    inner: csv::Writer<W>,
    buffer: Vec<String>,
}

impl<W: io::Write> TableWriter<W> {
    /// A writer into `w` (buffered: call [`TableWriter::finish`]).
    pub fn new(w: W) -> TableWriter<W> {
        TableWriter {
            inner: csv::WriterBuilder::new()
                .flexible(false)
                .terminator(csv::Terminator::Any(b'\n'))
                .from_writer(w),
            buffer: Vec::new(),
        }
    }

    /// The header line.
    pub fn header<S: AsRef<str>>(&mut self, names: &[S]) -> io::Result<()> {
        self.inner
            .write_record(names.iter().map(|s| s.as_ref()))
            .map_err(into_io)
    }

    /// One row, one cell per column.
    pub fn row(&mut self, cells: &[Cell<'_>]) -> io::Result<()> {
        self.buffer.clear();
        self.buffer.extend(cells.iter().map(|c| match *c {
            Cell::Real(x) => format_real(x),
            Cell::Integer(i) => i.to_string(),
            Cell::Boolean(b) => if b { "1" } else { "0" }.to_owned(),
            Cell::Text(s) => s.to_owned(),
        }));
        self.inner.write_record(&self.buffer).map_err(into_io)
    }

    /// Flushes and returns the underlying writer.
    pub fn finish(self) -> io::Result<W> {
        self.inner.into_inner().map_err(|e| e.into_error())
    }
}

fn into_io(e: csv::Error) -> io::Error {
    match e.into_kind() {
        csv::ErrorKind::Io(e) => e,
        other => io::Error::other(format!("{other:?}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lines_of(text: &str) -> (usize, Vec<usize>, Option<ParseError>) {
        let t = Table::parse("x.csv", text).unwrap();
        let rows = t.rows().filter_map(Result::ok).map(Row::line).collect();
        (t.header_line(), rows, t.rows().find_map(Result::err))
    }

    #[test]
    fn line_numbers_with_lf_crlf_blank_lines_and_quoted_newlines() {
        assert_eq!(lines_of("a,b\n0,0\n1,1\n"), (1, vec![2, 3], None));
        assert_eq!(
            lines_of("\n\na,b\r\n0,0\r\n1,1\r\n\r\n"),
            (3, vec![4, 5], None)
        );
        assert_eq!(lines_of("a,b\n\"x\ny\",0\n1,1"), (1, vec![2, 4], None));
        let (_, rows, e) = lines_of("a,b\n0,0\n\n1,1\n");
        assert_eq!(rows, [2]);
        assert_eq!(
            e.unwrap().to_string(),
            "x.csv:3: blank line between data rows"
        );
        let (_, _, e) = lines_of("a,b\r\n0,0\r\n  \r\n1,1\r\n");
        assert_eq!(e.unwrap().line, 3);
        let (_, _, e) = lines_of("a,b\r\n0,0\r\n\r\n\r\n1,1\r\n");
        assert_eq!(e.unwrap().line, 3);
        // Trailing blank or whitespace-only lines are fine.
        assert_eq!(lines_of("a,b\n0,0\n\n  \n\n").2, None);
    }

    #[test]
    fn bom_quotes_and_trimming() {
        let t = Table::parse("x", "\u{feff} time ,\"a, b\"\n 1 ,\"say \"\"hi\"\"\"\n").unwrap();
        assert_eq!(t.header(), ["time", "a, b"]);
        let row = t.rows().next().unwrap().unwrap();
        assert_eq!(row.fields(), ["1", "say \"hi\""]);
        assert_eq!(row.real(0, "time"), Ok(1.0));
    }

    #[test]
    fn columns_are_checked_with_a_hint() {
        let t = Table::parse("x", "time_s,speed_kph,Phase\n").unwrap();
        let e = t
            .check_columns(&["time", "time_s", "speed_kmh", "phase"])
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "x:1: unknown columns \"speed_kph\" (did you mean \"speed_kmh\"?), \"Phase\" (did you \
             mean \"phase\"?) (columns found: time_s, speed_kph, Phase; accepted: time, time_s, \
             speed_kmh, phase)"
        );
        let both = Table::parse("x", "time,time_s\n").unwrap();
        assert_eq!(
            both.time_column().unwrap_err().problem,
            Problem::DuplicateColumn("time_s".into())
        );
        let none = Table::parse("x", "t,u\n").unwrap();
        assert_eq!(
            none.time_column().unwrap_err().to_string(),
            "x:1: no time column: expected time or time_s (columns found: t, u)"
        );
    }

    #[test]
    fn line_numbers_are_counted_forward_and_after_a_step_back() {
        let text = "a\nb\r\n\nc\n";
        let mut lines = Lines::default();
        let want = [(0, 1), (2, 2), (5, 3), (6, 4), (8, 5), (100, 5)];
        for (at, line) in want {
            assert_eq!(lines.at(text, at), line, "at {at}");
            assert_eq!(line_at(text, at), line, "at {at}, from the start");
        }
        assert_eq!(
            lines.at(text, 2),
            2,
            "a step back counts again from the start"
        );
    }

    #[test]
    fn a_long_file_names_the_line_of_its_last_row() {
        let mut text = String::from("time,u\n");
        for k in 0..200_000 {
            text.push_str(&format!("{k},1\n"));
        }
        text.push_str("200000,1\n");
        text.push_str("\n200001,1\n");
        let t = Table::parse("long.csv", &text).unwrap();
        let rows: Vec<_> = t.rows().collect();
        let last = rows[200_000].as_ref().unwrap();
        assert_eq!((last.line(), last.field(0)), (200_002, "200000"));
        assert_eq!(
            rows[200_001].as_ref().unwrap_err().line,
            200_003,
            "the blank line"
        );
    }

    #[test]
    fn close_names() {
        let names = ["m", "Cr", "rho_a", "C_d", "F_traction", "v0", "v"];
        let close = |n: &str| Suggestions::for_name(n, names).0;
        assert_eq!(close("cr"), ["Cr"]);
        assert_eq!(close("Cd"), ["C_d"], "not Cr, one letter off");
        assert_eq!(close("V"), ["v"], "not v0, x or m, one edit off");
        assert_eq!(close("rhoa"), ["rho_a"]);
        assert_eq!(close("Crr"), ["Cr"]);
        assert_eq!(close("rho"), ["rho_a"]);
        assert_eq!(close("F_tracton"), ["F_traction"]);
        assert_eq!(
            close("vv"),
            ["v0", "v"],
            "every nearest match, not the first"
        );
        assert!(close("gravity").is_empty());
        assert_eq!(
            Suggestions::for_name("x", ["y"]).0,
            ["y"],
            "one edit is a typo"
        );
        assert_eq!(Suggestions::for_name("a", ["b", "b"]).0, ["b"], "once each");
    }

    #[test]
    fn suggestions_read_as_a_question() {
        let s = |v: &[&str]| Suggestions(v.iter().map(|n| n.to_string()).collect());
        assert_eq!(s(&[]).to_string(), "");
        assert_eq!(s(&["v"]).to_string(), "; did you mean \"v\"?");
        assert_eq!(
            s(&["v0", "v"]).to_string(),
            "; did you mean \"v0\" or \"v\"?"
        );
        assert_eq!(
            s(&["a", "b", "c"]).question().unwrap(),
            "did you mean \"a\", \"b\" or \"c\"?"
        );
    }

    #[test]
    fn reals_round_trip_bit_exactly() {
        let xs = [
            0.1,
            1.0 / 3.0,
            1e-300,
            -2.5e17,
            f64::MIN_POSITIVE,
            5e-324,
            -0.0,
        ];
        let mut w = TableWriter::new(Vec::new());
        w.header(&["time", "x, quoted"]).unwrap();
        for &x in &xs {
            w.row(&[Cell::Real(x), Cell::Text("a,b")]).unwrap();
        }
        let text = String::from_utf8(w.finish().unwrap()).unwrap();
        assert!(text.starts_with("time,\"x, quoted\"\n"), "{text}");
        let t = Table::parse("w", &text).unwrap();
        for (row, x) in t.rows().zip(xs) {
            let row = row.unwrap();
            assert_eq!(row.real(0, "time").unwrap().to_bits(), x.to_bits());
            assert_eq!(row.field(1), "a,b");
        }
    }

    #[test]
    fn tab_and_semicolon_separators_are_sniffed() {
        let tab = Table::parse("x", "Title line\nTest Time, secs\tTarget, mph\n0\t1.5\n").unwrap();
        assert_eq!(tab.delimiter(), b'\t');
        assert_eq!(tab.header(), ["Title line"]);
        let semi = Table::parse("x", "time_s;speed_kmh\n0;1,5\n").unwrap();
        assert_eq!(semi.delimiter(), b';');
        assert_eq!(semi.header(), ["time_s", "speed_kmh"]);
        let row = semi.rows().next().unwrap().unwrap();
        assert_eq!(row.fields(), ["0", "1,5"]);
        assert_eq!(Table::parse("x", "a,b\n").unwrap().delimiter(), b',');
        assert_eq!(delimiter_name(b'\t'), "tab");
    }

    #[test]
    fn empty_and_ragged() {
        for text in ["", "\n\n", "   \r\n"] {
            assert_eq!(Table::parse("x", text).unwrap_err().problem, Problem::Empty);
        }
        let (_, rows, e) = lines_of("a,b\n0,0\n1\n");
        assert_eq!(rows, [2]);
        assert_eq!(
            e.unwrap().problem,
            Problem::Ragged {
                expected: 2,
                got: 1
            }
        );
    }
}
