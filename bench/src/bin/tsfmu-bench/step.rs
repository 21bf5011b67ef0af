//! Section 1 of BENCHMARKS.md: the cost of one controller communication step at h = 1 ms
//! (and of the plant step), every peer replaying the same Fig. 1 y sequence in the same round.

use crate::{py, ratio, Ctx, Section};
use anyhow::{bail, Result};
use std::collections::BTreeMap;
use std::path::PathBuf;
use ts_model::runtime::observer::{DEFAULT_DT, DEFAULT_EPS};
use ts_model::runtime::{Injection, PlantIntegrator};
use tsfmu_bench::fmu_replay::{ControllerReplay, PlantReplay};
use tsfmu_bench::replay::{self, Fig1};
use tsfmu_bench::timing::{adaptive_secs, summaries_json, summary, Summary};

#[derive(clap::Args)]
pub struct Args {
    #[arg(long, default_value_t = 5)]
    pub rounds: usize,
    /// Folder with controller.fmu and plant.fmu (`tsfmu export --out DIR`).
    #[arg(long)]
    pub fmus: Option<PathBuf>,
    /// The pythonfmu controller FMU (bench/python/tsfmu_py_controller.py).
    #[arg(long)]
    pub py_fmu: Option<PathBuf>,
}

/// Samples of one quantity over the rounds, by name.
#[derive(Default)]
struct Samples(BTreeMap<String, Vec<f64>>);

impl Samples {
    fn push(&mut self, key: String, v: f64) {
        self.0.entry(key).or_default().push(v);
    }
    fn get(&self, key: &str) -> Option<Summary> {
        self.0.get(key).map(|v| summary(v))
    }
}

pub fn run(ctx: &Ctx, a: &Args) -> Result<Section> {
    let fig = Fig1::record();
    let n = fig.steps() as f64;
    let y_file = ctx.out.join("fig1_y.txt");
    let ys: Vec<String> = fig.ys.iter().map(|y| format!("{y:?}")).collect();
    std::fs::write(&y_file, ys.join("\n"))?;
    let mut fmu = match &a.fmus {
        Some(d) => Some(ControllerReplay::open(&d.join("controller.fmu"), &fig)?),
        None => None,
    };
    let mut plant_fmu = match &a.fmus {
        Some(d) => Some(PlantReplay::open(&d.join("plant.fmu"), &fig)?),
        None => None,
    };
    if let Some(f) = fmu.as_mut() {
        same_as_runtime(&fig, f)?;
    }
    let mut plant = PlantIntegrator::new(&fig.model)?;
    let mut s = Samples::default();
    let ns = |secs: f64| secs / n * 1e9;
    for round in 0..a.rounds {
        eprintln!("step: round {}/{}", round + 1, a.rounds);
        for inj in Injection::SUBSTEPPED {
            let name = inj.name();
            let rc = fig.c_ref(inj, DEFAULT_DT, DEFAULT_EPS);
            let mut oc = fig.runtime(inj, DEFAULT_DT, DEFAULT_EPS);
            let c = ns(adaptive_secs(0.05, 0.4, || {
                replay::c_ref(&fig, &rc, |_, _, _| {})
            }));
            let rt = ns(adaptive_secs(0.05, 0.4, || {
                replay::runtime(&fig, &mut oc, |_, _, _| {})
            }));
            s.push(format!("{name}/c"), c);
            s.push(format!("{name}/runtime"), rt);
            s.push(format!("{name}/runtime:c"), rt / c);
            if let Some(f) = fmu.as_mut() {
                let mut err = None;
                let t = ns(adaptive_secs(0.05, 0.4, || {
                    f.start(inj.code(), DEFAULT_DT, DEFAULT_EPS)
                        .and_then(|_| f.replay(&fig, false, |_, _, _| {}))
                        .map_err(|e| err = Some(e))
                }));
                if let Some(e) = err {
                    return Err(e);
                }
                let mut err = None;
                let io = ns(adaptive_secs(0.05, 0.3, || {
                    f.start(inj.code(), DEFAULT_DT, DEFAULT_EPS)
                        .and_then(|_| f.replay_io(&fig))
                        .map_err(|e| err = Some(e))
                }));
                if let Some(e) = err {
                    return Err(e);
                }
                s.push(format!("{name}/fmu"), t);
                s.push(format!("{name}/fmu:c"), t / c);
                s.push(format!("{name}/fmu-dostep"), t - io);
                s.push(format!("{name}/fmu-dostep:c"), (t - io) / c);
            }
            if let Some(p) = &a.py_fmu {
                let v = step_fmpy(ctx, p, &y_file, inj, 1)?;
                let t = py::f64_of(&v, "ns_per_step")?;
                check_final(&fig, inj, &v)?;
                s.push(format!("{name}/python"), t);
                if let Some(f) = s.0.get(&format!("{name}/fmu")) {
                    s.push(format!("{name}/python:fmu"), t / f[f.len() - 1]);
                }
                s.push(format!("{name}/python:runtime"), t / rt);
            }
        }
        if let Some(d) = &a.fmus {
            // The Rust FMU driven by fmpy: what a Python master pays per call.
            let v = step_fmpy(
                ctx,
                &d.join("controller.fmu"),
                &y_file,
                Injection::Implicit,
                3,
            )?;
            check_final(&fig, Injection::Implicit, &v)?;
            let t = py::f64_of(&v, "ns_per_step")?;
            s.push("implicit/fmpy-rust".into(), t);
            if let Some(f) = s.0.get("implicit/fmu") {
                s.push("implicit/fmpy-rust:fmu".into(), t / f[f.len() - 1]);
            }
        }
        let p = ns(adaptive_secs(0.05, 0.4, || replay::plant(&fig, &mut plant)));
        s.push("plant/runtime".into(), p);
        if let Some(f) = plant_fmu.as_mut() {
            let mut err = None;
            let t = ns(adaptive_secs(0.05, 0.4, || {
                f.start()
                    .and_then(|_| f.replay(&fig))
                    .map_err(|e| err = Some(e))
            }));
            if let Some(e) = err {
                return Err(e);
            }
            s.push("plant/fmu".into(), t);
            s.push("plant/fmu:runtime".into(), t / p);
        }
    }
    Ok(report(&s, a.rounds))
}

fn step_fmpy(
    ctx: &Ctx,
    fmu: &std::path::Path,
    y_file: &std::path::Path,
    inj: Injection,
    reps: usize,
) -> Result<serde_json::Value> {
    py::json(
        &ctx.python,
        "bench/python/step_fmpy.py",
        &[
            "--fmu".into(),
            fmu.display().to_string(),
            "--y".into(),
            y_file.display().to_string(),
            "--injection".into(),
            inj.code().to_string(),
            "--dt".into(),
            format!("{DEFAULT_DT:?}"),
            "--eps".into(),
            format!("{DEFAULT_EPS:?}"),
            "--reps".into(),
            reps.to_string(),
        ],
    )
}

/// The FMU replay must compute what the runtime does, step for step (it is the same code
/// behind the FMI layer), or its timing would compare different work.
fn same_as_runtime(fig: &Fig1, f: &mut ControllerReplay) -> Result<()> {
    for inj in Injection::SUBSTEPPED {
        let mut want = Vec::new();
        let mut oc = fig.runtime(inj, DEFAULT_DT, DEFAULT_EPS);
        replay::runtime(fig, &mut oc, |_, x, u| {
            want.extend_from_slice(x);
            want.extend_from_slice(u);
        });
        let mut got = Vec::new();
        f.start(inj.code(), DEFAULT_DT, DEFAULT_EPS)?;
        f.replay(fig, true, |_, x, u| {
            got.extend_from_slice(x);
            got.extend_from_slice(u);
        })?;
        let d = replay::max_abs_diff(&got, &want);
        if d > 1e-12 {
            bail!(
                "{}: the FMU replay differs from the runtime by {d:e}",
                inj.name()
            );
        }
    }
    Ok(())
}

/// The Python-side replay must end where the runtime's does (same work, same result).
fn check_final(fig: &Fig1, inj: Injection, v: &serde_json::Value) -> Result<()> {
    let mut oc = fig.runtime(inj, DEFAULT_DT, DEFAULT_EPS);
    let mut last = Vec::new();
    replay::runtime(fig, &mut oc, |_, x, _| {
        last.clear();
        last.extend_from_slice(x);
    });
    let got: Vec<f64> = v["x_hat"]
        .as_array()
        .map(|a| a.iter().filter_map(|x| x.as_f64()).collect())
        .unwrap_or_default();
    if replay::max_abs_diff(&got, &last) > 1e-9 {
        bail!(
            "{}: the fmpy replay ends at x_hat = {got:?}, the runtime at {last:?}",
            inj.name()
        );
    }
    Ok(())
}

fn report(s: &Samples, rounds: usize) -> Section {
    let mut md = String::from("### 1. Controller step at h = 1 ms (dt = 1e-4: 10 sub-steps)\n\n");
    md += &format!(
        "Per communication step, averaged over the 10 000 steps of Fig. 1; median (min-max) over \
         {rounds} rounds; ratios are taken within each round.\n\n"
    );
    md += "| injection | C -O2 [ns] | runtime [ns] | FMU doStep [ns] | FMU set+get+doStep [ns] \
           | pythonfmu via fmpy [us] | runtime / C | doStep / C | FMU step / C | Python / FMU |\n\
           |---|---|---|---|---|---|---|---|---|---|\n";
    let cell = |k: &str, scale: f64, d: usize| {
        s.get(k).map_or("-".to_string(), |v| {
            Summary {
                min: v.min * scale,
                median: v.median * scale,
                max: v.max * scale,
                n: v.n,
            }
            .show(d)
        })
    };
    let rcell = |k: &str| {
        s.get(k).map_or("-".to_string(), |v| {
            format!("{} ({}-{})", ratio(v.median), ratio(v.min), ratio(v.max))
        })
    };
    for inj in Injection::SUBSTEPPED {
        let n = inj.name();
        md += &format!(
            "| {n} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            cell(&format!("{n}/c"), 1.0, 0),
            cell(&format!("{n}/runtime"), 1.0, 0),
            cell(&format!("{n}/fmu-dostep"), 1.0, 0),
            cell(&format!("{n}/fmu"), 1.0, 0),
            cell(&format!("{n}/python"), 1e-3, 1),
            rcell(&format!("{n}/runtime:c")),
            rcell(&format!("{n}/fmu-dostep:c")),
            rcell(&format!("{n}/fmu:c")),
            rcell(&format!("{n}/python:fmu")),
        );
    }
    md += &format!(
        "\nThe Rust controller FMU stepped by fmpy (implicit): {} ns per step, {} x the same FMU \
         stepped through the fmi crate.\n\nPlant (59), RK4 with its default dt = {:e}: runtime {} ns, FMU {} \
         ns per step (FMU / runtime {}).\n",
        cell("implicit/fmpy-rust", 1.0, 0),
        rcell("implicit/fmpy-rust:fmu"),
        ts_model::runtime::plant::DEFAULT_DT,
        cell("plant/runtime", 1.0, 0),
        cell("plant/fmu", 1.0, 0),
        rcell("plant/fmu:runtime"),
    );
    Section {
        name: "step",
        markdown: md,
        json: summaries_json(&s.0),
    }
}
