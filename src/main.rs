//! The `tsfmu` command line: clap parses, [`tsfmu::commands`] does the work.
#![forbid(unsafe_code)]

use clap::{Parser, Subcommand};
use std::process::ExitCode;
use tsfmu::commands::{design, export, fig1, simulate, sweep};

#[derive(Parser)]
#[command(name = "tsfmu", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Design the observer and controller for a TS model (default: the paper's example).
    Design(design::DesignArgs),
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
    let result = match cli.command {
        Command::Design(args) => design::run(&args),
        Command::Export(args) => export::run(&args),
        Command::Simulate(args) => simulate::run(&args),
        Command::Fig1(args) => fig1::run(&args),
        Command::Sweep(args) => sweep::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("tsfmu: error: {e:#}");
            if tsfmu::interrupt::requested() {
                return ExitCode::from(tsfmu::interrupt::EXIT_STATUS);
            }
            // A bad sweep spec is a usage error, like a bad argument (clap exits 2 too).
            if e.downcast_ref::<tsfmu::sweep::SpecError>().is_some() {
                return ExitCode::from(2);
            }
            ExitCode::FAILURE
        }
    }
}
