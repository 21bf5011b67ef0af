//! One design of a synthetic model, with its profile:
//! `design_point NX NY S [SEED] [const|sin] [--conic FILE] [--json] [--max-memory GB]
//! [--margin auto|always|never]` (`DesignOptions::margin`: the max-margin re-solve).
//! `--conic FILE` writes the controller SDP (55)-(58) exactly as clarabel gets it
//! (bench/python/conic_solve.py solves the same file); `--json` prints one JSON line (used by
//! bench/python/scale_bench.py), else a readable profile.
use serde_json::json;
use ts_design::controller::{self, ControllerTask};
use ts_design::MarginSolve;
use ts_model::synthetic::{model, Memberships};

/// Peak resident set of this process (kB), from /proc (Linux).
fn max_rss_kb() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut flag = |name: &str, value: bool| -> Option<String> {
        let i = args.iter().position(|a| a == name)?;
        args.remove(i);
        if value {
            Some(args.remove(i))
        } else {
            Some(String::new())
        }
    };
    let conic = flag("--conic", true);
    let as_json = flag("--json", false).is_some();
    let max_memory = flag("--max-memory", true);
    let margin = match flag("--margin", true).as_deref() {
        None | Some("auto") => MarginSolve::Auto,
        Some("always") => MarginSolve::Always,
        Some("never") => MarginSolve::Never,
        Some(o) => panic!("--margin {o}: auto, always or never"),
    };
    let num = |k: usize, d: usize| args.get(k).map_or(d, |s| s.parse().expect("a number"));
    let (nx, ny, s, seed) = (num(0, 4), num(1, 1), num(2, 2), num(3, 1) as u64);
    let kind = match args.get(4).map(String::as_str) {
        Some("const") => Memberships::Constant,
        _ => Memberships::Sinusoidal,
    };
    let m = model(nx, ny, s, seed, kind);
    let mut opts = ts_design::DesignOptions {
        margin,
        ..Default::default()
    };
    if let Some(gb) = max_memory {
        opts.max_memory_gb = gb.parse().expect("GB");
    }
    let t0 = std::time::Instant::now();
    let d = ts_design::design(&m, &opts);
    let secs = t0.elapsed().as_secs_f64();
    let verdict = match &d {
        Ok(d) if d.passed() => "passed".to_string(),
        Ok(d) => format!("not certified: {:?}", d.failures.first()),
        Err(e) => format!("error: {e}"),
    };
    let mut sdps = Vec::new();
    let mut stages = Vec::new();
    if let Ok(d) = &d {
        let mut rec = |what: &str, c: &ts_design::ControllerResult| {
            sdps.push(json!({"what": what, "size": c.size, "rows": c.size.rows(),
                "iterations": c.iterations, "solve_s": c.solve_time, "status": c.solver_status}));
        };
        rec("controller", &d.controller);
        if let Some(v) = &d.verification {
            rec("verify published", v);
        }
        if let Some(v) = &d.margin_verification {
            rec("margin of the exported K", v);
        }
        sdps.push(
            json!({"what": "observer", "size": d.observer.size, "rows": d.observer.size.rows(),
            "iterations": d.observer.iterations, "solve_s": d.observer.solve_time,
            "status": d.observer.solver_status}),
        );
        stages = d
            .profile
            .iter()
            .map(|st| json!([st.name, st.seconds]))
            .collect();
        if let Some(path) = &conic {
            let p =
                ts_design::controller_problem(&m, &d.transform, d.lambda, d.bounds.used.k8, &opts);
            let b = controller::build(&p, &ControllerTask::Synthesize(m.design.objective));
            std::fs::write(path, b.sdp.conic_json().to_string()).expect("writing the conic file");
        }
    }
    let rss = max_rss_kb();
    if as_json {
        println!(
            "{}",
            json!({"nx": nx, "ny": ny, "s": s, "seed": seed, "design_s": secs,
                "margin": format!("{margin:?}"), "margin_verified": matches!(&d, Ok(d) if d.margin_verified),
                "margin_value": d.as_ref().ok().and_then(|d| d.certificate.margin),
                "passed": matches!(&d, Ok(d) if d.passed()), "verdict": verdict,
                "h_max": d.as_ref().ok().and_then(|d| d.certificate.validity.as_ref())
                    .map(|v| (v.h_max, v.h_max_jacobi)),
                "sdps": sdps, "stages": stages, "max_rss_kb": rss})
        );
    } else {
        println!("nx {nx} ny {ny} s {s}: {secs:.3} s, {verdict}, max RSS {rss:?} kB");
        for st in &stages {
            println!("  {st}");
        }
        for sd in &sdps {
            println!("  {sd}");
        }
    }
}
