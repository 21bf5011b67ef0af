//! The design report: JSON for design.json and the readable text (Display).

use crate::controller::{objective_name, Block22, ControllerResult};
use crate::linalg::{fmt_rows, to_rows};
use crate::observer::ObserverResult;
use crate::recheck::Check;
use crate::Design;
use nalgebra::DMatrix;
use serde_json::{json, Value};
use std::fmt;

/// The paper readings this implementation uses (NOTES.md).
pub const READINGS: &[&str] = &[
    "(32): G1 = T^-1 [A_j^12; A_j^22 - A_s], G2 = T^-1 [0; I]",
    "(46): off-diagonal block -A_j^21' P^21 (from (44))",
    "(47): alpha condition checked in the printed indices and in the indices of (22)",
    "(47): homogeneous; normalisation P21 >= p I, p >= 1, ratio via P11 <= rho p I",
    "(53): first block (A_z - B_z K_z) H + (*) + (1/eps) I (no stray B_z K_z H)",
    "(53)-(58): block (2,2) = -lambda H T' - lambda T H + lambda I (Property 2, A = lambda T H, B = lambda I)",
    "(55): 2/(s-1) F_ii + F_il + F_li <= -delta I for all ordered (i, l); s = 1: F_11 <= -delta I",
    "mu = 1/eps is the variable, K_l = S_l H^-1",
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

pub fn json(d: &Design) -> Value {
    let b = &d.dominant.blocks;
    json!({
        "readings": READINGS,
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
            Block22::Corrected => "corrected (NOTES)",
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
        writeln!(
            f,
            "design of {}: {}",
            self.model_name,
            if self.passed() { "CERTIFIED" } else { "FAILED" }
        )?;
        writeln!(f, "paper readings used (NOTES.md):")?;
        for r in READINGS {
            writeln!(f, "  {r}")?;
        }
        let b = &self.dominant.blocks;
        writeln!(
            f,
            "dominant model ({:?}): A_j = {}, B_j = {}",
            self.dominant.source,
            M(&self.dominant.a),
            M(&self.dominant.b)
        )?;
        writeln!(f, "T (10) = {}", M(&self.transform.t))?;
        writeln!(
            f,
            "blocks of T A_j T^-1: a11 = {}, a12 = {}, a21 = {}, a22 = {}; A_s = {}",
            M(&b.a11),
            M(&b.a12),
            M(&b.a21),
            M(&b.a22),
            M(&self.a_s)
        )?;
        writeln!(
            f,
            "observer gains (32): G1 = {}, G2 = {}",
            M(&self.gains32.g1),
            M(&self.gains32.g2)
        )?;
        let bd = &self.bounds;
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
            writeln!(
                f,
                "  {}: stated {:<8} computed {:<10} used {:.6} ({:?}) {flag}",
                r.name, r.stated, comp, r.used, r.origin
            )?;
        }
        for n in &bd.notes {
            writeln!(f, "  note: {n}")?;
        }
        let o = &self.observer;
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
        writeln!(f, "controller (55)-(58):")?;
        write_controller(f, &self.controller)?;
        if let Some(v) = &self.verification {
            writeln!(f, "published gains:")?;
            write_controller(f, v)?;
        }
        let g = &self.file.gains;
        writeln!(
            f,
            "exported gains: {:?} (objective {})",
            g.source,
            self.controller
                .objective
                .map(objective_name)
                .unwrap_or("verify")
        )?;
        writeln!(f, "  G1 = {:?}, G2 = {:?}, alpha = {}", g.g1, g.g2, g.alpha)?;
        for (l, k) in g.k.iter().enumerate() {
            writeln!(f, "  K_{} = {:?}", l + 1, k)?;
        }
        for x in &self.failures {
            writeln!(f, "FAILURE: {x}")?;
        }
        Ok(())
    }
}
