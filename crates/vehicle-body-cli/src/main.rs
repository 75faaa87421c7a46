//! `vehicle-body`: package the FMU, run FMUs, verify the drive cycles.

use clap::Parser;
use fmi2_loader::run::Record;
use fmi2_loader::{Assignment, ModelDescription};
use fmu_package as package;
use std::process::ExitCode;
use vehicle_body_cli::{Cli, Command, PlatformArg, UnitsArg};
use vehicle_physics::Params;
use vehicle_roadload as roadload;
use vehicle_verify as verify;

/// The VehicleBody model description, against which the `--set` of `linearize`, `roadload` and
/// `coastdown` is checked like every other `--set` (the FMU's parameters are the physics').
const VEHICLE_BODY_XML: &str = include_str!("../../../modelDescription/modelDescription.xml");

type Failure = Box<dyn std::error::Error>;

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
            let (outcome, written) = verify::run(&opts, &mut std::io::stderr())?;
            print!("{}", verify::report::terminal(&outcome, &written));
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
            // The platform folders of an archive of `version`, as the archive lists them.
            let folders = |version| {
                let mut f: Vec<_> = platforms.iter().map(|p| p.folder_in(version)).collect();
                f.dedup();
                f.join(", ")
            };
            if let Some(out) = out {
                verify::vehicle_body_source()?.package(&out, &platforms)?;
                println!(
                    "wrote {} ({})",
                    out.display(),
                    folders(package::FmiVersion::Fmi2)
                );
                return Ok(true);
            }
            let root = package::workspace_root()?;
            let written = test_bench::package(&root, &root.join("fmus"), &platforms)?;
            for a in &written.archives {
                println!("wrote {} ({})", a.path.display(), folders(a.version));
            }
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
