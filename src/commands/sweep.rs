//! `tsfmu sweep SPEC.toml --out DIR`: the closed loop once per scenario of the spec, on all cores
//! ([`crate::sweep`], docs/sweeps.md).

use crate::sweep::{export, plan, plot, run, spec, summary, table, SpecError};
use anyhow::{Context, Result};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct SweepArgs {
    /// The sweep specification (docs/sweeps.md).
    pub spec: PathBuf,
    /// Output folder: results.csv, summary.json, success_map.png, histograms.png.
    #[arg(long)]
    pub out: PathBuf,
    /// Worker threads, each with its own FMU instances (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Only check the spec, export the FMUs if asked, and write DIR/plan.json (what the Dask
    /// path runs); no co-simulation.
    #[arg(long)]
    pub plan_only: bool,
    /// Run at most this many of the remaining scenarios, then stop (the table stays partial;
    /// run again to resume).
    #[arg(long, hide = true)]
    pub limit: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

pub fn run(args: &SweepArgs) -> Result<()> {
    let spec = spec::Spec::load(&args.spec)?;
    if let Some(0) = args.threads {
        return Err(SpecError("--threads must be at least 1".into()).into());
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create the output folder {}", args.out.display()))?;
    let mut prepared = export::prepare(&spec, &args.out)?;
    let scenarios = plan::plan(&spec, prepared.controllers.len());
    export::validate_values(&spec, &prepared, &scenarios)?;
    prepared.commit()?;
    let layout = table::Layout {
        variants: prepared.controllers.iter().map(|c| c.0.clone()).collect(),
        inputs: spec.vary.iter().map(|v| v.column()).collect(),
    };
    if args.plan_only {
        let path = export::write_plan(&spec, &prepared, &layout, &scenarios, &args.out)?;
        println!(
            "plan: {} ({} scenarios, {} controller(s))",
            path.display(),
            scenarios.len(),
            prepared.controllers.len()
        );
        return Ok(());
    }
    let threads = args
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let outcome = run::run(
        &spec,
        &prepared,
        &layout,
        &scenarios,
        &args.out,
        threads,
        args.limit,
        !args.quiet,
    )?;
    if outcome.rows.len() < scenarios.len() {
        println!(
            "stopped after {} of {} scenarios ({} this time): {} holds them; run again to resume",
            outcome.rows.len(),
            scenarios.len(),
            outcome.ran,
            args.out.join(table::PARTIAL).display()
        );
        return Ok(());
    }
    let table_path = table::finish(&args.out, &layout, &outcome.rows)?;
    let summary = summary::Summary::of(&layout, &outcome.rows)?;
    let mut files = crate::package::atomic::FileSet::new();
    let json = summary.json(&spec, &prepared, threads, &outcome);
    files.stage(
        &args.out.join("summary.json"),
        (serde_json::to_string_pretty(&json)? + "\n").as_bytes(),
    )?;
    let pngs = plot::render(&spec, &prepared, &layout, &summary)?;
    for (name, bytes) in &pngs {
        files.stage(&args.out.join(name), bytes)?;
    }
    files.commit()?;
    println!(
        "{} scenarios ({} run now in {:.2} s on {} thread(s), {} resumed): {} converged, {} \
         failed runs",
        scenarios.len(),
        outcome.ran,
        outcome.wall,
        threads,
        scenarios.len() - outcome.ran,
        summary.converged,
        summary.failed
    );
    println!("table:   {}", table_path.display());
    println!("summary: {}", args.out.join("summary.json").display());
    for (name, _) in &pngs {
        println!("plot:    {}", args.out.join(name).display());
    }
    Ok(())
}
