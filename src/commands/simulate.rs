//! `tsfmu simulate`: co-simulate a controller and a plant FMU, write CSV and/or PNG. The rows
//! stream to the CSV and to a decimated copy for the PNG, so a run of any length needs bounded
//! memory.

use crate::cosim::csv::CsvWriter;
use crate::cosim::decimate::Decimator;
use crate::cosim::plot;
use crate::cosim::Source;
use crate::cosim::{parse_override, simulate_into, Coupling, LastRow, Record, Signal, SimOptions};
use crate::package::atomic;
use anyhow::Result;
use std::io::BufWriter;
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args, Debug)]
pub struct SimulateArgs {
    /// The controller FMU (inputs y[j]; outputs u[k], x_hat[i], e_y[j]); or --controller.
    #[arg(
        required_unless_present = "controller_flag",
        conflicts_with = "controller_flag"
    )]
    pub controller: Option<PathBuf>,
    /// The plant FMU (inputs u[k]; outputs y[j], x[i]); or --plant.
    #[arg(required_unless_present = "plant_flag", conflicts_with = "plant_flag")]
    pub plant: Option<PathBuf>,
    /// The controller FMU, as a flag.
    #[arg(long = "controller", id = "controller_flag", value_name = "CONTROLLER")]
    pub controller_flag: Option<PathBuf>,
    /// The plant FMU, as a flag.
    #[arg(long = "plant", id = "plant_flag", value_name = "PLANT")]
    pub plant_flag: Option<PathBuf>,
    /// Communication step h [s].
    #[arg(long, default_value_t = 1e-3)]
    pub step: f64,
    /// Stop time [s].
    #[arg(long, default_value_t = 10.0)]
    pub stop: f64,
    /// gauss-seidel (plant first, the controller sees y(t_{k+1})) or jacobi.
    #[arg(long, default_value = "gauss-seidel")]
    pub coupling: Coupling,
    /// Start value of a controller variable, NAME=VALUE (repeatable), e.g. alpha=16.
    #[arg(long = "set-controller", value_name = "NAME=VALUE", value_parser = parse_override)]
    pub set_controller: Vec<(String, f64)>,
    /// Start value of a plant variable, NAME=VALUE (repeatable), e.g. x0[1]=0.5.
    #[arg(long = "set-plant", value_name = "NAME=VALUE", value_parser = parse_override)]
    pub set_plant: Vec<(String, f64)>,
    /// Write the trajectory as CSV (t,x1..,xh1..,u..).
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Write a PNG of the states and estimates.
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Title of the PNG.
    #[arg(
        long,
        default_value = "Closed loop: plant states x and observer estimates x_hat"
    )]
    pub title: String,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

pub fn run(args: &SimulateArgs) -> Result<()> {
    let opts = SimOptions {
        step: args.step,
        stop: args.stop,
        coupling: args.coupling,
        overrides_controller: args.set_controller.clone(),
        overrides_plant: args.set_plant.clone(),
        progress: !args.quiet,
    };
    let started = Instant::now();
    // clap guarantees one of each pair.
    let controller = args.controller.as_ref().or(args.controller_flag.as_ref());
    let plant = args.plant.as_ref().or(args.plant_flag.as_ref());
    let (Some(controller), Some(plant)) = (controller, plant) else {
        anyhow::bail!("simulate needs a controller FMU and a plant FMU");
    };
    // The outputs are checked before the run and written as a set after it.
    for p in args.csv.iter().chain(args.png.iter()) {
        atomic::check_output(p)?;
    }
    if let (Some(a), Some(b)) = (&args.csv, &args.png) {
        if a == b {
            anyhow::bail!("--csv and --png name the same file {}", a.display());
        }
    }
    crate::interrupt::install()?;
    // The rows stream to the CSV and to a decimated copy for the PNG: any --stop runs in
    // bounded memory.
    let csv = match &args.csv {
        Some(p) => Some(CsvWriter::new(BufWriter::new(atomic::Staged::create(p)?))),
        None => None,
    };
    let png = args.png.as_ref().map(|_| Decimator::new(args.step));
    let mut rec = (LastRow::default(), (Optional(csv), Optional(png)));
    simulate_into(controller, plant, &opts, &mut rec)?;
    let wall = started.elapsed().as_secs_f64();
    let (last, (Optional(csv), Optional(png))) = rec;
    let mut outputs = atomic::FileSet::new();
    if let Some(w) = csv {
        let staged = w
            .into_inner()
            .into_inner()
            .map_err(|e| anyhow::Error::new(e.into_error()).context("writing the CSV"))?;
        outputs.add(staged)?;
    }
    if let (Some(p), Some(d)) = (&args.png, png) {
        let traj = d.finish();
        let run = plot::Run {
            label: "",
            traj: &traj,
        };
        outputs.stage(p, &plot::render_png(&args.title, &[run])?)?;
    }
    outputs.commit()?;
    print_summary(&last, wall);
    Ok(())
}

/// A recorder that may be absent (no --csv, no --png).
struct Optional<R>(Option<R>);

impl<R: Record> Record for Optional<R> {
    fn begin(&mut self, signals: &[(Source, String)], rows: usize) -> Result<()> {
        self.0.as_mut().map_or(Ok(()), |r| r.begin(signals, rows))
    }

    fn row(&mut self, t: f64, values: &[f64]) -> Result<()> {
        self.0.as_mut().map_or(Ok(()), |r| r.row(t, values))
    }
}

/// The line on stderr after a run: steps, wall time, the final x, x_hat and u.
fn print_summary(last: &LastRow, wall: f64) {
    let traj = &last.last;
    let fmt = |v: Vec<(usize, &Signal)>| {
        v.iter()
            .map(|(_, s)| format!("{:.6}", s.values[0]))
            .collect::<Vec<_>>()
            .join(", ")
    };
    eprintln!(
        "{} communication steps in {wall:.2} s; at t = {}: x = [{}], x_hat = [{}], u = [{}]",
        last.rows - 1,
        traj.t[0],
        fmt(traj.states()),
        fmt(traj.estimates()),
        fmt(traj.commands()),
    );
}
