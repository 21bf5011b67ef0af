//! `tsfmu export --design`: are the gains in design.json the ones its certificate proves?
//!
//! design.json carries the gains the controller uses (`gains`) and the design's report with the
//! certificate of those gains (`report.certificate`, docs/certificate.md). A hand-edited gain
//! (K = 1e308) or a report of another run makes the two disagree; export refuses such a file
//! unless `--allow-uncertified` is given. Checked: the report passed, the certificate holds
//! (guarantee asymptotic or ultimately-bounded, no failed condition), and its alpha, P21 and
//! K_l are the exported ones; G2 by `T G2 = [0; I]`, G1 by `T G1 = [g1; g2]` with
//! `A_s = A_j^22 - g2` and `||A_j^12 - g1|| = D12_norm` (README, "What the design does").

use nalgebra::DMatrix;
use serde_json::Value;
use ts_model::design_file::{DesignFile, Rows};

/// Relative tolerance of the comparisons (the numbers went through JSON once).
const TOL: f64 = 1e-9;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= TOL * a.abs().max(b.abs()).max(1.0)
}

fn rows(v: Option<&Value>) -> Option<Rows> {
    serde_json::from_value(v?.clone()).ok()
}

fn matrix(r: &Rows) -> Option<DMatrix<f64>> {
    let n = r.first().map_or(0, Vec::len);
    if r.iter().any(|row| row.len() != n) {
        return None;
    }
    Some(DMatrix::from_fn(r.len(), n, |i, j| r[i][j]))
}

/// The first entry where `gains` and `cert` differ, as `NAME[i,j] = a in gains, b in WHERE`.
fn compare(name: &str, gains: &Rows, cert: Option<Rows>, place: &str) -> Result<(), String> {
    let Some(cert) = cert else {
        return Err(format!("{place} is missing"));
    };
    if gains.len() != cert.len() || gains.iter().zip(&cert).any(|(a, b)| a.len() != b.len()) {
        return Err(format!("{name} has another shape than {place}"));
    }
    for (i, (a, b)) in gains.iter().zip(&cert).enumerate() {
        for (j, (x, y)) in a.iter().zip(b).enumerate() {
            if !close(*x, *y) {
                return Err(format!(
                    "{name}[{},{}] = {x:?} in gains, {y:?} in {place}",
                    i + 1,
                    j + 1
                ));
            }
        }
    }
    Ok(())
}

/// Ok when the gains of `file` are the ones its certificate proves, else why not (one line).
pub fn check(file: &DesignFile) -> Result<(), String> {
    let report = &file.report;
    if report.get("passed") != Some(&Value::Bool(true)) {
        return Err("its report does not say the design passed (report.passed)".into());
    }
    let cert = report
        .get("certificate")
        .filter(|c| c.is_object())
        .ok_or("it has no report.certificate")?;
    match cert.get("guarantee").and_then(Value::as_str) {
        Some("asymptotic" | "ultimately-bounded") => {}
        g => {
            return Err(format!(
                "report.certificate.guarantee is {}",
                g.map_or("missing".to_string(), |g| format!("`{g}`"))
            ))
        }
    }
    if let Some(f) = cert.get("first_failure").filter(|f| !f.is_null()) {
        return Err(format!("report.certificate.first_failure is {f}"));
    }
    let g = &file.gains;
    match cert.get("alpha").and_then(Value::as_f64) {
        Some(a) if close(a, g.alpha) => {}
        a => {
            return Err(format!(
                "alpha = {:?} in gains, {} in report.certificate.alpha",
                g.alpha,
                a.map_or("nothing".into(), |a| format!("{a:?}"))
            ))
        }
    }
    compare(
        "P21",
        &g.p21,
        rows(cert.pointer("/observer/P21")),
        "report.certificate.observer.P21",
    )?;
    let ks: Option<Vec<Value>> = cert
        .pointer("/controller/K")
        .and_then(Value::as_array)
        .cloned();
    let ks = ks.ok_or("report.certificate.controller.K is missing")?;
    if ks.len() != g.k.len() {
        return Err(format!(
            "gains has {} K_l, report.certificate.controller.K {}",
            g.k.len(),
            ks.len()
        ));
    }
    for (l, (k, c)) in g.k.iter().zip(&ks).enumerate() {
        let place = format!("report.certificate.controller.K[{l}]");
        compare(&format!("K{}", l + 1), k, rows(Some(c)), &place)?;
    }
    check_observer_gains(file, cert)
}

/// G1 and G2 against T, A_s and D12_norm of the certificate and the dominant blocks.
fn check_observer_gains(file: &DesignFile, cert: &Value) -> Result<(), String> {
    let get = |v: Option<&Value>, place: &str| {
        rows(v)
            .as_ref()
            .and_then(matrix)
            .ok_or_else(|| format!("{place} is missing or not a matrix"))
    };
    let t = get(cert.get("T"), "report.certificate.T")?;
    let a_s = get(cert.get("A_s"), "report.certificate.A_s")?;
    let a12 = get(file.report.pointer("/dominant/a12"), "report.dominant.a12")?;
    let a22 = get(file.report.pointer("/dominant/a22"), "report.dominant.a22")?;
    let g1 = matrix(&file.gains.g1).ok_or("gains.g1 is not a matrix")?;
    let g2 = matrix(&file.gains.g2).ok_or("gains.g2 is not a matrix")?;
    let ny = a22.nrows();
    let n1 = a12.nrows();
    let fits = |m: &DMatrix<f64>| m.shape() == (n1 + ny, ny) && t.ncols() == n1 + ny;
    if !(fits(&g1) && fits(&g2) && t.nrows() == n1 + ny && a_s.shape() == (ny, ny)) {
        return Err("the gains' shapes do not fit report.certificate.T".into());
    }
    let tg2 = &t * &g2;
    for i in 0..n1 + ny {
        for j in 0..ny {
            let want = if i == n1 + j { 1.0 } else { 0.0 };
            if !close(tg2[(i, j)] + 1.0, want + 1.0) {
                return Err(format!(
                    "T G2 is not [0; I] (entry [{},{}] = {:?}): G2 is not the certified one",
                    i + 1,
                    j + 1,
                    tg2[(i, j)]
                ));
            }
        }
    }
    let tg1 = &t * &g1;
    let g1_top = tg1.rows(0, n1).into_owned();
    let g1_bottom = tg1.rows(n1, ny).into_owned();
    let a_s_of_g1 = &a22 - &g1_bottom;
    for i in 0..ny {
        for j in 0..ny {
            if !close(a_s_of_g1[(i, j)], a_s[(i, j)]) {
                return Err(format!(
                    "A_s = A_j^22 - (T G1)^21 is {:?} at [{},{}], report.certificate.A_s {:?}: \
                     G1 is not the certified one",
                    a_s_of_g1[(i, j)],
                    i + 1,
                    j + 1,
                    a_s[(i, j)]
                ));
            }
        }
    }
    let d12 = ts_design::linalg::norm2(&(&a12 - &g1_top));
    match cert.get("D12_norm").and_then(Value::as_f64) {
        Some(n) if (n - d12).abs() <= 1e-7 * d12.max(1.0) => Ok(()),
        n => Err(format!(
            "||A_j^12 - (T G1)^11|| = {d12:?}, report.certificate.D12_norm {}: G1 is not the \
             certified one",
            n.map_or("missing".into(), |n| format!("{n:?}"))
        )),
    }
}
