//! `vehicle-body`: package the FMU, run FMUs, verify the drive cycles.

use clap::{Parser, Subcommand, ValueEnum};
use fmi2_loader::run::Record;
use fmi2_loader::{Assignment, ModelDescription};
use fmu_package as package;
use std::path::PathBuf;
use std::process::ExitCode;
use vehicle_physics::Params;
use vehicle_roadload as roadload;
use vehicle_verify as verify;

#[derive(Parser)]
#[command(
    name = "vehicle-body",
    version,
    about = "The VehicleBody FMU: package, run, verify"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum PlatformArg {
    /// Every platform this machine can build (linux64, and win64, aarch64-linux or darwin when
    /// their Rust target and linker tools are installed); says which it left out and why.
    Auto,
    /// This machine's platform only.
    Host,
    Linux64,
    Win64,
    /// Linux on 64-bit ARM (the FMI 3 platform tuple; FMI 2.0 names no folder for it).
    #[value(name = "aarch64-linux")]
    Aarch64Linux,
    /// macOS, x86-64 and arm64, linked without Apple's SDK: FMI 2's binaries/darwin64 is one
    /// universal file, FMI 3 has x86_64-darwin and aarch64-darwin.
    Darwin,
    /// linux64, win64, aarch64-linux and darwin; fails at once, naming what to install, when
    /// one cannot be built.
    All,
}

#[derive(Subcommand)]
enum Command {
    /// Build the FMUs' libraries in release mode and write fmus/VehicleBody.fmu,
    /// fmus/DriveCycle.fmu, fmus/Driver.fmu, the test bench fmus/VehicleTestBench.ssp and the
    /// FMI 3.0 archive fmus/fmi3/VehicleBody.fmu (the same binaries).
    Package {
        /// Write only VehicleBody.fmu, at this path [default: all of them, in fmus/ of the
        /// workspace].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Which platform binaries to put in the FMU (several separated by commas:
        /// `--platform linux64,aarch64-linux`).
        #[arg(long, value_enum, value_delimiter = ',', default_value = "auto")]
        platform: Vec<PlatformArg>,
    },
    /// Verify the FMU against drive cycles: the paper's force demand beside its Table 2, and a
    /// closed loop (feedforward + PI driver) through the FMU. Writes per cycle a CSV and a PNG,
    /// report.md and summary.json.
    ///
    /// A cycle fails when the closed loop leaves the EPA speed tolerance (±2 mph within ±1 s)
    /// or the car cannot drive at all. A demand peak above a limit is a finding
    /// (limit_exceeded: where, by how much, how long the limit bound), not a failure, unless
    /// --strict.
    ///
    /// Exit status: 0 every verdict passes; 1 a verdict fails; 2 bad input or usage, or the FMU
    /// cannot be built or loaded.
    Verify {
        /// A drive cycle: udds, hwfet, wltc_class2, all, or a CSV file (repeatable).
        #[arg(long = "cycle", value_name = "udds|hwfet|wltc_class2|all|FILE.csv", default_values_t = ["all".to_string()])]
        cycles: Vec<String>,
        /// A parameter of the FMU, NAME=VALUE (repeatable); validated by the FMU, and used by
        /// the demand model too. `theta` (a constant road slope, rad) is accepted as well.
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<Assignment>,
        /// Communication step of the closed loop, s.
        #[arg(long, default_value_t = verify::DEFAULT_STEP_S, allow_negative_numbers = true)]
        step: f64,
        /// Output directory.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Use this FMU as is instead of packaging fmus/VehicleBody.fmu when missing or stale.
        #[arg(long)]
        fmu: Option<PathBuf>,
        /// Fail a cycle on any demand peak over a limit (the paper's open-loop reading).
        #[arg(long)]
        strict: bool,
        /// Rows of the time-series CSV: `samples` (the cycle's own sample times), a step in
        /// seconds, or `all` (every communication point).
        #[arg(
            long,
            value_name = "samples|H|all",
            default_value = "samples",
            allow_negative_numbers = true
        )]
        csv_step: verify::CsvStep,
    },
    /// Many closed-loop runs on every core: parameter ranges (grid, Monte Carlo) × cycles ×
    /// seeds from a JSON spec (see examples/sweep-200.json), one row per run in spec order:
    /// parameters, verdict (fail = outside the EPA tolerance), findings (demand over a limit),
    /// demand peaks, limit margins, EPA violations, energy in Wh/km when the FMU has E_traction.
    /// CSV, or Apache Parquet for `--out NAME.parquet` in a build with `--features parquet`.
    Sweep {
        /// The spec (JSON).
        spec: PathBuf,
        /// The rows to write: CSV, or Parquet when the name ends in `.parquet` (a build with
        /// `--features parquet`).
        #[arg(long, default_value = "out/sweep.csv")]
        out: PathBuf,
        /// Worker threads, each with one FMU instance [default: one per core].
        #[arg(long)]
        threads: Option<usize>,
        /// Use this FMU as is instead of packaging fmus/VehicleBody.fmu when missing or stale.
        #[arg(long)]
        fmu: Option<PathBuf>,
        /// Only the runs FROM..TO (spec order, from 0, TO excluded), as rows with their index in
        /// the whole sweep: one task's share of a distributed sweep (validation/sweep_dask.py
        /// puts the shares together into the whole sweep's file, byte for byte).
        #[arg(long, value_name = "FROM..TO", value_parser = parse_runs)]
        runs: Option<std::ops::Range<usize>>,
        /// Check the spec and every vehicle, run none, and print on stdout what would run, as
        /// JSON: {"runs": N, "cycles": [the spec's cycles, files with the spec's directory]}.
        #[arg(long, conflicts_with = "runs")]
        plan: bool,
    },
    /// The linear state-space model at constant speed V on slope theta, for controller design.
    ///
    /// Exit status: 0, or 2 when the model cannot be linearized (one line on stderr says why).
    Linearize {
        /// Speed of the operating point, m/s (> 0: at standstill the model is not differentiable).
        #[arg(long = "v", value_name = "V", allow_negative_numbers = true)]
        v: f64,
        /// Road slope, rad (positive uphill).
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        theta: f64,
        /// Wind speed of the operating point, m/s (headwind positive).
        #[arg(long = "v-wind", default_value_t = 0.0, allow_negative_numbers = true)]
        v_wind: f64,
        /// A parameter of the FMU's model description, NAME=VALUE: m, g, Cr, rho_a, A_f, C_d,
        /// m_rot, F1 (repeatable).
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<Assignment>,
        /// Print JSON: {"A": [[...]], "B": ..., "C": ..., "D": ..., ...}.
        #[arg(long)]
        json: bool,
    },
    /// Road-load coefficients F = A + B v + C v²: from the parameters (--set) to A, B, C in SI
    /// and EPA units; or, given --a, --b, --c, back to Cr, F1 and C_d A_f for the mass m.
    Roadload {
        /// A parameter, NAME=VALUE: m, g, Cr, rho_a, A_f, C_d, m_rot, F1 (repeatable).
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<Assignment>,
        /// Published A (with --b and --c: convert back to Cr, F1, C_d A_f).
        #[arg(long, requires_all = ["b", "c"], allow_negative_numbers = true)]
        a: Option<f64>,
        /// Published B (may be negative, as published EPA coefficients can be).
        #[arg(long, requires_all = ["a", "c"], allow_negative_numbers = true)]
        b: Option<f64>,
        /// Published C.
        #[arg(long, requires_all = ["a", "b"], allow_negative_numbers = true)]
        c: Option<f64>,
        /// The unit of --a, --b, --c: SI (N, N/(m/s), N/(m/s)²) or EPA (lbf, lbf/mph, lbf/mph²).
        #[arg(long, value_enum, default_value_t = UnitsArg::Si)]
        units: UnitsArg,
        /// Print JSON: {"A_N": ..., "B_N_per_mps": ..., "C_N_per_mps2": ..., ...}.
        #[arg(long)]
        json: bool,
    },
    /// Fit A, B, C by least squares to a coastdown run (SAE J2263 / 40 CFR 1066.310): a CSV with
    /// a time column and a speed column (speed_mps, speed_kmh, speed_mph, or `v` in m/s as
    /// run-fmu records it; other columns are ignored), the car in neutral.
    Coastdown {
        /// The coastdown run.
        file: PathBuf,
        /// The car's parameters, NAME=VALUE: m and m_rot give the effective mass; g and rho_a the
        /// conversion back to Cr and C_d A_f.
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<Assignment>,
        /// Print JSON: {"A_N": ..., "B_N_per_mps": ..., "C_N_per_mps2": ..., "Cr": ..., ...}.
        #[arg(long)]
        json: bool,
    },
    /// Run any FMI 2.0 or FMI 3.0 Co-Simulation FMU through our loader, like fmusim (the
    /// archive's fmiVersion says which; the options are the same).
    ///
    /// Exit status: 0, or 2 when the FMU cannot be run (one line on stderr says why: not a zip,
    /// no modelDescription.xml, not Co-Simulation, no binary for this platform, a refused
    /// instantiation such as a wrong GUID or instantiationToken, ...).
    RunFmu {
        /// The .fmu file.
        fmu: PathBuf,
        /// Start time (default: the DefaultExperiment's, else 0).
        #[arg(long, allow_negative_numbers = true)]
        start: Option<f64>,
        /// Stop time (default: the DefaultExperiment's, else 1).
        #[arg(long, allow_negative_numbers = true)]
        stop: Option<f64>,
        /// Communication step (default: the DefaultExperiment's, else (stop - start) / 500).
        #[arg(long, allow_negative_numbers = true)]
        step: Option<f64>,
        /// A start value, NAME=VALUE, parsed as the variable's type (repeatable).
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<Assignment>,
        /// Input CSV: a time column (`time` or `time_s`) and one column per input, held
        /// constant between rows.
        #[arg(long)]
        input: Option<PathBuf>,
        /// Output CSV: `time` and the recorded variables (default: standard output).
        #[arg(long)]
        out: Option<PathBuf>,
        /// What to record at every communication point: NAME,NAME,... (any variables: inputs,
        /// parameters, locals, outputs) or `all` (every variable). Default: the outputs.
        #[arg(long, value_name = "NAME,...|all")]
        record: Option<String>,
        /// Turn the FMU's debug logging on and print its messages.
        #[arg(long)]
        log: bool,
    },
}

/// `FROM..TO`: a range of run indices.
fn parse_runs(s: &str) -> Result<std::ops::Range<usize>, String> {
    let bad = || format!("{s:?} is not FROM..TO (run indices from 0, TO excluded, e.g. 0..50)");
    let (a, b) = s.split_once("..").ok_or_else(bad)?;
    let a: usize = a.trim().parse().map_err(|_| bad())?;
    let b: usize = b.trim().parse().map_err(|_| bad())?;
    if a > b {
        return Err(bad());
    }
    Ok(a..b)
}

/// The VehicleBody model description, against which the `--set` of `linearize`, `roadload` and
/// `coastdown` is checked like every other `--set` (the FMU's parameters are the physics').
const VEHICLE_BODY_XML: &str = include_str!("../../../modelDescription/modelDescription.xml");

type Failure = Box<dyn std::error::Error>;

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum UnitsArg {
    Si,
    Epa,
}

/// The physics' parameters with the `--set` assignments applied: through the one parser, against
/// VehicleBody's model description, then the one name → field table of [`Params`]. `what` names
/// the command in the error for a variable that is not a parameter of the physics.
fn params_from_sets(set: &[Assignment], what: &str) -> Result<Params, Failure> {
    let md = ModelDescription::from_xml(VEHICLE_BODY_XML)?;
    let mut p = Params::default();
    for a in set {
        let (var, value) = a.resolve(&md)?;
        let field = p.get_mut(&var.name).ok_or_else(|| {
            format!(
                "--set {}: not a parameter of {what} ({})",
                a.name,
                Params::NAMES.join(", ")
            )
        })?;
        *field = value.as_f64().expect("the physics' parameters are Reals");
    }
    Ok(p)
}

/// The coefficients as `roadload` and `coastdown` print them, SI and EPA, with the parameters
/// they stand for when `back` is given.
fn print_road_load(
    co: &vehicle_physics::RoadLoadCoefficients,
    back: Option<&roadload::Recovered>,
    json: bool,
) -> Result<(), Failure> {
    let epa = roadload::Epa::from_si(co);
    if json {
        let mut j = serde_json::json!({
            "A_N": co.a_n,
            "B_N_per_mps": co.b_n_per_mps,
            "C_N_per_mps2": co.c_n_per_mps2,
            "A_lbf": epa.a_lbf,
            "B_lbf_per_mph": epa.b_lbf_per_mph,
            "C_lbf_per_mph2": epa.c_lbf_per_mph2,
        });
        if let Some(r) = back {
            j["Cr"] = r.cr.into();
            j["F1"] = r.f1.into();
            j["CdA_m2"] = r.cd_af_m2.into();
        }
        println!("{}", serde_json::to_string_pretty(&j)?);
    } else {
        // `d` decimals, never `-0.000000`; numbers past 21 characters in 6 significant digits.
        let f = |x: f64, d: usize| {
            let s = format!("{x:.d$}");
            let unsigned = s.trim_start_matches('-');
            if unsigned.chars().all(|c| c == '0' || c == '.') {
                unsigned.to_string()
            } else {
                shorten_numbers(&s)
            }
        };
        println!("A = {} N = {} lbf", f(co.a_n, 6), f(epa.a_lbf, 6));
        println!(
            "B = {} N/(m/s) = {} lbf/mph",
            f(co.b_n_per_mps, 6),
            f(epa.b_lbf_per_mph, 6)
        );
        println!(
            "C = {} N/(m/s)^2 = {} lbf/mph^2",
            f(co.c_n_per_mps2, 6),
            f(epa.c_lbf_per_mph2, 8)
        );
        if let Some(r) = back {
            println!(
                "Cr = {}, F1 = {} N/(m/s), C_d A_f = {} m^2",
                f(r.cr, 6),
                f(r.f1, 6),
                f(r.cd_af_m2, 6)
            );
        }
    }
    if let Some(note) = back.and_then(roadload::Recovered::f1_note) {
        eprintln!("note: {}", shorten_numbers(&note));
    }
    Ok(())
}

fn run(cli: Cli) -> Result<bool, Failure> {
    match cli.command {
        Command::Verify {
            cycles,
            set,
            step,
            out,
            fmu,
            strict,
            csv_step,
        } => {
            let opts = verify::Options {
                cycles,
                sets: set.into_iter().map(|a| (a.name, a.value)).collect(),
                step,
                out,
                fmu,
                strict,
                csv_step,
            };
            let outcome = verify::run(&opts, &mut std::io::stderr())?;
            print!("{}", verify::report::terminal(&outcome));
            // Once a run, on stderr; VB_NO_WIN64_WARNING=1 turns it off for Linux-only users.
            let quiet = std::env::var_os("VB_NO_WIN64_WARNING").is_some_and(|v| v == "1");
            if let (Some(w), false) = (&outcome.fmu.warning, quiet) {
                eprintln!("warning: {w} (VB_NO_WIN64_WARNING=1 turns this off)");
            }
            Ok(outcome.pass)
        }
        Command::Sweep {
            spec,
            out,
            threads,
            fmu,
            runs,
            plan,
        } => {
            let opts = vehicle_sweep::Options {
                spec,
                fmu,
                out,
                threads,
                progress: true,
                runs,
            };
            if plan {
                println!("{}", serde_json::to_string(&vehicle_sweep::plan(&opts)?)?);
            } else {
                eprintln!("{}", vehicle_sweep::run(&opts)?.line());
            }
            Ok(true)
        }
        Command::Linearize {
            v,
            theta,
            v_wind,
            set,
            json,
        } => {
            let p = params_from_sets(&set, "the linear model")?;
            let l = vehicle_linearize::linearize_in_wind(&p, v, theta, v_wind)?;
            // A trim point beyond what f64 carries (`--v 1e308`: drag of 1e616 N) is no model.
            let op = &l.point;
            let figures = [
                op.f_traction_n,
                op.f_brake_n,
                l.gain_mps_per_n,
                l.time_constant_s,
            ]
            .into_iter()
            .chain(l.a.iter().copied())
            .chain(l.b.iter().copied())
            .chain(l.c.iter().copied())
            .chain(l.d.iter().copied());
            if let Some(bad) = figures.into_iter().find(|x| !x.is_finite()) {
                return Err(format!(
                    "linearize --v {} --theta {} --v-wind {}: the operating point is beyond what \
                     the model can compute (trim F_traction = {} N, a figure is {bad}); give a \
                     speed and parameters whose forces are finite",
                    verify::report::sig(v),
                    verify::report::sig(theta),
                    verify::report::sig(v_wind),
                    verify::report::sig(op.f_traction_n)
                )
                .into());
            }
            if json {
                let text = serde_json::to_string_pretty(&vehicle_linearize::to_json(&l))?;
                println!("{text}");
            } else {
                print!("{}", shorten_numbers(&vehicle_linearize::to_text(&l)));
            }
            Ok(true)
        }
        Command::Roadload {
            set,
            a,
            b,
            c,
            units,
            json,
        } => {
            let p = params_from_sets(&set, "roadload")?;
            p.check()?;
            match (a, b, c) {
                (Some(a), Some(b), Some(c)) => {
                    let co = match units {
                        UnitsArg::Si => vehicle_physics::RoadLoadCoefficients {
                            a_n: a,
                            b_n_per_mps: b,
                            c_n_per_mps2: c,
                        },
                        UnitsArg::Epa => roadload::Epa {
                            a_lbf: a,
                            b_lbf_per_mph: b,
                            c_lbf_per_mph2: c,
                        }
                        .to_si(),
                    };
                    let back = roadload::to_params(&co, p.m, p.g, p.rho_a)?;
                    print_road_load(&co, Some(&back), json)?;
                }
                _ => print_road_load(&roadload::from_params(&p), None, json)?,
            }
            Ok(true)
        }
        Command::Coastdown { file, set, json } => {
            let p = params_from_sets(&set, "coastdown")?;
            p.check()?;
            let run =
                drive_cycles::Cycle::from_csv_path_reading(&file, drive_cycles::Reading::Run)?;
            let fit = roadload::fit_coastdown(&run, p.m, p.m_rot)?;
            let co = &fit.coefficients;
            if ![co.a_n, co.b_n_per_mps, co.c_n_per_mps2, fit.rms_residual_n]
                .iter()
                .all(|x| x.is_finite())
            {
                return Err(format!(
                    "coastdown {}: the fit is beyond what f64 carries (A = {} N, residual {} N): \
                     check the run's speeds and --set m, m_rot",
                    file.display(),
                    verify::report::sig(co.a_n),
                    verify::report::sig(fit.rms_residual_n)
                )
                .into());
            }
            // A fit of a run that is not a coastdown (accelerating, noisy) gives coefficients
            // no car has: say which file.
            let back = roadload::to_params(&fit.coefficients, p.m, p.g, p.rho_a).map_err(|e| {
                format!(
                    "coastdown {}: the fit gives no car's road load ({e}); is it a run in \
                     neutral, slowing down?",
                    file.display()
                )
            })?;
            print_road_load(&fit.coefficients, Some(&back), json)?;
            if !json {
                println!(
                    "{} samples, rms residual {:.3} N",
                    fit.samples, fit.rms_residual_n
                );
            }
            Ok(true)
        }
        Command::RunFmu {
            fmu,
            start,
            stop,
            step,
            set,
            input,
            out,
            record,
            log,
        } => {
            let opts = fmi2_loader::run::RunOptions {
                fmu,
                start_time: start,
                stop_time: stop,
                step_size: step,
                start_values: set,
                input_csv: input,
                output_csv: out.clone(),
                record: record.as_deref().map_or(Record::Outputs, Record::parse),
                logging_on: log,
            };
            let report = fmi2_loader::run::run_fmu(&opts)?;
            for line in &report.log {
                eprintln!("{}", shorten_numbers(&line.to_string()));
            }
            if out.is_none() {
                print!("{}", report.to_csv());
            }
            let line = format!(
                "{}: {} steps of {} s from {} to {}{}",
                report.model_name,
                report.steps,
                report.step_size,
                report.start_time,
                report.stop_time,
                report.terminated_early.map_or(String::new(), |t| format!(
                    " (the FMU ended the run at {t})"
                ))
            );
            eprintln!("{}", shorten_numbers(&line));
            Ok(true)
        }
        Command::Package { out, platform } => {
            let mut platforms: Vec<package::Platform> = Vec::new();
            for arg in platform {
                let these = match arg {
                    PlatformArg::Auto => {
                        let (buildable, left_out) = package::buildable_platforms();
                        for (name, missing) in &left_out {
                            eprintln!(
                                "note: {name} left out: missing {}",
                                package::describe_missing(missing)
                            );
                        }
                        buildable
                    }
                    PlatformArg::Host => vec![package::Platform::host().ok_or_else(|| {
                        format!(
                            "this machine ({} {}) is not a platform FMUs of ours can carry",
                            std::env::consts::OS,
                            std::env::consts::ARCH
                        )
                    })?],
                    PlatformArg::Linux64 => vec![package::LINUX64],
                    PlatformArg::Win64 => vec![package::WIN64],
                    PlatformArg::Aarch64Linux => vec![package::AARCH64_LINUX],
                    PlatformArg::Darwin => package::platforms_named("darwin"),
                    PlatformArg::All => package::PLATFORMS.to_vec(),
                };
                for p in these {
                    if !platforms.contains(&p) {
                        platforms.push(p);
                    }
                }
            }
            // The archive's order is the table's, whatever the order asked for.
            platforms.sort_by_key(|p| package::PLATFORMS.iter().position(|q| q == p));
            let mut folders: Vec<_> = platforms.iter().map(|p| p.folder).collect();
            folders.dedup();
            let folders = folders.join(", ");
            if let Some(out) = out {
                verify::vehicle_body_source()?.package(&out, &platforms)?;
                println!("wrote {} ({folders})", out.display());
                return Ok(true);
            }
            let root = package::workspace_root()?;
            let written = test_bench::package(&root, &root.join("fmus"), &platforms)?;
            for fmu in &written.fmus {
                println!("wrote {} ({folders})", fmu.display());
            }
            // The FMI 3.0 archive of VehicleBody: the binaries just built (they export fmi3*
            // too), in the FMI 3 platform folders.
            let body = verify::vehicle_body_source()?;
            let binaries: Vec<_> = platforms
                .iter()
                .map(|&p| (p, body.library_path(p)))
                .collect();
            let fmi2 = body.default_fmu_path()?;
            let fmi3 = root
                .join("fmus")
                .join("fmi3")
                .join(fmi2.file_name().unwrap_or_default());
            body.write_fmu3(&fmi3, &binaries)?;
            let tuples: Vec<_> = platforms.iter().map(|p| p.fmi3_folder).collect();
            println!("wrote {} ({})", fmi3.display(), tuples.join(", "));
            println!("wrote {}", written.ssp.display());
            Ok(true)
        }
    }
}

/// Numbers as people read them, in every message: `verify::report::tidy_numbers`.
fn shorten_numbers(text: &str) -> String {
    verify::report::tidy_numbers(text)
}

/// Exit status 0: done and every verdict passed; 1: a verdict failed; 2: an error (bad input,
/// the FMU cannot be built or loaded), as clap's usage errors are.
fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        // Usage errors, as clap prints them, but with the numbers they echo as `sig` writes
        // them (no 300 digits, no `-0`); help and version as clap prints them.
        Err(e) if e.use_stderr() => {
            eprint!("{}", shorten_numbers(&e.render().to_string()));
            return ExitCode::from(verify::EXIT_ERROR);
        }
        Err(e) => e.exit(),
    };
    match run(cli) {
        Ok(true) => ExitCode::from(verify::EXIT_PASS),
        Ok(false) => ExitCode::from(verify::EXIT_FAIL),
        Err(error) => {
            // One line: an FMU's log lines, which some errors carry, are joined with "; ".
            let text = shorten_numbers(&error.to_string());
            let lines: Vec<&str> = text
                .lines()
                .map(str::trim)
                .filter(|l| !l.is_empty())
                .collect();
            eprintln!("error: {}", lines.join("; "));
            ExitCode::from(verify::EXIT_ERROR)
        }
    }
}
