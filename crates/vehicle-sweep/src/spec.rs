//! The sweep spec: a small JSON file of parameter ranges × cycles × seeds, expanded into runs.
//!
//! ```json
//! {
//!   "step_s": 0.1,
//!   "cycles": ["udds", "hwfet"],
//!   "parameters": {
//!     "m":   {"linspace": [1300, 1700, 5]},
//!     "Cr":  [0.010, 0.013, 0.016, 0.019],
//!     "C_d": {"uniform": [0.28, 0.34]},
//!     "A_f": {"normal": [2.26, 0.05]},
//!     "theta": 0.0
//!   },
//!   "seeds": {"first": 1, "count": 5}
//! }
//! ```
//!
//! - `step_s`: the closed loop's communication step, s (default [`DEFAULT_STEP_S`]).
//! - `cycles`: built-in names (`udds`, `hwfet`, `wltc_class2`, `all`) or cycle files, as `verify
//!   --cycle` takes them; any other name is a file, and a relative one is relative to the
//!   spec's directory.
//! - `parameters`: any parameter of the FMU (and `theta`, a constant slope). A value is a number
//!   (fixed), a list (grid), `{"linspace": [from, to, n]}` (grid, `n` points, ends included),
//!   `{"uniform": [low, high]}` or `{"normal": [mean, sd]}` (Monte Carlo, one draw per seed).
//!   Unnamed parameters keep the FMU's defaults.
//! - `seeds`: a list of integers or `{"first": s, "count": n}`; required when a parameter is
//!   random, refused when none is (every seed would repeat the same runs).
//!
//! # Order and reproducibility
//! Runs are, outermost first: the grid's points (parameters in alphabetical order of their
//! names, the last varying fastest), the seeds, the cycles. A seed's draws come from SplitMix64
//! seeded with the seed, taken in alphabetical order of the random parameters: uniform
//! `low + (high − low) u` with `u = (next >> 11) · 2⁻⁵³`, normal `mean + sd √(−2 ln(1 − u₁))
//! cos(2π u₂)` (Box–Muller, one draw of two uniforms). The same seed gives the same vehicle on
//! every grid point (common random numbers), here and in `validation/sweep_dask.py`, which
//! implements the same expansion.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use serde_json::Value;
use thiserror::Error;
use timeseries_csv::Suggestions;

/// The closed loop's default step in a sweep, s: 10× `verify`'s, so that a sweep of hundreds of
/// runs stays quick; the EPA tolerance check does not need a finer grid.
pub const DEFAULT_STEP_S: f64 = 0.1;

/// Why a spec is not usable.
#[derive(Debug, Error)]
pub enum SpecError {
    /// Reading the file.
    #[error("{path}: {source}")]
    Io {
        /// The spec.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// Not JSON of the spec's shape (serde names the unknown key and the expected ones).
    #[error("{path}: {source}")]
    Json {
        /// The spec.
        path: PathBuf,
        /// Why.
        #[source]
        source: serde_json::Error,
    },
    /// A parameter's range is not one of the accepted forms, or is empty or not finite.
    #[error("parameter {name}: {why}")]
    BadRange {
        /// The parameter.
        name: String,
        /// What is wrong, and what would be right.
        why: String,
    },
    /// A bad `seeds` entry.
    #[error("seeds: {0}")]
    BadSeeds(String),
    /// `step_s` not a finite number > 0.
    #[error("step_s = {0}: the communication step must be a finite number > 0 (seconds)")]
    BadStep(f64),
    /// A `cycles` entry that is neither a built-in name nor a file.
    #[error(
        "cycles: \"{entry}\" is no built-in cycle (udds, hwfet, wltc_class2, all) and no file \
         ({path} does not exist){suggestions}"
    )]
    NoSuchCycle {
        /// The entry as written.
        entry: String,
        /// The file it would be, with the spec's directory.
        path: String,
        /// The built-in names close to it.
        suggestions: Suggestions,
    },
    /// `cycles` empty.
    #[error("cycles: name at least one cycle (udds, hwfet, wltc_class2, all, or a CSV file)")]
    NoCycles,
    /// A parameter the FMU does not have (or may not be set by the sweep).
    #[error("parameter {name}: the FMU has no such parameter{suggestions}; it has: {known}")]
    UnknownParameter {
        /// The name in the spec.
        name: String,
        /// The known names close to it.
        suggestions: Suggestions,
        /// The settable names.
        known: String,
    },
}

/// One parameter's range, as parsed.
#[derive(Clone, Debug, PartialEq)]
pub enum Range {
    /// Grid values (a fixed number is a grid of one).
    Values(Vec<f64>),
    /// Uniform on `[low, high)`.
    Uniform {
        /// Lower end.
        low: f64,
        /// Upper end.
        high: f64,
    },
    /// Normal.
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation (≥ 0).
        sd: f64,
    },
}

impl Range {
    /// A Monte Carlo range (drawn per seed)?
    pub fn is_random(&self) -> bool {
        !matches!(self, Range::Values(_))
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpec {
    #[serde(default)]
    step_s: Option<f64>,
    cycles: Vec<String>,
    #[serde(default)]
    parameters: BTreeMap<String, Value>,
    #[serde(default)]
    seeds: Option<Value>,
}

/// A parsed, checked spec.
#[derive(Clone, Debug, PartialEq)]
pub struct Spec {
    /// Communication step, s.
    pub step_s: f64,
    /// Cycle names or paths (relative paths already resolved against the spec's directory).
    pub cycles: Vec<String>,
    /// Parameters in alphabetical order with their ranges.
    pub parameters: Vec<(String, Range)>,
    /// Seeds (empty when no parameter is random).
    pub seeds: Vec<u64>,
}

/// One vehicle of the sweep: a grid point with one seed's draws.
#[derive(Clone, Debug, PartialEq)]
pub struct Vehicle {
    /// The seed of its draws, `None` for a pure grid.
    pub seed: Option<u64>,
    /// Every spec parameter's value, in [`Spec::parameters`] order.
    pub values: Vec<f64>,
}

impl Spec {
    /// Reads and checks a spec file.
    pub fn from_path(path: &Path) -> Result<Spec, SpecError> {
        let text = std::fs::read_to_string(path).map_err(|source| SpecError::Io {
            path: path.to_owned(),
            source,
        })?;
        let base = path.parent().unwrap_or(Path::new(""));
        let raw: Option<RawSpec> = serde_json::from_str(&text).ok();
        let spec = Spec::from_json(&text, base).map_err(|e| match e {
            SpecError::Json { source, .. } => SpecError::Json {
                path: path.to_owned(),
                source,
            },
            e => e,
        })?;
        // A cycle that is neither built in nor a file, said here with the name as written
        // (resolving the cycles would call it `--cycle "/the/spec/dir/uds"`).
        let raw_cycles = raw.map(|r| r.cycles).unwrap_or_default();
        let cycles = &spec.cycles;
        for (entry, path) in raw_cycles.iter().zip(cycles) {
            let lower = entry.to_ascii_lowercase();
            let builtin = lower == "all" || drive_cycles::BUILTIN_NAMES.contains(&lower.as_str());
            if !builtin && !Path::new(path).exists() {
                return Err(SpecError::NoSuchCycle {
                    entry: entry.clone(),
                    path: path.clone(),
                    suggestions: Suggestions::for_name(entry, drive_cycles::BUILTIN_NAMES),
                });
            }
        }
        Ok(spec)
    }

    /// Parses a spec; relative cycle files are taken relative to `base`.
    pub fn from_json(text: &str, base: &Path) -> Result<Spec, SpecError> {
        let raw: RawSpec = serde_json::from_str(text).map_err(|source| SpecError::Json {
            path: PathBuf::new(),
            source,
        })?;
        let step_s = raw.step_s.unwrap_or(DEFAULT_STEP_S);
        if !(step_s.is_finite() && step_s > 0.0) {
            return Err(SpecError::BadStep(step_s));
        }
        if raw.cycles.is_empty() {
            return Err(SpecError::NoCycles);
        }
        let cycles = raw
            .cycles
            .into_iter()
            .map(|c| {
                // Anything but a built-in name is a file (a `.csv`, EPA's `.txt`, ...).
                let lower = c.to_ascii_lowercase();
                let builtin =
                    lower == "all" || drive_cycles::BUILTIN_NAMES.contains(&lower.as_str());
                if !builtin && Path::new(&c).is_relative() {
                    base.join(&c).display().to_string()
                } else {
                    c
                }
            })
            .collect();
        let mut parameters = Vec::with_capacity(raw.parameters.len());
        for (name, v) in raw.parameters {
            let range = parse_range(&name, &v)?;
            parameters.push((name, range));
        }
        let any_random = parameters.iter().any(|(_, r)| r.is_random());
        let seeds = match (raw.seeds, any_random) {
            (None, false) => Vec::new(),
            (None, true) => {
                return Err(SpecError::BadSeeds(
                    "a parameter is random (uniform/normal): give \"seeds\", e.g. [1, 2, 3] or \
                     {\"first\": 1, \"count\": 10}"
                        .into(),
                ));
            }
            (Some(_), false) => {
                return Err(SpecError::BadSeeds(
                    "no parameter is random (uniform/normal), so every seed would repeat the \
                     same runs: drop \"seeds\""
                        .into(),
                ));
            }
            (Some(s), true) => parse_seeds(&s)?,
        };
        Ok(Spec {
            step_s,
            cycles,
            parameters,
            seeds,
        })
    }

    /// The vehicles in run order (grid points, then seeds), without the cycles.
    pub fn vehicles(&self) -> Vec<Vehicle> {
        let grid: Vec<(usize, &Vec<f64>)> = self
            .parameters
            .iter()
            .enumerate()
            .filter_map(|(i, (_, r))| match r {
                Range::Values(v) => Some((i, v)),
                _ => None,
            })
            .collect();
        let points: usize = grid.iter().map(|(_, v)| v.len()).product();
        let seeds: Vec<Option<u64>> = if self.seeds.is_empty() {
            vec![None]
        } else {
            self.seeds.iter().copied().map(Some).collect()
        };
        let mut out = Vec::with_capacity(points * seeds.len());
        for p in 0..points {
            // Mixed-radix digits of p, the last grid parameter fastest.
            let mut values = vec![f64::NAN; self.parameters.len()];
            let mut rest = p;
            for (i, v) in grid.iter().rev() {
                values[*i] = v[rest % v.len()];
                rest /= v.len();
            }
            for &seed in &seeds {
                let mut values = values.clone();
                if let Some(s) = seed {
                    let mut rng = SplitMix64(s);
                    for (i, (_, r)) in self.parameters.iter().enumerate() {
                        match *r {
                            Range::Values(_) => {}
                            Range::Uniform { low, high } => {
                                values[i] = low + (high - low) * rng.uniform();
                            }
                            Range::Normal { mean, sd } => {
                                let (u1, u2) = (rng.uniform(), rng.uniform());
                                let z = (-2.0 * (1.0 - u1).ln()).sqrt()
                                    * (2.0 * std::f64::consts::PI * u2).cos();
                                values[i] = mean + sd * z;
                            }
                        }
                    }
                }
                out.push(Vehicle { seed, values });
            }
        }
        out
    }

    /// Checks the parameter names against the names the sweep may set (`settable`), with a
    /// did-you-mean for a near miss.
    pub fn check_names(&self, settable: &[String]) -> Result<(), SpecError> {
        for (name, _) in &self.parameters {
            if !settable.contains(name) {
                return Err(SpecError::UnknownParameter {
                    name: name.clone(),
                    suggestions: Suggestions::for_name(name, settable.iter().map(String::as_str)),
                    known: settable.join(", "),
                });
            }
        }
        Ok(())
    }
}

/// SplitMix64 (Steele, Lea, Flood 2014): tiny, seedable with any integer, easy to write the
/// same in Python, statistically good enough for a Monte Carlo of a few thousand runs.
#[derive(Clone, Debug)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// The next 64 bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform on `[0, 1)` with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)
    }
}

fn number(name: &str, v: &Value, what: &str) -> Result<f64, SpecError> {
    match v.as_f64() {
        Some(x) if x.is_finite() => Ok(x),
        _ => Err(SpecError::BadRange {
            name: name.into(),
            why: format!("{what} must be a finite number, not {v}"),
        }),
    }
}

fn pair(name: &str, v: &Value, form: &str) -> Result<(f64, f64), SpecError> {
    match v.as_array().map(Vec::as_slice) {
        Some([a, b]) => Ok((number(name, a, form)?, number(name, b, form)?)),
        _ => Err(SpecError::BadRange {
            name: name.into(),
            why: format!("{{\"{form}\": ...}} takes two numbers, not {v}"),
        }),
    }
}

const FORMS: &str = "a number, a list of numbers, {\"linspace\": [from, to, n]}, \
                     {\"uniform\": [low, high]} or {\"normal\": [mean, sd]}";

fn parse_range(name: &str, v: &Value) -> Result<Range, SpecError> {
    let bad = |why: String| SpecError::BadRange {
        name: name.into(),
        why,
    };
    match v {
        Value::Number(_) => Ok(Range::Values(vec![number(name, v, "a value")?])),
        Value::Array(xs) => {
            if xs.is_empty() {
                return Err(bad("an empty list gives no runs".into()));
            }
            let xs = xs
                .iter()
                .map(|x| number(name, x, "each listed value"))
                .collect::<Result<_, _>>()?;
            Ok(Range::Values(xs))
        }
        Value::Object(m) if m.len() == 1 => {
            let (form, args) = m.iter().next().expect("one entry");
            match form.as_str() {
                "linspace" => {
                    let Some([a, b, n]) = args.as_array().map(Vec::as_slice) else {
                        return Err(bad(format!(
                            "{{\"linspace\": [from, to, n]}} takes three numbers, not {args}"
                        )));
                    };
                    let (a, b) = (number(name, a, "from")?, number(name, b, "to")?);
                    let n = n.as_u64().filter(|&n| n >= 1).ok_or_else(|| {
                        bad(format!("linspace: n = {n} must be a whole number >= 1"))
                    })? as usize;
                    let xs = if n == 1 {
                        vec![a]
                    } else {
                        (0..n)
                            .map(|i| {
                                if i == n - 1 {
                                    b
                                } else {
                                    a + (b - a) * (i as f64 / (n - 1) as f64)
                                }
                            })
                            .collect()
                    };
                    Ok(Range::Values(xs))
                }
                "uniform" => {
                    let (low, high) = pair(name, args, "uniform")?;
                    if low >= high {
                        return Err(bad(format!(
                            "uniform: low = {low} must be below high = {high}"
                        )));
                    }
                    Ok(Range::Uniform { low, high })
                }
                "normal" => {
                    let (mean, sd) = pair(name, args, "normal")?;
                    if sd < 0.0 {
                        return Err(bad(format!("normal: sd = {sd} must be >= 0")));
                    }
                    Ok(Range::Normal { mean, sd })
                }
                other => Err(bad(format!("unknown form \"{other}\"; use {FORMS}"))),
            }
        }
        _ => Err(bad(format!("{v} is not a range; use {FORMS}"))),
    }
}

fn parse_seeds(v: &Value) -> Result<Vec<u64>, SpecError> {
    let seed = |x: &Value| {
        x.as_u64().ok_or_else(|| {
            SpecError::BadSeeds(format!("{x} is not a whole number >= 0 (a 64-bit seed)"))
        })
    };
    match v {
        Value::Array(xs) if !xs.is_empty() => xs.iter().map(seed).collect(),
        Value::Object(m) if m.len() == 2 && m.contains_key("first") && m.contains_key("count") => {
            let first = seed(&m["first"])?;
            let count = seed(&m["count"])?;
            if count == 0 {
                return Err(SpecError::BadSeeds("count = 0 gives no runs".into()));
            }
            (0..count)
                .map(|i| {
                    first
                        .checked_add(i)
                        .ok_or_else(|| SpecError::BadSeeds("first + count overflows".into()))
                })
                .collect()
        }
        _ => Err(SpecError::BadSeeds(format!(
            "{v}: give a non-empty list of integers or {{\"first\": s, \"count\": n}}"
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(text: &str) -> Result<Spec, SpecError> {
        Spec::from_json(text, Path::new("/specs"))
    }

    #[test]
    fn grid_order_is_alphabetical_last_fastest() {
        let s = spec(r#"{"cycles": ["udds"], "parameters": {"m": [1, 2], "Cr": {"linspace": [0.01, 0.02, 3]}}}"#)
            .unwrap();
        assert_eq!(s.parameters[0].0, "Cr");
        assert_eq!(s.step_s, DEFAULT_STEP_S);
        let v: Vec<Vec<f64>> = s.vehicles().into_iter().map(|v| v.values).collect();
        assert_eq!(v.len(), 6);
        assert_eq!(v[0], [0.01, 1.0]);
        assert_eq!(v[1], [0.01, 2.0]);
        assert_eq!(v[2], [0.015, 1.0]);
        assert_eq!(v[5], [0.02, 2.0], "linspace ends exactly on `to`");
    }

    #[test]
    fn monte_carlo_is_reproducible_and_in_range() {
        let text = r#"{"cycles": ["hwfet"], "parameters": {"C_d": {"uniform": [0.28, 0.34]},
            "A_f": {"normal": [2.26, 0.05]}, "m": [1400, 1600]}, "seeds": {"first": 7, "count": 50}}"#;
        let a = spec(text).unwrap().vehicles();
        let b = spec(text).unwrap().vehicles();
        assert_eq!(a, b);
        assert_eq!(a.len(), 100);
        // Common random numbers: seed k draws the same C_d and A_f on both grid points.
        assert_eq!(a[0].values[..2], a[50].values[..2]);
        assert_eq!(a[0].seed, Some(7));
        assert!(a.iter().all(|v| (0.28..0.34).contains(&v.values[1])));
        let mean = a.iter().map(|v| v.values[0]).sum::<f64>() / 100.0;
        assert!((mean - 2.26).abs() < 0.03, "{mean}");
        assert_ne!(a[0].values, a[1].values);
    }

    #[test]
    fn splitmix_matches_the_published_sequence() {
        // SplitMix64 seeded with 0: the first outputs of Vigna's reference splitmix64.c.
        let mut r = SplitMix64(0);
        assert_eq!(r.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(r.next_u64(), 0x6E78_9E6A_A1B9_65F4);
        assert_eq!(r.next_u64(), 0x06C4_5D18_8009_454F);
    }

    #[test]
    fn bad_specs_say_what_is_wrong() {
        let e = |t: &str| spec(t).unwrap_err().to_string();
        assert!(e(r#"{"cycles": ["udds"], "parameters": {"m": []}}"#).contains("empty list"));
        assert!(
            e(r#"{"cycles": ["udds"], "parameters": {"m": {"uniform": [2, 1]}}, "seeds": [1]}"#)
                .contains("must be below")
        );
        assert!(
            e(r#"{"cycles": ["udds"], "parameters": {"m": {"linspace": [1, 2, 0]}}}"#)
                .contains(">= 1")
        );
        assert!(
            e(r#"{"cycles": ["udds"], "parameters": {"m": {"gauss": [1, 2]}}}"#)
                .contains("unknown form \"gauss\"")
        );
        assert!(
            e(r#"{"cycles": ["udds"], "parameters": {"m": {"normal": [1, 2]}}}"#)
                .contains("give \"seeds\"")
        );
        assert!(e(r#"{"cycles": ["udds"], "seeds": [1]}"#).contains("drop \"seeds\""));
        assert!(e(r#"{"cycles": []}"#).contains("at least one cycle"));
        assert!(e(r#"{"cycles": ["udds"], "step_s": -1}"#).contains("step_s = -1"));
        assert!(e(r#"{"cycle": ["udds"]}"#).contains("unknown field `cycle`"));
    }

    #[test]
    fn unknown_parameters_get_a_did_you_mean() {
        let s = spec(r#"{"cycles": ["udds"], "parameters": {"cr": 0.01, "Cd": 0.3}}"#).unwrap();
        let known: Vec<String> = ["C_d", "Cr", "m"].map(String::from).into();
        let e = s.check_names(&known).unwrap_err().to_string();
        assert!(
            e.contains("parameter Cd: the FMU has no such parameter; did you mean \"C_d\"?"),
            "{e}"
        );
    }

    #[test]
    fn relative_cycle_files_are_relative_to_the_spec() {
        let s = spec(r#"{"cycles": ["udds", "my/cycle.csv", "/abs.csv"]}"#).unwrap();
        assert_eq!(s.cycles, ["udds", "/specs/my/cycle.csv", "/abs.csv"]);
    }
}
