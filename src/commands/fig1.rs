//! `tsfmu fig1 [--out DIR]`: the whole job on the embedded paper example, as in Fig. 1:
//! design -> export both FMUs -> co-simulate with the built-in master -> CSV and PNG.
//!
//! Fig. 1 uses the published gains (63)-(64); the designed gains run beside them with the same plant.

use crate::cosim::{self as simulate, plot, Source, Trajectory};
use crate::package::fmu::fmu_bytes;
use crate::package::{atomic, registry};
use anyhow::{Context, Result};
use controller_model::{design_json, published_design, ControllerData};
use plant_model::PlantData;
use std::path::PathBuf;
use ts_model::design_file::DesignFile;
use ts_model::TsModel;

#[derive(clap::Args)]
pub struct Fig1Args {
    /// Output folder.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Communication step h of the co-simulation [s].
    #[arg(long, default_value_t = 1e-3)]
    pub step: f64,
    /// Stop time [s].
    #[arg(long, default_value_t = 10.0)]
    pub stop: f64,
}

const ORIGIN: &str = "the built-in paper example";

pub fn run(args: &Fig1Args) -> Result<()> {
    crate::interrupt::install()?;
    // Every argument is checked before any work (no folder, no file for a bad step).
    simulate::master::grid(args.step, args.stop)?;
    let model = TsModel::paper();
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create the output folder {}", args.out.display()))?;
    let out = |name: &str| args.out.join(name);

    let design = ts_design::design(&model, &ts_design::DesignOptions::default())?
        .require_passed()
        .context("designing the controller for the paper example")?;
    // All seven files are one set: staged next to their final names, renamed when all are
    // written (the co-simulations run on the staged FMUs).
    let mut set = atomic::FileSet::new();
    let design_path = out("design.json");
    set.stage(&design_path, &design_json(&design.file))?;
    println!(
        "design:      {} (designed gains, certified; report: `tsfmu design`)",
        design_path.display()
    );

    let published = published_design(&model).context("the paper example has published gains")?;
    let plant_path = out("plant.fmu");
    let plant = PlantData::from_text(&model.source, ORIGIN)?;
    let plant_staged = set.stage(&plant_path, &fmu_bytes(&plant, registry::plant())?)?;
    println!("plant:       {}", plant_path.display());
    let published_path = out("controller.fmu");
    let published_staged = set.stage(
        &published_path,
        &controller_bytes(&model, &published, "the published gains")?,
    )?;
    println!(
        "controller:  {} (published gains (63)-(64))",
        published_path.display()
    );
    let designed_path = out("controller_designed.fmu");
    let designed_staged = set.stage(
        &designed_path,
        &controller_bytes(&model, &design.file, "design.json")?,
    )?;
    println!("controller:  {} (designed gains)", designed_path.display());

    let opts = simulate::SimOptions {
        step: args.step,
        stop: args.stop,
        progress: true,
        ..simulate::SimOptions::default()
    };
    let runs = [
        (
            "published gains (63)-(64)",
            &published,
            &published_staged,
            "fig1.csv",
        ),
        (
            "designed gains",
            &design.file,
            &designed_staged,
            "fig1_designed.csv",
        ),
    ];
    let mut trajs = Vec::new();
    for (label, file, fmu, csv) in runs {
        let traj = simulate::simulate(fmu, &plant_staged, &opts)
            .with_context(|| format!("co-simulating with the {label}"))?;
        set.stage(&out(csv), simulate::csv::to_csv(&traj)?.as_bytes())?;
        println!("csv:         {} ({label})", out(csv).display());
        summary(label, file, &traj)?;
        trajs.push((label, traj));
    }
    let png = out("fig1.png");
    let png_bytes = plot::render_png(
        "Fig. 1: states of the controlled nonlinear system (59), x(0) = [1, 0.5], x_hat(0) = 0",
        &[
            plot::Run {
                label: trajs[0].0,
                traj: &trajs[0].1,
            },
            plot::Run {
                label: trajs[1].0,
                traj: &trajs[1].1,
            },
        ],
    )?;
    set.stage(&png, &png_bytes)?;
    set.commit()?;
    println!("figure:      {}", png.display());
    Ok(())
}

fn controller_bytes(model: &TsModel, file: &DesignFile, origin: &str) -> Result<Vec<u8>> {
    let data = ControllerData::from_bytes(&model.source, ORIGIN, &design_json(file), origin)?;
    fmu_bytes(&data, registry::controller())
}

/// ||x(t)|| at every row, from the plant's outputs x[i].
fn state_norms(traj: &Trajectory) -> Vec<f64> {
    let x = traj.family(Source::Plant, "x");
    (0..traj.len())
        .map(|k| {
            x.iter()
                .map(|(_, s)| s.values[k].powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .collect()
}

/// The settling time: the last time ||x|| is above 2 % of ||x(0)||.
pub fn settling_time(t: &[f64], norms: &[f64]) -> f64 {
    let band = 0.02 * norms.first().copied().unwrap_or(0.0);
    match norms.iter().rposition(|n| *n > band) {
        Some(k) if k + 1 < t.len() => t[k + 1],
        Some(k) => t[k],
        None => t.first().copied().unwrap_or(0.0),
    }
}

fn summary(label: &str, file: &DesignFile, traj: &Trajectory) -> Result<()> {
    let norms = state_norms(traj);
    let g = &file.gains;
    let k: Vec<String> =
        g.k.iter()
            .enumerate()
            .map(|(i, k)| format!("K{} = {:?}", i + 1, k))
            .collect();
    println!(
        "  {label}: G1 = {:?}, {}, alpha = {}",
        g.g1,
        k.join(", "),
        g.alpha
    );
    println!(
        "  {label}: settling time (2 % of ||x(0)||) = {:.3} s, ||x({})|| = {:.3e}",
        settling_time(&traj.t, &norms),
        traj.t.last().copied().unwrap_or(0.0),
        norms.last().copied().unwrap_or(f64::NAN)
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::settling_time;

    #[test]
    fn settling_time_is_first_time_after_last_excursion() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0];
        let n = [1.0, 0.5, 0.03, 0.01, 0.001];
        assert_eq!(settling_time(&t, &n), 3.0);
        assert_eq!(settling_time(&t, &[1.0, 1.0, 1.0, 1.0, 1.0]), 4.0);
    }
}
