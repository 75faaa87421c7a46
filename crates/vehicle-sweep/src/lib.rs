//! `vehicle-body sweep SPEC`: many closed-loop drive-cycle runs of `VehicleBody.fmu` through our
//! loader, on every core, one CSV row per run.
//!
//! - **Spec** ([`spec`]): parameter ranges (grid and Monte Carlo) × cycles × seeds, in JSON.
//! - **Validation up front.** Every vehicle's parameters are given to the FMU once, on a probe
//!   instance, before any run starts ([`vehicle_verify::fmu_plant::resolve`]): a value the FMU
//!   refuses stops the sweep at once, naming the vehicle, instead of after an hour. The values
//!   read back are the ones the demand model and the driver use, as in `verify`.
//! - **Workers.** Scoped threads, one per core (or `--threads`); each instantiates the FMU
//!   **once** and reuses the instance for all its runs with `fmi2Reset` (→ parameters →
//!   initialization → steps), taking the next run from a shared counter. Runs cost about the
//!   same but not exactly, so a counter balances better than fixed chunks.
//! - **Rows in spec order** whatever the scheduling: the writer holds rows that come early until
//!   their predecessors are written ([`row`]).
//! - **Verdict** per run, verify's ([`vehicle_verify::verdict::judge`], not strict): the run fails
//!   when the closed loop leaves the EPA tolerance (±2 mph within ±1 s) or the car cannot drive
//!   (rolling resistance and slope reach the traction limit, a non-finite speed or demand); a
//!   demand peak over a limit is a finding.
//! - **Output**: CSV, or Apache Parquet when `--out` ends in `.parquet` and the crate is built
//!   with its `parquet` feature ([`parquet_file`]); the same columns either way ([`row::columns`]).
//! - **Energy** in Wh/km when the FMU has outputs `E_traction` and `E_brake` (detected by name,
//!   over the cycle's distance); empty fields otherwise.
//!
//! `validation/sweep_dask.py` runs the same spec on Dask distributed: each task runs this engine
//! (`vehicle-body sweep --runs FROM..TO`) on its share, and the shares make this file byte for
//! byte.

#[cfg(feature = "parquet")]
pub mod parquet_file;
pub mod row;
pub mod spec;

use std::collections::BTreeMap;
use std::io::{BufWriter, IsTerminal, Write};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use thiserror::Error;

use drive_cycles::Cycle;
use fmi2_loader::{Causality, Fmu, VariableType};
use fmi2_sys::fmi2ValueReference;
use vehicle_verify::driver::{self, Driver, DriverConfig};
use vehicle_verify::fmu_plant::{self, FmuPlant, Resolved};
use vehicle_verify::rating::{Keep, Rater};
use vehicle_verify::{VerifyError, demand, verdict};

pub use row::{Row, Verdict};
pub use spec::{Spec, SpecError};

/// Why a sweep could not run (a failed verdict is a row, not an error).
#[derive(Debug, Error)]
pub enum SweepError {
    /// The spec.
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// Cycles, packaging or opening the FMU (boxed: it is large, and rare).
    #[error(transparent)]
    Verify(Box<VerifyError>),
    /// The FMU refused one vehicle's parameters (found before any run started).
    #[error("vehicle {what}: {source}")]
    Vehicle {
        /// Its seed and parameter values.
        what: String,
        /// The FMU's reason.
        #[source]
        source: Box<VerifyError>,
    },
    /// An FMI call failed during a run.
    #[error("run {run} ({what}): {source}")]
    Run {
        /// The run's index.
        run: usize,
        /// Its cycle, seed and parameters.
        what: String,
        /// The loader's error, with the FMU's log (boxed: it is large, and rare).
        #[source]
        source: Box<fmi2_loader::Error>,
    },
    /// `--threads 0`.
    #[error("--threads 0: give at least one thread")]
    NoThreads,
    /// `--runs` outside the sweep.
    #[error("--runs {from}..{to}: the spec has runs 0..{runs} (from <= to <= {runs})")]
    BadRuns {
        /// First run asked for.
        from: usize,
        /// One past the last.
        to: usize,
        /// Runs of the spec.
        runs: usize,
    },
    /// `--out NAME.parquet` from a build without the `parquet` feature.
    #[error(
        "{}: Parquet output is not in this build; build with the `parquet` feature \
         (`cargo run --release --features parquet -- sweep ...`), or write CSV (`--out NAME.csv`)",
        path.display()
    )]
    ParquetNotBuilt {
        /// The file asked for.
        path: PathBuf,
    },
    /// Writing the Parquet file.
    #[cfg(feature = "parquet")]
    #[error("{}: {source}", path.display())]
    Parquet {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: ::parquet::errors::ParquetError,
    },
    /// Writing the CSV.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
}

impl From<VerifyError> for SweepError {
    fn from(e: VerifyError) -> SweepError {
        SweepError::Verify(Box::new(e))
    }
}

/// What to sweep and where to write.
#[derive(Clone, Debug)]
pub struct Options {
    /// The spec file.
    pub spec: PathBuf,
    /// An FMU to use as is; `None`: `fmus/VehicleBody.fmu`, packaged if missing or stale.
    pub fmu: Option<PathBuf>,
    /// The CSV to write.
    pub out: PathBuf,
    /// Worker threads; `None`: one per core.
    pub threads: Option<usize>,
    /// Show a progress bar (when stderr is a terminal).
    pub progress: bool,
    /// Only the runs with these indices (spec order, from 0, end excluded), as rows with their
    /// indices in the whole sweep: a share of the runs for one task of a distributed sweep
    /// (`validation/sweep_dask.py`), whose rows put together are the whole sweep's file byte for
    /// byte. `None`: every run.
    pub runs: Option<std::ops::Range<usize>>,
}

/// How a sweep went.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// Runs.
    pub runs: usize,
    /// Runs that passed.
    pub passed: usize,
    /// Runs with at least one finding.
    pub with_findings: usize,
    /// Worker threads.
    pub threads: usize,
    /// Wall time of the runs (from the first worker's start to the last row), s.
    pub runs_s: f64,
    /// Wall time from start to the last row, including packaging and validation, s.
    pub total_s: f64,
    /// The CSV.
    pub out: PathBuf,
}

impl Summary {
    /// Runs per second of wall time over the runs.
    pub fn runs_per_s(&self) -> f64 {
        self.runs as f64 / self.runs_s
    }

    /// The final line: `sweep: 200 runs (150 pass, 50 fail, 80 with findings) in 2.31 s, …`.
    pub fn line(&self) -> String {
        format!(
            "sweep: {} runs ({} pass, {} fail, {} with findings) in {:.2} s on {} thread{}, \
             {:.1} runs/s ({:.2} s in all); rows in {}",
            self.runs,
            self.passed,
            self.runs - self.passed,
            self.with_findings,
            self.runs_s,
            self.threads,
            if self.threads == 1 { "" } else { "s" },
            self.runs_per_s(),
            self.total_s,
            self.out.display()
        )
    }
}

/// One run: a vehicle on a cycle.
struct Job {
    vehicle: usize,
    /// The cycle, on the vehicle's road: a constant `theta` added to a graded cycle's slope
    /// (`vehicle_verify::on_the_road`); an index into [`Checked::cycles`].
    cycle: usize,
}

/// A vehicle, validated by the FMU.
struct Checked {
    seed: Option<u64>,
    values: Vec<f64>,
    resolved: Resolved,
    /// The spec's cycles on this vehicle's road (shared with the spec's when `theta` is 0).
    cycles: std::sync::Arc<Vec<Cycle>>,
}

fn describe(names: &[String], seed: Option<u64>, values: &[f64]) -> String {
    let mut parts: Vec<String> = seed.map(|s| format!("seed {s}")).into_iter().collect();
    parts.extend(names.iter().zip(values).map(|(n, v)| format!("{n}={v}")));
    if parts.is_empty() {
        "the FMU's defaults".into()
    } else {
        parts.join(", ")
    }
}

/// The names a sweep may set: the FMU's parameters and its `theta` input (a constant slope),
/// not the driven inputs.
fn settable(fmu: &Fmu) -> Vec<String> {
    fmu.model_description()
        .model_variables
        .iter()
        .filter(|v| v.causality == Causality::Parameter || v.name == "theta")
        .map(|v| v.name.clone())
        .collect()
}

/// The value references of `E_traction` and `E_brake` when the FMU outputs both.
fn energy_outputs(fmu: &Fmu) -> Option<[fmi2ValueReference; 2]> {
    let md = fmu.model_description();
    let vr = |n: &str| {
        md.variable(n)
            .filter(|v| v.causality == Causality::Output && v.variable_type() == VariableType::Real)
            .map(|v| v.value_reference)
    };
    // verify's names of the energy outputs: the first two are traction and brake.
    let [traction, brake, ..] = vehicle_verify::Energy::OUTPUTS;
    Some([vr(traction)?, vr(brake)?])
}

/// Runs the sweep of `opts`; the progress bar and notes go to stderr.
pub fn run(opts: &Options) -> Result<Summary, SweepError> {
    let started = Instant::now();
    let format = Format::of(&opts.out)?;
    let plan = Plan::new(opts)?;
    run_plan(opts, plan, format, started)
}

/// What a sweep would run, for a distributed sweep to share out: the number of runs and the
/// spec's cycles as the sweep reads them (built-in names, and files with the spec's directory
/// applied).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PlanInfo {
    /// Runs in the sweep.
    pub runs: usize,
    /// The spec's `cycles`, resolved.
    pub cycles: Vec<String>,
}

/// [`PlanInfo`] of `opts`'s spec, after the same checks as [`run`] (the spec, its cycles, every
/// vehicle validated by the FMU), without running anything.
pub fn plan(opts: &Options) -> Result<PlanInfo, SweepError> {
    let p = Plan::new(opts)?;
    Ok(PlanInfo {
        runs: p.jobs.len(),
        cycles: p.cycle_entries,
    })
}

/// The checked spec: its vehicles, cycles and runs, and the FMU.
struct Plan {
    fmu: Fmu,
    cycle_entries: Vec<String>,
    names: Vec<String>,
    vehicles: Vec<Checked>,
    jobs: Vec<Job>,
    step: f64,
}

impl Plan {
    fn new(opts: &Options) -> Result<Plan, SweepError> {
        let spec = Spec::from_path(&opts.spec)?;
        let cycles = vehicle_verify::resolve_cycles(&spec.cycles)?;
        vehicle_verify::check_steps(&cycles, spec.step_s)?;
        let fmu_path = match &opts.fmu {
            Some(p) => p.clone(),
            None => {
                let src = vehicle_verify::vehicle_body_source().map_err(VerifyError::from)?;
                let p = src.default_fmu_path().map_err(VerifyError::from)?;
                let status = fmu_package::ensure_fresh(&src, &p).map_err(VerifyError::from)?;
                if let p @ fmu_package::Packaging::CargoUnavailable(_) = &status {
                    eprintln!("warning: {}", p.describe());
                }
                p
            }
        };
        let fmu = Fmu::open(&fmu_path).map_err(|source| VerifyError::Open {
            path: fmu_path.clone(),
            source,
        })?;
        vehicle_verify::check_vehicle_body(&fmu, &fmu_path)?;
        spec.check_names(&settable(&fmu))?;
        let names: Vec<String> = spec.parameters.iter().map(|(n, _)| n.clone()).collect();
        let mut vehicles = Vec::new();
        let flat = std::sync::Arc::new(cycles.clone());
        // What the runs do that the spec does not say, said once each (a clipped value, v0 from a
        // cycle that starts moving, theta added to a graded cycle's grade).
        let mut notes: Vec<String> = Vec::new();
        let mut note = |n: String| {
            if !notes.contains(&n) {
                eprintln!("note: {}", vehicle_verify::report::tidy_numbers(&n));
                notes.push(n);
            }
        };
        for v in spec.vehicles() {
            let sets: Vec<(String, String)> = names
                .iter()
                .zip(&v.values)
                .map(|(n, x)| (n.clone(), format!("{x}")))
                .collect();
            let what = || describe(&names, v.seed, &v.values);
            let resolved =
                fmu_plant::resolve(&fmu, &sets).map_err(|source| SweepError::Vehicle {
                    what: what(),
                    source: Box::new(source),
                })?;
            for c in &resolved.clipped {
                note(format!("spec parameter {c}"));
            }
            let on_road = if resolved.theta != 0.0 && cycles.iter().any(|c| c.road().is_some()) {
                let c = vehicle_verify::on_the_road(&cycles, resolved.theta).map_err(|source| {
                    SweepError::Vehicle {
                        what: what(),
                        source: Box::new(source),
                    }
                })?;
                std::sync::Arc::new(c)
            } else {
                flat.clone()
            };
            for c in on_road.iter() {
                for n in vehicle_verify::cycle_notes(fmu.model_description(), &resolved, c) {
                    // Per cycle, not per vehicle: the numbers of a theta note vary with the vehicle.
                    let n = if c.road().is_some() && resolved.theta != 0.0 && n.contains("theta") {
                        format!(
                            "{}: a constant theta adds to the cycle's own grade",
                            c.name()
                        )
                    } else {
                        n
                    };
                    note(n);
                }
            }
            vehicles.push(Checked {
                seed: v.seed,
                values: v.values,
                resolved,
                cycles: on_road,
            });
        }
        let jobs: Vec<Job> = (0..vehicles.len())
            .flat_map(|vehicle| (0..cycles.len()).map(move |cycle| Job { vehicle, cycle }))
            .collect();
        Ok(Plan {
            fmu,
            cycle_entries: spec.cycles.clone(),
            names,
            vehicles,
            jobs,
            step: spec.step_s,
        })
    }
}

fn run_plan(
    opts: &Options,
    plan: Plan,
    format: Format,
    started: Instant,
) -> Result<Summary, SweepError> {
    let Plan {
        fmu,
        cycle_entries: _,
        names,
        vehicles,
        jobs,
        step,
    } = plan;
    let runs = match &opts.runs {
        None => 0..jobs.len(),
        Some(r) if r.start <= r.end && r.end <= jobs.len() => r.clone(),
        Some(r) => {
            return Err(SweepError::BadRuns {
                from: r.start,
                to: r.end,
                runs: jobs.len(),
            });
        }
    };
    let threads = match opts.threads {
        Some(0) => return Err(SweepError::NoThreads),
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    }
    .min(runs.len().max(1));
    let energy = energy_outputs(&fmu);
    let ctx = Context {
        fmu: &fmu,
        vehicles: &vehicles,
        jobs: &jobs,
        runs: runs.clone(),
        names: &names,
        step,
        energy,
    };
    let mut sink = Sink::create(&opts.out, format, &names)?;
    let mut bar = Progress::new(runs.len(), opts.progress && std::io::stderr().is_terminal());
    let runs_started = Instant::now();
    let ran = ctx.run_all(threads, |r| {
        sink.write(r)?;
        bar.tick();
        Ok(())
    });
    bar.finish();
    // The rows written so far are kept (and a Parquet file closed readable) when a run failed.
    let closed = sink.finish();
    let (passed, with_findings) = ran?;
    closed?;
    Ok(Summary {
        runs: runs.len(),
        passed,
        with_findings,
        threads,
        runs_s: runs_started.elapsed().as_secs_f64(),
        total_s: started.elapsed().as_secs_f64(),
        out: opts.out.clone(),
    })
}

/// The format of the rows, from the name of the file: Parquet for `.parquet`, else CSV.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Csv,
    #[cfg(feature = "parquet")]
    Parquet,
}

impl Format {
    /// The format for `path`; a `.parquet` name without the `parquet` feature is refused.
    fn of(path: &std::path::Path) -> Result<Format, SweepError> {
        let parquet = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("parquet"));
        if !parquet {
            return Ok(Format::Csv);
        }
        #[cfg(feature = "parquet")]
        return Ok(Format::Parquet);
        #[cfg(not(feature = "parquet"))]
        Err(SweepError::ParquetNotBuilt {
            path: path.to_path_buf(),
        })
    }
}

/// Where the rows go, in spec order.
enum Sink {
    Csv {
        out: BufWriter<std::fs::File>,
        path: PathBuf,
    },
    #[cfg(feature = "parquet")]
    Parquet {
        // Boxed: the writer is large, and one lives per sweep.
        rows: Box<parquet_file::ParquetRows>,
        path: PathBuf,
    },
}

impl Sink {
    /// Creates `path` (and its folder) in `format` ([`Format::of`] the path, decided before the
    /// sweep starts) with the header or schema of a sweep over `names`.
    fn create(
        path: &std::path::Path,
        format: Format,
        names: &[String],
    ) -> Result<Sink, SweepError> {
        let io = |source| SweepError::Io {
            path: path.to_path_buf(),
            source,
        };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        let file = std::fs::File::create(path).map_err(io)?;
        let path = path.to_path_buf();
        match format {
            Format::Csv => {
                let mut out = BufWriter::new(file);
                writeln!(out, "{}", row::header(names)).map_err(io)?;
                Ok(Sink::Csv { out, path })
            }
            #[cfg(feature = "parquet")]
            Format::Parquet => match parquet_file::ParquetRows::create(file, names) {
                Ok(rows) => Ok(Sink::Parquet {
                    rows: Box::new(rows),
                    path,
                }),
                Err(source) => Err(SweepError::Parquet { path, source }),
            },
        }
    }

    fn write(&mut self, r: &Row) -> Result<(), SweepError> {
        match self {
            Sink::Csv { out, path } => row::write_row(out, r).map_err(|source| SweepError::Io {
                path: path.clone(),
                source,
            }),
            #[cfg(feature = "parquet")]
            Sink::Parquet { rows, path } => rows.push(r).map_err(|source| SweepError::Parquet {
                path: path.clone(),
                source,
            }),
        }
    }

    /// Flushes the CSV, or writes the last row group and the footer of the Parquet file.
    fn finish(self) -> Result<(), SweepError> {
        match self {
            Sink::Csv { mut out, path } => out
                .flush()
                .map_err(|source| SweepError::Io { path, source }),
            #[cfg(feature = "parquet")]
            Sink::Parquet { rows, path } => rows
                .finish()
                .map_err(|source| SweepError::Parquet { path, source }),
        }
    }
}

/// What the workers share.
struct Context<'a> {
    fmu: &'a Fmu,
    vehicles: &'a [Checked],
    jobs: &'a [Job],
    /// The runs to do (all of `jobs`, or a share).
    runs: std::ops::Range<usize>,
    names: &'a [String],
    step: f64,
    energy: Option<[fmi2ValueReference; 2]>,
}

impl Context<'_> {
    /// Runs every job on `threads` workers and hands the rows to `sink` in job order. Returns
    /// (passed, with findings).
    fn run_all(
        &self,
        threads: usize,
        mut sink: impl FnMut(&Row) -> Result<(), SweepError>,
    ) -> Result<(usize, usize), SweepError> {
        let next = AtomicUsize::new(self.runs.start);
        let stop = AtomicBool::new(false);
        let (tx, rx) = mpsc::channel::<Result<Row, SweepError>>();
        std::thread::scope(|s| {
            for w in 0..threads {
                let tx = tx.clone();
                let (next, stop) = (&next, &stop);
                s.spawn(move || {
                    if let Err(e) = self.worker(w, next, stop, &tx) {
                        stop.store(true, Ordering::Relaxed);
                        let _ = tx.send(Err(e));
                    }
                });
            }
            drop(tx);
            // Rows in job order: hold the early ones until their predecessors are written.
            let mut pending: BTreeMap<usize, Row> = BTreeMap::new();
            let (mut written, mut passed, mut findings) = (self.runs.start, 0, 0);
            let mut result = Ok(());
            for r in rx {
                let r = match r {
                    Ok(r) => r,
                    Err(e) => {
                        stop.store(true, Ordering::Relaxed);
                        result = result.and(Err(e));
                        continue;
                    }
                };
                pending.insert(r.run, r);
                while let Some(r) = pending.remove(&written) {
                    if result.is_ok() {
                        if let Err(e) = sink(&r) {
                            stop.store(true, Ordering::Relaxed);
                            result = Err(e);
                        }
                    }
                    passed += usize::from(r.verdict == Verdict::Pass);
                    findings += usize::from(!r.findings.is_empty());
                    written += 1;
                }
            }
            result.map(|()| (passed, findings))
        })
    }

    /// One worker: one instance, reused with `fmi2Reset` for every run it takes.
    fn worker(
        &self,
        w: usize,
        next: &AtomicUsize,
        stop: &AtomicBool,
        tx: &mpsc::Sender<Result<Row, SweepError>>,
    ) -> Result<(), SweepError> {
        let mut plant: Option<FmuPlant> = None;
        loop {
            let i = next.fetch_add(1, Ordering::Relaxed);
            if i >= self.runs.end || stop.load(Ordering::Relaxed) {
                return Ok(());
            }
            let job = &self.jobs[i];
            let v = &self.vehicles[job.vehicle];
            let fail = |source: fmi2_loader::Error| SweepError::Run {
                run: i,
                what: format!(
                    "{}, {}",
                    v.cycles[job.cycle].name(),
                    describe(self.names, v.seed, &v.values)
                ),
                source: Box::new(source),
            };
            let plant = match &mut plant {
                Some(p) => {
                    p.instance().reset().map_err(fail)?;
                    p
                }
                None => {
                    let inst = self
                        .fmu
                        .instantiate(&format!("sweep-worker-{w}"), false)
                        .map_err(fail)?;
                    plant.insert(FmuPlant::new(inst).map_err(fail)?)
                }
            };
            let row = self.run_one(i, plant).map_err(fail)?;
            if tx.send(Ok(row)).is_err() {
                return Ok(());
            }
        }
    }

    /// Run `i` on a fresh or just reset instance: initialize, drive the cycle, rate, terminate.
    fn run_one(&self, i: usize, plant: &mut FmuPlant) -> Result<Row, fmi2_loader::Error> {
        let job = &self.jobs[i];
        let v = &self.vehicles[job.vehicle];
        let cycle = &v.cycles[job.cycle];
        let r = &v.resolved;
        let sets = fmu_plant::sets_for_cycle(self.fmu.model_description(), &r.sets, cycle);
        fmu_plant::initialize(plant.instance(), &sets, cycle.start_s(), cycle.end_s())?;
        let mut drv = Driver::new(
            DriverConfig::for_mass_and_step(r.params.m, self.step),
            r.params,
            r.theta,
            r.limits,
        );
        // Rated as it runs, keeping no row: verify's rating without its trace.
        let mut rater = Rater::new(cycle, self.step, &r.params, r.theta, Keep::none(), false);
        driver::run(plant, &mut drv, cycle, self.step, &mut rater)?;
        let energy = match self.energy {
            Some(vrs) => {
                let mut e = [0.0; 2];
                plant.instance().get_real_into(&vrs, &mut e)?;
                Some(e)
            }
            None => None,
        };
        plant.instance().terminate()?;
        let (cl, _, _) = rater.finish();
        let d = demand::summarize(cycle, &r.params, r.theta);
        // verify's verdict, not a copy of its rule: the sweep is many `verify` runs.
        let judged = verdict::judge(&d, &cl, &r.limits, false);
        let lim = [
            r.limits.f_traction_max,
            r.limits.f_brake_max,
            r.limits.p_traction_max,
        ];
        let peak = [d.peak_traction_n, d.peak_brake_n, d.peak_power_w];
        let km = cl.cycle_distance_m / 1000.0;
        Ok(Row {
            run: i,
            cycle: cycle.name().to_string(),
            seed: v.seed,
            values: v.values.clone(),
            verdict: judged.verdict,
            findings: judged.findings.iter().map(|f| f.limit).collect(),
            demand_peak: peak,
            margin: [lim[0] - peak[0], lim[1] - peak[1], lim[2] - peak[2]],
            epa_violations: cl.epa.violations.len(),
            epa_violation_time_s: cl.epa.total_time_s,
            epa_min_margin_kmh: cl.epa.min_margin_mps * 3.6,
            rms_error_kmh: cl.rms_error_kmh,
            max_error_kmh: cl.max_error_kmh,
            applied_peak: [cl.peak_traction_n, cl.peak_brake_n, cl.peak_power_w],
            binding_s: [
                cl.binding.traction_s,
                cl.binding.power_s,
                cl.binding.brake_s,
            ],
            distance_m: cl.distance_m,
            energy_wh_per_km: energy.map(|[t, b]| [t / 3600.0 / km, b / 3600.0 / km]),
        })
    }
}

/// A progress bar on stderr, redrawn at most every 100 ms, with the time left; nothing when
/// stderr is not a terminal (the caller prints the final line).
struct Progress {
    total: usize,
    done: usize,
    started: Instant,
    drawn: Option<Instant>,
    on: bool,
}

impl Progress {
    fn new(total: usize, on: bool) -> Progress {
        Progress {
            total,
            done: 0,
            started: Instant::now(),
            drawn: None,
            on,
        }
    }

    fn tick(&mut self) {
        self.done += 1;
        if !self.on
            || self
                .drawn
                .is_some_and(|d| d.elapsed() < Duration::from_millis(100))
        {
            return;
        }
        self.drawn = Some(Instant::now());
        let t = self.started.elapsed().as_secs_f64();
        let rate = self.done as f64 / t;
        let left = (self.total - self.done) as f64 / rate;
        const WIDTH: usize = 30;
        let filled = WIDTH * self.done / self.total;
        eprint!(
            "\r[{}{}] {}/{} runs, {:.1} runs/s, {} left ",
            "#".repeat(filled),
            "-".repeat(WIDTH - filled),
            self.done,
            self.total,
            rate,
            clock(left)
        );
    }

    fn finish(&mut self) {
        if self.on && self.drawn.is_some() {
            eprint!("\r{}\r", " ".repeat(80));
        }
    }
}

/// `m:ss` (or `h:mm:ss`).
fn clock(s: f64) -> String {
    let s = s.round() as u64;
    if s >= 3600 {
        format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
    } else {
        format!("{}:{:02}", s / 60, s % 60)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn the_format_follows_the_file_name() {
        assert_eq!(Format::of(Path::new("out/sweep.csv")).unwrap(), Format::Csv);
        assert_eq!(Format::of(Path::new("rows")).unwrap(), Format::Csv);
        #[cfg(feature = "parquet")]
        assert_eq!(
            Format::of(Path::new("out/Sweep.PARQUET")).unwrap(),
            Format::Parquet
        );
    }

    /// Without the feature a `.parquet` name is refused before anything runs, saying how to
    /// get it (scripts/test runs this crate's unit tests once without the feature for this).
    #[cfg(not(feature = "parquet"))]
    #[test]
    fn parquet_without_the_feature_says_how_to_build_it() {
        let e = Format::of(Path::new("out/sweep.parquet")).unwrap_err();
        let msg = e.to_string();
        assert!(msg.starts_with("out/sweep.parquet: Parquet output is not in this build"));
        assert!(msg.contains("--features parquet"), "{msg}");
    }
}
