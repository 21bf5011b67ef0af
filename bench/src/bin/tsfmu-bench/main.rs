//! `tsfmu-bench`: the side-by-side measurements of BENCHMARKS.md (run by scripts/bench.sh).
//! Each subcommand prints a markdown section and writes its numbers to `<out>/<name>.json`.

mod accuracy;
mod design;
mod py;
mod scaling;
mod step;
mod whole;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser)]
#[command(about = "tsfmu benchmarks, peers measured in the same run")]
struct Cli {
    /// Where the JSON results (and intermediate files) go.
    #[arg(long, default_value = "target/bench", global = true)]
    out: PathBuf,
    /// Python interpreter with fmpy, pythonfmu, numpy, scipy, cvxpy.
    #[arg(long, default_value = ".venv/bin/python", global = true)]
    python: PathBuf,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// 1. Controller and plant step: C reference, runtime, FMU, pythonfmu FMU through fmpy.
    Step(step::Args),
    /// 2. Whole Fig. 1 run: built-in master, fmpy, numpy.
    Whole(whole::Args),
    /// 3. Design: in-process and whole-process, against cvxpy + Clarabel.
    Design(design::Args),
    /// 4. Scaling of design and step time in s, n_x, n_y.
    Scaling(scaling::Args),
    /// 5. Accuracy against the Filippov reference versus step cost.
    Accuracy(accuracy::Args),
}

/// One section of the report.
pub struct Section {
    pub name: &'static str,
    pub markdown: String,
    pub json: serde_json::Value,
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    std::fs::create_dir_all(&cli.out).with_context(|| format!("creating {}", cli.out.display()))?;
    let ctx = Ctx {
        out: cli.out,
        python: cli.python,
    };
    let section = match &cli.command {
        Command::Step(a) => step::run(&ctx, a)?,
        Command::Whole(a) => whole::run(&ctx, a)?,
        Command::Design(a) => design::run(&ctx, a)?,
        Command::Scaling(a) => scaling::run(&ctx, a)?,
        Command::Accuracy(a) => accuracy::run(&ctx, a)?,
    };
    let path = ctx.out.join(format!("{}.json", section.name));
    std::fs::write(&path, serde_json::to_string_pretty(&section.json)?)
        .with_context(|| format!("writing {}", path.display()))?;
    println!("{}", section.markdown);
    Ok(())
}

/// Settings shared by the subcommands.
pub struct Ctx {
    pub out: PathBuf,
    pub python: PathBuf,
}

/// Ratio formatting: two significant digits are all the noise allows.
pub fn ratio(x: f64) -> String {
    if x >= 100.0 {
        format!("{x:.0}")
    } else if x >= 10.0 {
        format!("{x:.1}")
    } else {
        format!("{x:.2}")
    }
}
