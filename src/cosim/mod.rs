//! The built-in co-simulation master: loads the controller and plant FMUs, couples them at a fixed
//! communication step, records the closed loop, and writes it as CSV and PNG.
//!
//! The coupling (order of calls, communication grid) is documented in [`master`]; the command is
//! [`crate::commands::simulate`].

pub mod csv;
pub mod decimate;
pub(crate) mod fmu_log;
pub mod master;
pub mod plot;
mod progress;
pub mod slave;
pub mod structure;
pub mod symbols;
pub mod trajectory;
pub mod unpack;

pub use master::Slave;
pub use trajectory::{LastRow, Record, Signal, Source, Trajectory};

use anyhow::Result;
use std::path::Path;

/// How the two slaves exchange values within a communication step (see [`master`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Coupling {
    /// Plant first, the controller then sees y(t_{k+1}).
    #[default]
    GaussSeidel,
    /// Both step with the values exchanged at t_k.
    Jacobi,
}

impl std::str::FromStr for Coupling {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().replace(['-', '_'], "").as_str() {
            "gaussseidel" | "gs" => Ok(Coupling::GaussSeidel),
            "jacobi" => Ok(Coupling::Jacobi),
            _ => Err(format!(
                "unknown coupling `{s}` (expected gauss-seidel or jacobi)"
            )),
        }
    }
}

#[derive(Clone, Debug)]
pub struct SimOptions {
    /// Communication step h [s].
    pub step: f64,
    /// Stop time [s]; the run starts at 0.
    pub stop: f64,
    pub coupling: Coupling,
    /// Start values set before initialisation, e.g. `("alpha", 16.0)`; Integer variables take
    /// whole numbers (`("injection", 1.0)`), Boolean ones 0 or 1.
    pub overrides_controller: Vec<(String, f64)>,
    /// Start values set before initialisation, e.g. `("x0[1]", 1.0)`.
    pub overrides_plant: Vec<(String, f64)>,
    /// Show a progress bar (only on a terminal, only for long runs).
    pub progress: bool,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            step: 1e-3,
            stop: 10.0,
            coupling: Coupling::GaussSeidel,
            overrides_controller: Vec::new(),
            overrides_plant: Vec::new(),
            progress: false,
        }
    }
}

/// Parses a `NAME=VALUE` start-value override (for the CLI), e.g. `x0[1]=0.5`.
pub fn parse_override(s: &str) -> Result<(String, f64), String> {
    let (name, value) = s
        .split_once('=')
        .ok_or_else(|| format!("start value `{s}` is not of the form NAME=VALUE"))?;
    let name = name.trim();
    if name.is_empty() {
        return Err(format!("start value `{s}` has no variable name"));
    }
    let v: f64 = value
        .trim()
        .parse()
        .map_err(|_| format!("start value `{s}`: `{}` is not a number", value.trim()))?;
    Ok((name.to_string(), v))
}

/// Co-simulates `controller` and `plant` (two FMI 2.0 co-simulation .fmu files) with the fixed-step
/// master of [`master`] and returns one row per communication point.
pub fn simulate(controller: &Path, plant: &Path, opts: &SimOptions) -> Result<Trajectory> {
    let mut traj = Trajectory::default();
    simulate_into(controller, plant, opts, &mut traj)?;
    Ok(traj)
}

/// [`simulate`], handing each row to `out` as it is recorded: a run of any length in bounded
/// memory when `out` streams (e.g. [`csv::CsvWriter`], [`decimate::Decimator`]).
pub fn simulate_into(
    controller: &Path,
    plant: &Path,
    opts: &SimOptions,
    out: &mut dyn Record,
) -> Result<()> {
    // Everything that can be checked without loading a binary is checked first.
    master::Grid::new(opts.step, opts.stop)?;
    let plant = slave::Fmu::open("plant", plant)?;
    let controller = slave::Fmu::open("controller", controller)?;
    master::check_links(
        (plant.label(), plant.variables()),
        (controller.label(), controller.variables()),
    )?;
    plant.check_start_values(&opts.overrides_plant)?;
    controller.check_start_values(&opts.overrides_controller)?;
    let mut plant_fmu = plant.instantiate()?;
    let mut ctrl_fmu = controller.instantiate()?;
    plant_fmu.set_start_values(&opts.overrides_plant)?;
    ctrl_fmu.set_start_values(&opts.overrides_controller)?;
    master::run_into(&mut plant_fmu, &mut ctrl_fmu, opts, out)
}
