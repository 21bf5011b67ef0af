//! tsfmu: design a sliding-mode-observer-based fuzzy controller for a TS model and export it as
//! FMI 2.0 co-simulation FMUs.

mod atomic;
mod binaries;
mod design_cmd;
mod export;
mod fig1;
mod fmu_archive;
mod simulate;
mod ssp;
mod sweep;

use anyhow::Result;
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// The FMU binaries, built and embedded by build.rs.
#[allow(dead_code)]
mod fmu_binaries {
    pub const CONTROLLER: &[u8] = include_bytes!(env!("TSFMU_CONTROLLER_SO"));
    pub const PLANT: &[u8] = include_bytes!(env!("TSFMU_PLANT_SO"));
}

#[derive(Parser)]
#[command(name = "tsfmu", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Design the observer and controller for a TS model (default: the paper's example).
    Design(design_cmd::DesignArgs),
    /// Co-simulate a controller FMU with a plant FMU with the built-in master (CSV, PNG).
    Simulate(simulate::SimulateArgs),
    /// The whole job on the paper example: design, export both FMUs, co-simulate, Fig. 1 PNG.
    Fig1(fig1::Fig1Args),
    /// Export the controller and plant as FMI 2.0 co-simulation FMUs (controller.fmu, plant.fmu).
    Export(export::ExportArgs),
    /// Many co-simulations over varied parameters and start values, on all cores (docs/sweeps.md).
    Sweep(sweep::SweepArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result: Result<()> = match cli.command {
        Command::Design(args) => design_cmd::run(&args),
        Command::Export(args) => export::run(&args),
        Command::Simulate(args) => simulate::run_cli(&args),
        Command::Fig1(args) => fig1::run(&args),
        Command::Sweep(args) => sweep::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("tsfmu: error: {e:#}");
            // A bad sweep spec is a usage error, like a bad argument (clap exits 2 too).
            if e.downcast_ref::<sweep::SpecError>().is_some() {
                return ExitCode::from(2);
            }
            ExitCode::FAILURE
        }
    }
}

/// Read a model file, or the embedded paper example when none is given.
pub fn load_model(path: Option<&PathBuf>) -> Result<ts_model::TsModel> {
    match path {
        None => Ok(ts_model::TsModel::paper()),
        Some(p) => {
            // Regular files only, non-blocking, capped: a FIFO must not make tsfmu wait.
            let text = ts_model::regular_file::read_regular_to_string(
                p,
                ts_model::regular_file::MAX_FILE_BYTES,
            )
            .map_err(|e| anyhow::anyhow!("cannot read model file {}: {e}", p.display()))?;
            Ok(ts_model::file::parse_model(
                &text,
                &p.display().to_string(),
            )?)
        }
    }
}
