//! `vehicle-body verify`: the paper's verification end to end, plus the closed loop it lacks.
//!
//! Per drive cycle:
//!
//! 1. **Demand** (the paper's Fig. 8 method, [`crate::demand`]): the force and power the cycle
//!    needs, exact over the cycle's interpolant, beside the paper's Table 2, checked against the
//!    measured limits.
//! 2. **Closed loop** ([`driver`]): a feedforward + PI driver drives `VehicleBody.fmu` through our
//!    loader ([`fmu_plant`]) at the communication step; the trace is rated for speed tracking
//!    (RMS and max error, the EPA ±2 mph / ±1 s tolerance, [`epa`]) and drive quality (SAE J2951,
//!    [`j2951`]), with the peak applied forces and how long each limit was binding.
//! 3. **Verdict**: fail if a demand peak exceeds its limit (traction, brake, power) or the closed
//!    loop leaves the EPA tolerance; the reasons say which, by how much and when.
//!
//! The parameters are the FMU's (with `--set` applied and validated by the FMU, then read back),
//! so the demand model, the driver and the FMU use the same values. Outputs: a terminal table,
//! and in the output directory per cycle a CSV time series and a PNG ([`plot`]), plus `report.md`
//! and `summary.json` ([`report`]).

pub mod demand;
pub mod driver;
pub mod epa;
pub mod fmu_plant;
pub mod j2951;
pub mod plot;
pub mod report;

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;
use thiserror::Error;

use demand::{DemandSample, DemandSummary, PaperRow};
use drive_cycles::{BUILTIN_NAMES, Cycle, CycleError, CycleStats};
use fmi2_loader::{self as loader, Fmu};
use vehicle_physics::Params;

use driver::{Binding, Driver, DriverConfig, Trace};
use epa::EpaResult;
use fmu_plant::{FmuPlant, Resolved};
use j2951::{Ratings, RoadLoad};

/// The default communication step, s.
pub const DEFAULT_STEP_S: f64 = 0.01;

/// Why the verification could not run (a failed verdict is not an error).
#[derive(Debug, Error)]
pub enum VerifyError {
    /// A cycle file could not be read.
    #[error(transparent)]
    Cycle(#[from] CycleError),
    /// `--cycle` names neither a built-in cycle nor a file.
    #[error(
        "--cycle {0:?}: no such built-in cycle (udds, hwfet, wltc_class2, all) and no such file"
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
}

impl Default for Options {
    fn default() -> Self {
        Options {
            cycles: vec!["all".into()],
            sets: Vec::new(),
            step: DEFAULT_STEP_S,
            out: PathBuf::from("out"),
            fmu: None,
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
    pub peak_traction_n: f64,
    /// When, s.
    pub peak_traction_t_s: f64,
    /// Largest applied brake force, N.
    pub peak_brake_n: f64,
    /// When, s.
    pub peak_brake_t_s: f64,
    /// Largest traction power, W.
    pub peak_power_w: f64,
    /// When, s.
    pub peak_power_t_s: f64,
    /// Limits binding.
    pub binding: BindingSummary,
    /// Distance the FMU drove, m.
    pub distance_m: f64,
    /// Distance of the cycle, m.
    pub cycle_distance_m: f64,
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
    pub applied_traction_n: f64,
}

/// Everything about one cycle.
#[derive(Clone, Debug)]
pub struct CycleResult {
    /// Key in `summary.json`: the built-in name or the file's stem.
    pub key: String,
    /// The cycle.
    pub cycle: Cycle,
    /// Its statistics.
    pub stats: CycleStats,
    /// Demand peaks.
    pub demand: DemandSummary,
    /// Demand verdict against the limits.
    pub demand_verdict: demand::Verdict,
    /// The demand at each cycle sample (for the plot and the CSV's neighbour).
    pub demand_series: Vec<DemandSample>,
    /// Table 2's row, if the cycle is one of the paper's.
    pub paper: Option<PaperRow>,
    /// Closed-loop results.
    pub closed_loop: ClosedLoop,
    /// The closed loop around the demand's traction peak.
    pub at_demand_peak: PeakContext,
    /// The closed loop's record.
    pub trace: Trace,
    /// Overall verdict.
    pub pass: bool,
    /// Why not (empty on a pass).
    pub reasons: Vec<String>,
    /// Wall time of this cycle's closed loop, s.
    pub closed_loop_runtime_s: f64,
}

/// The whole run.
#[derive(Debug)]
pub struct Outcome {
    /// The FMU used.
    pub fmu: PathBuf,
    /// How it was obtained: `None` when given with `--fmu` and used as is.
    pub packaging: Option<fmu_package::Packaging>,
    /// The parameters.
    pub resolved: Resolved,
    /// Communication step, s.
    pub step_s: f64,
    /// Per cycle, in order.
    pub cycles: Vec<CycleResult>,
    /// Output directory.
    pub out: PathBuf,
    /// Files written.
    pub written: Vec<PathBuf>,
    /// Wall time from start to the last file, s.
    pub runtime_s: f64,
    /// Wall time of the closed loops alone, s.
    pub closed_loop_runtime_s: f64,
}

impl Outcome {
    /// True if every cycle passed.
    pub fn pass(&self) -> bool {
        self.cycles.iter().all(|c| c.pass)
    }
}

/// The model's road load as J2951 terms: `A = Cr m g cos θ + m g sin θ`, `B = 0`, `C = k`.
pub fn road_load(p: &Params, theta: f64) -> RoadLoad {
    vehicle_physics::RoadLoad::new(p, theta).coefficients()
}

/// The closed loop of one cycle through the FMU.
pub fn closed_loop(
    fmu: &Fmu,
    resolved: &Resolved,
    cycle: &Cycle,
    step: f64,
) -> Result<(ClosedLoop, Trace), VerifyError> {
    let inst = fmu_plant::instantiate(
        fmu,
        cycle.name(),
        &resolved.sets,
        cycle.start_s(),
        cycle.end_s(),
    )?;
    let mut plant = FmuPlant::new(inst)?;
    let mut driver = Driver::new(
        DriverConfig::for_mass_and_step(resolved.params.m, step),
        resolved.params,
        resolved.theta,
        resolved.limits,
    );
    let mut trace = Trace::default();
    driver::run(&mut plant, &mut driver, cycle, step, &mut trace)?;
    plant.instance().terminate()?;
    let cl = rate_trace(cycle, &trace, step, &resolved.params, resolved.theta);
    Ok((cl, trace))
}

/// Rates a closed-loop trace (tracking, EPA, J2951, peaks, binding).
pub fn rate_trace(cycle: &Cycle, tr: &Trace, step: f64, params: &Params, theta: f64) -> ClosedLoop {
    let n = tr.len();
    let mut sq = 0.0;
    let (mut max_e, mut max_e_t) = (0.0_f64, tr.t[0]);
    let peak = |get: &dyn Fn(usize) -> f64| {
        let (mut best, mut at) = (0.0_f64, tr.t[0]);
        for i in 0..n {
            if get(i) > best {
                best = get(i);
                at = tr.t[i];
            }
        }
        (best, at)
    };
    let (peak_traction_n, peak_traction_t_s) = peak(&|i| tr.out[i].f_traction);
    let (peak_brake_n, peak_brake_t_s) = peak(&|i| tr.out[i].f_brake);
    let (peak_power_w, peak_power_t_s) = peak(&|i| tr.out[i].p_traction);
    let v: Vec<f64> = tr.out.iter().map(|o| o.v).collect();
    for ((&vi, &vc), &t) in v.iter().zip(&tr.v_cycle).zip(&tr.t) {
        let e = vi - vc;
        sq += e * e;
        if e.abs() > max_e || e.is_nan() {
            max_e = e.abs();
            max_e_t = t;
        }
    }
    let epa = epa::check(cycle, &tr.t, &v, epa::Tolerance::default());
    let target = j2951::sample(cycle.start_s(), cycle.end_s(), j2951::DT_S, |t| {
        cycle.speed_at(t)
    });
    let driven = j2951::resample(&tr.t, &v, j2951::DT_S);
    let j = j2951::rate(&target, &driven, road_load(params, theta), params.m);
    ClosedLoop {
        step_s: step,
        steps: n.saturating_sub(1),
        rms_error_kmh: (sq / n as f64).sqrt() * 3.6,
        max_error_kmh: max_e * 3.6,
        max_error_t_s: max_e_t,
        epa,
        j2951: j,
        peak_traction_n,
        peak_traction_t_s,
        peak_brake_n,
        peak_brake_t_s,
        peak_power_w,
        peak_power_t_s,
        binding: binding_summary(tr),
        distance_m: tr.out[n - 1].x - tr.out[0].x,
        cycle_distance_m: cycle.stats().distance_m,
    }
}

/// Binding times and episodes from the trace's commands (the last row applies to no step).
pub fn binding_summary(tr: &Trace) -> BindingSummary {
    let mut s = BindingSummary::default();
    let mut open: Option<BindingEpisode> = None;
    for k in 0..tr.len().saturating_sub(1) {
        let c = &tr.cmd[k];
        let (t0, t1) = (tr.t[k], tr.t[k + 1]);
        let dt = t1 - t0;
        let excess = match c.binding {
            Binding::None => 0.0,
            Binding::Traction | Binding::Power => c.f_request - c.f_traction,
            Binding::Brake => -c.f_request - c.f_brake,
        };
        match c.binding {
            Binding::None => {}
            Binding::Traction => s.traction_s += dt,
            Binding::Power => s.power_s += dt,
            Binding::Brake => s.brake_s += dt,
        }
        match (&mut open, c.binding) {
            (Some(e), b) if e.limit == b => {
                e.end_s = t1;
                e.max_excess_n = e.max_excess_n.max(excess);
            }
            (_, b) => {
                if let Some(e) = open.take() {
                    s.episodes.push(e);
                }
                if b != Binding::None {
                    open = Some(BindingEpisode {
                        limit: b,
                        start_s: t0,
                        end_s: t1,
                        max_excess_n: excess,
                    });
                }
            }
        }
    }
    if let Some(e) = open {
        s.episodes.push(e);
    }
    s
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
            applied = applied.max(tr.out[i].f_traction);
        }
        if (tr.t[i] - t).abs() <= 5.0 {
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

/// The verdict's reasons: the demand's exceedances, then the closed loop's EPA violations.
fn reasons(demand_verdict: &demand::Verdict, cl: &ClosedLoop) -> Vec<String> {
    // The demand's reasons, each exceedance with its margin ("by 1.3 N, 0.05 %").
    let mut r: Vec<String> = demand_verdict
        .reasons
        .iter()
        .map(|s| {
            let by = demand_verdict
                .exceedances
                .iter()
                .find(|e| e.to_string() == *s)
                .map(|e| {
                    let (scale, unit) = match e.kind {
                        demand::LimitKind::Power => (1e-3, "kW"),
                        _ => (1.0, "N"),
                    };
                    format!(
                        " (by {:.1} {unit}, {:.2} %)",
                        (e.value - e.limit) * scale,
                        100.0 * (e.value - e.limit) / e.limit
                    )
                })
                .unwrap_or_default();
            format!("demand: {s}{by}")
        })
        .collect();
    let v = &cl.epa.violations;
    if !v.is_empty() {
        let worst = v
            .iter()
            .max_by(|a, b| a.worst_mps.total_cmp(&b.worst_mps))
            .expect("non-empty");
        r.push(format!(
            "closed loop: {} EPA tolerance violation{} (±2 mph within ±1 s), {:.2} s in total; \
             first {}; worst {}",
            v.len(),
            if v.len() == 1 { "" } else { "s" },
            cl.epa.total_time_s,
            v[0].describe(),
            worst.describe()
        ));
    }
    if !cl.max_error_kmh.is_finite() {
        r.push("closed loop: the speed is not a finite number".into());
    }
    r
}

/// Verifies one cycle.
pub fn verify_cycle(
    fmu: &Fmu,
    resolved: &Resolved,
    cycle: &Cycle,
    step: f64,
) -> Result<CycleResult, VerifyError> {
    let demand = demand::summarize(cycle, &resolved.params, resolved.theta);
    let demand_verdict = demand::check(&resolved.limits, &demand);
    let started = Instant::now();
    let (cl, trace) = closed_loop(fmu, resolved, cycle, step)?;
    let runtime = started.elapsed().as_secs_f64();
    let at_demand_peak = peak_context(cycle, &trace, &cl, demand.peak_traction_t_s);
    let reasons = reasons(&demand_verdict, &cl);
    Ok(CycleResult {
        key: cycle.name().to_string(),
        stats: cycle.stats(),
        demand_series: demand::series(cycle, &resolved.params, resolved.theta),
        paper: demand::paper_table2(cycle.name()).copied(),
        pass: reasons.is_empty(),
        reasons,
        demand,
        demand_verdict,
        closed_loop: cl,
        at_demand_peak,
        trace,
        cycle: cycle.clone(),
        closed_loop_runtime_s: runtime,
    })
}

/// The VehicleBody FMU of this workspace: the root package `vehicle-body`.
pub fn vehicle_body_source() -> Result<fmu_package::FmuSource, fmu_package::PackageError> {
    Ok(fmu_package::FmuSource::new(
        fmu_package::workspace_root()?,
        ".",
        "vehicle-body",
    ))
}

impl Outcome {
    /// How the FMU was obtained, in one line.
    pub fn packaging_line(&self) -> String {
        match &self.packaging {
            None => "given with --fmu, used as is".into(),
            Some(p) => p.describe(),
        }
    }
}

/// Runs the whole verification: FMU, parameters, cycles, outputs. Progress notes go to `log`.
pub fn run(opts: &Options, log: &mut dyn Write) -> Result<Outcome, VerifyError> {
    let started = Instant::now();
    if !(opts.step.is_finite() && opts.step > 0.0) {
        return Err(VerifyError::BadStep(opts.step));
    }
    let cycles = resolve_cycles(&opts.cycles)?;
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
    let resolved = fmu_plant::resolve(&fmu, &opts.sets)?;
    let mut results = Vec::with_capacity(cycles.len());
    let mut cl_time = 0.0;
    for c in &cycles {
        let r = verify_cycle(&fmu, &resolved, c, opts.step)?;
        cl_time += r.closed_loop_runtime_s;
        results.push(r);
    }
    let mut outcome = Outcome {
        fmu: fmu_path,
        packaging,
        resolved,
        step_s: opts.step,
        cycles: results,
        out: opts.out.clone(),
        written: Vec::new(),
        runtime_s: 0.0,
        closed_loop_runtime_s: cl_time,
    };
    report::write_all(&mut outcome, started)?;
    Ok(outcome)
}

/// `summary.json`'s object: one entry per cycle key.
pub fn summary_json(o: &Outcome) -> serde_json::Value {
    let mut map = BTreeMap::new();
    let params: BTreeMap<String, serde_json::Value> = o
        .resolved
        .values
        .iter()
        .map(|(n, v)| {
            let j = match v {
                loader::Value::Real(x) => serde_json::json!(x),
                loader::Value::Integer(x) => serde_json::json!(x),
                loader::Value::Boolean(x) => serde_json::json!(x),
                loader::Value::String(x) => serde_json::json!(x),
            };
            (n.clone(), j)
        })
        .collect();
    for c in &o.cycles {
        let d = &c.demand;
        let cl = &c.closed_loop;
        let j = &cl.j2951;
        let paper = c.paper.map(|p| {
            serde_json::json!({
                "max_traction_N": p.max_traction_n,
                "max_brake_N": p.max_brake_n,
                "traction_diff_N": d.peak_traction_n - p.max_traction_n,
                "brake_diff_N": d.peak_brake_n - p.max_brake_n,
            })
        });
        let value = serde_json::json!({
            "verdict": if c.pass { "pass" } else { "fail" },
            "reasons": c.reasons,
            "demand": {
                "peak_traction_N": d.peak_traction_n,
                "peak_traction_t_s": d.peak_traction_t_s,
                "peak_brake_N": d.peak_brake_n,
                "peak_brake_t_s": d.peak_brake_t_s,
                "peak_power_W": d.peak_power_w,
                "peak_power_t_s": d.peak_power_t_s,
                "peak_brake_power_W": d.peak_brake_power_w,
                "rolling_resistance_N": d.f_roll_n,
                "pass": c.demand_verdict.pass,
                "details": c.demand_verdict.details,
                "paper_table2": paper,
            },
            "closed_loop": {
                "step_s": cl.step_s,
                "steps": cl.steps,
                "rms_error_kmh": cl.rms_error_kmh,
                "max_error_kmh": cl.max_error_kmh,
                "max_error_t_s": cl.max_error_t_s,
                "epa_violations": cl.epa.violations.len(),
                "epa_violation_time_s": cl.epa.total_time_s,
                "epa_min_margin_kmh": cl.epa.min_margin_mps * 3.6,
                "epa_violation_list": cl.epa.violations,
                "rmsse_kmh": j.rmsse_kmh(),
                "rmsse_mph": j.rmsse_mph(),
                "iwr_pct": j.iwr_pct,
                "ascr_pct": j.ascr_pct,
                "eer_pct": j.eer_pct,
                "er_pct": j.er_pct,
                "dr_pct": j.dr_pct,
                "peak_traction_N": cl.peak_traction_n,
                "peak_traction_t_s": cl.peak_traction_t_s,
                "peak_brake_N": cl.peak_brake_n,
                "peak_brake_t_s": cl.peak_brake_t_s,
                "peak_power_W": cl.peak_power_w,
                "binding_traction_s": cl.binding.traction_s,
                "binding_power_s": cl.binding.power_s,
                "binding_brake_s": cl.binding.brake_s,
                "binding_episodes": cl.binding.episodes,
                "at_demand_peak": c.at_demand_peak,
                "distance_m": cl.distance_m,
                "cycle_distance_m": cl.cycle_distance_m,
                "runtime_s": c.closed_loop_runtime_s,
            },
            "cycle": {
                "duration_s": c.stats.duration_s,
                "distance_km": c.stats.distance_km(),
                "max_speed_kmh": c.stats.max_speed_kmh(),
                "mean_speed_kmh": c.stats.mean_speed_kmh(),
                "stops": c.stats.stops,
            },
            "parameters": params,
            "fmu": o.fmu.display().to_string(),
            "csv": format!("{}.csv", c.key),
            "png": format!("{}.png", c.key),
        });
        map.insert(c.key.clone(), value);
    }
    serde_json::to_value(map).expect("JSON of plain data")
}
