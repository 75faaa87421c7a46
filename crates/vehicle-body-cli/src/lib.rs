//! The `vehicle-body` command's arguments: the clap definition the program parses, as a library
//! so that the docs generator (`cargo xtask docs`, docs/cli.md) reads the same definition.

use clap::{CommandFactory, Parser, Subcommand, ValueEnum};
use fmi2_loader::Assignment;
use std::path::PathBuf;
use vehicle_verify as verify;

/// The command's clap definition, for the docs generator.
pub fn command() -> clap::Command {
    Cli::command()
}

#[derive(Parser)]
#[command(
    name = "vehicle-body",
    version,
    about = "The VehicleBody FMU: package, run, verify"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum PlatformArg {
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
pub enum Command {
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

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum UnitsArg {
    Si,
    Epa,
}
