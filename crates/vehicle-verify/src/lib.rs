//! `vehicle-body verify`: the paper's verification end to end, plus the closed loop it lacks.
//!
//! Per drive cycle:
//!
//! 1. **Demand** (the paper's Fig. 8 method, [`crate::demand`]): the force and power the cycle
//!    needs, exact over the cycle's interpolant, beside the paper's Table 2, checked against the
//!    measured limits.
//! 2. **Closed loop** ([`driver`]): a feedforward + PI driver drives `VehicleBody.fmu` through our
//!    loader ([`fmu_plant`]) at the communication step; the loop is rated as it runs
//!    ([`rating`], keeping only the rows the renderings read) for speed tracking
//!    (RMS and max error, the EPA ±2 mph / ±1 s tolerance, [`epa`]) and drive quality (SAE J2951,
//!    [`j2951`]), with the peak applied forces and how long each limit was binding.
//! 3. **Verdict** ([`verdict`]): a cycle fails when the closed loop leaves the EPA tolerance or
//!    the car cannot drive at all; a demand peak above a limit is a finding (where, by how much,
//!    how long the limit bound in closed loop), a failure only with `--strict`.
//!
//! The parameters are the FMU's (with `--set` applied and validated by the FMU, then read back),
//! so the demand model, the driver and the FMU use the same values. [`run`] computes one typed
//! result, [`Outcome`], first; [`report`] then renders it: the terminal table, and in the output
//! directory per cycle a CSV time series and a PNG ([`plot`]), `report.md`, and `summary.json`,
//! which is the [`Outcome`] serialized with serde (its JSON Schema: `summary.schema.json`).

pub mod demand;
pub mod driver;
pub mod envelope;
pub mod epa;
pub mod fmu_plant;
pub mod j2951;
pub mod numbers;
pub mod paper;
pub mod plot;
pub mod rating;
pub mod report;
pub mod verdict;

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Serialize, Serializer};
use thiserror::Error;

use demand::{DemandSample, DemandSummary, PaperRow};
use drive_cycles::{BUILTIN_NAMES, Cycle, CycleError, CycleStats};
use fmi2_loader::{self as loader, Fmu};
use vehicle_physics::{Limits, Params};

use driver::{Binding, Driver, DriverConfig, Trace};
use epa::EpaResult;
use fmu_plant::{FmuPlant, Resolved};
use j2951::{Ratings, RoadLoad};
use rating::{Keep, PlotSeries, Rater};
pub use rating::{binding_summary, rate_trace};
use verdict::{Finding, Judgement, Verdict};

/// The default communication step, s.
pub const DEFAULT_STEP_S: f64 = 0.01;

/// The most communication steps a closed loop takes over one cycle (1e8: about a minute): a
/// step that needs more (`--step 1e-9` on a 60 s cycle, 6e10 steps, hours) is refused at once,
/// saying the smallest step that would do, instead of running without a word.
pub const MAX_STEPS: f64 = 1e8;

/// The most rows a cycle's time-series CSV may get (1e7: about 1 GB of text and of trace kept
/// in memory): `--csv-step all` or a tiny `--csv-step` beyond it is refused at once.
pub const MAX_CSV_ROWS: f64 = 1e7;

/// The version of `summary.json`'s layout (`summary.schema.json`); raised on any change a reader
/// could notice (a key renamed, moved or removed; a new required key).
pub const SCHEMA_VERSION: u32 = 1;

/// Process exit status: every verdict passed.
pub const EXIT_PASS: u8 = 0;
/// Process exit status: a verdict failed.
pub const EXIT_FAIL: u8 = 1;
/// Process exit status: bad input or usage, or the FMU could not be built or loaded.
pub const EXIT_ERROR: u8 = 2;

/// Why the verification could not run (a failed verdict is not an error).
#[derive(Debug, Error)]
pub enum VerifyError {
    /// A cycle file could not be read.
    #[error(transparent)]
    Cycle(#[from] CycleError),
    /// `--cycle` names neither a built-in cycle nor a file.
    #[error(
        "--cycle {0:?}: no such built-in cycle (udds, hwfet, wltc_class2, all) and no such file{hint}",
        hint = cycle_hint(.0)
    )]
    NoSuchCycle(String),
    /// Two cycles with the same key.
    #[error("two cycles are named \"{0}\" (a file's stem names its cycle); rename one")]
    DuplicateCycle(String),
    /// The FMU could not be opened.
    #[error("{path}: {source}")]
    Open {
        /// The FMU.
        path: PathBuf,
        /// Why.
        #[source]
        source: loader::LoadError,
    },
    /// An FMU without VehicleBody's variables (`--fmu fmus/Driver.fmu`).
    #[error(
        "{path}: this is not a VehicleBody FMU (model {model:?}): it has no {missing}; verify \
         drives a body with VehicleBody's inputs, outputs and parameters"
    )]
    NotVehicleBody {
        /// The FMU.
        path: PathBuf,
        /// Its model name.
        model: String,
        /// The variables it lacks, the first few.
        missing: String,
    },
    /// An FMI call failed (e.g. the FMU refused a `--set` value; its log says why).
    #[error("the FMU refused: {0}")]
    Fmu(#[from] loader::Error),
    /// `--set` with a name the FMU does not have (with "did you mean"), or a value that does not
    /// parse as the variable's type.
    #[error(transparent)]
    Set(#[from] loader::SetError),
    /// `--set` of a variable the verification does not let the user set.
    #[error("--set {name}: cannot be set: {why}")]
    NotSettable {
        /// The variable.
        name: String,
        /// Why not.
        why: String,
    },
    /// A bad `--step`.
    #[error("--step {0}: the communication step must be a finite number > 0 (seconds)")]
    BadStep(f64),
    /// `--csv-step` finer than the communication step: there are no rows between communication
    /// points.
    #[error(
        "--csv-step {csv}: finer than the communication step {step} s, and the closed loop has \
         no rows between its communication points; use --csv-step all (every point) or a step \
         >= {step}"
    )]
    CsvStepBelowStep {
        /// `--csv-step`, s.
        csv: f64,
        /// `--step`, s.
        step: f64,
    },
    /// A communication step so small that a cycle would take more than [`MAX_STEPS`] steps, or
    /// a CSV of more than [`MAX_CSV_ROWS`] rows: the message says which, and what would do.
    #[error("{0}")]
    TooMuch(String),
    /// A constant `theta` that tilts a graded cycle's road to or past vertical.
    #[error(
        "--set theta={theta}: on {cycle}, which carries its own grade, a constant theta adds to \
         the road's slope, and one segment would have {sum} rad, not within ±pi/2"
    )]
    SlopeOutOfRange {
        /// The constant slope, rad.
        theta: f64,
        /// The cycle.
        cycle: String,
        /// The segment's slope it would give, rad.
        sum: f64,
    },
    /// Packaging failed and there is no FMU to fall back on.
    #[error(transparent)]
    Package(#[from] fmu_package::PackageError),
    /// Writing an output.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// Drawing a plot.
    #[error("{path}: cannot draw the plot: {message}")]
    Plot {
        /// The file.
        path: PathBuf,
        /// Why.
        message: String,
    },
}

/// `; did you mean "udds"?` for a near miss of a built-in name.
fn cycle_hint(name: &str) -> String {
    let names = BUILTIN_NAMES.iter().copied().chain(["all"]);
    timeseries_csv::Suggestions::for_name(name, names).to_string()
}

/// What to verify and where to write.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// `udds`, `hwfet`, `wltc_class2`, `all` or a CSV path, in order (duplicates dropped).
    pub cycles: Vec<String>,
    /// `--set NAME=VALUE`.
    pub sets: Vec<(String, String)>,
    /// Communication step, s.
    pub step: f64,
    /// Output directory.
    pub out: PathBuf,
    /// An FMU to use as is; `None`: `fmus/VehicleBody.fmu`, packaged if missing or stale.
    pub fmu: Option<PathBuf>,
    /// Any demand peak over a limit fails the cycle (the paper's open-loop reading).
    pub strict: bool,
    /// Rows of the time-series CSV.
    pub csv_step: CsvStep,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            cycles: vec!["all".into()],
            sets: Vec::new(),
            step: DEFAULT_STEP_S,
            out: PathBuf::from("out"),
            fmu: None,
            strict: false,
            csv_step: CsvStep::Samples,
        }
    }
}

/// Which rows of the closed loop's trace the CSV holds. The trace has one row per communication
/// step (76 501 for HWFET at 0.01 s); the cycle's own samples are what most readers want.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum CsvStep {
    /// The first communication point at or after each of the cycle's sample times.
    #[default]
    Samples,
    /// The first communication point at or after every multiple of this many seconds.
    Every(f64),
    /// Every communication point.
    All,
}

impl std::str::FromStr for CsvStep {
    type Err = String;

    /// `samples`, `all`, or a number of seconds > 0.
    fn from_str(s: &str) -> Result<CsvStep, String> {
        match s.trim().to_ascii_lowercase().as_str() {
            "samples" => Ok(CsvStep::Samples),
            "all" => Ok(CsvStep::All),
            t => match t.parse::<f64>() {
                Ok(h) if h.is_finite() && h > 0.0 => Ok(CsvStep::Every(h)),
                _ => Err(format!(
                    "{s:?} is not `samples`, `all` or a number of seconds > 0"
                )),
            },
        }
    }
}

impl Serialize for CsvStep {
    /// `"samples"`, `"all"` or the step in seconds.
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            CsvStep::Samples => s.serialize_str("samples"),
            CsvStep::All => s.serialize_str("all"),
            CsvStep::Every(h) => s.serialize_f64(*h),
        }
    }
}

/// Reads the cycles named by `specs` (see [`Options::cycles`]).
pub fn resolve_cycles(specs: &[String]) -> Result<Vec<Cycle>, VerifyError> {
    let mut out: Vec<Cycle> = Vec::new();
    let mut add = |c: Cycle, explicit: bool| -> Result<(), VerifyError> {
        if let Some(prev) = out.iter().find(|p| p.name() == c.name()) {
            if explicit && *prev != c {
                return Err(VerifyError::DuplicateCycle(c.name().to_string()));
            }
            return Ok(());
        }
        out.push(c);
        Ok(())
    };
    let specs: Vec<String> = if specs.is_empty() {
        vec!["all".into()]
    } else {
        specs.to_vec()
    };
    for s in &specs {
        let lower = s.to_ascii_lowercase();
        if lower == "all" {
            for c in Cycle::builtins() {
                add(c, false)?;
            }
        } else if BUILTIN_NAMES.contains(&lower.as_str()) {
            add(Cycle::builtin(&lower)?, false)?;
        } else if Path::new(s).exists() || s.ends_with(".csv") {
            add(Cycle::from_csv_path(s)?, true)?;
        } else {
            return Err(VerifyError::NoSuchCycle(s.clone()));
        }
    }
    Ok(out)
}

/// A stretch of consecutive steps in which one limit was binding.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BindingEpisode {
    /// Which limit.
    pub limit: Binding,
    /// Start of the first step, s.
    pub start_s: f64,
    /// End of the last step, s.
    pub end_s: f64,
    /// Largest request beyond the limit, N (positive).
    #[serde(rename = "max_excess_N")]
    pub max_excess_n: f64,
}

/// How long each limit was binding over the closed loop.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct BindingSummary {
    /// Time with the traction force limit binding, s.
    pub traction_s: f64,
    /// Time with the traction power limit binding, s.
    pub power_s: f64,
    /// Time with the brake force limit binding, s.
    pub brake_s: f64,
    /// The episodes, in time order.
    pub episodes: Vec<BindingEpisode>,
}

/// The closed loop's results for one cycle.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ClosedLoop {
    /// Communication step, s.
    pub step_s: f64,
    /// `fmi2DoStep` calls.
    pub steps: usize,
    /// RMS of `v − v_cycle` over the communication points, km/h.
    pub rms_error_kmh: f64,
    /// Largest `|v − v_cycle|`, km/h.
    pub max_error_kmh: f64,
    /// When, s.
    pub max_error_t_s: f64,
    /// The EPA tolerance check.
    pub epa: EpaResult,
    /// SAE J2951 ratings.
    pub j2951: Ratings,
    /// Largest applied traction force, N.
    #[serde(rename = "peak_traction_N")]
    pub peak_traction_n: f64,
    /// When, s.
    pub peak_traction_t_s: f64,
    /// Largest applied brake force, N.
    #[serde(rename = "peak_brake_N")]
    pub peak_brake_n: f64,
    /// When, s.
    pub peak_brake_t_s: f64,
    /// Largest traction power, W.
    #[serde(rename = "peak_power_W")]
    pub peak_power_w: f64,
    /// When, s.
    pub peak_power_t_s: f64,
    /// Limits binding.
    pub binding: BindingSummary,
    /// Distance the FMU drove, m.
    pub distance_m: f64,
    /// Distance of the cycle, m.
    pub cycle_distance_m: f64,
    /// Wall time of the closed loop, s (not reproducible; for the log).
    pub runtime_s: f64,
    /// The FMU's energy outputs at the cycle's end (`None` for an FMU without them).
    #[serde(skip)]
    pub energy: Option<Energy>,
}

/// Energy at the wheels over the cycle, from the FMU's `E_*` outputs (exact per step).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[allow(non_snake_case)]
pub struct Energy {
    /// Work of the traction force, kJ.
    pub traction_kJ: f64,
    /// Taken by the brakes, kJ.
    pub brake_kJ: f64,
    /// Taken by drag, kJ.
    pub aero_kJ: f64,
    /// Taken by rolling resistance, kJ.
    pub roll_kJ: f64,
    /// Work against the slope, kJ.
    pub slope_kJ: f64,
    /// Taken by the road-load term linear in speed (`F1 v`, the B of A + B v + C v²), kJ; 0
    /// for an FMU without an `E_F1` output.
    pub linear_kJ: f64,
    /// Traction energy per km driven, Wh/km.
    pub traction_Wh_per_km: f64,
    /// Braking energy per km driven, Wh/km.
    pub brake_Wh_per_km: f64,
    /// Braking energy over traction energy: the share a regenerative brake could recover.
    pub regen_share: f64,
    /// Drag's share of the traction work.
    pub aero_share: f64,
    /// Rolling resistance's share of the traction work.
    pub roll_share: f64,
    /// The slope's share of the traction work (negative downhill).
    pub slope_share: f64,
    /// The linear road-load term's share of the traction work.
    pub linear_share: f64,
    /// What is left as kinetic energy at the cycle's end, `traction − brake − aero − roll −
    /// slope − linear`, kJ (0 to rounding on a cycle that ends at rest).
    pub kinetic_kJ: f64,
}

impl Energy {
    /// The names of the FMU's energy outputs [`Energy::from_outputs`] takes, in its order;
    /// the last, `E_F1`, may be absent (an FMU without the linear road-load term: 0).
    pub const OUTPUTS: [&'static str; 6] = [
        "E_traction",
        "E_brake",
        "E_aero",
        "E_roll",
        "E_slope",
        "E_F1",
    ];

    /// The figures from the FMU's [`Energy::OUTPUTS`] (J) over `distance_m` driven. A ratio is
    /// NaN (`null` in JSON) when the car did not move.
    pub fn from_outputs(e: [f64; 6], distance_m: f64) -> Energy {
        let [traction, brake, aero, roll, slope, linear] = e;
        let km = distance_m / 1e3;
        let share = |x: f64| {
            if traction > 0.0 {
                x / traction
            } else {
                f64::NAN
            }
        };
        let per_km = |x: f64| if km > 0.0 { x / 3600.0 / km } else { f64::NAN };
        Energy {
            traction_kJ: traction / 1e3,
            brake_kJ: brake / 1e3,
            aero_kJ: aero / 1e3,
            roll_kJ: roll / 1e3,
            slope_kJ: slope / 1e3,
            linear_kJ: linear / 1e3,
            traction_Wh_per_km: per_km(traction),
            brake_Wh_per_km: per_km(brake),
            regen_share: share(brake),
            aero_share: share(aero),
            roll_share: share(roll),
            slope_share: share(slope),
            linear_share: share(linear),
            kinetic_kJ: (traction - brake - aero - roll - slope - linear) / 1e3,
        }
    }
}

/// What the closed loop did around one instant (the demand's traction peak).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PeakContext {
    /// The instant, s.
    pub t_s: f64,
    /// Binding episodes that overlap `[t − 2, t + 2]` s.
    pub episodes: Vec<BindingEpisode>,
    /// Largest `|v − v_cycle|` over `[t − 5, t + 5]` s, km/h.
    pub max_error_kmh: f64,
    /// Smallest EPA margin over `[t − 5, t + 5]` s, km/h (negative: outside).
    pub min_epa_margin_kmh: f64,
    /// Largest applied traction over `[t − 2, t + 2]` s, N.
    #[serde(rename = "applied_traction_N")]
    pub applied_traction_n: f64,
}

/// Table 2's row beside our exact peaks.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PaperComparison {
    /// The row.
    #[serde(flatten)]
    pub row: PaperRow,
    /// Our peak traction minus Table 2's, N.
    #[serde(rename = "traction_diff_N")]
    pub traction_diff_n: f64,
    /// Our peak brake minus Table 2's, N.
    #[serde(rename = "brake_diff_N")]
    pub brake_diff_n: f64,
}

/// The files written for one cycle, relative to the output directory.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CycleFiles {
    /// The time series.
    pub csv: String,
    /// The figure.
    pub png: String,
}

/// Everything about one cycle; `summary.json`'s `cycles.<key>` is its serialization.
#[derive(Clone, Debug, Serialize)]
pub struct CycleResult {
    /// Key in `summary.json`: the built-in name or the file's stem.
    #[serde(skip)]
    pub key: String,
    /// The cycle.
    #[serde(skip)]
    pub cycle: Cycle,
    /// Pass or fail, the findings and the reasons.
    #[serde(flatten)]
    pub judgement: Judgement,
    /// Its statistics.
    pub stats: CycleStats,
    /// Demand peaks, exact and at the samples.
    pub demand: DemandSummary,
    /// The demand at each cycle sample (for the plot).
    #[serde(skip)]
    pub demand_series: Vec<DemandSample>,
    /// Table 2's row, if the cycle is one of the paper's.
    pub paper_table2: Option<PaperComparison>,
    /// Closed-loop results.
    pub closed_loop: ClosedLoop,
    /// Energy at the wheels from the FMU's `E_*` outputs (absent for an FMU without them).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub energy: Option<Energy>,
    /// The closed loop around the demand's traction peak.
    pub at_demand_peak: PeakContext,
    /// The closed loop's rows that its renderings read (every row with `--csv-step all`; see
    /// [`verify_cycle`]).
    #[serde(skip)]
    pub trace: Trace,
    /// The plot's series of the closed loop, from every row.
    #[serde(skip)]
    pub plot: PlotSeries,
    /// The files written for it.
    pub files: CycleFiles,
}

impl CycleResult {
    /// True if the verdict is `pass`.
    pub fn pass(&self) -> bool {
        self.judgement.verdict == Verdict::Pass
    }

    /// Why it failed (empty on a pass).
    pub fn reasons(&self) -> &[String] {
        &self.judgement.reasons
    }

    /// Its findings.
    pub fn findings(&self) -> &[Finding] {
        &self.judgement.findings
    }
}

/// A parameter's value as JSON: a number, a bool or a string.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum ParamValue {
    /// Real.
    Real(f64),
    /// Integer or Enumeration.
    Integer(i32),
    /// Boolean.
    Boolean(bool),
    /// String.
    String(String),
}

impl From<&loader::Value> for ParamValue {
    fn from(v: &loader::Value) -> ParamValue {
        match v {
            loader::Value::Real(x) => ParamValue::Real(*x),
            loader::Value::Integer(x) => ParamValue::Integer(*x),
            loader::Value::Boolean(x) => ParamValue::Boolean(*x),
            loader::Value::String(x) => ParamValue::String(x.clone()),
        }
    }
}

/// The FMU verified.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FmuInfo {
    /// Its path.
    pub path: PathBuf,
    /// SHA-256 of the `.fmu` file, hex.
    pub sha256: String,
    /// The platform folders under `binaries/` it carries (`linux64`, `win64`, ...).
    pub platforms: Vec<String>,
    /// How it was obtained.
    pub packaging: String,
    /// Set when it lacks win64: Simulink on Windows cannot load it; the line says how to add it.
    pub warning: Option<String>,
}

/// The whole run: computed first, then rendered. `summary.json` is its serialization.
#[derive(Debug, Serialize)]
pub struct Outcome {
    /// [`SCHEMA_VERSION`].
    pub schema_version: u32,
    /// True if every cycle passed.
    pub pass: bool,
    /// `--strict` was given.
    pub strict: bool,
    /// The FMU used.
    pub fmu: FmuInfo,
    /// Every parameter and `theta` as the FMU holds them (read back after `--set`).
    pub parameters: BTreeMap<String, ParamValue>,
    /// The `--set` values, as accepted by the FMU.
    pub set: BTreeMap<String, ParamValue>,
    /// The limits judged against.
    pub limits: Limits,
    /// The model's road load, as J2951 terms.
    pub road_load: RoadLoad,
    /// The closed-loop driver's gains.
    pub driver: DriverConfig,
    /// Communication step, s.
    pub step_s: f64,
    /// The CSV's rows.
    pub csv_step: CsvStep,
    /// Per cycle, in order; in JSON an object keyed by [`CycleResult::key`].
    #[serde(serialize_with = "cycles_by_key")]
    pub cycles: Vec<CycleResult>,
    /// The figures of the report's notes on the paper.
    pub paper: paper::PaperNotes,
    /// Wall time of the computation, s (not reproducible).
    pub runtime_s: f64,
    /// Wall time of the closed loops alone, s.
    pub closed_loop_runtime_s: f64,
    /// The parameters, as used in the computation.
    #[serde(skip)]
    pub resolved: Resolved,
    /// Output directory.
    #[serde(skip)]
    pub out: PathBuf,
    /// What the run did that the user did not write: a value clipped, `v0` taken from a cycle
    /// that starts moving, a constant slope added to a graded cycle's, a title line read. The
    /// terminal prints them once, before the table.
    #[serde(skip)]
    pub notes: Vec<String>,
}

fn cycles_by_key<S: Serializer>(cycles: &[CycleResult], s: S) -> Result<S::Ok, S::Error> {
    s.collect_map(cycles.iter().map(|c| (&c.key, c)))
}

/// The model's road load as J2951 terms: `A = Cr m g cos θ + m g sin θ`, `B = 0`, `C = k`.
pub fn road_load(p: &Params, theta: f64) -> RoadLoad {
    vehicle_physics::RoadLoad::new(p, theta).coefficients()
}

/// The closed loop of one cycle through the FMU, with its whole trace.
pub fn closed_loop(
    fmu: &Fmu,
    resolved: &Resolved,
    cycle: &Cycle,
    step: f64,
) -> Result<(ClosedLoop, Trace), VerifyError> {
    let (cl, trace, _) = closed_loop_keeping(fmu, resolved, cycle, step, Keep::all(), false)?;
    Ok((cl, trace))
}

/// The closed loop of one cycle through the FMU, rated as it runs ([`Rater`]): the rows `keep`
/// names, and the plot's series if `plot`.
pub fn closed_loop_keeping(
    fmu: &Fmu,
    resolved: &Resolved,
    cycle: &Cycle,
    step: f64,
    keep: Keep,
    plot: bool,
) -> Result<(ClosedLoop, Trace, Option<PlotSeries>), VerifyError> {
    let sets = fmu_plant::sets_for_cycle(fmu.model_description(), &resolved.sets, cycle);
    let inst = fmu_plant::instantiate(fmu, cycle.name(), &sets, cycle.start_s(), cycle.end_s())?;
    let mut plant = FmuPlant::new(inst)?;
    let mut driver = Driver::new(
        DriverConfig::for_mass_and_step(resolved.params.m, step),
        resolved.params,
        resolved.theta,
        resolved.limits,
    );
    let mut rater = Rater::new(cycle, step, &resolved.params, resolved.theta, keep, plot);
    driver::run(&mut plant, &mut driver, cycle, step, &mut rater)?;
    let mut e = [0.0; 6];
    let mut have = true;
    for (i, (slot, n)) in e.iter_mut().zip(Energy::OUTPUTS).enumerate() {
        match plant.instance().get_real_by_name(n) {
            Ok(x) => *slot = x,
            // E_F1 (the last) is optional: without the term, nothing is taken by it.
            Err(_) if i == Energy::OUTPUTS.len() - 1 => *slot = 0.0,
            Err(_) => have = false,
        }
    }
    plant.instance().terminate()?;
    let (mut cl, trace, plot) = rater.finish();
    cl.energy = have.then(|| Energy::from_outputs(e, cl.distance_m));
    Ok((cl, trace, plot))
}

fn peak_context(cycle: &Cycle, tr: &Trace, cl: &ClosedLoop, t: f64) -> PeakContext {
    let episodes = cl
        .binding
        .episodes
        .iter()
        .filter(|e| e.end_s >= t - 2.0 && e.start_s <= t + 2.0)
        .copied()
        .collect();
    let (mut max_e, mut min_margin, mut applied) = (0.0_f64, f64::INFINITY, 0.0_f64);
    for i in 0..tr.len() {
        if (tr.t[i] - t).abs() <= 2.0 {
            applied = applied.max(tr.out[i].f_traction_applied);
        }
        if (tr.t[i] - t).abs() <= rating::PEAK_WINDOW_S {
            let v = tr.out[i].v;
            max_e = max_e.max((v - tr.v_cycle[i]).abs());
            let (lo, hi) = epa::band(cycle, tr.t[i], epa::Tolerance::default());
            min_margin = min_margin.min((v - lo).min(hi - v));
        }
    }
    PeakContext {
        t_s: t,
        episodes,
        max_error_kmh: max_e * 3.6,
        min_epa_margin_kmh: min_margin * 3.6,
        applied_traction_n: applied,
    }
}

/// Verifies one cycle: demand, closed loop, verdict (`strict`: a demand peak over a limit fails).
/// The closed loop is rated as it runs and keeps the rows its renderings read: the CSV's at
/// `csv_step`, those around the demand peak, the first of each binding stretch.
pub fn verify_cycle(
    fmu: &Fmu,
    resolved: &Resolved,
    cycle: &Cycle,
    step: f64,
    strict: bool,
    csv_step: CsvStep,
) -> Result<CycleResult, VerifyError> {
    let demand = demand::summarize(cycle, &resolved.params, resolved.theta);
    let keep = Keep::for_renderings(cycle, step, csv_step, demand.peak_traction_t_s);
    let started = Instant::now();
    let (mut cl, trace, plot) = closed_loop_keeping(fmu, resolved, cycle, step, keep, true)?;
    cl.runtime_s = started.elapsed().as_secs_f64();
    let at_demand_peak = peak_context(cycle, &trace, &cl, demand.peak_traction_t_s);
    let judgement = verdict::judge(&demand, &cl, &resolved.limits, strict);
    let paper_table2 = paper_row(cycle).map(|row| PaperComparison {
        row: *row,
        traction_diff_n: demand.peak_traction_n - row.max_traction_n,
        brake_diff_n: demand.peak_brake_n - row.max_brake_n,
    });
    let key = cycle.name().to_string();
    Ok(CycleResult {
        files: CycleFiles {
            csv: format!("{key}.csv"),
            png: format!("{key}.png"),
        },
        key,
        stats: cycle.stats(),
        demand_series: demand::series(cycle, &resolved.params, resolved.theta),
        paper_table2,
        judgement,
        demand,
        energy: cl.energy,
        closed_loop: cl,
        at_demand_peak,
        trace,
        plot: plot.unwrap_or_default(),
        cycle: cycle.clone(),
    })
}

/// Table 2's row for a cycle that is one of the paper's: matched by content (the schedule of a
/// built-in cycle on a level road), not by name, so a file named `udds.csv` that holds another
/// schedule is not compared with UDDS's row, and EPA's own `uddscol.txt` is.
pub fn paper_row(cycle: &Cycle) -> Option<&'static PaperRow> {
    if cycle.road().is_some() {
        return None;
    }
    Cycle::builtins()
        .iter()
        .find(|b| b.same_schedule(cycle))
        .and_then(|b| demand::paper_table2(b.name()))
}

/// Seconds with the decimals they need (`455`, `12.34`).
pub fn fmt_t(t: f64) -> String {
    if !t.is_finite() || t.abs() >= 1e9 {
        numbers::sig(t)
    } else if t == 0.0 {
        "0".into()
    } else {
        let d = if (t - t.round()).abs() < 1e-6 { 0 } else { 2 };
        let s = format!("{t:.d$}");
        // No `-0` or `-0.00` for a time that rounds to zero.
        if s.trim_start_matches('-')
            .chars()
            .all(|c| c == '0' || c == '.')
        {
            s.trim_start_matches('-').to_string()
        } else {
            s
        }
    }
}

/// The platform folders under the FMU's `binaries/` (sorted), from its extracted directory.
fn platforms(fmu: &Fmu) -> Vec<String> {
    let mut out: Vec<String> = std::fs::read_dir(fmu.directory().join("binaries"))
        .map(|dir| {
            dir.filter_map(|e| e.ok())
                .filter(|e| e.path().is_dir())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    out.sort();
    out
}

/// The warning for an FMU without win64, with what installs it (`None` when it has win64).
pub fn win64_warning(platforms: &[String]) -> Option<String> {
    if platforms.iter().any(|p| p == fmu_package::WIN64.folder) {
        return None;
    }
    let missing = fmu_package::missing_tools(fmu_package::WIN64);
    let install = if missing.is_empty() {
        String::new()
    } else {
        format!("install {}, then ", fmu_package::describe_missing(&missing))
    };
    Some(format!(
        "the FMU carries no win64 binary ({}): Simulink on Windows cannot load it; {install}run `cargo run --release -- package --platform linux64,win64`",
        if platforms.is_empty() {
            "no binaries".to_string()
        } else {
            platforms.join(", ")
        }
    ))
}

fn sha256_hex(path: &Path) -> Result<String, VerifyError> {
    use sha2::Digest;
    let bytes = std::fs::read(path).map_err(|source| VerifyError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(sha2::Sha256::digest(&bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect())
}

/// The VehicleBody FMU of this workspace ([`fmu_package::registry::VEHICLE_BODY`]).
pub fn vehicle_body_source() -> Result<fmu_package::FmuSource, fmu_package::PackageError> {
    Ok(fmu_package::registry::VEHICLE_BODY.source(fmu_package::workspace_root()?))
}

/// The files [`report::write_all`] wrote, with their sizes in bytes.
pub type Written = Vec<(PathBuf, u64)>;

/// Runs the whole verification: FMU, parameters, cycles; computes the [`Outcome`], then writes
/// its renderings ([`report::write_all`]), which read it and change nothing. Progress notes go
/// to `log`.
pub fn run(opts: &Options, log: &mut dyn Write) -> Result<(Outcome, Written), VerifyError> {
    let outcome = compute(opts, log)?;
    let written = report::write_all(&outcome)?;
    Ok((outcome, written))
}

/// The computation of [`run`], writing nothing.
pub fn compute(opts: &Options, log: &mut dyn Write) -> Result<Outcome, VerifyError> {
    let started = Instant::now();
    if !(opts.step.is_finite() && opts.step > 0.0) {
        return Err(VerifyError::BadStep(opts.step));
    }
    if let CsvStep::Every(h) = opts.csv_step {
        if h < opts.step {
            return Err(VerifyError::CsvStepBelowStep {
                csv: h,
                step: opts.step,
            });
        }
    }
    let cycles = resolve_cycles(&opts.cycles)?;
    check_steps(&cycles, opts.step)?;
    for c in &cycles {
        let duration = c.end_s() - c.start_s();
        let (csv, every) = match opts.csv_step {
            CsvStep::Samples => continue,
            CsvStep::All => ("all".to_string(), opts.step),
            CsvStep::Every(h) => (numbers::sig(h), h),
        };
        let rows = duration / every;
        if rows > MAX_CSV_ROWS {
            return Err(VerifyError::TooMuch(format!(
                "--csv-step {csv}: {} would get {} rows in its CSV, more than the {} it may \
                 have; choose --csv-step {} or more (or samples)",
                c.name(),
                numbers::sig(rows.ceil()),
                numbers::sig(MAX_CSV_ROWS),
                numbers::sig(duration / MAX_CSV_ROWS)
            )));
        }
    }
    let (fmu_path, packaging) = match &opts.fmu {
        Some(p) => (p.clone(), None),
        None => {
            let src = vehicle_body_source()?;
            let p = src.default_fmu_path()?;
            let status = fmu_package::ensure_fresh(&src, &p)?;
            (p, Some(status))
        }
    };
    if let Some(p @ fmu_package::Packaging::CargoUnavailable(_)) = &packaging {
        let _ = writeln!(log, "warning: {}", p.describe());
    }
    let fmu = Fmu::open(&fmu_path).map_err(|source| VerifyError::Open {
        path: fmu_path.clone(),
        source,
    })?;
    check_vehicle_body(&fmu, &fmu_path)?;
    let platforms = platforms(&fmu);
    let info = FmuInfo {
        sha256: sha256_hex(&fmu_path)?,
        packaging: match &packaging {
            None => "given with --fmu, used as is".into(),
            Some(p) => p.describe(),
        },
        warning: win64_warning(&platforms),
        platforms,
        path: fmu_path,
    };
    let resolved = fmu_plant::resolve(&fmu, &opts.sets)?;
    let mut notes: Vec<String> = resolved.clipped.iter().map(|c| c.to_string()).collect();
    let cycles = on_the_road(&cycles, resolved.theta)?;
    for c in &cycles {
        notes.extend(cycle_notes(fmu.model_description(), &resolved, c));
    }
    let mut results = Vec::with_capacity(cycles.len());
    for c in &cycles {
        results.push(verify_cycle(
            &fmu,
            &resolved,
            c,
            opts.step,
            opts.strict,
            opts.csv_step,
        )?);
    }
    let p = resolved.params;
    Ok(Outcome {
        schema_version: SCHEMA_VERSION,
        pass: results.iter().all(CycleResult::pass),
        strict: opts.strict,
        fmu: info,
        parameters: resolved
            .values
            .iter()
            .map(|(n, v)| (n.clone(), v.into()))
            .collect(),
        set: resolved
            .sets
            .iter()
            .map(|(n, v)| (n.clone(), v.into()))
            .collect(),
        limits: resolved.limits,
        road_load: road_load(&p, resolved.theta),
        driver: DriverConfig::for_mass_and_step(p.m, opts.step),
        step_s: opts.step,
        csv_step: opts.csv_step,
        closed_loop_runtime_s: results.iter().map(|r| r.closed_loop.runtime_s).sum(),
        cycles: results,
        paper: paper::notes(&p, resolved.theta, &resolved.limits),
        runtime_s: started.elapsed().as_secs_f64(),
        resolved,
        out: opts.out.clone(),
        notes,
    })
}

/// Refuses an FMU without the variables verify and sweep drive and read: VehicleBody's
/// parameters, limits, inputs and outputs.
pub fn check_vehicle_body(fmu: &Fmu, path: &Path) -> Result<(), VerifyError> {
    let md = fmu.model_description();
    let needed = Params::NAMES
        .iter()
        .copied()
        .chain([
            "F_traction_max",
            "F_brake_max",
            "P_traction_max",
            "F_traction",
            "F_brake",
        ])
        .chain(["theta", "x"])
        .chain(driver::PlantOutputs::NAMES);
    let mut missing: Vec<&str> = needed.filter(|n| md.variable(n).is_none()).collect();
    missing.dedup();
    let mut seen = std::collections::HashSet::new();
    missing.retain(|n| seen.insert(*n));
    if missing.is_empty() {
        return Ok(());
    }
    let mut list = missing
        .iter()
        .take(4)
        .copied()
        .collect::<Vec<_>>()
        .join(", ");
    if missing.len() > 4 {
        list += &format!(" and {} more", missing.len() - 4);
    }
    Err(VerifyError::NotVehicleBody {
        path: path.to_path_buf(),
        model: md.model_name.clone(),
        missing: list,
    })
}

/// Refuses a communication step with which a cycle would take more than [`MAX_STEPS`] steps.
pub fn check_steps(cycles: &[Cycle], step: f64) -> Result<(), VerifyError> {
    for c in cycles {
        let duration = c.end_s() - c.start_s();
        let steps = duration / step;
        if steps > MAX_STEPS {
            return Err(VerifyError::TooMuch(format!(
                "step {} s: {} ({} s) would take {} communication steps, more than the {} a run \
                 may take; choose a step of at least {} s",
                numbers::sig(step),
                c.name(),
                numbers::sig(duration),
                numbers::sig(steps.ceil()),
                numbers::sig(MAX_STEPS),
                numbers::sig(duration / MAX_STEPS)
            )));
        }
    }
    Ok(())
}

/// The cycles with a constant slope `theta` added to the road of each graded one
/// ([`Cycle::with_added_slope`]); a flat cycle runs on the constant slope itself. Refused when
/// a graded road would reach ±π/2.
pub fn on_the_road(cycles: &[Cycle], theta: f64) -> Result<Vec<Cycle>, VerifyError> {
    cycles
        .iter()
        .map(|c| {
            c.with_added_slope(theta)
                .map_err(|sum| VerifyError::SlopeOutOfRange {
                    theta,
                    cycle: c.name().to_string(),
                    sum,
                })
        })
        .collect()
}

/// What a run of `cycle` does that the user did not write: `v0` from a cycle that starts
/// moving, a constant slope added to its grade, the title line it was read under.
pub fn cycle_notes(
    md: &fmi2_loader::ModelDescription,
    resolved: &Resolved,
    cycle: &Cycle,
) -> Vec<String> {
    let mut notes = Vec::new();
    if let Some(title) = cycle.title() {
        notes.push(format!(
            "{}: read under its title line \"{title}\", speeds in {}",
            cycle.name(),
            cycle.source_unit().column().trim_start_matches("speed_")
        ));
    }
    if let Some(v) = fmu_plant::v0_from_cycle(md, &resolved.sets, cycle) {
        notes.push(format!(
            "{}: the cycle starts moving at {} km/h, so the car starts there: v0 = {} m/s from \
             the cycle (--set v0=... to choose)",
            cycle.name(),
            numbers::sig(v * 3.6),
            numbers::sig(v)
        ));
    }
    if let (Some(road), true) = (cycle.road(), resolved.theta != 0.0) {
        let (lo, hi) = road.extremes();
        notes.push(format!(
            "{}: theta = {} rad adds to the cycle's own grade: the road's slope is now {} to {} rad",
            cycle.name(),
            numbers::sig(resolved.theta),
            numbers::sig(lo),
            numbers::sig(hi)
        ));
    }
    notes
}
