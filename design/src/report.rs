//! The design report: JSON for design.json and the readable text (Display).

use crate::controller::{objective_name, Block22, ControllerResult};
use crate::linalg::{fmt_rows, to_rows};
use crate::observer::ObserverResult;
use crate::recheck::Check;
use crate::Design;
use nalgebra::DMatrix;
use serde_json::{json, Value};
use std::fmt;

/// The readings of the sound certificate (derived in docs/certificate.md).
pub const READINGS: &[&str] = &[
    "(32): G1 = T^-1 [A_j^12; A_j^22 - A_s], G2 = T^-1 [0; I]; exported G1 checked through A_s = A_j^22 - (T G1)^21, D12 = A_j^12 - (T G1)^11 (k3e = k3 + ||D12||)",
    "(10): T = [N; C] with N R = 0 and orthonormal rows of N",
    "(22): k2..k5 = max over the rules of the blocks of T (A_i - A_j) T^-1 (memberships clamped to [0, 1] and renormalised); k1, k6, k7, k8 proved by interval arithmetic",
    "(46): (1,1) block Q~ - 2 k2 p11 I - lambda I with P11 <= p11 I (the norm bound (22) gives ||P11||, not P11); off-diagonal -A_j^21' P^21 (44)",
    "(47): alpha > k3e E11 ||P11||/||P21|| + k4 E11 + k5 E21 + k7 + ||C R|| k1 y_max (from (28) with (22); xi enters the measured channel)",
    "(30): k6 > 0 gives an ultimate bound 2 k6 p11 / lambda on ||e_v||, required < E11",
    "(47): homogeneous; normalisation P21 >= p I, p >= 1, ratio via p11 <= rho p",
    "(53): first block (A_z - B_z K_z) H + (*) + (1/eps) I (no stray B_z K_z H)",
    "(52)-(58): block (2,2) = -lambda (H W + W H) + lambda I, W = (T'T)^1/2 (Property 2 with A = lambda W H, B = lambda I); for T = I the paper's corrected block",
    "(55): 2/(s-1) F_ii + F_il + F_li <= -delta I for all ordered (i, l); s = 1: F_11 <= -delta I",
    "mu = 1/eps is the variable, K_l = S_l H^-1",
];

/// The paper's printed forms (`--reading paper`): not a proof (docs/certificate.md).
pub const PAPER_READINGS: &[&str] = &[
    "(46): (1,1) block Q~ - 2 k2 P11 - lambda I as printed",
    "(47): alpha in the printed indices and in those of (22), without xi",
    "(53)-(58): block (2,2) = -lambda H T' - lambda T H + lambda I (sign corrected; needs -T Hurwitz)",
    "bounds of the region grid: sampled maxima for k1, k6, k7, k8",
];

fn checks_json(c: &[Check]) -> Value {
    serde_json::to_value(c).unwrap_or(Value::Null)
}

fn controller_json(c: &ControllerResult) -> Value {
    json!({
        "mode": c.mode,
        "lambda": c.lambda,
        "k8": c.k8,
        "delta": c.delta,
        "block22": c.block22,
        "status": c.status,
        "solver_status": c.solver_status,
        "iterations": c.iterations,
        "H": c.h.as_ref().map(to_rows),
        "mu": c.mu,
        "K": c.k.iter().map(to_rows).collect::<Vec<_>>(),
        "gain_norms": c.gain_norms,
        "checks": checks_json(&c.checks),
        "notes": c.notes,
        "passed": c.passed,
    })
}

fn observer_json(o: &ObserverResult) -> Value {
    json!({
        "lambda": o.lambda,
        "delta": o.delta,
        "alpha": o.alpha,
        "necessary_conditions_violated": o.necessary,
        "status": o.status,
        "solver_status": o.solver_status,
        "P11": o.certificate.as_ref().map(|c| to_rows(&c.p11)),
        "P21": o.certificate.as_ref().map(|c| to_rows(&c.p21)),
        "Q_tilde": o.certificate.as_ref().map(|c| to_rows(&c.q_tilde)),
        "Q21": o.certificate.as_ref().map(|c| to_rows(&c.q21)),
        "ratio_P11_P21": o.ratio,
        "checks": checks_json(&o.checks),
        "diagnosis": o.diagnosis,
        "passed": o.passed,
    })
}

fn readings(d: &Design) -> Vec<&'static str> {
    match d.observer.reading {
        crate::Reading::Sound => READINGS.to_vec(),
        crate::Reading::Paper => PAPER_READINGS.to_vec(),
    }
}

pub fn json(d: &Design) -> Value {
    let b = &d.dominant.blocks;
    json!({
        "readings": readings(d),
        "reading": d.observer.reading,
        "certificate": d.certificate.json(),
        "lambda": d.lambda,
        "T": to_rows(&d.transform.t),
        "dominant": {
            "source": d.dominant.source,
            "A_j": to_rows(&d.dominant.a),
            "B_j": to_rows(&d.dominant.b),
            "a11": to_rows(&b.a11), "a12": to_rows(&b.a12),
            "a21": to_rows(&b.a21), "a22": to_rows(&b.a22),
        },
        "A_s": to_rows(&d.a_s),
        "G1_32": to_rows(&d.gains32.g1),
        "G2_32": to_rows(&d.gains32.g2),
        "bounds": d.bounds,
        "observer": observer_json(&d.observer),
        "controller": controller_json(&d.controller),
        "verification": d.verification.as_ref().map(controller_json),
        "exported_gains": d.file.gains.source,
        "failures": d.failures,
        "passed": d.passed(),
    })
}

struct M<'a>(&'a DMatrix<f64>);

impl fmt::Display for M<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&fmt_rows(self.0))
    }
}

fn write_checks(f: &mut fmt::Formatter<'_>, checks: &[Check]) -> fmt::Result {
    for c in checks {
        writeln!(
            f,
            "    {:<28} {:<18} value {:>13.6e}  margin {:>13.6e}  {}",
            c.name,
            c.requirement,
            c.value,
            c.margin,
            if c.passed { "ok" } else { "FAIL" }
        )?;
    }
    Ok(())
}

fn write_controller(f: &mut fmt::Formatter<'_>, c: &ControllerResult) -> fmt::Result {
    writeln!(
        f,
        "  {} at lambda = {}, k8 = {}, block (2,2) {}: solver {} ({} iterations)",
        c.mode,
        c.lambda,
        c.k8,
        match c.block22 {
            Block22::Sound => "-lambda (H W + W H) + lambda I, W = (T'T)^1/2",
            Block22::Corrected => "-lambda (H T' + T H) + lambda I (paper, sign corrected)",
            Block22::Printed => "as printed",
            Block22::Gram => "-2 lambda H + lambda (T'T)^-1 (not the paper's)",
        },
        c.solver_status,
        c.iterations
    )?;
    if let (Some(h), Some(mu)) = (&c.h, c.mu) {
        writeln!(f, "    H = {}, mu = 1/eps = {mu:.6}", M(h))?;
    }
    for (l, (k, n)) in c.k.iter().zip(&c.gain_norms).enumerate() {
        writeln!(f, "    K_{} = {}   ||K_{}|| = {n:.4}", l + 1, M(k), l + 1)?;
    }
    for n in &c.notes {
        writeln!(f, "    note: {n}")?;
    }
    write_checks(f, &c.checks)
}

impl fmt::Display for Design {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write_model(f, self)?;
        write_bounds(f, self)?;
        write_observer(f, self)?;
        writeln!(f, "controller (55)-(58):")?;
        write_controller(f, &self.controller)?;
        if let Some(v) = &self.verification {
            writeln!(f, "published gains:")?;
            write_controller(f, v)?;
        }
        write_exported(f, self)?;
        write_certificate(f, self)?;
        for x in &self.failures {
            writeln!(f, "FAILURE: {x}")?;
        }
        Ok(())
    }
}

/// The verdict, the readings, the dominant model (5), T (10), its blocks and (32).
fn write_model(f: &mut fmt::Formatter<'_>, d: &Design) -> fmt::Result {
    writeln!(
        f,
        "design of {}: {}",
        d.model_name,
        if d.passed() { "CERTIFIED" } else { "FAILED" }
    )?;
    writeln!(f, "readings used ({:?}):", d.observer.reading)?;
    for r in readings(d) {
        writeln!(f, "  {r}")?;
    }
    let b = &d.dominant.blocks;
    writeln!(
        f,
        "dominant model ({:?}): A_j = {}, B_j = {}",
        d.dominant.source,
        M(&d.dominant.a),
        M(&d.dominant.b)
    )?;
    writeln!(f, "T (10) = {}", M(&d.transform.t))?;
    writeln!(
        f,
        "blocks of T A_j T^-1: a11 = {}, a12 = {}, a21 = {}, a22 = {}; A_s = {}",
        M(&b.a11),
        M(&b.a12),
        M(&b.a21),
        M(&b.a22),
        M(&d.a_s)
    )?;
    writeln!(
        f,
        "observer gains (32): G1 = {}, G2 = {}",
        M(&d.gains32.g1),
        M(&d.gains32.g2)
    )?;
    Ok(())
}

/// The Theorem's bounds: stated, proved, sampled, used.
fn write_bounds(f: &mut fmt::Formatter<'_>, d: &Design) -> fmt::Result {
    let bd = &d.bounds;
    writeln!(
        f,
        "bounds ({:?} used; {} x samples, {} (x,u) samples):",
        bd.choice, bd.samples_x, bd.samples_xu
    )?;
    for r in &bd.rows {
        let flag = if r.violated {
            "stated VIOLATED"
        } else if r.loose {
            "stated loose"
        } else {
            ""
        };
        let comp = r.computed.map_or("-".to_string(), |c| format!("{c:.6}"));
        let samp = r.sampled.map_or("-".to_string(), |c| format!("{c:.6}"));
        writeln!(
            f,
            "  {}: stated {:<8} proved <= {:<10} sampled {:<10} used {:.6} ({:?}{}) {flag} [{}]",
            r.name,
            r.stated,
            comp,
            samp,
            r.used,
            r.origin,
            if r.proved { ", proved" } else { ", NOT proved" },
            r.method
        )?;
    }
    for n in &bd.notes {
        writeln!(f, "  note: {n}")?;
    }
    Ok(())
}

/// The observer conditions (47) and their certificate.
fn write_observer(f: &mut fmt::Formatter<'_>, d: &Design) -> fmt::Result {
    let o = &d.observer;
    writeln!(
        f,
        "observer (47) at lambda = {}, k2 = {}, alpha = {}: solver {}",
        o.lambda, o.k2, o.alpha.alpha, o.solver_status
    )?;
    for n in &o.necessary {
        writeln!(f, "  necessary condition violated: {n}")?;
    }
    for n in &o.diagnosis {
        writeln!(f, "  diagnosis: {n}")?;
    }
    if let Some(c) = &o.certificate {
        writeln!(
            f,
            "  P11 = {}, P21 = {}, Q~ = {}, Q21 = {}, ||P11||/||P21|| = {:.6}",
            M(&c.p11),
            M(&c.p21),
            M(&c.q_tilde),
            M(&c.q21),
            o.ratio.unwrap_or(f64::NAN)
        )?;
    }
    write_checks(f, &o.checks)?;
    Ok(())
}

/// The gains design.json exports.
fn write_exported(f: &mut fmt::Formatter<'_>, d: &Design) -> fmt::Result {
    let g = &d.file.gains;
    writeln!(
        f,
        "exported gains: {:?} (objective {})",
        g.source,
        d.controller
            .objective
            .map(objective_name)
            .unwrap_or("verify")
    )?;
    writeln!(f, "  G1 = {:?}, G2 = {:?}, alpha = {}", g.g1, g.g2, g.alpha)?;
    for (l, k) in g.k.iter().enumerate() {
        writeln!(f, "  K_{} = {:?}", l + 1, k)?;
    }
    Ok(())
}

/// The certificate: guarantee, margins, where it holds (docs/certificate.md).
fn write_certificate(f: &mut fmt::Formatter<'_>, d: &Design) -> fmt::Result {
    let c = &d.certificate;
    writeln!(
        f,
        "certificate: {:?}{}",
        c.guarantee,
        c.first_failure
            .as_ref()
            .map(|x| format!(", first failing condition: {x}"))
            .unwrap_or_default()
    )?;
    let opt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.4e}"));
    writeln!(
        f,
        "  margin of (55) {}, of (54) {}, scale-free (margin / ||H||) {}, decay rate {} 1/s",
        opt(c.margin),
        opt(c.margin_z),
        opt(c.scale_free_margin),
        opt(c.decay_rate)
    )?;
    if let Some(u) = c.ultimate_bound {
        writeln!(f, "  k6 > 0: ||e_v|| ultimately below {u:.4e}")?;
    }
    if let Some(v) = &c.validity {
        writeln!(
            f,
            "  start: ||e_v^11(0)|| = {:.4} (E11 {}), ||e_v^21(0)|| = {:.4} (E21 {}): {}; x0 {} the region",
            v.e0_v11,
            d.observer_data.k.ev11,
            v.e0_v21,
            d.observer_data.k.ev21,
            if v.start_in_e { "within E" } else { "OUTSIDE E" },
            if v.x0_in_region { "inside" } else { "OUTSIDE" }
        )?;
        writeln!(
            f,
            "  region of attraction: V <= {:.4e} (limited by {}); x semi-axes {:?}",
            v.level, v.level_limited_by, v.semi_axes
        )?;
        if v.h_max_computed {
            let show = |h: Option<f64>| {
                h.map_or("1 s (the whole scan)".to_string(), |h| format!("{h:.4e} s"))
            };
            writeln!(
                f,
                "  sampled loop stable at every vertex for h < {} (Gauss-Seidel), {} (Jacobi)",
                show(v.h_max),
                show(v.h_max_jacobi)
            )?;
        }
    }
    Ok(())
}
