//! `vehicle-body`: package the FMU, run FMUs, verify the drive cycles.

use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;
use std::process::ExitCode;
use vehicle_body::cycles::Cycle;
use vehicle_body::demand::{self, Limits};
use vehicle_body::model::Params;
use vehicle_body::package;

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
    Linux64,
    Win64,
    All,
}

#[derive(Subcommand)]
enum Command {
    /// Build the FMU's library in release mode and write fmus/VehicleBody.fmu.
    Package {
        /// Where to write the FMU.
        #[arg(long, default_value_os_t = package::default_fmu_path())]
        out: PathBuf,
        /// Which platform binaries to put in the FMU.
        #[arg(long, value_enum, default_value_t = PlatformArg::Linux64)]
        platform: PlatformArg,
    },
    /// Package the FMU and verify the paper's force demand of the three drive cycles.
    Verify,
    /// The linear state-space model at constant speed V on slope theta, for controller design.
    Linearize {
        /// Speed of the operating point, m/s (> 0: at standstill the model is not differentiable).
        #[arg(long = "v", value_name = "V", allow_negative_numbers = true)]
        v: f64,
        /// Road slope, rad (positive uphill).
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        theta: f64,
        /// A parameter, NAME=VALUE: m, g, Cr, rho_a, A_f, C_d (repeatable).
        #[arg(long = "set", value_name = "NAME=VALUE", value_parser = parse_assignment)]
        set: Vec<(String, String)>,
        /// Print JSON: {"A": [[...]], "B": ..., "C": ..., "D": ..., ...}.
        #[arg(long)]
        json: bool,
    },
    /// Run any FMI 2.0 Co-Simulation FMU through our loader, like fmusim.
    RunFmu {
        /// The .fmu file.
        fmu: PathBuf,
        /// Start time (default: the DefaultExperiment's, else 0).
        #[arg(long)]
        start: Option<f64>,
        /// Stop time (default: the DefaultExperiment's, else 1).
        #[arg(long)]
        stop: Option<f64>,
        /// Communication step (default: the DefaultExperiment's, else (stop - start) / 500).
        #[arg(long)]
        step: Option<f64>,
        /// A start value, NAME=VALUE, parsed as the variable's type (repeatable).
        #[arg(long = "set", value_name = "NAME=VALUE", value_parser = parse_assignment)]
        set: Vec<(String, String)>,
        /// Input CSV: a `time` column, then one column per input, held constant between rows.
        #[arg(long)]
        input: Option<PathBuf>,
        /// Output CSV: `time` and every output (default: standard output).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Turn the FMU's debug logging on and print its messages.
        #[arg(long)]
        log: bool,
    },
}

/// `NAME=VALUE` for `--set`.
fn parse_assignment(s: &str) -> Result<(String, String), String> {
    match s.split_once('=') {
        Some((name, value)) if !name.trim().is_empty() => {
            Ok((name.trim().to_string(), value.trim().to_string()))
        }
        _ => Err(format!("{s:?} is not NAME=VALUE")),
    }
}

fn run(cli: Cli) -> Result<bool, Box<dyn std::error::Error>> {
    match cli.command {
        Command::Verify => verify(),
        Command::Linearize {
            v,
            theta,
            set,
            json,
        } => {
            let mut p = Params::default();
            for (name, value) in &set {
                let x: f64 = value
                    .parse()
                    .map_err(|_| format!("--set {name}={value}: {value:?} is not a number"))?;
                let field = match name.as_str() {
                    "m" => &mut p.m,
                    "g" => &mut p.g,
                    "Cr" => &mut p.cr,
                    "rho_a" => &mut p.rho_a,
                    "A_f" => &mut p.a_f,
                    "C_d" => &mut p.c_d,
                    _ => {
                        return Err(format!(
                            "--set {name}: not a parameter of the linear model (m, g, Cr, rho_a, A_f, C_d)"
                        )
                        .into());
                    }
                };
                *field = x;
            }
            let l = vehicle_body::linearize::linearize(&p, v, theta)?;
            if json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&vehicle_body::linearize::to_json(&l))?
                );
            } else {
                print!("{}", vehicle_body::linearize::to_text(&l));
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
            log,
        } => {
            let opts = vehicle_body::loader::run::RunOptions {
                fmu,
                start_time: start,
                stop_time: stop,
                step_size: step,
                start_values: set,
                input_csv: input,
                output_csv: out.clone(),
                logging_on: log,
            };
            let report = vehicle_body::loader::run::run_fmu(&opts)?;
            for line in &report.log {
                eprintln!("{line}");
            }
            if out.is_none() {
                print!("{}", report.to_csv());
            }
            eprintln!(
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
            Ok(true)
        }
        Command::Package { out, platform } => {
            let platforms = match platform {
                PlatformArg::Linux64 => vec![package::LINUX64],
                PlatformArg::Win64 => vec![package::WIN64],
                PlatformArg::All => vec![package::LINUX64, package::WIN64],
            };
            let mut binaries = Vec::new();
            for p in platforms {
                binaries.push((p, package::build_library(p)?));
            }
            package::write_fmu(&out, &binaries)?;
            let folders: Vec<_> = binaries.iter().map(|(p, _)| p.folder).collect();
            println!("wrote {} ({})", out.display(), folders.join(", "));
            Ok(true)
        }
    }
}

/// The demand table beside the paper's Table 2; `Ok(false)` when a verdict fails.
fn verify() -> Result<bool, Box<dyn std::error::Error>> {
    let fmu = package::default_fmu_path();
    package::write_fmu(
        &fmu,
        &[(package::LINUX64, package::build_library(package::LINUX64)?)],
    )?;
    println!("packaged {}", fmu.display());
    let params = Params::default();
    let limits = Limits::default();
    let mut all_pass = true;
    println!(
        "{:<12} {:>12} {:>12} {:>11} {:>14} {:>12}  verdict",
        "cycle", "traction N", "brake N", "power kW", "paper trac. N", "paper brake N"
    );
    for cycle in Cycle::builtins() {
        let s = demand::summarize(&cycle, &params, 0.0);
        let verdict = limits.check(&s);
        let paper = demand::paper_table2(cycle.name());
        all_pass &= verdict.pass;
        println!(
            "{:<12} {:>12.1} {:>12.1} {:>11.2} {:>14} {:>12}  {}",
            cycle.name(),
            s.peak_traction_n,
            s.peak_brake_n,
            s.peak_power_w / 1e3,
            paper.map_or("-".into(), |p| format!("{:.0}", p.max_traction_n)),
            paper.map_or("-".into(), |p| format!("{:.0}", p.max_brake_n)),
            if verdict.pass {
                "pass".to_string()
            } else {
                format!("FAIL: {}", verdict.reasons.join("; "))
            }
        );
    }
    Ok(all_pass)
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::FAILURE,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
