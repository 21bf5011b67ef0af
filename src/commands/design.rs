//! `tsfmu design [MODEL.toml] [--out design.json] [--verify-gains]`.

use super::load_model;
use crate::package::atomic;
use anyhow::{bail, Result};
use std::path::PathBuf;
use ts_design::{Block22, BoundsChoice, DesignOptions, MarginSolve, Reading};
use ts_model::model::Objective;

#[derive(clap::Args)]
pub struct DesignArgs {
    /// The TS model file (TOML); default: the paper's example (59)-(62).
    pub model: Option<PathBuf>,
    /// Where to write the design file.
    #[arg(long, default_value = "design.json")]
    pub out: PathBuf,
    /// Also verify the model's published gains K_l: find H and eps that certify them.
    #[arg(long)]
    pub verify_gains: bool,
    /// Export the published gains instead of the designed ones (they are verified first).
    #[arg(long)]
    pub use_published_gains: bool,
    /// lambda of (47) and (55)-(58); default: the model file's.
    #[arg(long)]
    pub lambda: Option<f64>,
    /// Controller objective: feasibility, min-gain or max-margin; default: the model file's.
    #[arg(long, value_parser = parse_objective)]
    pub objective: Option<Objective>,
    /// Bounds of the Theorem: stated (the file's) or computed (a posteriori over the region).
    #[arg(long, value_parser = parse_bounds)]
    pub bounds: Option<BoundsChoice>,
    /// Conditions checked: sound (docs/certificate.md, the default) or paper (the printed
    /// (46)-(47) and the paper's (2,2) block: not a proof, kept for comparison).
    #[arg(long, value_parser = parse_reading, default_value = "sound")]
    pub reading: Reading,
    /// Refuse a design whose SDPs are estimated to need more memory than this (GB, default 4).
    #[arg(long, value_name = "GB")]
    pub max_memory: Option<f64>,
    /// The certificate's H, mu: auto (a max-margin re-solve for the exported K when the
    /// controller SDP has at most 1000 rows), always, or never (the design's own H, mu).
    #[arg(long, value_parser = parse_margin, default_value = "auto")]
    pub margin: MarginSolve,
}

fn parse_margin(s: &str) -> Result<MarginSolve, String> {
    match s {
        "auto" => Ok(MarginSolve::Auto),
        "always" => Ok(MarginSolve::Always),
        "never" => Ok(MarginSolve::Never),
        _ => Err(format!("unknown margin {s:?} (auto, always, never)")),
    }
}

fn parse_reading(s: &str) -> Result<Reading, String> {
    match s {
        "sound" => Ok(Reading::Sound),
        "paper" => Ok(Reading::Paper),
        _ => Err(format!("unknown reading {s:?} (sound, paper)")),
    }
}

fn parse_objective(s: &str) -> Result<Objective, String> {
    match s {
        "feasibility" => Ok(Objective::Feasibility),
        "min-gain" => Ok(Objective::MinGain),
        "max-margin" => Ok(Objective::MaxMargin),
        _ => Err(format!(
            "unknown objective {s:?} (feasibility, min-gain, max-margin)"
        )),
    }
}

fn parse_bounds(s: &str) -> Result<BoundsChoice, String> {
    match s {
        "stated" => Ok(BoundsChoice::Stated),
        "computed" => Ok(BoundsChoice::Computed),
        _ => Err(format!("unknown bounds {s:?} (stated, computed)")),
    }
}

impl DesignArgs {
    pub fn options(&self) -> DesignOptions {
        DesignOptions {
            lambda: self.lambda,
            objective: self.objective,
            bounds: self.bounds,
            use_published_gains: self.use_published_gains,
            verify_gains: self.verify_gains,
            reading: self.reading,
            block22: match self.reading {
                Reading::Sound => Block22::Sound,
                Reading::Paper => Block22::Corrected,
            },
            max_memory_gb: self
                .max_memory
                .unwrap_or(ts_design::size::DEFAULT_MAX_MEMORY_GB),
            margin: self.margin,
            ..DesignOptions::default()
        }
    }
}

/// Design, print the report, write design.json; a failed design writes nothing and exits non-zero.
pub fn run(args: &DesignArgs) -> Result<()> {
    crate::interrupt::install()?;
    let model = load_model(args.model.as_ref())?;
    let design = ts_design::design(&model, &args.options())?;
    println!("{design}");
    if !design.passed() {
        bail!("design failed: {}", design.failures.join("; "));
    }
    // The same bytes as `tsfmu export` and `tsfmu fig1` write, so GUIDs agree.
    atomic::write(&args.out, &controller_model::design_json(&design.file))?;
    println!("wrote {}", args.out.display());
    Ok(())
}
