//! Section 4 of BENCHMARKS.md: design time and step time as the model grows, s = 2..64 rules,
//! n_x = 2..20 states, n_y = 1..4 outputs (ts_model::synthetic models), with fitted power laws.

use crate::{Ctx, Section};
use anyhow::Result;
use serde_json::json;
use std::time::Instant;
use ts_design::{design, DesignOptions};
use ts_model::runtime::{Injection, ObserverController};
use ts_model::synthetic::{self, Memberships};
use ts_model::TsModel;
use tsfmu_bench::timing::{adaptive_secs, loglog_slope};

#[derive(clap::Args)]
pub struct Args {
    /// Largest s of the rules series (powers of 2 from 2).
    #[arg(long, default_value_t = 64)]
    pub max_s: usize,
    /// Largest n_x of the states series (design at n_x = 16 takes ~45 s, at 20 minutes).
    #[arg(long, default_value_t = 12)]
    pub max_nx: usize,
}

struct Point {
    series: &'static str,
    x: usize,
    nx: usize,
    ny: usize,
    s: usize,
    design_s: f64,
    passed: bool,
    step_ns: Option<f64>,
    note: String,
}

/// Per communication step (h = 1 ms, dt = 1e-4, implicit), replaying 1000 steps of
/// y_j(t) = 0.5 sin(2 pi t + j) with u = -K_z x_hat fed back, as the FMU does.
fn step_ns(m: &TsModel, oc: &mut ObserverController) -> Result<f64, String> {
    let (nx, ny, nu) = (m.nx(), m.ny(), m.nu());
    let steps = 1000;
    let ys: Vec<f64> = (0..steps * ny)
        .map(|i| {
            let (k, j) = (i / ny, i % ny);
            0.5 * (2.0 * std::f64::consts::PI * k as f64 * 1e-3 + j as f64).sin()
        })
        .collect();
    let mut err = None;
    let mut t = f64::INFINITY;
    for _ in 0..3 {
        t = t.min(adaptive_secs(0.02, 0.1, || {
            let mut x = vec![0.0; nx];
            let mut u = vec![0.0; nu];
            for k in 0..steps {
                let y = &ys[k * ny..(k + 1) * ny];
                if let Err(e) = oc
                    .control(y, &x, &mut u)
                    .and_then(|_| oc.step(&mut x, y, &u, 1e-3))
                {
                    err = Some(e.to_string());
                    break;
                }
            }
            x
        }));
    }
    match err {
        Some(e) => Err(e),
        None => Ok(t / steps as f64 * 1e9),
    }
}

fn point(series: &'static str, x: usize, nx: usize, ny: usize, s: usize) -> Point {
    let opts = DesignOptions::default();
    // A random model may have no certificate: the next seeds are tried (named in the note).
    let (mut m, mut t0, mut first, mut seed) = (
        synthetic::model(nx, ny, s, 1, Memberships::Sinusoidal),
        Instant::now(),
        None,
        1,
    );
    for sd in 1..=4u64 {
        m = synthetic::model(nx, ny, s, sd, Memberships::Sinusoidal);
        t0 = Instant::now();
        let d = design(&m, &opts);
        seed = sd;
        let ok = matches!(&d, Ok(d) if d.passed());
        first = Some(d);
        if ok {
            break;
        }
    }
    let first = first.expect("tried");
    let once = t0.elapsed().as_secs_f64();
    // Fast designs are repeated (min of several); slow ones are timed once.
    let design_s = if once < 0.2 {
        adaptive_secs(0.0, 0.5, || design(&m, &opts)).min(once)
    } else {
        once
    };
    let mut p = Point {
        series,
        x,
        nx,
        ny,
        s,
        design_s,
        passed: false,
        step_ns: None,
        note: String::new(),
    };
    if seed != 1 {
        p.note = format!(
            "seed {seed} (seeds 1..{} had no certified design)",
            seed - 1
        );
    }
    match first {
        Ok(d) => {
            p.passed = d.passed();
            if !p.passed {
                p.note = d.failures.first().cloned().unwrap_or_default();
            }
            match ObserverController::new(&m, &d.file.gains) {
                Ok(mut oc) => {
                    oc.params.injection = Injection::Implicit;
                    oc.params.max_norm = 1e300;
                    if let Err(e) = oc.prepare() {
                        p.note = e.to_string();
                    } else {
                        match step_ns(&m, &mut oc) {
                            Ok(ns) => p.step_ns = Some(ns),
                            Err(e) => p.note = e,
                        }
                    }
                }
                Err(e) => p.note = e.to_string(),
            }
        }
        Err(e) => p.note = e.to_string(),
    }
    eprintln!(
        "scaling {series} {x}: design {:.4} s passed {} step {:?} ns {}",
        p.design_s, p.passed, p.step_ns, p.note
    );
    p
}

pub fn run(_ctx: &Ctx, a: &Args) -> Result<Section> {
    let mut pts = Vec::new();
    let mut s = 2;
    while s <= a.max_s {
        pts.push(point("rules s (n_x = 2, n_y = 1)", s, 2, 1, s));
        s *= 2;
    }
    for nx in [2usize, 3, 4, 6, 8, 12, 16, 20] {
        if nx <= a.max_nx {
            pts.push(point("states n_x (s = 2, n_y = 1)", nx, nx, 1, 2));
        }
    }
    for ny in 1..=4 {
        pts.push(point("outputs n_y (n_x = 6, s = 2)", ny, 6, ny, 2));
    }
    Ok(report(&pts))
}

/// Least squares y = a + b x.
fn linear_fit(x: &[f64], y: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    let b = sxy / sxx;
    (my - b * mx, b)
}

/// Exponent of the fit over the series, and the local exponents between neighbours.
fn law(xs: &[f64], ys: &[f64]) -> (f64, Vec<f64>) {
    let local = xs
        .windows(2)
        .zip(ys.windows(2))
        .map(|(x, y)| (y[1] / y[0]).ln() / (x[1] / x[0]).ln())
        .collect();
    (loglog_slope(xs, ys), local)
}

fn report(pts: &[Point]) -> Section {
    let mut md = String::from(
        "### 4. Scaling (random models, ts_model::synthetic, sinusoidal memberships, seed 1)\n\n",
    );
    md += "| series | x | n_x | n_y | s | design [ms] | certified | step [ns] |\n\
           |---|---|---|---|---|---|---|---|\n";
    for p in pts {
        md += &format!(
            "| {} | {} | {} | {} | {} | {:.1} | {} | {} |\n",
            p.series,
            p.x,
            p.nx,
            p.ny,
            p.s,
            p.design_s * 1e3,
            if p.passed { "yes" } else { "no" },
            p.step_ns.map_or("-".into(), |v| format!("{v:.0}")),
        );
    }
    md += "\nFitted exponents p of time ~ x^p (least squares on log-log; then the local \
           exponents between neighbouring points):\n\n";
    let mut laws = Vec::new();
    let mut series: Vec<&str> = pts.iter().map(|p| p.series).collect();
    series.dedup();
    for name in series {
        let sel: Vec<&Point> = pts.iter().filter(|p| p.series == name).collect();
        let xs: Vec<f64> = sel.iter().map(|p| p.x as f64).collect();
        let ds: Vec<f64> = sel.iter().map(|p| p.design_s).collect();
        let (pd, ld) = law(&xs, &ds);
        let with_step: Vec<&&Point> = sel.iter().filter(|p| p.step_ns.is_some()).collect();
        let (ps, ls) = if with_step.len() >= 2 {
            let xs: Vec<f64> = with_step.iter().map(|p| p.x as f64).collect();
            let ys: Vec<f64> = with_step.iter().filter_map(|p| p.step_ns).collect();
            law(&xs, &ys)
        } else {
            (f64::NAN, vec![])
        };
        let fmt = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{x:.2}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let (a0, a1) = if with_step.len() >= 2 {
            let xs: Vec<f64> = with_step.iter().map(|p| p.x as f64).collect();
            let ys: Vec<f64> = with_step.iter().filter_map(|p| p.step_ns).collect();
            linear_fit(&xs, &ys)
        } else {
            (f64::NAN, f64::NAN)
        };
        md += &format!(
            "- {name}: design p = {pd:.2} (local {}); step p = {ps:.2} (local {}), \
             linear fit step = {a0:.0} + {a1:.1} x ns\n",
            fmt(&ld),
            fmt(&ls)
        );
        laws.push(json!({"series": name, "design_p": pd, "design_local": ld,
            "step_p": ps, "step_local": ls}));
    }
    let notes: Vec<String> = pts
        .iter()
        .filter(|p| !p.note.is_empty())
        .map(|p| format!("{} {}: {}", p.series, p.x, p.note))
        .collect();
    if !notes.is_empty() {
        md += "\nNotes:\n";
        for n in &notes {
            md += &format!("- {n}\n");
        }
    }
    let json = json!({
        "points": pts.iter().map(|p| json!({"series": p.series, "x": p.x, "nx": p.nx,
            "ny": p.ny, "s": p.s, "design_s": p.design_s, "passed": p.passed,
            "step_ns": p.step_ns, "note": p.note})).collect::<Vec<_>>(),
        "laws": laws,
    });
    Section {
        name: "scaling",
        markdown: md,
        json,
    }
}
