//! Section 5 of BENCHMARKS.md: accuracy for the cost. The Fig. 1 loop with each injection
//! discretisation and internal step of the controller, against the Filippov-exact scipy
//! reference of the same sampled loop (tests/reference/closed_loop_ref.py), next to the measured
//! cost of a controller step.

use crate::{Ctx, Section};
use anyhow::{bail, Context, Result};
use serde_json::json;
use std::path::PathBuf;
use ts_model::runtime::closed_loop::{simulate, MonolithicOptions, MonolithicRun};
use ts_model::runtime::observer::DEFAULT_EPS;
use ts_model::runtime::{Injection, PlantIntegrator};
use tsfmu_bench::replay::{self, Fig1};
use tsfmu_bench::timing::adaptive_secs;

#[derive(clap::Args)]
pub struct Args {
    /// CSV of tests/reference/closed_loop_ref.py (t,x1,x2,x1_hat,x2_hat,u); made if missing.
    #[arg(long, default_value = "target/bench/closed_loop_ref.csv")]
    pub reference: PathBuf,
}

const DTS: [f64; 7] = [1e-3, 5e-4, 2e-4, 1e-4, 5e-5, 2e-5, 1e-5];

fn reference(ctx: &Ctx, path: &PathBuf) -> Result<Vec<[f64; 6]>> {
    if !path.exists() {
        eprintln!("accuracy: computing the reference (scipy, ~10 s)");
        let st = crate::py::command(&ctx.python)
            .arg("tests/reference/closed_loop_ref.py")
            .arg("--out")
            .arg(path)
            .status()?;
        if !st.success() {
            bail!("closed_loop_ref.py failed ({st})");
        }
    }
    let text = std::fs::read_to_string(path).with_context(|| path.display().to_string())?;
    text.lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l
                .split(',')
                .map(|s| s.trim().parse())
                .collect::<Result<_, _>>()?;
            v.try_into().map_err(|v: Vec<f64>| {
                anyhow::anyhow!("{}: row of {} values", path.display(), v.len())
            })
        })
        .collect()
}

/// max |x - x_ref| and max |x_hat - x_hat_ref| over the samples.
fn errors(tr: &MonolithicRun, r: &[[f64; 6]]) -> Result<(f64, f64)> {
    if tr.len() != r.len() {
        bail!(
            "trajectory has {} samples, the reference {}",
            tr.len(),
            r.len()
        );
    }
    let (mut ex, mut eh) = (0.0f64, 0.0f64);
    for (k, row) in r.iter().enumerate() {
        for i in 0..2 {
            ex = ex.max((tr.x_at(k)[i] - row[1 + i]).abs());
            eh = eh.max((tr.x_hat_at(k)[i] - row[3 + i]).abs());
        }
    }
    Ok((ex, eh))
}

struct Setting {
    injection: Injection,
    dt: f64,
    eps: f64,
    err_x: f64,
    err_xhat: f64,
    step_ns: f64,
}

pub fn run(ctx: &Ctx, a: &Args) -> Result<Section> {
    let r = reference(ctx, &a.reference)?;
    let fig = Fig1::record();
    let n = fig.steps() as f64;
    let mut rows = Vec::new();
    let mut settings = Vec::new();
    for inj in Injection::ALL {
        let epss: &[f64] = if inj == Injection::BoundaryLayer {
            &[1e-2, 1e-3, 1e-4]
        } else {
            &[DEFAULT_EPS]
        };
        // The exact scheme does not sub-step: one row.
        let dts: &[f64] = if inj == Injection::Exact {
            &[1e-3]
        } else {
            &DTS
        };
        for &eps in epss {
            for &dt in dts {
                settings.push((inj, dt, eps));
            }
        }
    }
    for (inj, dt, eps) in settings {
        let opts = MonolithicOptions {
            injection: inj,
            observer_dt: dt,
            eps,
            ..MonolithicOptions::default()
        };
        let (err_x, err_xhat) = match simulate(&fig.model, &fig.gains, &opts) {
            Ok(tr) => errors(&tr, &r)?,
            Err(_) => (f64::INFINITY, f64::INFINITY),
        };
        let mut oc = fig.runtime(inj, dt, eps);
        let step_ns =
            adaptive_secs(0.02, 0.15, || replay::runtime(&fig, &mut oc, |_, _, _| {})) / n * 1e9;
        eprintln!(
            "accuracy {} dt {dt:e} eps {eps:e}: x {err_x:.2e} x_hat {err_xhat:.2e} {step_ns:.0} ns",
            inj.name()
        );
        rows.push(Setting {
            injection: inj,
            dt,
            eps,
            err_x,
            err_xhat,
            step_ns,
        });
    }
    let plant = plant_rows(&fig)?;
    Ok(report(&rows, &plant))
}

/// The plant's RK4 sub-step: closed-loop effect (against plant dt = 1e-5) and cost.
fn plant_rows(fig: &Fig1) -> Result<Vec<(f64, f64, f64)>> {
    let base = |pdt: f64| {
        simulate(
            &fig.model,
            &fig.gains,
            &MonolithicOptions {
                plant_dt: pdt,
                ..MonolithicOptions::default()
            },
        )
    };
    let fine = base(1e-5)?;
    let mut out = Vec::new();
    for pdt in [1e-3, 5e-4, 2.5e-4, 1e-4] {
        let tr = base(pdt)?;
        let d = (0..tr.len())
            .flat_map(|k| (0..2).map(move |i| (k, i)))
            .map(|(k, i)| (tr.x_at(k)[i] - fine.x_at(k)[i]).abs())
            .fold(0.0, f64::max);
        let mut p = PlantIntegrator::new(&fig.model)?;
        p.set_dt(pdt)?;
        let ns = adaptive_secs(0.02, 0.15, || replay::plant_from_recorded(fig, &mut p))
            / fig.steps() as f64
            * 1e9;
        out.push((pdt, d, ns));
    }
    Ok(out)
}

fn report(rows: &[Setting], plant: &[(f64, f64, f64)]) -> Section {
    let mut md = String::from(
        "### 5. Accuracy for the cost (Fig. 1, h = 1 ms, published gains)\n\n\
         Error: max over the 10 001 samples of |x - x_ref| and |x_hat - x_hat_ref| (reference: \
         tests/reference/closed_loop_ref.py, Filippov-exact observer, LSODA plant, same 1 ms \
         sampling). Cost: runtime controller step (control + observer) in ns, this run.\n\n\
         | injection | eps | dt | sub-steps | err x | err x_hat | step [ns] |\n\
         |---|---|---|---|---|---|---|\n",
    );
    for s in rows {
        md += &format!(
            "| {} | {} | {:e} | {} | {:.1e} | {:.1e} | {:.0} |\n",
            s.injection.name(),
            if s.injection == Injection::BoundaryLayer {
                format!("{:e}", s.eps)
            } else {
                "-".into()
            },
            s.dt,
            (1e-3 / s.dt).round(),
            s.err_x,
            s.err_xhat,
            s.step_ns
        );
    }
    md += "\nCheapest setting per accuracy target (error on both x and x_hat):\n\n";
    let mut best = Vec::new();
    for tol in [1e-3, 1e-4] {
        let pick = rows
            .iter()
            .filter(|s| s.err_x.max(s.err_xhat) <= tol)
            .min_by(|a, b| a.step_ns.total_cmp(&b.step_ns));
        md += &match pick {
            Some(s) => format!(
                "- {tol:e}: {} dt = {:e}{} ({:.0} ns per step; err x {:.1e}, x_hat {:.1e})\n",
                s.injection.name(),
                s.dt,
                if s.injection == Injection::BoundaryLayer {
                    format!(", eps = {:e}", s.eps)
                } else {
                    String::new()
                },
                s.step_ns,
                s.err_x,
                s.err_xhat
            ),
            None => format!("- {tol:e}: no setting reaches it\n"),
        };
        best.push(
            json!({"tol": tol, "setting": pick.map(|s| json!({"injection": s.injection.name(),
            "dt": s.dt, "eps": s.eps, "step_ns": s.step_ns}))}),
        );
    }
    md +=
        "\nPlant RK4 sub-step (controller implicit, dt = 1e-4): closed-loop max |x - x(plant dt = \
           1e-5)| and plant step cost:\n\n| plant dt | diff x | plant step [ns] |\n|---|---|---|\n";
    for (pdt, d, ns) in plant {
        md += &format!("| {pdt:e} | {d:.1e} | {ns:.0} |\n");
    }
    let json = json!({
        "settings": rows.iter().map(|s| json!({"injection": s.injection.name(), "dt": s.dt,
            "eps": s.eps, "err_x": s.err_x, "err_x_hat": s.err_xhat, "step_ns": s.step_ns}))
            .collect::<Vec<_>>(),
        "cheapest": best,
        "plant": plant.iter().map(|(p, d, n)| json!({"dt": p, "diff_x": d, "step_ns": n}))
            .collect::<Vec<_>>(),
    });
    Section {
        name: "accuracy",
        markdown: md,
        json,
    }
}
