//! Section 2 of BENCHMARKS.md: the whole Fig. 1 run (10 s at h = 1 ms): the built-in Rust
//! master (`tsfmu simulate`, and the same loop in-process here), fmpy as the master of the same
//! two FMUs, and a plain numpy simulation; plus where the time goes (FMI calls vs model work).

use crate::{py, ratio, Ctx, Section};
use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;
use ts_model::runtime::closed_loop::{simulate, MonolithicOptions};
use ts_model::runtime::observer::{DEFAULT_DT, DEFAULT_EPS};
use ts_model::runtime::{Injection, PlantIntegrator};
use tsfmu::cosim::slave::FmuSlave;
use tsfmu::cosim::Slave;
use tsfmu_bench::fmu_replay;
use tsfmu_bench::replay::{self, Fig1};
use tsfmu_bench::timing::{adaptive_secs, min_secs, push_round, summaries_json, summary};

#[derive(clap::Args)]
pub struct Args {
    #[arg(long, default_value_t = 3)]
    pub rounds: usize,
    /// Folder with controller.fmu and plant.fmu.
    #[arg(long)]
    pub fmus: PathBuf,
    /// The tsfmu executable.
    #[arg(long, default_value = "target/release/tsfmu")]
    pub tsfmu: PathBuf,
}

/// The built-in master's Gauss-Seidel loop (src/cosim/master.rs, 6 FMI calls per step) over the
/// fmi crate, with every Real output of both FMUs recorded per step. Returns the final plant state x.
/// `injection`: the controller's injection code to set before initialisation (None: its default).
fn fmu_master(
    ctrl: &mut FmuSlave,
    plant: &mut FmuSlave,
    steps: usize,
    h: f64,
    injection: Option<i32>,
) -> Result<Vec<f64>> {
    let vr = |f: &FmuSlave, name: &str| f.value_reference(name);
    let (py, cy) = (vr(plant, "y[1]")?, vr(ctrl, "y[1]")?);
    let (cu, pu) = (vr(ctrl, "u[1]")?, vr(plant, "u[1]")?);
    let outputs = |f: &FmuSlave| f.variables().outputs.iter().map(|(_, v)| *v).collect();
    let (po, co): (Vec<u32>, Vec<u32>) = (outputs(plant), outputs(ctrl));
    let row = po.len() + co.len();
    let mut rows = vec![0.0; (steps + 1) * row];
    let t_end = steps as f64 * h;
    plant.reset()?;
    ctrl.reset()?;
    if let Some(code) = injection {
        let vr = ctrl.value_reference("injection")?;
        ctrl.set_integer(&[vr], &[code])?;
    }
    fmu_replay::init(plant, t_end)?;
    fmu_replay::init(ctrl, t_end)?;
    // As the master: the controller's outputs (u among them) once per step, and the plant's
    // right after doStep (its outputs depend on no input, so y is taken from them).
    if !plant.outputs_independent_of_inputs() {
        bail!("the plant FMU's outputs are declared to depend on its inputs");
    }
    let (u_at, y_at) = (
        co.iter()
            .position(|&v| v == cu)
            .context("u[1] is an output")?,
        po.iter()
            .position(|&v| v == py)
            .context("y[1] is an output")?,
    );
    let mut exchange = |plant: &mut FmuSlave, ctrl: &mut FmuSlave, k: usize| -> Result<()> {
        let r = &mut rows[k * row..(k + 1) * row];
        let (p, c) = r.split_at_mut(po.len());
        plant.get_real(&po, p)?;
        ctrl.set_real(&[cy], &p[y_at..y_at + 1])?;
        ctrl.get_real(&co, c)?;
        plant.set_real(&[pu], &c[u_at..u_at + 1])
    };
    exchange(plant, ctrl, 0)?;
    for k in 0..steps {
        let t = k as f64 * h;
        let hk = ((k + 1) as f64 * h).min(t_end) - t;
        plant.do_step(t, hk)?;
        let r = &mut rows[(k + 1) * row..(k + 2) * row];
        let (p, c) = r.split_at_mut(po.len());
        plant.get_real(&po, p)?;
        ctrl.set_real(&[cy], &p[y_at..y_at + 1])?;
        ctrl.do_step(t, hk)?;
        ctrl.get_real(&co, c)?;
        plant.set_real(&[pu], &c[u_at..u_at + 1])?;
    }
    let xs = (1..=2)
        .map(|i| plant.value_reference(&format!("x[{i}]")))
        .collect::<Result<Vec<_>>>()?;
    let mut x = vec![0.0; xs.len()];
    plant.get_real(&xs, &mut x)?;
    std::hint::black_box(&rows);
    Ok(x)
}

/// `tsfmu simulate` as a process (its own report has 10 ms resolution): process wall time.
fn tsfmu_simulate(tsfmu: &Path, fmus: &Path, extra: &[&str]) -> Result<f64> {
    let t0 = Instant::now();
    let out = Command::new(tsfmu)
        .arg("simulate")
        .arg(fmus.join("controller.fmu"))
        .arg(fmus.join("plant.fmu"))
        .arg("--quiet")
        .args(extra)
        .output()
        .with_context(|| format!("running {}", tsfmu.display()))?;
    let wall = t0.elapsed().as_secs_f64();
    let err = String::from_utf8_lossy(&out.stderr);
    if !out.status.success() {
        bail!("tsfmu simulate failed ({}):\n{err}", out.status);
    }
    if !err.contains("communication steps") {
        bail!("tsfmu simulate did not report its run:\n{err}");
    }
    Ok(wall)
}

pub fn run(ctx: &Ctx, a: &Args) -> Result<Section> {
    let fig = Fig1::record();
    let model = &fig.model;
    let opts = MonolithicOptions::default();
    let steps = fig.steps();
    let mut ctrl = fmu_replay::open(&a.fmus.join("controller.fmu"))?;
    let mut plant = fmu_replay::open(&a.fmus.join("plant.fmu"))?;
    let mut p = PlantIntegrator::new(model)?;
    let mut oc = fig.runtime(Injection::Implicit, DEFAULT_DT, DEFAULT_EPS);
    let mut v: std::collections::BTreeMap<&str, Vec<f64>> = Default::default();
    let mut x_fmu = Vec::new();
    let mut x_np = Vec::new();
    for round in 0..a.rounds {
        eprintln!("whole: round {}/{}", round + 1, a.rounds);
        let rt = min_secs(3, || simulate(model, &fig.gains, &opts).expect("runs"));
        let work_c = adaptive_secs(0.05, 0.3, || replay::runtime(&fig, &mut oc, |_, _, _| {}));
        let work_p = adaptive_secs(0.05, 0.3, || replay::plant(&fig, &mut p));
        let mut err = None;
        let fm = min_secs(3, || {
            match fmu_master(&mut ctrl, &mut plant, steps, fig.h, None) {
                Ok(x) => x_fmu = x,
                Err(e) => err = Some(e),
            }
        });
        let fm_exact = min_secs(3, || {
            let code = Some(Injection::Exact.code());
            if let Err(e) = fmu_master(&mut ctrl, &mut plant, steps, fig.h, code) {
                err = Some(e);
            }
        });
        if let Some(e) = err {
            return Err(e);
        }
        let mut proc_wall = f64::INFINITY;
        let mut proc_dt3 = f64::INFINITY;
        for _ in 0..3 {
            proc_wall = proc_wall.min(tsfmu_simulate(&a.tsfmu, &a.fmus, &[])?);
            proc_dt3 = proc_dt3.min(tsfmu_simulate(
                &a.tsfmu,
                &a.fmus,
                &["--set-plant", "dt=1e-3"],
            )?);
        }
        let fp = py::json(
            &ctx.python,
            "bench/python/fig1_fmpy.py",
            &[
                "--controller".into(),
                a.fmus.join("controller.fmu").display().to_string(),
                "--plant".into(),
                a.fmus.join("plant.fmu").display().to_string(),
                "--reps".into(),
                "2".into(),
            ],
        )?;
        let np = py::json(
            &ctx.python,
            "bench/python/loop_numpy.py",
            &["--reps".into(), "1".into()],
        )?;
        x_np = np["x"]
            .as_array()
            .map(|a| a.iter().filter_map(|x| x.as_f64()).collect())
            .unwrap_or_default();
        let (fw, ff) = (py::f64_of(&fp, "wall_s")?, py::f64_of(&fp, "fmi_s")?);
        let nw = py::f64_of(&np, "wall_s")?;
        push_round(
            &mut v,
            [
                ("runtime_s", rt),
                ("model_work_s", work_c + work_p),
                ("controller_work_s", work_c),
                ("plant_work_s", work_p),
                ("fmu_master_s", fm),
                ("fmu_master_exact_s", fm_exact),
                ("tsfmu_process_s", proc_wall),
                ("tsfmu_process_plant_dt3_s", proc_dt3),
                ("fmpy_s", fw),
                ("fmpy_in_calls_s", ff),
                ("numpy_s", nw),
                ("numpy:runtime", nw / rt),
                ("numpy:fmu_master", nw / fm),
                ("numpy:tsfmu_process", nw / proc_wall),
                ("fmpy:fmu_master", fw / fm),
                ("fmpy:fmu_master_exact", fw / fm_exact),
                ("fmu_master:runtime", fm / rt),
            ],
        );
    }
    // All masters ran the same loop: the numpy one to rounding, the FMU one exactly.
    let tr = simulate(model, &fig.gains, &opts)?;
    let x_end = tr.x_at(tr.len() - 1).to_vec();
    Ok(report(&v, &x_end, &x_fmu, &x_np))
}

fn report(
    v: &std::collections::BTreeMap<&str, Vec<f64>>,
    x_end: &[f64],
    x_fmu: &[f64],
    x_np: &[f64],
) -> Section {
    let s = |k: &str| summary(&v[k]);
    let r = |k: &str| {
        let x = s(k);
        format!("{} ({}-{})", ratio(x.median), ratio(x.min), ratio(x.max))
    };
    let scale = |k: &str| {
        let mut x = s(k);
        x.min *= 1e3;
        x.median *= 1e3;
        x.max *= 1e3;
        x
    };
    let n = v["runtime_s"].len();
    let mut md = String::from("### 2. Whole Fig. 1 run (10 s, h = 1 ms, 10 000 steps)\n\n");
    md += &format!("Wall time in ms, median (min-max) of {n} rounds.\n\n");
    md += "| run | time [ms] | ratio |\n|---|---|---|\n";
    for (name, k, rk) in [
        (
            "runtime loop in-process, no FMI (ts_model closed_loop)",
            "runtime_s",
            None,
        ),
        (
            "  of which: controller replay (observer + (34))",
            "controller_work_s",
            None,
        ),
        ("  of which: plant replay (RK4)", "plant_work_s", None),
        (
            "built-in master loop over the FMUs, in-process (fmi crate)",
            "fmu_master_s",
            Some("fmu_master:runtime"),
        ),
        (
            "  the same with the controller's injection = 3 (exact)",
            "fmu_master_exact_s",
            Some("fmpy:fmu_master_exact"),
        ),
        (
            "`tsfmu simulate` whole process (unpack, load, loop, exit)",
            "tsfmu_process_s",
            None,
        ),
        (
            "  the same with the plant's RK4 dt = 1e-3 (`--set-plant dt=1e-3`)",
            "tsfmu_process_plant_dt3_s",
            None,
        ),
        (
            "fmpy master loop over the same FMUs",
            "fmpy_s",
            Some("fmpy:fmu_master"),
        ),
        (
            "  of which: inside fmpy's FMI calls",
            "fmpy_in_calls_s",
            None,
        ),
        (
            "numpy loop (same discretisation)",
            "numpy_s",
            Some("numpy:runtime"),
        ),
    ] {
        md += &format!(
            "| {name} | {} | {} |\n",
            scale(k).show(1),
            rk.map_or(String::new(), r)
        );
    }
    md += &format!(
        "\nRatios: the FMU master loop over the runtime loop; the fmpy loop over the FMU master \
         loop (on the exact-injection row: over that loop, fmpy running the default); numpy over the runtime loop (over the FMU master loop: {}; over the whole \
         `tsfmu simulate` process: {}).\n\
         Same loop: max |x(10) numpy - runtime| = {:.1e}; FMU master (Gauss-Seidel: the \
         controller sees y(t_k+1)) - runtime (y(t_k)) = {:.1e}.\n",
        r("numpy:fmu_master"),
        r("numpy:tsfmu_process"),
        replay::max_abs_diff(x_np, x_end),
        replay::max_abs_diff(x_fmu, x_end),
    );
    Section {
        name: "whole",
        markdown: md,
        json: summaries_json(v),
    }
}
