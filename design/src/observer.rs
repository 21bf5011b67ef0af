//! Observer: gains (32) and the conditions (47) (with (20), (25), (46)) as an SDP.
//!
//! Two readings (docs/certificate.md, section 3):
//! - `sound` (default): (46) with `2 k2 ||P11|| I` (the norm bound (22) gives a norm, not P11),
//!   bounded convexly by `P11 <= p11 I`; alpha from (28) with (22):
//!   `alpha > k3e E11 r + k4 E11 + k5 E21 + k7 + ||C R|| k1 y_max`; and, when k6 > 0, the ball
//!   condition `2 k6 p11 / lambda < E11`.
//! - `paper`: (46) with `2 k2 P11`; alpha in the printed indices and in those of (22), without xi.
//!
//! The off-diagonal block of (46) is `-A_j^21' P^21` (from (44)). Normalisation: (47) is
//! homogeneous in (P, Q, lambda); with lambda as given, `P21 >= p I, p >= 1` fixes the scale, and
//! `p11 <= rho p` bounds `r = ||P11|| / ||P21||` by rho, the largest ratio alpha allows. Objective:
//! minimise tr P11 + tr P21. Strict inequalities get the margin delta.

use crate::linalg::{lyapunov, max_real_eig, norm2};
use crate::lmi::{Affine, Sdp, SdpSize, SdpStatus};
use crate::recheck::{self, Check};
use crate::transform::{Blocks, Transform};
use nalgebra::DMatrix;
use serde::Serialize;

/// G1, G2 of (32).
#[derive(Debug, Clone)]
pub struct ObserverGains {
    pub g1: DMatrix<f64>,
    pub g2: DMatrix<f64>,
}

/// (32): `G1 = T^-1 [A_j^12; A_j^22 - A_s]`, `G2 = T^-1 [0; I]`.
pub fn gains(tr: &Transform, blocks: &Blocks, a_s: &DMatrix<f64>) -> ObserverGains {
    let (n1, ny) = (tr.n1, tr.ny);
    let mut top = DMatrix::zeros(n1 + ny, ny);
    top.rows_mut(0, n1).copy_from(&blocks.a12);
    top.rows_mut(n1, ny).copy_from(&(&blocks.a22 - a_s));
    let mut sel = DMatrix::zeros(n1 + ny, ny);
    sel.rows_mut(n1, ny).fill_with_identity();
    ObserverGains {
        g1: &tr.t_inv * top,
        g2: &tr.t_inv * sel,
    }
}

/// Which form of the paper's conditions is checked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Reading {
    /// docs/certificate.md: every step a proved inequality.
    #[default]
    Sound,
    /// The printed (46)-(47) (2 k2 P11, shifted alpha indices, no xi): not a proof for n1 > 1.
    Paper,
}

/// What the observer conditions need, for the exported gains.
#[derive(Debug, Clone)]
pub struct ObserverData {
    pub a11: DMatrix<f64>,
    pub a21: DMatrix<f64>,
    /// `A_s = A_j^22 - (T G1)^21`: the model's design.As for the gains of (32).
    pub a_s: DMatrix<f64>,
    /// `Omega = (C C')^-1`, the weight of e^21 in the decay of (46).
    pub omega: DMatrix<f64>,
    /// The bounds used (k1..k8, E11, E21).
    pub k: ts_model::model::Bounds,
    /// `k3 + ||D12||`, `D12 = A_j^12 - (T G1)^11`.
    pub k3e: f64,
    /// `||C R|| k1 y_max`: the bound of `||xi^21||` on the region.
    pub xi21: f64,
    pub lambda: f64,
    pub alpha: f64,
    pub delta: f64,
    pub reading: Reading,
}

/// The alpha condition's right-hand sides `c0 + c1 r`, one per form checked.
#[derive(Debug, Clone, Serialize)]
pub struct AlphaTerms {
    pub alpha: f64,
    /// (form, c0, c1): sound: one form; paper: printed and (22) indices.
    pub forms: Vec<(String, f64, f64)>,
}

impl AlphaTerms {
    pub fn new(d: &ObserverData) -> AlphaTerms {
        let k = &d.k;
        let forms = match d.reading {
            Reading::Sound => vec![(
                "(28) with (22)".to_string(),
                k.k4 * k.ev11 + k.k5 * k.ev21 + k.k7 + d.xi21,
                d.k3e * k.ev11,
            )],
            Reading::Paper => vec![
                (
                    "printed".to_string(),
                    k.k3 * k.ev11 + k.k4 * k.ev21 + k.k6 + k.k7,
                    k.k2 * k.ev11,
                ),
                (
                    "(22) indices".to_string(),
                    k.k4 * k.ev11 + k.k5 * k.ev21 + k.k6 + k.k7,
                    d.k3e * k.ev11,
                ),
            ],
        };
        AlphaTerms {
            alpha: d.alpha,
            forms,
        }
    }
    /// The right-hand side of each form at ratio r.
    pub fn required(&self, r: f64) -> Vec<(String, f64)> {
        self.forms
            .iter()
            .map(|(n, c0, c1)| (n.clone(), c0 + c1 * r))
            .collect()
    }
    /// Largest ratio r every form allows (inf if r does not enter), None if alpha is too small
    /// for any r.
    pub fn max_ratio(&self) -> Option<f64> {
        let mut rho = f64::INFINITY;
        for (_, c0, c1) in &self.forms {
            if !(self.alpha > *c0) {
                return None;
            }
            if *c1 > 0.0 {
                rho = rho.min((self.alpha - c0) / c1);
            }
        }
        Some(rho)
    }
}

/// A solution of (47).
#[derive(Debug, Clone)]
pub struct ObserverCertificate {
    pub p11: DMatrix<f64>,
    pub p21: DMatrix<f64>,
    pub q_tilde: DMatrix<f64>,
    pub q21: DMatrix<f64>,
    /// `||P11||`, the p11 of (46) in the re-check.
    pub p11_bound: f64,
}

/// The observer conditions' outcome.
#[derive(Debug, Clone)]
pub struct ObserverResult {
    pub reading: Reading,
    pub lambda: f64,
    pub delta: f64,
    pub k2: f64,
    pub k6: f64,
    pub alpha: AlphaTerms,
    /// Violated analytic necessary conditions, each with its reason.
    pub necessary: Vec<String>,
    pub status: SdpStatus,
    pub solver_status: String,
    /// The SDP's sizes, clarabel's iterations and solve time (s) of the full (47).
    pub size: SdpSize,
    pub iterations: u32,
    pub solve_time: f64,
    pub certificate: Option<ObserverCertificate>,
    /// Re-check at the certificate, in the proof's order.
    pub checks: Vec<Check>,
    /// The first condition, in the proof's order, that fails (solver or re-check).
    pub first_failure: Option<String>,
    /// When infeasible: the proof-order prefix that first becomes infeasible.
    pub diagnosis: Vec<String>,
    pub ratio: Option<f64>,
    /// `2 k6 p11 / lambda` when k6 > 0: e_v converges into this ball (O5).
    pub ultimate_bound: Option<f64>,
    pub passed: bool,
}

impl ObserverResult {
    /// P^21 for the injection (19): the certificate's, else the solution of (20) with Q21 = I.
    pub fn p21_for_runtime(&self, a_s: &DMatrix<f64>) -> DMatrix<f64> {
        match &self.certificate {
            Some(c) => c.p21.clone(),
            None => lyapunov(a_s, &DMatrix::identity(a_s.nrows(), a_s.nrows()))
                .unwrap_or_else(|| DMatrix::identity(a_s.nrows(), a_s.nrows())),
        }
    }
}

/// Condition names, in the proof's order (docs/certificate.md, section 3).
pub const C20: &str = "(20)";
pub const C25: &str = "(25)";
pub const CP11: &str = "P11 <= p11 I";
pub const C46: &str = "(46)";
pub const CALPHA: &str = "alpha (47)";
pub const CBALL: &str = "k6 ball (30)";
const PROOF_ORDER: [&str; 5] = [C20, C25, C46, CALPHA, CBALL];

/// Analytic necessary conditions of (47), each violated one with the reason.
pub fn necessary_conditions(d: &ObserverData, alpha: &AlphaTerms) -> Vec<String> {
    let mut out = Vec::new();
    let re_s = max_real_eig(&d.a_s);
    if re_s >= 0.0 {
        out.push(format!(
            "(20): A_s is not Hurwitz (max Re eig = {re_s:.6}), so no P21 > 0 gives A_s'P21 + P21 A_s <= -Q21 < 0"
        ));
    }
    let n1 = d.a11.nrows();
    let k2 = d.k.k2;
    if n1 > 0 {
        let shifted = &d.a11 + DMatrix::identity(n1, n1) * k2;
        let re = max_real_eig(&shifted);
        if re >= -1e-12 {
            let re11 = max_real_eig(&d.a11);
            out.push(format!(
                "(25) + (46): (25) gives Q~ <= -(A11'P11 + P11 A11) while the (1,1) block of (46) \
                 needs Q~ >= 2 k2 ||P11|| I + lambda I; together -(A11 + k2 I)'P11 - P11 (A11 + k2 I) >= \
                 lambda I > 0, which needs A_j^11 + k2 I Hurwitz. Here max Re eig(A_j^11) = {re11:.6} \
                 and k2 = {k2}, so A_j^11 + k2 I has max Re eig {re:.6} >= 0: infeasible for every \
                 lambda. It needs k2 < {:.6}",
                -re11
            ));
        }
    }
    if alpha.max_ratio().is_none() {
        let req: Vec<String> = alpha
            .required(0.0)
            .iter()
            .map(|(n, v)| format!("{n}: {v:.6}"))
            .collect();
        out.push(format!(
            "alpha (47): alpha = {} does not exceed the ratio-free part of the condition ({})",
            alpha.alpha,
            req.join(", ")
        ));
    }
    out
}

/// The stage of [`PROOF_ORDER`] a constraint belongs to (None: always kept).
fn stage(name: &str) -> Option<usize> {
    match name {
        C20 => Some(0),
        C25 | CP11 => Some(1),
        C46 => Some(2),
        CALPHA => Some(3),
        CBALL => Some(4),
        _ => None,
    }
}

/// The unknowns of (47) in the builder.
struct Unknowns {
    p11: Affine,
    p21: Affine,
    qt: Affine,
    q21: Affine,
}

/// Build (47) with its normalisation and objective.
fn build(d: &ObserverData, alpha_t: &AlphaTerms) -> (Sdp, Unknowns) {
    let n1 = d.a11.nrows();
    let ny = d.a_s.nrows();
    let (k, lambda, delta) = (&d.k, d.lambda, d.delta);
    let mut sdp = Sdp::new();
    let p11 = sdp.symmetric(n1);
    let p21 = sdp.symmetric(ny);
    let qt = sdp.symmetric(n1);
    let q21 = sdp.symmetric(ny);
    let p = sdp.scalar();
    let p11s = sdp.scalar();
    let one = |c: f64| Affine::constant(DMatrix::from_element(1, 1, c));
    let i1 = |c: f64| Affine::scaled_identity(n1, c);
    let iy = |c: f64| Affine::scaled_identity(ny, c);
    sdp.psd("normalisation P21 >= p I", p21.sub(&p.times_identity(ny)));
    sdp.psd("normalisation p >= 1", p.sub(&one(1.0)));
    sdp.psd("P11 > 0", p11.sub(&i1(delta)));
    sdp.psd("Q~ > 0", qt.sub(&i1(delta)));
    sdp.psd("Q21 > 0", q21.sub(&iy(delta)));
    sdp.psd("P21 > 0", p21.sub(&iy(delta)));
    sdp.nsd(
        C20,
        p21.lmul(&d.a_s.transpose())
            .plus_t()
            .add(&q21)
            .add(&iy(delta)),
    );
    sdp.nsd(
        C25,
        p11.lmul(&d.a11.transpose())
            .plus_t()
            .add(&qt)
            .add(&i1(delta)),
    );
    if n1 > 0 {
        sdp.psd(CP11, p11s.times_identity(n1).sub(&p11));
    }
    let k2_term = match d.reading {
        Reading::Sound => p11s.times_identity(n1).scale(2.0 * k.k2),
        Reading::Paper => p11.scale(2.0 * k.k2),
    };
    let m46 = Affine::blocks(&[
        vec![
            qt.sub(&k2_term).sub(&i1(lambda)),
            p21.lmul(&d.a21.transpose()).scale(-1.0),
        ],
        vec![
            p21.rmul(&d.a21).scale(-1.0),
            q21.sub(&Affine::constant(&d.omega * lambda)),
        ],
    ]);
    sdp.psd(C46, m46.sub(&Affine::scaled_identity(n1 + ny, delta)));
    match alpha_t.max_ratio() {
        // p11 <= rho (1 - 1e-6) p with P21 >= p I: ||P11|| / ||P21|| <= rho (1 - 1e-6).
        Some(rho) if rho.is_finite() && n1 > 0 => {
            sdp.psd(CALPHA, p.scale(rho * (1.0 - 1e-6)).sub(&p11s));
        }
        Some(_) => {}
        // No ratio works: an infeasible stand-in so that the proof-order diagnosis names alpha.
        None => sdp.psd(CALPHA, one(-1.0)),
    }
    if d.reading == Reading::Sound && k.k6 > 0.0 && n1 > 0 {
        // (O5): 2 k6 p11 / lambda < E11.
        let cap = lambda * k.ev11 / (2.0 * k.k6) * (1.0 - 1e-6);
        // A far cap only hurts the solver's conditioning; the re-check still checks it.
        if cap < 1e6 {
            sdp.psd(CBALL, one(cap).sub(&p11s));
        }
    }
    sdp.minimize(&p11.trace().add(&p21.trace()));
    (sdp, Unknowns { p11, p21, qt, q21 })
}

/// Build and solve (47); re-check the certificate with nalgebra.
pub fn solve(d: &ObserverData) -> ObserverResult {
    let alpha_t = AlphaTerms::new(d);
    let necessary = necessary_conditions(d, &alpha_t);
    let (sdp, u) = build(d, &alpha_t);
    let sol = sdp.solve();
    let mut result = ObserverResult {
        reading: d.reading,
        lambda: d.lambda,
        delta: d.delta,
        k2: d.k.k2,
        k6: d.k.k6,
        alpha: alpha_t,
        necessary,
        status: sol.status,
        solver_status: sol.solver_status.clone(),
        size: sol.size.clone(),
        iterations: sol.iterations,
        solve_time: sol.solve_time,
        certificate: None,
        checks: Vec::new(),
        first_failure: None,
        diagnosis: Vec::new(),
        ratio: None,
        ultimate_bound: None,
        passed: false,
    };
    if sol.status.has_solution() {
        let p11v = sol.value(&u.p11);
        // The proof needs ||P11|| (the solver's p11 only bounds it).
        let p11_bound = norm2(&p11v);
        let cert = ObserverCertificate {
            p11: p11v,
            p21: sol.value(&u.p21),
            q_tilde: sol.value(&u.qt),
            q21: sol.value(&u.q21),
            p11_bound,
        };
        accept(d, cert, &mut result);
    } else {
        diagnose(&sdp, &mut result);
    }
    result
}

/// The re-check of a solution of (47), in the proof's order.
fn accept(d: &ObserverData, cert: ObserverCertificate, result: &mut ObserverResult) {
    result.checks = recheck_certificate(d, &cert);
    result.ratio = Some(ratio(&cert));
    result.first_failure = result
        .checks
        .iter()
        .find(|c| !c.passed)
        .map(|c| c.name.clone());
    result.passed = result.first_failure.is_none();
    if d.reading == Reading::Sound && d.k.k6 > 0.0 {
        result.ultimate_bound = Some(2.0 * d.k.k6 * cert.p11_bound / d.lambda);
    }
    result.certificate = Some(cert);
}

/// The proof-order prefix that first becomes infeasible names the obstruction.
fn diagnose(sdp: &Sdp, result: &mut ObserverResult) {
    let names = sdp.constraint_names();
    for (st, c) in PROOF_ORDER.iter().enumerate() {
        if !names.contains(c) {
            continue;
        }
        let s = sdp.solve_filtered(|n| stage(n).is_none_or(|k| k <= st));
        if !s.status.has_solution() {
            result.first_failure = Some(c.to_string());
            result.diagnosis.push(format!(
                "{c} is the first condition in the proof's order that cannot hold together with \
                 the ones before it ({})",
                s.solver_status
            ));
            return;
        }
    }
    result.first_failure = Some(C46.to_string());
    result
        .diagnosis
        .push("every proof-order prefix is feasible alone; the full set is not".into());
}

fn ratio(c: &ObserverCertificate) -> f64 {
    let d = norm2(&c.p21);
    if d > 0.0 {
        norm2(&c.p11) / d
    } else {
        f64::INFINITY
    }
}

/// Every condition of (47) assembled with nalgebra, in the proof's order.
pub fn recheck_certificate(d: &ObserverData, c: &ObserverCertificate) -> Vec<Check> {
    let n1 = d.a11.nrows();
    let ny = d.a_s.nrows();
    let (k, lambda, delta) = (&d.k, d.lambda, d.delta);
    let i1 = DMatrix::<f64>::identity(n1, n1);
    let mut out = vec![
        recheck::psd("P21 > 0", &c.p21, delta),
        recheck::psd("Q21 > 0", &c.q21, delta),
    ];
    let m20 = d.a_s.transpose() * &c.p21 + &c.p21 * &d.a_s + &c.q21;
    out.push(recheck::nsd(C20, &m20, delta));
    if n1 > 0 {
        out.push(recheck::psd("P11 > 0", &c.p11, delta));
        out.push(recheck::psd("Q~ > 0", &c.q_tilde, delta));
        let m25 = d.a11.transpose() * &c.p11 + &c.p11 * &d.a11 + &c.q_tilde;
        out.push(recheck::nsd(C25, &m25, delta));
    }
    let k2_term = match d.reading {
        Reading::Sound => &i1 * (2.0 * k.k2 * c.p11_bound),
        Reading::Paper => &c.p11 * (2.0 * k.k2),
    };
    let m46 = recheck::sym_blocks(
        &[
            vec![
                Some(&c.q_tilde - k2_term - &i1 * lambda),
                Some(-(d.a21.transpose() * &c.p21)),
            ],
            vec![None, Some(&c.q21 - &d.omega * lambda)],
        ],
        &[n1, ny],
    );
    out.push(recheck::psd(C46, &m46, delta));
    let r = ratio(c);
    let alpha = AlphaTerms::new(d);
    for (form, rhs) in alpha.required(r) {
        let name = match d.reading {
            Reading::Sound => CALPHA.to_string(),
            Reading::Paper => format!("{CALPHA} {form}"),
        };
        out.push(recheck::greater(name, "alpha", d.alpha, rhs));
    }
    if d.reading == Reading::Sound && k.k6 > 0.0 && n1 > 0 {
        let rho_e = 2.0 * k.k6 * c.p11_bound / lambda;
        out.push(recheck::greater(CBALL, "E11", k.ev11, rho_e));
    }
    out
}
