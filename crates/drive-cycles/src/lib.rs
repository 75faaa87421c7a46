//! Drive cycles: reading and statistics.
//!
//! A [`Cycle`] is a speed schedule sampled at strictly increasing times. Everything here reads it
//! as its **linear interpolant**: between two samples the speed changes linearly, so on each
//! interval the acceleration is constant (the interval's slope) and the distance is the trapezoid.
//! That is the reading the paper's Simulink model makes of a drive-cycle table, and the one under
//! which [`crate::demand`] computes exact force peaks.
//!
//! # File format
//! A CSV file (comma separated, no quoting) with a header line and one sample per line:
//!
//! - `time_s` (required): time in s, finite and strictly increasing.
//! - one or more speed columns whose name says the unit: `speed_kmh`, `speed_mps`, `speed_mph`.
//!   If several are present the cycle is read from the first of **kmh, mps, mph** (in that order
//!   of preference): the EPA schedules in `cycles/` carry `speed_mph` (the regulation's value) and
//!   `speed_kmh` (= mph × 1.609344 to 7 decimals) and the two agree, so either reading gives the
//!   same cycle; km/h is preferred because it is the unit the statistics are published in. The
//!   other speed columns are still checked: each value must be a number ≥ 0 and agree with the
//!   preferred column within [`SPEED_AGREEMENT_KMH`], so a file whose columns contradict each
//!   other (swapped, or mislabelled) is refused rather than silently read one way.
//! - `phase` (optional): a non-empty label per sample, e.g. WLTC's `low`, `medium`, ...
//!
//! Any other column is refused (a typo such as `speed_kph` must not make a file read wrongly).
//! Whitespace around fields, a UTF-8 byte-order mark, CRLF line ends and blank lines before the
//! header or after the last row are accepted; a blank line between rows is refused.
//!
//! Every refusal is a [`CycleError`] whose message names the file, the line and the problem, e.g.
//! `cycles/x.csv:17: speed_kmh is "abc", not a number`.

use std::path::Path;

use serde::Serialize;
use thiserror::Error;

/// The time column's name.
pub const TIME_COLUMN: &str = "time_s";
/// The optional phase column's name.
pub const PHASE_COLUMN: &str = "phase";
/// Every column a cycle file may have.
pub const ACCEPTED_COLUMNS: [&str; 5] = ["time_s", "speed_kmh", "speed_mps", "speed_mph", "phase"];
/// How far (km/h) the speed columns of one file may disagree. A schedule printed in mph to 0.1
/// and converted to km/h rounded to 0.1 differs by at most 0.05 + 0.08 = 0.13 km/h; any real
/// contradiction (mph labelled km/h, swapped columns) is far larger at any speed above 1 km/h.
pub const SPEED_AGREEMENT_KMH: f64 = 0.2;
/// The names [`Cycle::builtin`] knows.
pub const BUILTIN_NAMES: [&str; 3] = ["udds", "hwfet", "wltc_class2"];

const UDDS_CSV: &str = include_str!("../../../cycles/udds.csv");
const HWFET_CSV: &str = include_str!("../../../cycles/hwfet.csv");
const WLTC_CLASS2_CSV: &str = include_str!("../../../cycles/wltc_class2.csv");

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
    /// All units, in the order of preference when a file has several speed columns.
    pub const PREFERENCE: [SpeedUnit; 3] = [SpeedUnit::Kmh, SpeedUnit::Mps, SpeedUnit::Mph];

    /// The column header that carries this unit.
    pub fn column(self) -> &'static str {
        match self {
            SpeedUnit::Kmh => "speed_kmh",
            SpeedUnit::Mps => "speed_mps",
            SpeedUnit::Mph => "speed_mph",
        }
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

    fn from_column(name: &str) -> Option<SpeedUnit> {
        SpeedUnit::PREFERENCE
            .into_iter()
            .find(|u| u.column() == name)
    }
}

/// Why a cycle was refused. Wrapped in a [`CycleError`] that says where.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum Problem {
    /// No header line at all.
    #[error("the file is empty; expected a header line such as `time_s,speed_kmh`")]
    Empty,
    /// A header but no sample.
    #[error("the header is not followed by any data row")]
    NoData,
    /// One sample: no interval, no duration.
    #[error("only one sample; a cycle needs at least two")]
    TooFewSamples,
    /// Header columns that are not in [`ACCEPTED_COLUMNS`].
    #[error(
        "unknown column{} {} (columns found: {}; accepted: {})",
        if .unknown.len() == 1 { "" } else { "s" },
        quoted(.unknown),
        .found.join(", "),
        ACCEPTED_COLUMNS.join(", ")
    )]
    UnknownColumns {
        /// The offending names, in header order.
        unknown: Vec<String>,
        /// The whole header.
        found: Vec<String>,
    },
    /// A column named twice.
    #[error("column \"{0}\" appears more than once")]
    DuplicateColumn(String),
    /// No `time_s` column.
    #[error(
        "no time_s column (columns found: {}; accepted: {})",
        .found.join(", "),
        ACCEPTED_COLUMNS.join(", ")
    )]
    NoTimeColumn {
        /// The whole header.
        found: Vec<String>,
    },
    /// No speed column.
    #[error(
        "no speed column (columns found: {}; accepted speed columns: speed_kmh, speed_mps, speed_mph)",
        .found.join(", ")
    )]
    NoSpeedColumn {
        /// The whole header.
        found: Vec<String>,
    },
    /// An empty line between data rows.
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
    /// An empty field.
    #[error("{column} is missing (empty field)")]
    Missing {
        /// The column.
        column: &'static str,
    },
    /// A field that does not parse as a number.
    #[error("{column} is \"{value}\", not a number")]
    NotANumber {
        /// The column.
        column: &'static str,
        /// The field as written.
        value: String,
    },
    /// `inf`, `NaN` and the like.
    #[error("{column} is \"{value}\", not a finite number")]
    NotFinite {
        /// The column.
        column: &'static str,
        /// The field as written.
        value: String,
    },
    /// A speed below zero (a drive cycle never reverses).
    #[error("{column} is {value}, a negative speed")]
    NegativeSpeed {
        /// The column.
        column: &'static str,
        /// The value, in the column's unit.
        value: f64,
    },
    /// A time not after the previous one.
    #[error(
        "time_s is {value}, not after the previous sample's {previous} (time must strictly increase)"
    )]
    TimeNotIncreasing {
        /// This sample's time, s.
        value: f64,
        /// The previous sample's time, s.
        previous: f64,
    },
    /// Two speed columns of one row that contradict each other.
    #[error(
        "{column} is {value} but {other} is {other_value} (= {:.3} km/h); the speed columns must agree within {} km/h",
        .other_kmh, SPEED_AGREEMENT_KMH
    )]
    SpeedsDisagree {
        /// The preferred column.
        column: &'static str,
        /// Its value, in its unit.
        value: f64,
        /// The contradicting column.
        other: &'static str,
        /// Its value, in its unit.
        other_value: f64,
        /// Its value in km/h.
        other_kmh: f64,
    },
    /// [`Cycle::new`] with a phase list of the wrong length.
    #[error("{got} phase labels for {expected} samples")]
    PhaseLength {
        /// Samples.
        expected: usize,
        /// Labels.
        got: usize,
    },
}

fn quoted(names: &[String]) -> String {
    names
        .iter()
        .map(|n| format!("\"{n}\""))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A cycle that could not be read or built.
#[derive(Debug, Error)]
pub enum CycleError {
    /// The file could not be read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The path, as given.
        file: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The text is not a valid cycle: where and why.
    #[error("{file}:{line}: {problem}")]
    Parse {
        /// The file (or the name given to [`Cycle::from_csv_str`]).
        file: String,
        /// 1-based line number; the header is line 1 (unless blank lines precede it).
        line: usize,
        /// What is wrong.
        problem: Problem,
    },
    /// [`Cycle::new`] was given invalid data.
    #[error("cycle \"{name}\", sample {index}: {problem}")]
    Invalid {
        /// The cycle's name.
        name: String,
        /// 0-based sample index.
        index: usize,
        /// What is wrong.
        problem: Problem,
    },
    /// [`Cycle::builtin`] with a name it does not know.
    #[error("no built-in cycle \"{name}\" (built in: udds, hwfet, wltc_class2)")]
    UnknownBuiltin {
        /// The name asked for.
        name: String,
    },
}

impl CycleError {
    /// The problem, for the errors that have one.
    pub fn problem(&self) -> Option<&Problem> {
        match self {
            CycleError::Parse { problem, .. } | CycleError::Invalid { problem, .. } => {
                Some(problem)
            }
            _ => None,
        }
    }

    /// The 1-based line of a parse error.
    pub fn line(&self) -> Option<usize> {
        match self {
            CycleError::Parse { line, .. } => Some(*line),
            _ => None,
        }
    }
}

/// A drive cycle: speed samples at strictly increasing times, read as a linear interpolant.
///
/// The fields are private so that every `Cycle` keeps its invariants, on which the statistics
/// and [`crate::demand`] rely: at least two samples, finite strictly increasing times, finite
/// speeds ≥ 0, and one phase label per sample if there are phases.
#[derive(Clone, Debug, PartialEq)]
pub struct Cycle {
    name: String,
    time_s: Vec<f64>,
    speed_mps: Vec<f64>,
    phase: Option<Vec<String>>,
    source_unit: SpeedUnit,
}

impl Cycle {
    /// Builds a cycle from samples, checking the invariants (see [`Cycle`]).
    pub fn new(
        name: impl Into<String>,
        time_s: Vec<f64>,
        speed_mps: Vec<f64>,
        phase: Option<Vec<String>>,
    ) -> Result<Cycle, CycleError> {
        let name = name.into();
        let invalid = |index: usize, problem: Problem| CycleError::Invalid {
            name: name.clone(),
            index,
            problem,
        };
        let n = time_s.len();
        if speed_mps.len() != n {
            let index = n.min(speed_mps.len());
            let problem = if speed_mps.len() < n {
                Problem::Missing {
                    column: "speed_mps",
                }
            } else {
                Problem::Missing {
                    column: TIME_COLUMN,
                }
            };
            return Err(invalid(index, problem));
        }
        if n == 0 {
            return Err(invalid(0, Problem::NoData));
        }
        if n == 1 {
            return Err(invalid(0, Problem::TooFewSamples));
        }
        for (i, (&t, &v)) in time_s.iter().zip(&speed_mps).enumerate() {
            if !t.is_finite() {
                let value = t.to_string();
                let column = TIME_COLUMN;
                return Err(invalid(i, Problem::NotFinite { column, value }));
            }
            if i > 0 && t <= time_s[i - 1] {
                let previous = time_s[i - 1];
                return Err(invalid(
                    i,
                    Problem::TimeNotIncreasing { value: t, previous },
                ));
            }
            if !v.is_finite() {
                let value = v.to_string();
                let column = "speed_mps";
                return Err(invalid(i, Problem::NotFinite { column, value }));
            }
            if v < 0.0 {
                let column = "speed_mps";
                return Err(invalid(i, Problem::NegativeSpeed { column, value: v }));
            }
        }
        if let Some(p) = &phase {
            if p.len() != n {
                let problem = Problem::PhaseLength {
                    expected: n,
                    got: p.len(),
                };
                return Err(invalid(p.len().min(n), problem));
            }
            if let Some(i) = p.iter().position(|s| s.trim().is_empty()) {
                return Err(invalid(
                    i,
                    Problem::Missing {
                        column: PHASE_COLUMN,
                    },
                ));
            }
        }
        let mut speed_mps = speed_mps;
        normalise_zero(&mut speed_mps);
        Ok(Cycle {
            name,
            time_s,
            speed_mps,
            phase,
            source_unit: SpeedUnit::Mps,
        })
    }

    /// Reads a cycle file (see the [module documentation](self) for the format). The cycle is
    /// named after the file's stem (`cycles/udds.csv` → `udds`); errors name the path as given.
    pub fn from_csv_path(path: impl AsRef<Path>) -> Result<Cycle, CycleError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| CycleError::Io {
            file: file.clone(),
            source,
        })?;
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| file.clone());
        parse_csv(&file, name, &text)
    }

    /// Reads a cycle from CSV text. `name` names the cycle and stands for the file in errors.
    pub fn from_csv_str(name: &str, text: &str) -> Result<Cycle, CycleError> {
        parse_csv(name, name.to_string(), text)
    }

    /// One of the cycles shipped in `cycles/` and embedded in the binary: `udds`, `hwfet` or
    /// `wltc_class2` (ASCII case ignored). See [`BUILTIN_NAMES`].
    pub fn builtin(name: &str) -> Result<Cycle, CycleError> {
        let (canonical, text) = match name.to_ascii_lowercase().as_str() {
            "udds" => ("udds", UDDS_CSV),
            "hwfet" => ("hwfet", HWFET_CSV),
            "wltc_class2" => ("wltc_class2", WLTC_CLASS2_CSV),
            _ => {
                return Err(CycleError::UnknownBuiltin {
                    name: name.to_string(),
                });
            }
        };
        parse_csv(
            &format!("cycles/{canonical}.csv"),
            canonical.to_string(),
            text,
        )
    }

    /// All built-in cycles, in the order of [`BUILTIN_NAMES`].
    pub fn builtins() -> Vec<Cycle> {
        BUILTIN_NAMES
            .iter()
            .map(|n| Cycle::builtin(n).expect("the embedded cycles are valid (tested)"))
            .collect()
    }

    /// The cycle's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Sample times, s (strictly increasing).
    pub fn time_s(&self) -> &[f64] {
        &self.time_s
    }

    /// Sample speeds, m/s (≥ 0).
    pub fn speed_mps(&self) -> &[f64] {
        &self.speed_mps
    }

    /// Phase label of each sample, if the cycle has phases.
    pub fn phase(&self) -> Option<&[String]> {
        self.phase.as_deref()
    }

    /// The unit of the column the speeds were read from ([`SpeedUnit::Mps`] for [`Cycle::new`]).
    pub fn source_unit(&self) -> SpeedUnit {
        self.source_unit
    }

    /// Number of samples (≥ 2).
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// Always false: a cycle has at least two samples. (For clippy's `len_without_is_empty`.)
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    /// First sample time, s.
    pub fn start_s(&self) -> f64 {
        self.time_s[0]
    }

    /// Last sample time, s.
    pub fn end_s(&self) -> f64 {
        self.time_s[self.time_s.len() - 1]
    }

    /// The linear interpolant's speed at `t`, m/s; held at the first and last sample outside
    /// the cycle's time span (NaN for a NaN `t`).
    pub fn speed_at(&self, t: f64) -> f64 {
        let (ts, vs) = (&self.time_s, &self.speed_mps);
        if t.is_nan() {
            return f64::NAN;
        }
        if t <= ts[0] {
            return vs[0];
        }
        let last = ts.len() - 1;
        if t >= ts[last] {
            return vs[last];
        }
        // First index with ts[j] > t: 1 ..= last.
        let j = ts.partition_point(|&x| x <= t);
        let (t0, t1, v0, v1) = (ts[j - 1], ts[j], vs[j - 1], vs[j]);
        v0 + (v1 - v0) * ((t - t0) / (t1 - t0))
    }

    /// [`Cycle::speed_at`] for lookups that mostly move forward in time, as a closed loop's do:
    /// the search starts at `*hint` (the interval of the previous lookup) and walks, so each
    /// lookup costs O(1) instead of a binary search; a lookup before the hint falls back to the
    /// binary search. The value is the same, bit for bit.
    pub fn speed_at_near(&self, t: f64, hint: &mut usize) -> f64 {
        let (ts, vs) = (&self.time_s, &self.speed_mps);
        if t.is_nan() {
            return f64::NAN;
        }
        if t <= ts[0] {
            return vs[0];
        }
        let last = ts.len() - 1;
        if t >= ts[last] {
            return vs[last];
        }
        let j = self.interval_near(t, hint);
        let (t0, t1, v0, v1) = (ts[j - 1], ts[j], vs[j - 1], vs[j]);
        v0 + (v1 - v0) * ((t - t0) / (t1 - t0))
    }

    /// The slope of the interpolant's interval that starts at or before `t` and ends after it,
    /// m/s² (looking forward: at a sample time, the slope of the interval that begins there);
    /// 0 before the first sample and from the last one on, where the speed is held. `hint` as
    /// in [`Cycle::speed_at_near`].
    pub fn slope_at_near(&self, t: f64, hint: &mut usize) -> f64 {
        let (ts, vs) = (&self.time_s, &self.speed_mps);
        if t.is_nan() {
            return f64::NAN;
        }
        if t < ts[0] || t >= ts[ts.len() - 1] {
            return 0.0;
        }
        let j = self.interval_near(t, hint);
        (vs[j] - vs[j - 1]) / (ts[j] - ts[j - 1])
    }

    /// The first index `j` with `ts[j] > t`, for `ts[0] <= t < ts[last]` (so `1 ..= last`):
    /// a walk from `*hint`, or a binary search when `t` is before the hint's interval.
    fn interval_near(&self, t: f64, hint: &mut usize) -> usize {
        let ts = &self.time_s;
        let last = ts.len() - 1;
        // ts[last] > t ends the walk.
        let mut j = (*hint).clamp(1, last);
        if ts[j - 1] > t {
            j = ts.partition_point(|&x| x <= t);
        } else {
            while ts[j] <= t {
                j += 1;
            }
        }
        *hint = j;
        j
    }

    /// The cycle's statistics; see [`CycleStats`] for the definitions.
    pub fn stats(&self) -> CycleStats {
        CycleStats::of(self)
    }
}

/// `-0.0` is a valid speed (`-0.0 >= 0.0`) but would print as `-0`.
fn normalise_zero(v: &mut [f64]) {
    for x in v {
        if *x == 0.0 {
            *x = 0.0;
        }
    }
}

/// One column of the header, classified.
#[derive(Clone, Copy, PartialEq)]
enum Col {
    Time,
    Speed(SpeedUnit),
    Phase,
}

fn parse_csv(file: &str, name: String, text: &str) -> Result<Cycle, CycleError> {
    let err = |line: usize, problem: Problem| CycleError::Parse {
        file: file.to_string(),
        line,
        problem,
    };
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    // `lines()` also strips the `\r` of CRLF line ends.
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));

    // The header: the first non-blank line.
    let (header_line, header) = loop {
        match lines.next() {
            None => return Err(err(1, Problem::Empty)),
            Some((_, l)) if l.trim().is_empty() => continue,
            Some(h) => break h,
        }
    };
    let found: Vec<String> = header.split(',').map(|s| s.trim().to_string()).collect();
    let unknown: Vec<String> = found
        .iter()
        .filter(|c| !ACCEPTED_COLUMNS.contains(&c.as_str()))
        .cloned()
        .collect();
    if !unknown.is_empty() {
        return Err(err(header_line, Problem::UnknownColumns { unknown, found }));
    }
    for (i, c) in found.iter().enumerate() {
        if found[..i].contains(c) {
            return Err(err(header_line, Problem::DuplicateColumn(c.clone())));
        }
    }
    let cols: Vec<Col> = found
        .iter()
        .map(|c| match c.as_str() {
            TIME_COLUMN => Col::Time,
            PHASE_COLUMN => Col::Phase,
            s => Col::Speed(SpeedUnit::from_column(s).expect("checked against ACCEPTED_COLUMNS")),
        })
        .collect();
    if !cols.contains(&Col::Time) {
        return Err(err(header_line, Problem::NoTimeColumn { found }));
    }
    let Some(unit) = SpeedUnit::PREFERENCE
        .into_iter()
        .find(|u| cols.contains(&Col::Speed(*u)))
    else {
        return Err(err(header_line, Problem::NoSpeedColumn { found }));
    };
    let has_phase = cols.contains(&Col::Phase);

    let mut time_s = Vec::new();
    let mut speed_mps = Vec::new();
    let mut phase = has_phase.then(Vec::new);
    let mut blank: Option<usize> = None;
    let mut last_line = header_line;
    // The other speed columns of a row, for the agreement check: (unit, value in its unit).
    let mut others: Vec<(SpeedUnit, f64)> = Vec::with_capacity(2);

    for (ln, line) in lines {
        if line.trim().is_empty() {
            blank.get_or_insert(ln);
            continue;
        }
        if let Some(b) = blank {
            return Err(err(b, Problem::BlankLine));
        }
        last_line = ln;
        let mut t = f64::NAN;
        let mut v = f64::NAN;
        let mut label = None;
        others.clear();
        let got = line.bytes().filter(|&b| b == b',').count() + 1;
        if got != cols.len() {
            let problem = Problem::Ragged {
                expected: cols.len(),
                got,
            };
            return Err(err(ln, problem));
        }
        for (&col, field) in cols.iter().zip(line.split(',')) {
            let field = field.trim();
            match col {
                Col::Time => t = number(TIME_COLUMN, field).map_err(|p| err(ln, p))?,
                Col::Speed(u) => {
                    let x = number(u.column(), field).map_err(|p| err(ln, p))?;
                    if x < 0.0 {
                        let problem = Problem::NegativeSpeed {
                            column: u.column(),
                            value: x,
                        };
                        return Err(err(ln, problem));
                    }
                    if u == unit {
                        v = x;
                    } else {
                        others.push((u, x));
                    }
                }
                Col::Phase => {
                    if field.is_empty() {
                        return Err(err(
                            ln,
                            Problem::Missing {
                                column: PHASE_COLUMN,
                            },
                        ));
                    }
                    label = Some(field.to_string());
                }
            }
        }
        if let Some(&previous) = time_s.last() {
            if t <= previous {
                return Err(err(ln, Problem::TimeNotIncreasing { value: t, previous }));
            }
        }
        let v_mps = unit.to_mps(v);
        for &(u, x) in &others {
            let other_kmh = u.to_mps(x) * 3.6;
            if (other_kmh - v_mps * 3.6).abs() > SPEED_AGREEMENT_KMH {
                let problem = Problem::SpeedsDisagree {
                    column: unit.column(),
                    value: v,
                    other: u.column(),
                    other_value: x,
                    other_kmh,
                };
                return Err(err(ln, problem));
            }
        }
        time_s.push(t);
        speed_mps.push(v_mps);
        if let (Some(p), Some(l)) = (phase.as_mut(), label) {
            p.push(l);
        }
    }
    match time_s.len() {
        0 => return Err(err(header_line, Problem::NoData)),
        1 => return Err(err(last_line, Problem::TooFewSamples)),
        _ => {}
    }
    normalise_zero(&mut speed_mps);
    Ok(Cycle {
        name,
        time_s,
        speed_mps,
        phase,
        source_unit: unit,
    })
}

/// A finite number, or why not.
fn number(column: &'static str, field: &str) -> Result<f64, Problem> {
    if field.is_empty() {
        return Err(Problem::Missing { column });
    }
    match field.parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        Ok(_) => Err(Problem::NotFinite {
            column,
            value: field.to_string(),
        }),
        Err(_) => Err(Problem::NotANumber {
            column,
            value: field.to_string(),
        }),
    }
}

/// Cycle and phase statistics (in their own module: the reader above knows nothing of them).
mod stats;
pub use stats::{CycleStats, PhaseStats, UDDS_BAGS};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slope_looks_forward_and_steps_to_the_next_speed() {
        let c = Cycle::new("s", vec![0.0, 1.0, 3.0], vec![0.0, 2.0, 1.0], None).unwrap();
        let mut hint = 0;
        let cases = [
            (-1.0, 0.0),
            (0.0, 2.0),
            (0.5, 2.0),
            (1.0, -0.5),
            (2.9, -0.5),
            (3.0, 0.0),
        ];
        for (t, want) in cases {
            assert_eq!(c.slope_at_near(t, &mut hint), want, "t = {t}");
        }
        // Backwards after the walk: the binary search.
        assert_eq!(c.slope_at_near(0.2, &mut hint), 2.0);
        // speed + slope * dt is the speed dt later inside an interval.
        let u = Cycle::builtin("udds").unwrap();
        let (mut h1, mut h2) = (0, 0);
        for k in 0..136_900 {
            let t = k as f64 * 0.01;
            let ahead = u.speed_at_near(t, &mut h1) + u.slope_at_near(t, &mut h2) * 0.01;
            assert!((ahead - u.speed_at(t + 0.01)).abs() < 1e-12, "t = {t}");
        }
    }

    #[test]
    fn speed_at_near_is_speed_at() {
        let c = Cycle::builtin("udds").unwrap();
        let mut hint = 0;
        // Forward with a 0.01 s step, then backwards jumps, then past both ends.
        let mut times: Vec<f64> = (0..137_000).map(|k| k as f64 * 0.01).collect();
        times.extend([500.5, 3.2, 1368.99, -1.0, 2000.0, 0.0, 700.25]);
        for t in times {
            assert_eq!(
                c.speed_at_near(t, &mut hint).to_bits(),
                c.speed_at(t).to_bits(),
                "t = {t}"
            );
        }
    }

    #[test]
    fn builtins_parse() {
        for c in Cycle::builtins() {
            assert!(c.len() > 700, "{}", c.name());
        }
        assert_eq!(
            Cycle::builtin("udds").unwrap().source_unit(),
            SpeedUnit::Kmh
        );
        assert!(Cycle::builtin("UDDS").is_ok());
        let e = Cycle::builtin("ftp75").unwrap_err();
        assert_eq!(
            e.to_string(),
            "no built-in cycle \"ftp75\" (built in: udds, hwfet, wltc_class2)"
        );
    }

    #[test]
    fn speed_at_interpolates_and_holds() {
        let c = Cycle::new("t", vec![0.0, 2.0, 3.0], vec![0.0, 4.0, 1.0], None).unwrap();
        assert_eq!(c.speed_at(-1.0), 0.0);
        assert_eq!(c.speed_at(1.0), 2.0);
        assert_eq!(c.speed_at(2.0), 4.0);
        assert_eq!(c.speed_at(2.5), 2.5);
        assert_eq!(c.speed_at(9.0), 1.0);
        assert!(c.speed_at(f64::NAN).is_nan());
    }

    #[test]
    fn new_checks_invariants() {
        let bad = |t: Vec<f64>, v: Vec<f64>| Cycle::new("x", t, v, None).unwrap_err().to_string();
        assert_eq!(
            bad(vec![0.0, 1.0, 1.0], vec![0.0; 3]),
            "cycle \"x\", sample 2: time_s is 1, not after the previous sample's 1 (time must strictly increase)"
        );
        assert_eq!(
            bad(vec![0.0, 1.0], vec![0.0, -1.0]),
            "cycle \"x\", sample 1: speed_mps is -1, a negative speed"
        );
        assert_eq!(
            bad(vec![0.0, f64::NAN], vec![0.0, 1.0]),
            "cycle \"x\", sample 1: time_s is \"NaN\", not a finite number"
        );
        assert_eq!(
            bad(vec![0.0], vec![0.0]),
            "cycle \"x\", sample 0: only one sample; a cycle needs at least two"
        );
        let e = Cycle::new("x", vec![0.0, 1.0], vec![0.0, 1.0], Some(vec!["a".into()]));
        assert_eq!(
            e.unwrap_err().to_string(),
            "cycle \"x\", sample 1: 1 phase labels for 2 samples"
        );
    }

    #[test]
    fn stats_of_a_small_cycle() {
        // 0 → 10 m/s in 5 s, hold 10 s, stop in 5 s, stand 5 s.
        let c = Cycle::new(
            "s",
            vec![0.0, 5.0, 15.0, 20.0, 25.0],
            vec![0.0, 10.0, 10.0, 0.0, 0.0],
            None,
        )
        .unwrap();
        let s = c.stats();
        assert_eq!(s.duration_s, 25.0);
        assert_eq!(s.distance_m, 25.0 + 100.0 + 25.0);
        assert_eq!(s.moving_time_s, 20.0);
        assert_eq!(s.idle_time_s, 5.0);
        assert_eq!(s.mean_moving_speed_mps, 150.0 / 20.0);
        assert_eq!(s.stops, 1);
        assert_eq!(s.max_accel_mps2, 2.0);
        assert_eq!(s.max_decel_mps2, 2.0);
        assert_eq!((s.max_speed_mps, s.max_speed_t_s), (10.0, 5.0));
        assert!(s.phases.is_empty());
        // RPA: ∫ v a⁺ dt = 10²/2 over the first 5 s, per metre driven.
        assert_eq!(s.rpa_mps2, 50.0 / 150.0);
        assert_eq!(s.idle_share_pct, 100.0 * 5.0 / 25.0);
        let still = Cycle::new("z", vec![0.0, 1.0], vec![0.0, 0.0], None).unwrap();
        let z = still.stats();
        assert_eq!(
            (z.rpa_mps2, z.mean_moving_speed_mps, z.idle_share_pct),
            (0.0, 0.0, 100.0)
        );
    }
}
