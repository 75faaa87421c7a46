//! Drive cycles: reading and statistics.
//!
//! A [`Cycle`] is a speed schedule sampled at strictly increasing times. Everything here reads it
//! as its **linear interpolant**: between two samples the speed changes linearly, so on each
//! interval the acceleration is constant (the interval's slope) and the distance is the trapezoid.
//! That is the reading the paper's Simulink model makes of a drive-cycle table, and the one under
//! which [`crate::demand`] computes exact force peaks.
//!
//! # File format
//! A CSV file with a header line and one sample per line, read by [`timeseries_csv`] (the
//! workspace's one CSV reader; its column convention is this one):
//!
//! - `time` or `time_s` (required, one of them): time in s, finite and strictly increasing.
//! - one or more speed columns whose name says the unit: `speed_kmh`, `speed_mps`, `speed_mph`.
//!   If several are present the cycle is read from the first of **kmh, mps, mph** (in that order
//!   of preference): the EPA schedules in `cycles/` carry `speed_mph` (the regulation's value) and
//!   `speed_kmh` (= mph × 1.609344 to 7 decimals) and the two agree, so either reading gives the
//!   same cycle; km/h is preferred because it is the unit the statistics are published in. The
//!   other speed columns are still checked: each value must be a number ≥ 0 and agree with the
//!   preferred column within [`SPEED_AGREEMENT_KMH`], so a file whose columns contradict each
//!   other (swapped, or mislabelled) is refused rather than silently read one way.
//! - `phase` (optional): a non-empty label per sample, e.g. WLTC's `low`, `medium`, ...
//! - at most one grade column (optional), which makes the cycle carry a [`Road`]: `grade_pct`
//!   (rise over run, %), `grade` (rise over run, a fraction) or `elevation_m` (m). It is sampled
//!   at the cycle's times and so defines the road as a function of the cycle's distance (the
//!   trapezoid of the speed): the grade at sample `i` holds from the distance of sample `i` to
//!   that of sample `i + 1`; an elevation profile is linear between the samples' distances, so
//!   its segment from `i` to `i + 1` has `sin θ = Δelevation / Δdistance`.
//!
//! Names are read in any case, and a unit may be written in the header instead of the name:
//! `Speed [km/h]`, `speed (mph)`, `Time (s)`, `Grade (%)`, `Elevation [m]`, and EPA's `Test Time,
//! secs` and `Target, mph` (km/h may be written `kmh` or `kph`). A speed, time or elevation
//! column without a unit (`speed`, `Target`) is refused, saying what to write.
//!
//! Fields are separated by commas, tabs or semicolons (the text says which:
//! [`timeseries_csv::sniff_delimiter`]); with tabs or semicolons a decimal comma (`1,5`) reads as
//! a decimal point. A first line that is one field and not a column, followed by a header, is a
//! title line ([`Cycle::title`]): EPA publishes its schedules as text, a title line then `Test
//! Time, secs<TAB>Target, mph`, and such a file reads as it is.
//!
//! Any other column is refused, naming the accepted ones and the closest (a typo such as
//! `speed_kmhh` must not make a file read wrongly); a header of one field that holds the columns
//! separated by spaces or `|` is refused saying so. [`Reading::Run`] reads a recorded run
//! instead (`run-fmu`'s output): `v` in m/s too, and other columns ignored. Quoted fields,
//! whitespace around fields, a UTF-8
//! byte-order mark, CRLF line ends and blank lines before the header or after the last row are
//! accepted; a blank line between rows is refused.
//!
//! Every refusal is a [`CycleError`] whose message names the file, the line and the problem, e.g.
//! `cycles/x.csv:17: speed_kmh is "abc", not a number`.

use std::path::Path;

use thiserror::Error;
use timeseries_csv::{ParseError, ReadError, Table};
pub use timeseries_csv::{Problem as TableProblem, SpeedUnit, TIME_COLUMNS};

/// The time column's name in the messages about a [`Cycle::new`] sample.
pub const TIME_COLUMN: &str = "time_s";
/// The optional phase column's name.
pub const PHASE_COLUMN: &str = "phase";
/// Every column a cycle file may have: [`TIME_COLUMNS`], the speed columns of [`SpeedUnit`] and
/// [`PHASE_COLUMN`].
pub const ACCEPTED_COLUMNS: [&str; 9] = [
    TIME_COLUMNS[0],
    TIME_COLUMNS[1],
    "speed_kmh",
    "speed_mps",
    "speed_mph",
    PHASE_COLUMN,
    GRADE_COLUMNS[0],
    GRADE_COLUMNS[1],
    GRADE_COLUMNS[2],
];
/// The grade columns, at most one per file: `grade_pct` (%), `grade` (fraction), `elevation_m`.
pub const GRADE_COLUMNS: [&str; 3] = ["grade_pct", "grade", "elevation_m"];
/// How far (km/h) the speed columns of one file may disagree. A schedule printed in mph to 0.1
/// and converted to km/h rounded to 0.1 differs by at most 0.05 + 0.08 = 0.13 km/h; any real
/// contradiction (mph labelled km/h, swapped columns) is far larger at any speed above 1 km/h.
pub const SPEED_AGREEMENT_KMH: f64 = 0.2;
/// The names [`Cycle::builtin`] knows.
pub const BUILTIN_NAMES: [&str; 3] = ["udds", "hwfet", "wltc_class2"];

const UDDS_CSV: &str = include_str!("../../../cycles/udds.csv");
const HWFET_CSV: &str = include_str!("../../../cycles/hwfet.csv");
const WLTC_CLASS2_CSV: &str = include_str!("../../../cycles/wltc_class2.csv");

/// Why a cycle was refused. Wrapped in a [`CycleError`] that says where.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum Problem {
    /// What the CSV reader refused: the file's syntax, its header, a field that is not a number.
    #[error(transparent)]
    Table(#[from] TableProblem),
    /// A header but no sample.
    #[error("the header is not followed by any data row")]
    NoData,
    /// One sample: no interval, no duration.
    #[error("only one sample; a cycle needs at least two")]
    TooFewSamples,
    /// No speed column.
    #[error(
        "no speed column (columns found: {}; accepted speed columns: speed_kmh, speed_mps, speed_mph)",
        .found.join(", ")
    )]
    NoSpeedColumn {
        /// The whole header.
        found: Vec<String>,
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
    /// Two grade columns: which one defines the road would be a guess.
    #[error(
        "two grade columns, {0} and {1}: give the road one way (grade_pct, grade or elevation_m)"
    )]
    TwoGradeColumns(String, String),
    /// The elevation changes while the cycle stands still (no distance for the climb).
    #[error("elevation_m changes from {from} to {to} m while the cycle stands still")]
    ElevationWhileStanding {
        /// The previous sample's elevation, m.
        from: f64,
        /// This sample's elevation, m.
        to: f64,
    },
    /// A column whose name says what it is but not in which unit (`speed`, `Target`).
    #[error(
        "column \"{column}\" gives no unit: write it in the name ({examples}), or in the header \
         as `{column} [{unit}]`"
    )]
    NoUnit {
        /// The column, as written.
        column: String,
        /// The accepted names, e.g. `speed_kmh, speed_mph, speed_mps`.
        examples: &'static str,
        /// A unit to show in the example.
        unit: &'static str,
    },
    /// A column whose unit is not one the reader converts.
    #[error("column \"{column}\": unit \"{unit}\" is not one of {accepted}")]
    BadUnit {
        /// The column, as written.
        column: String,
        /// The unit, as written.
        unit: String,
        /// The units accepted for it.
        accepted: &'static str,
    },
    /// A header of one field that holds the columns with another separator.
    #[error(
        "the header is one field, \"{header}\": its columns seem to be separated by {separator}; \
         the reader takes commas, tabs or semicolons: replace the separator"
    )]
    Separator {
        /// The header line, as read.
        header: String,
        /// What separates the columns (`spaces`, `"|"`).
        separator: String,
    },
    /// A header that is not one, after a first line read as a title (EPA's text schedules have
    /// one).
    #[error("{problem} (line {title_line}, \"{title}\", was taken as a title line)")]
    AfterTitle {
        /// The title line.
        title: String,
        /// Its line.
        title_line: usize,
        /// What is wrong with the header after it.
        problem: Box<Problem>,
    },
    /// An elevation change steeper than vertical over the distance between two samples.
    #[error("elevation_m rises {rise} m over {run} m of road: steeper than vertical")]
    ElevationTooSteep {
        /// The rise, m.
        rise: f64,
        /// The distance, m.
        run: f64,
    },
}

/// A cycle that could not be read or built.
#[derive(Debug, Error)]
pub enum CycleError {
    /// The file could not be read.
    #[error(transparent)]
    Io(#[from] ReadError),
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
    road: Option<Road>,
    /// A title line above the header (EPA's text schedules), if the file had one.
    title: Option<String>,
}

/// The road along the route, indexed by distance: the slope `theta_rad[i]` holds from
/// `start_m[i]` to `start_m[i + 1]` (the last one to the end and beyond, the first one before the
/// start too). A cycle's road has one segment per sample, starting at the sample's distance.
#[derive(Clone, Debug, PartialEq)]
pub struct Road {
    start_m: Vec<f64>,
    theta_rad: Vec<f64>,
}

impl Road {
    /// The road with slope `theta_rad[i]` from `start_m[i]` on; `start_m` non-decreasing (a
    /// zero-length segment never applies), both of one length >= 1, every slope within ±π/2.
    pub fn new(start_m: Vec<f64>, theta_rad: Vec<f64>) -> Road {
        assert!(!start_m.is_empty() && start_m.len() == theta_rad.len());
        assert!(start_m.windows(2).all(|w| w[0] <= w[1]));
        assert!(
            theta_rad
                .iter()
                .all(|t| t.abs() < std::f64::consts::FRAC_PI_2)
        );
        Road { start_m, theta_rad }
    }

    /// Where each segment starts, m.
    pub fn start_m(&self) -> &[f64] {
        &self.start_m
    }

    /// Each segment's slope, rad, positive uphill.
    pub fn theta_rad(&self) -> &[f64] {
        &self.theta_rad
    }

    /// The slope at distance `x` along the road: that of the last segment starting at or before
    /// `x` (the first segment's before the start).
    pub fn theta_at(&self, x: f64) -> f64 {
        let i = self.start_m.partition_point(|&s| s <= x);
        self.theta_rad[i.saturating_sub(1)]
    }

    /// The steepest climb and descent, rad: `(min, max)` of the slopes.
    pub fn extremes(&self) -> (f64, f64) {
        self.theta_rad
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &t| {
                (lo.min(t), hi.max(t))
            })
    }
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
            let column = if speed_mps.len() < n {
                "speed_mps"
            } else {
                TIME_COLUMN
            };
            return Err(invalid(index, missing(column)));
        }
        if n == 0 {
            return Err(invalid(0, Problem::NoData));
        }
        if n == 1 {
            return Err(invalid(0, Problem::TooFewSamples));
        }
        for (i, (&t, &v)) in time_s.iter().zip(&speed_mps).enumerate() {
            if !t.is_finite() {
                return Err(invalid(i, not_finite(TIME_COLUMN, t)));
            }
            if i > 0 && t <= time_s[i - 1] {
                let previous = time_s[i - 1];
                return Err(invalid(
                    i,
                    Problem::TimeNotIncreasing { value: t, previous },
                ));
            }
            if !v.is_finite() {
                return Err(invalid(i, not_finite("speed_mps", v)));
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
                return Err(invalid(i, missing(PHASE_COLUMN)));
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
            road: None,
            title: None,
        })
    }

    /// A schedule written by hand, each sample's `(time s, speed m/s)` together: [`Cycle::new`]
    /// without phases. Panics where `Cycle::new` refuses the points.
    pub fn from_points(name: impl Into<String>, points: &[(f64, f64)]) -> Cycle {
        let (time_s, speed_mps) = points.iter().copied().unzip();
        Cycle::new(name, time_s, speed_mps, None).unwrap_or_else(|e| panic!("{e}"))
    }

    /// The same cycle on a graded road given per sample as slopes, rad (one per sample: the
    /// slope from that sample's distance to the next one's). Panics on a wrong length or a slope
    /// not within ±π/2.
    pub fn with_slopes(mut self, theta_rad: Vec<f64>) -> Cycle {
        assert_eq!(theta_rad.len(), self.len(), "one slope per sample");
        self.road = Some(Road::new(self.sample_distances_m(), theta_rad));
        self
    }

    /// The same cycle with a constant slope `theta` (rad) added to its road's: a constant slope
    /// set on a graded cycle tilts the whole road by it. A cycle without a road is returned as
    /// it is (the constant slope is its road, and the caller applies it). Refused, with the
    /// segment's slope it would give, when a segment would reach ±π/2.
    pub fn with_added_slope(&self, theta: f64) -> Result<Cycle, f64> {
        let Some(road) = &self.road else {
            return Ok(self.clone());
        };
        let theta_rad: Vec<f64> = road.theta_rad.iter().map(|t| t + theta).collect();
        if let Some(&bad) = theta_rad
            .iter()
            .find(|t| t.is_nan() || t.abs() >= std::f64::consts::FRAC_PI_2)
        {
            return Err(bad);
        }
        let mut out = self.clone();
        out.road = Some(Road::new(road.start_m.clone(), theta_rad));
        Ok(out)
    }

    /// The road along the route, if the cycle carries a grade column.
    pub fn road(&self) -> Option<&Road> {
        self.road.as_ref()
    }

    /// The distance at each sample, m: the trapezoid of the speed, summed.
    pub fn sample_distances_m(&self) -> Vec<f64> {
        let mut s = 0.0;
        let mut out = Vec::with_capacity(self.len());
        out.push(0.0);
        for i in 1..self.len() {
            s += 0.5
                * (self.speed_mps[i - 1] + self.speed_mps[i])
                * (self.time_s[i] - self.time_s[i - 1]);
            out.push(s);
        }
        out
    }

    /// Reads a cycle file (see the [module documentation](self) for the format). The cycle is
    /// named after the file's stem (`cycles/udds.csv` → `udds`); errors name the path as given.
    pub fn from_csv_path(path: impl AsRef<Path>) -> Result<Cycle, CycleError> {
        Cycle::from_csv_path_reading(path, Reading::Cycle)
    }

    /// [`Cycle::from_csv_path`] with the columns `reading` accepts.
    pub fn from_csv_path_reading(
        path: impl AsRef<Path>,
        reading: Reading,
    ) -> Result<Cycle, CycleError> {
        let path = path.as_ref();
        let (file, text) = timeseries_csv::read_text(path)?;
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| file.clone());
        from_text(&file, &text, name, reading)
    }

    /// Reads a cycle from CSV text. `name` names the cycle and stands for the file in errors.
    pub fn from_csv_str(name: &str, text: &str) -> Result<Cycle, CycleError> {
        from_text(name, text, name.to_string(), Reading::Cycle)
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
        from_text(
            &format!("cycles/{canonical}.csv"),
            text,
            canonical.to_string(),
            Reading::Cycle,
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

    /// The title line above the header, if the file had one (EPA's text schedules do).
    pub fn title(&self) -> Option<&str> {
        self.title.as_deref()
    }

    /// True if `other` has the same schedule: the same sample times and speeds within 1e-9
    /// m/s (a schedule read from mph and the same one read from its km/h column differ in the
    /// last bits), whatever the names, phases and roads.
    pub fn same_schedule(&self, other: &Cycle) -> bool {
        self.time_s == other.time_s
            && self
                .speed_mps
                .iter()
                .zip(&other.speed_mps)
                .all(|(a, b)| (a - b).abs() <= 1e-9)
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

    /// Where the interpolant holds the speed: NaN for a NaN `t`, the first sample's up to it,
    /// the last sample's from it on; `None` strictly inside the span.
    #[inline]
    fn held_speed(&self, t: f64) -> Option<f64> {
        let (ts, vs) = (&self.time_s, &self.speed_mps);
        if t.is_nan() {
            return Some(f64::NAN);
        }
        if t <= ts[0] {
            return Some(vs[0]);
        }
        let last = ts.len() - 1;
        if t >= ts[last] {
            return Some(vs[last]);
        }
        None
    }

    /// The linear interpolant's speed at `t`, m/s; held at the first and last sample outside
    /// the cycle's time span (NaN for a NaN `t`).
    pub fn speed_at(&self, t: f64) -> f64 {
        if let Some(v) = self.held_speed(t) {
            return v;
        }
        let (ts, vs) = (&self.time_s, &self.speed_mps);
        // First index with ts[j] > t: 1 ..= last.
        let j = ts.partition_point(|&x| x <= t);
        lerp(ts, vs, j, t)
    }

    /// [`Cycle::speed_at`] for lookups that mostly move forward in time, as a closed loop's do:
    /// the search starts at `*hint` (the interval of the previous lookup) and walks, so each
    /// lookup costs O(1) instead of a binary search; a lookup before the hint falls back to the
    /// binary search. The value is the same, bit for bit.
    #[inline]
    pub fn speed_at_near(&self, t: f64, hint: &mut usize) -> f64 {
        let (ts, vs) = (&self.time_s, &self.speed_mps);
        // The common case, inlined: `t` inside the hint's interval, after the first sample
        // (where the speed is held) and before the last.
        let j = *hint;
        if j >= 1 && j < ts.len() && ts[j - 1] <= t && t < ts[j] && (j > 1 || ts[0] < t) {
            return lerp(ts, vs, j, t);
        }
        self.speed_at_walk(t, hint)
    }

    /// [`Cycle::speed_at_near`] when `t` left the hint's interval: walk or search.
    #[inline(never)]
    fn speed_at_walk(&self, t: f64, hint: &mut usize) -> f64 {
        if let Some(v) = self.held_speed(t) {
            return v;
        }
        let (ts, vs) = (&self.time_s, &self.speed_mps);
        let j = self.interval_near(t, hint);
        lerp(ts, vs, j, t)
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

/// The linear interpolant on the interval `ts[j - 1] <= t < ts[j]`: the one formula of
/// [`Cycle::speed_at`] and [`Cycle::speed_at_near`].
#[inline(always)]
fn lerp(ts: &[f64], vs: &[f64], j: usize, t: f64) -> f64 {
    let (t0, t1, v0, v1) = (ts[j - 1], ts[j], vs[j - 1], vs[j]);
    v0 + (v1 - v0) * ((t - t0) / (t1 - t0))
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
    /// One of [`GRADE_COLUMNS`], by index.
    Grade(usize),
    /// A column a [`Reading::Run`] does not read.
    Ignored,
}

impl From<ParseError> for CycleError {
    fn from(e: ParseError) -> CycleError {
        CycleError::Parse {
            file: e.file,
            line: e.line,
            problem: Problem::Table(e.problem),
        }
    }
}

fn missing(column: &str) -> Problem {
    Problem::Table(TableProblem::Missing {
        column: column.to_owned(),
    })
}

fn not_finite(column: &str, x: f64) -> Problem {
    Problem::Table(TableProblem::NotFinite {
        column: column.to_owned(),
        value: x.to_string(),
    })
}

/// Which columns a file may have.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reading {
    /// A drive cycle: [`ACCEPTED_COLUMNS`] (or the same with the unit in the header), nothing
    /// else.
    Cycle,
    /// A recorded run, such as `run-fmu`'s output: also `v` (m/s, the FMU's speed output), and
    /// any other column is ignored (a run records many variables).
    Run,
}

/// Reads a table's text as a cycle; a first line that is one field and no column, followed by
/// a header, is a title line (EPA's text schedules: `EPA Urban Dynamometer Driving Schedule`,
/// then `Test Time, secs<TAB>Target, mph`), kept as the cycle's [`Cycle::title`].
fn from_text(file: &str, text: &str, name: String, reading: Reading) -> Result<Cycle, CycleError> {
    let table = Table::parse(file, text)?;
    let first = match from_table(&table, name.clone(), reading) {
        Ok(c) => return Ok(c),
        Err(e) => e,
    };
    let header_problem = first.line() == Some(table.header_line());
    let title = match table.header() {
        [one] if header_problem && classify(one, reading).is_err() && !one.is_empty() => {
            one.clone()
        }
        _ => return Err(first),
    };
    // The title line blanked: blank lines before the header are skipped, and the line numbers
    // stay the file's.
    let at = table.header_line() - 1;
    let blanked: String = text
        .split_inclusive('\n')
        .enumerate()
        .map(|(i, l)| if i == at { "\n" } else { l })
        .collect();
    let Ok(second) = Table::parse(file, &blanked) else {
        return Err(first);
    };
    if second.header().len() < 2 {
        return Err(first);
    }
    match from_table(&second, name, reading) {
        Ok(mut c) => {
            c.title = Some(title);
            Ok(c)
        }
        Err(CycleError::Parse {
            file,
            line,
            problem,
        }) if line == second.header_line() => Err(CycleError::Parse {
            file,
            line,
            problem: Problem::AfterTitle {
                title,
                title_line: table.header_line(),
                problem: Box::new(problem),
            },
        }),
        Err(e) => Err(e),
    }
}

/// A column's name split into what it is and its unit, lower case: `Speed [km/h]`,
/// `speed (mph)`, `Target, mph`, `speed_kmh` → (`speed`, `km/h`...); no unit → `None`.
fn split_unit(name: &str) -> (String, Option<String>) {
    let lower = name.trim().to_lowercase();
    let squash = |s: &str| {
        s.split([' ', '_'])
            .filter(|w| !w.is_empty())
            .collect::<Vec<_>>()
            .join(" ")
    };
    for (open, close) in [('(', ')'), ('[', ']')] {
        if let (Some(stripped), Some(i)) = (lower.strip_suffix(close), lower.rfind(open)) {
            return (
                squash(&stripped[..i]),
                Some(stripped[i + 1..].trim().to_string()),
            );
        }
    }
    if let Some(i) = lower.rfind(',') {
        return (squash(&lower[..i]), Some(lower[i + 1..].trim().to_string()));
    }
    if let Some(i) = lower.rfind('_') {
        let unit = &lower[i + 1..];
        if unit_kind(unit).is_some() {
            return (squash(&lower[..i]), Some(unit.to_string()));
        }
    }
    (squash(&lower), None)
}

/// What a unit measures, with the speed unit for speeds: time (s), speed, percent, metres.
#[derive(Clone, Copy, Debug, PartialEq)]
enum UnitKind {
    Seconds,
    Speed(SpeedUnit),
    Percent,
    Metres,
}

fn unit_kind(unit: &str) -> Option<UnitKind> {
    let u: String = unit.chars().filter(|c| !matches!(c, ' ' | '.')).collect();
    Some(match u.as_str() {
        "s" | "sec" | "secs" | "second" | "seconds" => UnitKind::Seconds,
        "kmh" | "km/h" | "kph" | "km/hr" | "kmph" => UnitKind::Speed(SpeedUnit::Kmh),
        "mph" | "mi/h" | "mi/hr" => UnitKind::Speed(SpeedUnit::Mph),
        "mps" | "m/s" | "ms-1" | "ms^-1" => UnitKind::Speed(SpeedUnit::Mps),
        "pct" | "%" | "percent" => UnitKind::Percent,
        "m" => UnitKind::Metres,
        _ => return None,
    })
}

/// Why a header name is not a column of `reading`.
enum NotAColumn {
    /// Not a name the reader knows.
    Unknown,
    /// A known quantity with no unit, or one it does not convert.
    Unit(Problem),
}

/// The column a header name stands for: the names of [`ACCEPTED_COLUMNS`] in any case, or a
/// quantity with its unit written in the name (`Speed [km/h]`, `speed (mph)`, `Test Time,
/// secs`, `Target, mph`, `Grade (%)`, `Elevation [m]`).
fn classify(name: &str, reading: Reading) -> Result<Col, NotAColumn> {
    let (base, unit) = split_unit(name);
    let kind = unit.as_deref().map(unit_kind);
    let bad_unit = |accepted: &'static str| {
        NotAColumn::Unit(Problem::BadUnit {
            column: name.trim().to_string(),
            unit: unit.clone().unwrap_or_default(),
            accepted,
        })
    };
    let no_unit = |examples: &'static str, unit: &'static str| {
        NotAColumn::Unit(Problem::NoUnit {
            column: name.trim().to_string(),
            examples,
            unit,
        })
    };
    match base.as_str() {
        "time" | "test time" | "t" => match kind {
            None if base == "time" => Ok(Col::Time),
            Some(Some(UnitKind::Seconds)) => Ok(Col::Time),
            None => Err(no_unit("time_s", "s")),
            Some(_) => Err(bad_unit("s (seconds)")),
        },
        "speed" | "target" | "target speed" | "vehicle speed" | "velocity" | "v" => match kind {
            Some(Some(UnitKind::Speed(u))) => Ok(Col::Speed(u)),
            None if base == "v" && reading == Reading::Run => Ok(Col::Speed(SpeedUnit::Mps)),
            None => Err(no_unit("speed_kmh, speed_mph, speed_mps", "km/h")),
            Some(_) => Err(bad_unit("km/h, mph, m/s")),
        },
        "grade" => match kind {
            None => Ok(Col::Grade(1)),
            Some(Some(UnitKind::Percent)) => Ok(Col::Grade(0)),
            Some(_) => Err(bad_unit("% (grade_pct), or none for a fraction (grade)")),
        },
        "elevation" | "altitude" => match kind {
            Some(Some(UnitKind::Metres)) => Ok(Col::Grade(2)),
            None => Err(no_unit("elevation_m", "m")),
            Some(_) => Err(bad_unit("m")),
        },
        "phase" if kind.is_none() => Ok(Col::Phase),
        _ => Err(NotAColumn::Unknown),
    }
}

fn from_table(table: &Table, name: String, reading: Reading) -> Result<Cycle, CycleError> {
    let err = |line: usize, problem: Problem| CycleError::Parse {
        file: table.file().to_owned(),
        line,
        problem,
    };
    let header_line = table.header_line();
    let found = table.header();
    let mut cols: Vec<Col> = Vec::with_capacity(found.len());
    let mut unknown: Vec<(String, timeseries_csv::Suggestions)> = Vec::new();
    let mut unit_problem: Option<Problem> = None;
    for c in found {
        match classify(c, reading) {
            Ok(col) => cols.push(col),
            Err(_) if reading == Reading::Run => cols.push(Col::Ignored),
            Err(NotAColumn::Unit(p)) => {
                unit_problem.get_or_insert(p);
                cols.push(Col::Ignored);
            }
            Err(NotAColumn::Unknown) => {
                let hint = timeseries_csv::Suggestions::for_name(c, ACCEPTED_COLUMNS);
                unknown.push((c.clone(), hint));
                cols.push(Col::Ignored);
            }
        }
    }
    if let [one] = found {
        // One field that holds the columns with a separator the reader does not take.
        for (sep, what) in [(' ', "spaces"), ('|', "\"|\"")] {
            let parts: Vec<&str> = one.split(sep).filter(|p| !p.is_empty()).collect();
            if parts.len() >= 2 && parts.iter().all(|p| classify(p, reading).is_ok()) {
                let problem = Problem::Separator {
                    header: one.clone(),
                    separator: what.into(),
                };
                return Err(err(header_line, problem));
            }
        }
    }
    if !unknown.is_empty() {
        let problem = TableProblem::UnknownColumns {
            unknown,
            found: found.to_vec(),
            accepted: ACCEPTED_COLUMNS.iter().map(|s| s.to_string()).collect(),
        };
        return Err(err(header_line, problem.into()));
    }
    if let Some(p) = unit_problem {
        return Err(err(header_line, p));
    }
    for (i, c) in cols.iter().enumerate() {
        if *c != Col::Ignored && (cols[..i].contains(c) || found[..i].contains(&found[i])) {
            let problem = TableProblem::DuplicateColumn(found[i].clone());
            return Err(err(header_line, problem.into()));
        }
    }
    if !cols.contains(&Col::Time) {
        let problem = TableProblem::NoTimeColumn {
            found: found.to_vec(),
        };
        return Err(err(header_line, problem.into()));
    }
    let Some(unit) = SpeedUnit::PREFERENCE
        .into_iter()
        .find(|u| cols.contains(&Col::Speed(*u)))
    else {
        let found = found.to_vec();
        return Err(err(header_line, Problem::NoSpeedColumn { found }));
    };
    // A decimal comma (`1,5`) in a table separated by tabs or semicolons.
    let decimal_comma = table.delimiter() != b',';
    let real = |row: &timeseries_csv::Row, i: usize| -> Result<f64, Problem> {
        let column = found[i].as_str();
        match row.real(i, column) {
            Err(TableProblem::NotANumber { .. }) if decimal_comma && row.field(i).contains(',') => {
                let field = row.field(i).replacen(',', ".", 1);
                let alt = timeseries_csv::Row::parse_real(&field, column);
                alt.map_err(|_| TableProblem::NotANumber {
                    column: column.to_owned(),
                    value: row.field(i).to_owned(),
                })
                .map_err(Problem::from)
            }
            r => r.map_err(Problem::from),
        }
    };
    let has_phase = cols.contains(&Col::Phase);
    let grades: Vec<usize> = cols
        .iter()
        .filter_map(|c| match c {
            Col::Grade(g) => Some(*g),
            _ => None,
        })
        .collect();
    if let [a, b, ..] = grades[..] {
        let problem = Problem::TwoGradeColumns(GRADE_COLUMNS[a].into(), GRADE_COLUMNS[b].into());
        return Err(err(header_line, problem));
    }
    let grade_kind = grades.first().copied();
    let mut grade = Vec::new();
    let mut grade_lines = Vec::new();

    let mut time_s = Vec::new();
    let mut speed_mps = Vec::new();
    let mut phase = has_phase.then(Vec::new);
    // The other speed columns of a row, for the agreement check: (unit, value in its unit).
    let mut others: Vec<(SpeedUnit, f64)> = Vec::with_capacity(2);

    for row in table.rows() {
        let row = row?;
        let ln = row.line();
        let mut t = f64::NAN;
        let mut v = f64::NAN;
        let mut label = None;
        others.clear();
        for (i, &col) in cols.iter().enumerate() {
            match col {
                Col::Ignored => {}
                Col::Time => t = real(row, i).map_err(|p| err(ln, p))?,
                Col::Speed(u) => {
                    let x = real(row, i).map_err(|p| err(ln, p))?;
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
                    let field = row.field(i);
                    if field.is_empty() {
                        return Err(err(ln, missing(PHASE_COLUMN)));
                    }
                    label = Some(field.to_string());
                }
                Col::Grade(_) => {
                    let x = real(row, i).map_err(|p| err(ln, p))?;
                    grade.push(x);
                    grade_lines.push(ln);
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
        1 => return Err(err(table.last_line(), Problem::TooFewSamples)),
        _ => {}
    }
    normalise_zero(&mut speed_mps);
    let cycle = Cycle {
        name,
        time_s,
        speed_mps,
        phase,
        source_unit: unit,
        road: None,
        title: None,
    };
    let Some(kind) = grade_kind else {
        return Ok(cycle);
    };
    let theta = match GRADE_COLUMNS[kind] {
        "grade_pct" => grade.iter().map(|g| (g / 100.0).atan()).collect(),
        "grade" => grade.iter().map(|g| g.atan()).collect(),
        _ => elevation_slopes(&cycle.sample_distances_m(), &grade)
            .map_err(|(i, problem)| err(grade_lines[i], problem))?,
    };
    Ok(cycle.with_slopes(theta))
}

/// The slope of each segment of a piecewise-linear elevation profile over the distances `s`:
/// `asin(Δe / Δs)` from sample `i` to `i + 1`; a standing interval (`Δs = 0`) keeps the slope
/// before it (the first ones take the first moving segment's), and the last sample's segment
/// continues the last slope. Errors carry the sample index.
fn elevation_slopes(s: &[f64], e: &[f64]) -> Result<Vec<f64>, (usize, Problem)> {
    let n = s.len();
    let mut theta: Vec<Option<f64>> = vec![None; n];
    for i in 0..n - 1 {
        let (run, rise) = (s[i + 1] - s[i], e[i + 1] - e[i]);
        if run == 0.0 {
            if rise != 0.0 {
                let problem = Problem::ElevationWhileStanding {
                    from: e[i],
                    to: e[i + 1],
                };
                return Err((i + 1, problem));
            }
            continue;
        }
        if rise.abs() >= run {
            return Err((i + 1, Problem::ElevationTooSteep { rise, run }));
        }
        theta[i] = Some((rise / run).asin());
    }
    let first = theta.iter().flatten().next().copied().unwrap_or(0.0);
    let mut last = first;
    Ok(theta
        .into_iter()
        .map(|t| {
            last = t.unwrap_or(last);
            last
        })
        .collect())
}

/// Cycle and phase statistics (in their own module: the reader above knows nothing of them).
mod stats;
pub use stats::{CycleStats, PhaseStats, UDDS_BAGS};

#[cfg(test)]
mod tests {
    use super::*;

    /// The three grade columns, worked by hand: the road is indexed by the cycle's distance.
    #[test]
    fn grade_columns_define_the_road_by_distance() {
        // 0 -> 10 m/s in 2 s (10 m), 10 m/s for 2 s (20 m), stop in 2 s (10 m).
        let head = "time_s,speed_mps,";
        let rows = |col: &str, vals: [&str; 4]| {
            let t = ["0", "2", "4", "6"];
            let v = ["0", "10", "10", "0"];
            let mut text = format!("{head}{col}\n");
            for k in 0..4 {
                text += &format!("{},{},{}\n", t[k], v[k], vals[k]);
            }
            text
        };
        let c = Cycle::from_csv_str("p", &rows("grade_pct", ["0", "5", "-2", "0"])).unwrap();
        let r = c.road().unwrap();
        assert_eq!(r.start_m(), &[0.0, 10.0, 30.0, 40.0]);
        assert_eq!(r.theta_at(5.0), 0.0);
        assert_eq!(r.theta_at(10.0), 0.05f64.atan());
        assert_eq!(r.theta_at(29.9), 0.05f64.atan());
        assert_eq!(r.theta_at(30.0), (-0.02f64).atan());
        assert_eq!(r.theta_at(-3.0), 0.0);
        assert_eq!(r.theta_at(1e6), 0.0);
        let g = Cycle::from_csv_str("g", &rows("grade", ["0", "0.05", "-0.02", "0"])).unwrap();
        assert_eq!(g.road(), c.road());
        // Elevation: +0.5 m over the first 10 m, +1 m over the next 20 m, -0.4 m over 10 m.
        let e = Cycle::from_csv_str(
            "e",
            &rows("elevation_m", ["100", "100.5", "101.5", "101.1"]),
        )
        .unwrap();
        let r = e.road().unwrap();
        assert_eq!(r.theta_rad()[0], (0.5f64 / 10.0).asin());
        assert_eq!(r.theta_rad()[1], (1.0f64 / 20.0).asin());
        assert!((r.theta_rad()[2] - (-0.4f64 / 10.0).asin()).abs() < 1e-15);
        assert_eq!(
            r.theta_rad()[3],
            r.theta_rad()[2],
            "the last segment continues"
        );
        assert_eq!(e.road().unwrap().extremes().1, (0.05f64).asin());
        // Without a grade column, no road.
        assert!(Cycle::builtin("udds").unwrap().road().is_none());
        // A constant slope on top tilts every segment; a flat cycle stays as it is.
        let tilted = c.with_added_slope(0.01).unwrap();
        let r = tilted.road().unwrap();
        assert_eq!(r.theta_at(5.0), 0.01);
        assert_eq!(r.theta_at(10.0), 0.05f64.atan() + 0.01);
        assert_eq!(r.start_m(), c.road().unwrap().start_m());
        assert_eq!(c.with_added_slope(1.55), Err(0.05f64.atan() + 1.55));
        let udds = Cycle::builtin("udds").unwrap();
        assert_eq!(udds.with_added_slope(0.3).unwrap(), udds);
    }

    #[test]
    fn bad_grade_columns_are_refused_with_the_line() {
        let two = "time_s,speed_mps,grade,grade_pct\n0,0,0,0\n1,1,0,0\n";
        let e = Cycle::from_csv_str("two", two).unwrap_err();
        assert!(e.to_string().contains("two grade columns"), "{e}");
        let standing = "time_s,speed_mps,elevation_m\n0,0,10\n1,0,11\n2,1,11\n";
        let e = Cycle::from_csv_str("s", standing).unwrap_err();
        assert_eq!(e.line(), Some(3), "{e}");
        assert!(e.to_string().contains("stands still"), "{e}");
        let steep = "time_s,speed_mps,elevation_m\n0,1,0\n1,1,2\n";
        let e = Cycle::from_csv_str("v", steep).unwrap_err();
        assert!(e.to_string().contains("steeper than vertical"), "{e}");
        let nan = "time_s,speed_mps,grade_pct\n0,1,x\n1,1,0\n";
        assert!(Cycle::from_csv_str("n", nan).is_err());
    }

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

    /// Any hint, stale or out of range, at sample times, between them and at the ends: the
    /// value is speed_at's.
    #[test]
    fn speed_at_near_from_any_hint() {
        for c in Cycle::builtins() {
            let ts = c.time_s().to_vec();
            let mut times = vec![ts[0] - 1.0, f64::NAN, *ts.last().unwrap() + 1.0];
            for w in ts.windows(2) {
                times.extend([w[0], 0.5 * (w[0] + w[1]), w[1]]);
            }
            for start in [0, 1, 2, ts.len() / 2, ts.len() - 1, ts.len(), ts.len() + 7] {
                for &t in &times {
                    let mut hint = start;
                    assert_eq!(
                        c.speed_at_near(t, &mut hint).to_bits(),
                        c.speed_at(t).to_bits(),
                        "{} t = {t} from hint {start}",
                        c.name()
                    );
                }
            }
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
