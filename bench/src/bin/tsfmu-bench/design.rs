//! Section 3 of BENCHMARKS.md: the design of the paper example in-process (ts_design::design:
//! bounds grid, (32), (47), (55)-(58), re-check; and the LMIs alone) against cvxpy + Clarabel on
//! the same LMIs, and the whole process `tsfmu design` against the equivalent Python script.

use crate::{py, ratio, Ctx, Section};
use anyhow::{bail, Context, Result};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;
use ts_design::controller::{self, Block22, ControllerProblem, ControllerTask};
use ts_design::{design, observer, DesignOptions};
use ts_model::model::Objective;
use ts_model::TsModel;
use tsfmu_bench::timing::{adaptive_secs, push_round, summaries_json, summary};

#[derive(clap::Args)]
pub struct Args {
    #[arg(long, default_value_t = 3)]
    pub rounds: usize,
    /// The tsfmu executable.
    #[arg(long, default_value = "target/release/tsfmu")]
    pub tsfmu: PathBuf,
}

/// `key value` lines of scripts/cvxpy_design.py.
fn kv(text: &str, key: &str) -> Result<f64> {
    text.lines()
        .find_map(|l| l.strip_prefix(key)?.trim().parse().ok())
        .with_context(|| format!("no `{key}` in:\n{text}"))
}

pub fn run(ctx: &Ctx, a: &Args) -> Result<Section> {
    let m = TsModel::paper();
    let opts = DesignOptions::default();
    let d = design(&m, &opts)?;
    if !d.passed() {
        bail!("the paper design does not pass: {:?}", d.failures);
    }
    // The LMIs alone, as design/benches/design.rs and scripts/cvxpy_design.py.
    let k = d.bounds.used;
    let problem = ControllerProblem {
        rules: m.rules.iter().map(|r| (r.a.clone(), r.b.clone())).collect(),
        t: d.transform.t.clone(),
        w: d.transform.w.clone(),
        lambda: 10.0,
        k8: k.k8,
        delta: 1e-4,
        block22: Block22::Sound,
    };
    let lmis = || {
        let o = observer::solve(&d.observer_data);
        let c = controller::solve(&problem, &ControllerTask::Synthesize(Objective::MinGain));
        assert!(o.passed && c.passed);
    };
    let tmp = ctx.out.join("design-tmp");
    std::fs::create_dir_all(&tmp)?;
    let mut v: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
    for round in 0..a.rounds {
        eprintln!("design: round {}/{}", round + 1, a.rounds);
        let rust_design = adaptive_secs(0.1, 1.0, || design(&m, &opts).expect("designs"));
        let rust_lmis = adaptive_secs(0.1, 1.0, lmis);
        let out = py::command(&ctx.python)
            .args(["scripts/cvxpy_design.py", "10"])
            .output()?;
        if !out.status.success() {
            bail!("cvxpy_design.py: {}", String::from_utf8_lossy(&out.stderr));
        }
        let text = String::from_utf8_lossy(&out.stdout);
        let cvx_lmis = kv(&text, "cvxpy_lmis_ms_median")? * 1e-3;
        let cvx_solver = kv(&text, "cvxpy_solver_ms_median")? * 1e-3;
        let py_out = tmp.join("design_py.json");
        let full = py::json(
            &ctx.python,
            "bench/python/design_full.py",
            &[
                "--out".into(),
                py_out.display().to_string(),
                "--repeat".into(),
                "5".into(),
            ],
        )?;
        let py_design = py::f64_of(&full, "design_ms_median")? * 1e-3;
        // Whole processes: start-up, imports, design, design.json.
        let mut proc_rust = f64::INFINITY;
        let mut proc_py = f64::INFINITY;
        for _ in 0..2 {
            let t0 = Instant::now();
            let st = Command::new(&a.tsfmu)
                .arg("design")
                .arg("--out")
                .arg(tmp.join("design.json"))
                .output()?;
            proc_rust = proc_rust.min(t0.elapsed().as_secs_f64());
            if !st.status.success() {
                bail!("tsfmu design: {}", String::from_utf8_lossy(&st.stderr));
            }
            let t0 = Instant::now();
            let st = py::command(&ctx.python)
                .args(["bench/python/design_full.py", "--out"])
                .arg(&py_out)
                .output()?;
            let wall = t0.elapsed().as_secs_f64();
            if !st.status.success() {
                bail!("design_full.py: {}", String::from_utf8_lossy(&st.stderr));
            }
            proc_py = proc_py.min(wall);
        }
        push_round(
            &mut v,
            [
                ("rust_design_s", rust_design),
                ("rust_lmis_s", rust_lmis),
                ("cvxpy_lmis_s", cvx_lmis),
                ("cvxpy_solver_s", cvx_solver),
                ("python_design_s", py_design),
                ("rust_process_s", proc_rust),
                ("python_process_s", proc_py),
                ("cvxpy:rust_lmis", cvx_lmis / rust_lmis),
                ("python:rust_design", py_design / rust_design),
                ("python:rust_process", proc_py / proc_rust),
            ],
        );
    }
    Ok(report(&v))
}

fn report(v: &BTreeMap<&str, Vec<f64>>) -> Section {
    let ms = |k: &str| {
        let s = summary(&v[k]);
        format!(
            "{:.1} ({:.1}-{:.1})",
            s.median * 1e3,
            s.min * 1e3,
            s.max * 1e3
        )
    };
    let r = |k: &str| {
        let s = summary(&v[k]);
        format!("{} ({}-{})", ratio(s.median), ratio(s.min), ratio(s.max))
    };
    let n = v["rust_design_s"].len();
    let mut md = String::from("### 3. Design of the paper example\n\n");
    md += &format!("Milliseconds, median (min-max) of {n} rounds.\n\n");
    md += "| what | tsfmu (Rust, clarabel) | Python (cvxpy + Clarabel) | Python / Rust |\n\
           |---|---|---|---|\n";
    md += &format!(
        "| LMIs (47) + (55)-(58), build + solve | {} | {} (solver alone {}) | {} |\n",
        ms("rust_lmis_s"),
        ms("cvxpy_lmis_s"),
        ms("cvxpy_solver_s"),
        r("cvxpy:rust_lmis")
    );
    md += &format!(
        "| full design in-process (bounds grid, (32), LMIs, re-check) | {} | {} | {} |\n",
        ms("rust_design_s"),
        ms("python_design_s"),
        r("python:rust_design")
    );
    md += &format!(
        "| whole process (`tsfmu design` / `python design_full.py`) | {} | {} | {} |\n",
        ms("rust_process_s"),
        ms("python_process_s"),
        r("python:rust_process")
    );
    Section {
        name: "design",
        markdown: md,
        json: summaries_json(v),
    }
}
