//! `vehicle-body`: package the FMU, run FMUs, verify the drive cycles.

use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;
use std::process::ExitCode;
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
}

fn run(cli: Cli) -> Result<(), Box<dyn std::error::Error>> {
    match cli.command {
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
            Ok(())
        }
    }
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
