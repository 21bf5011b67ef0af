//! Observer: gains (32) and the conditions (47) (with (20), (25), (46)) as an SDP.
//!
//! Reading (NOTES.md): the off-diagonal block of (46) is `-A_j^21' P^21` (from (44)); the
//! alpha condition is checked in both the printed form of (47) and the form consistent with the
//! indices of (22):
//! - printed: `alpha > k2 E11 r + k3 E11 + k4 E21 + k6 + k7`,
//! - (22):    `alpha > k3 E11 r + k4 E11 + k5 E21 + k6 + k7`, with `r = ||P11|| / ||P21||`.
//!
//! Normalisation: (47) is homogeneous in (P, Q, lambda), so its feasibility does not depend on
//! lambda. We keep lambda as given and fix the scale by `P21 >= p I, p >= 1`; the nonconvex
//! ratio r is bounded by the convex `P11 <= rho p I` (then `r <= rho`), with rho the largest
//! ratio both alpha readings allow. Objective: minimise tr P11 + tr P21 (the smallest
//! certificate). Strict inequalities get the margin delta.

use crate::linalg::{lyapunov, max_real_eig, norm2};
use crate::lmi::{Affine, Sdp, SdpStatus};
use crate::recheck::{self, Check};
use crate::transform::{Blocks, Transform};
use nalgebra::DMatrix;
use serde::Serialize;
use ts_model::model::Bounds;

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

/// The alpha condition's right-hand side `c0 + c1 r` in both readings.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct AlphaTerms {
    pub alpha: f64,
    pub printed_const: f64,
    pub printed_ratio_coef: f64,
    pub shifted_const: f64,
    pub shifted_ratio_coef: f64,
}

impl AlphaTerms {
    pub fn new(alpha: f64, k: &Bounds) -> AlphaTerms {
        AlphaTerms {
            alpha,
            printed_const: k.k3 * k.ev11 + k.k4 * k.ev21 + k.k6 + k.k7,
            printed_ratio_coef: k.k2 * k.ev11,
            shifted_const: k.k4 * k.ev11 + k.k5 * k.ev21 + k.k6 + k.k7,
            shifted_ratio_coef: k.k3 * k.ev11,
        }
    }
    /// The larger right-hand side at ratio r.
    pub fn required(&self, r: f64) -> (f64, f64) {
        (
            self.printed_const + self.printed_ratio_coef * r,
            self.shifted_const + self.shifted_ratio_coef * r,
        )
    }
    /// Largest ratio r both readings allow (inf if r does not enter), None if alpha is too small
    /// for any r.
    pub fn max_ratio(&self) -> Option<f64> {
        let mut rho = f64::INFINITY;
        for (c0, c1) in [
            (self.printed_const, self.printed_ratio_coef),
            (self.shifted_const, self.shifted_ratio_coef),
        ] {
            if self.alpha <= c0 {
                return None;
            }
            if c1 > 0.0 {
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
}

/// The observer conditions' outcome.
#[derive(Debug, Clone)]
pub struct ObserverResult {
    pub lambda: f64,
    pub delta: f64,
    pub k2: f64,
    pub alpha: AlphaTerms,
    /// Violated analytic necessary conditions, each with its reason.
    pub necessary: Vec<String>,
    pub status: SdpStatus,
    pub solver_status: String,
    pub certificate: Option<ObserverCertificate>,
    /// Re-check at the certificate.
    pub checks: Vec<Check>,
    /// When infeasible: which single condition's removal makes the rest feasible.
    pub diagnosis: Vec<String>,
    pub ratio: Option<f64>,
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

/// Condition names, used for diagnosis by removal.
const C46: &str = "(46)";
const C25: &str = "(25)";
const C20: &str = "(20)";
const CALPHA: &str = "alpha (47)";

/// Analytic necessary conditions of (47), each violated one with the reason.
pub fn necessary_conditions(
    blocks: &Blocks,
    a_s: &DMatrix<f64>,
    k2: f64,
    alpha: &AlphaTerms,
) -> Vec<String> {
    let mut out = Vec::new();
    let re_s = max_real_eig(a_s);
    if re_s >= 0.0 {
        out.push(format!(
            "(20): A_s is not Hurwitz (max Re eig = {re_s:.6}), so no P21 > 0 gives A_s'P21 + P21 A_s <= -Q21 < 0"
        ));
    }
    let n1 = blocks.a11.nrows();
    if n1 > 0 {
        let shifted = &blocks.a11 + DMatrix::identity(n1, n1) * k2;
        let re = max_real_eig(&shifted);
        if re >= -1e-12 {
            let re11 = max_real_eig(&blocks.a11);
            out.push(format!(
                "(25) + (46): (25) gives Q~ <= -(A11'P11 + P11 A11) while the (1,1) block of (46) \
                 needs Q~ >= 2 k2 P11 + lambda I; together -(A11 + k2 I)'P11 - P11 (A11 + k2 I) >= \
                 lambda I > 0, which needs A_j^11 + k2 I Hurwitz. Here max Re eig(A_j^11) = {re11:.6} \
                 and k2 = {k2}, so A_j^11 + k2 I has max Re eig {re:.6} >= 0: infeasible for every \
                 lambda. It needs k2 < {:.6}",
                -re11
            ));
        }
    }
    if alpha.max_ratio().is_none() {
        let (p, s) = alpha.required(0.0);
        out.push(format!(
            "alpha (47): alpha = {} does not exceed the ratio-free part of the condition \
             (printed reading {p:.6}, (22) reading {s:.6})",
            alpha.alpha
        ));
    }
    out
}

/// Build and solve (47); re-check the certificate with nalgebra.
pub fn solve(
    blocks: &Blocks,
    a_s: &DMatrix<f64>,
    k: &Bounds,
    lambda: f64,
    alpha: f64,
    delta: f64,
) -> ObserverResult {
    let n1 = blocks.a11.nrows();
    let ny = a_s.nrows();
    let alpha_t = AlphaTerms::new(alpha, k);
    let necessary = necessary_conditions(blocks, a_s, k.k2, &alpha_t);

    let mut sdp = Sdp::new();
    let p11 = sdp.symmetric(n1);
    let p21 = sdp.symmetric(ny);
    let qt = sdp.symmetric(n1);
    let q21 = sdp.symmetric(ny);
    let p = sdp.scalar();
    let i1 = |c: f64| Affine::scaled_identity(n1, c);
    let iy = |c: f64| Affine::scaled_identity(ny, c);
    let p_eye = p.times_identity(ny);
    sdp.psd("normalisation P21 >= p I", p21.sub(&p_eye));
    sdp.psd(
        "normalisation p >= 1",
        p.sub(&Affine::constant(DMatrix::from_element(1, 1, 1.0))),
    );
    sdp.psd("P11 > 0", p11.sub(&i1(delta)));
    sdp.psd("Q~ > 0", qt.sub(&i1(delta)));
    sdp.psd("Q21 > 0", q21.sub(&iy(delta)));
    let m46 = Affine::blocks(&[
        vec![
            qt.sub(&p11.scale(2.0 * k.k2)).sub(&i1(lambda)),
            p21.lmul(&blocks.a21.transpose()).scale(-1.0),
        ],
        vec![p21.rmul(&blocks.a21).scale(-1.0), q21.sub(&iy(lambda))],
    ]);
    sdp.psd(C46, m46.sub(&Affine::scaled_identity(n1 + ny, delta)));
    sdp.nsd(
        C25,
        p11.lmul(&blocks.a11.transpose())
            .plus_t()
            .add(&qt)
            .add(&i1(delta)),
    );
    sdp.nsd(
        C20,
        p21.lmul(&a_s.transpose())
            .plus_t()
            .add(&q21)
            .add(&iy(delta)),
    );
    let rho = alpha_t.max_ratio();
    if let Some(rho) = rho.filter(|r| r.is_finite()) {
        // P11 <= rho (1 - 1e-6) p I, with P21 >= p I: ||P11|| / ||P21|| <= rho (1 - 1e-6).
        let p_eye1 = p.times_identity(n1);
        sdp.psd(CALPHA, p_eye1.scale(rho * (1.0 - 1e-6)).sub(&p11));
    }
    sdp.minimize(&p11.trace().add(&p21.trace()));
    let sol = sdp.solve();

    let mut result = ObserverResult {
        lambda,
        delta,
        k2: k.k2,
        alpha: alpha_t,
        necessary,
        status: sol.status,
        solver_status: sol.solver_status.clone(),
        certificate: None,
        checks: Vec::new(),
        diagnosis: Vec::new(),
        ratio: None,
        passed: false,
    };
    if sol.status.has_solution() {
        let cert = ObserverCertificate {
            p11: sol.value(&p11),
            p21: sol.value(&p21),
            q_tilde: sol.value(&qt),
            q21: sol.value(&q21),
        };
        result.checks = recheck_certificate(blocks, a_s, k, lambda, alpha, delta, &cert);
        result.ratio = Some(ratio(&cert));
        result.passed = result.checks.iter().all(|c| c.passed);
        result.certificate = Some(cert);
    } else {
        // Which single condition stands in the way?
        for c in [C46, C25, C20, CALPHA] {
            if !sdp.constraint_names().contains(&c) {
                continue;
            }
            let s = sdp.solve_filtered(|n| n != c);
            if s.status.has_solution() {
                result.diagnosis.push(format!(
                    "feasible without {c}: {c} conflicts with the others"
                ));
            }
        }
        if result.diagnosis.is_empty() {
            result
                .diagnosis
                .push("removing any single condition does not restore feasibility".into());
        }
    }
    result
}

fn ratio(c: &ObserverCertificate) -> f64 {
    let d = norm2(&c.p21);
    if d > 0.0 {
        norm2(&c.p11) / d
    } else {
        f64::INFINITY
    }
}

/// Every condition of (47) (and the Remark's Q11 > 0 of (26)) assembled with nalgebra.
pub fn recheck_certificate(
    blocks: &Blocks,
    a_s: &DMatrix<f64>,
    k: &Bounds,
    lambda: f64,
    alpha: f64,
    delta: f64,
    c: &ObserverCertificate,
) -> Vec<Check> {
    let n1 = blocks.a11.nrows();
    let ny = a_s.nrows();
    let i1 = DMatrix::<f64>::identity(n1, n1);
    let iy = DMatrix::<f64>::identity(ny, ny);
    let mut out = vec![
        recheck::psd("P11 > 0", &c.p11, delta),
        recheck::psd("P21 > 0", &c.p21, delta),
        recheck::psd("Q~ > 0", &c.q_tilde, delta),
        recheck::psd("Q21 > 0", &c.q21, delta),
    ];
    let m46 = recheck::sym_blocks(
        &[
            vec![
                Some(&c.q_tilde - &c.p11 * (2.0 * k.k2) - &i1 * lambda),
                Some(-(blocks.a21.transpose() * &c.p21)),
            ],
            vec![None, Some(&c.q21 - &iy * lambda)],
        ],
        &[n1, ny],
    );
    out.push(recheck::psd("(46)", &m46, delta));
    let m25 = blocks.a11.transpose() * &c.p11 + &c.p11 * &blocks.a11 + &c.q_tilde;
    out.push(recheck::nsd("(25)", &m25, delta));
    let m20 = a_s.transpose() * &c.p21 + &c.p21 * a_s + &c.q21;
    out.push(recheck::nsd("(20)", &m20, delta));
    if n1 > 0 {
        if let Some(q21_inv) = c.q21.clone().try_inverse() {
            let pa = &c.p21 * &blocks.a21;
            let q11 = &c.q_tilde - pa.transpose() * q21_inv * pa;
            out.push(recheck::psd("Q11 of (26) > 0 (Remark)", &q11, 0.0));
        }
    }
    let r = ratio(c);
    let (p, s) = AlphaTerms::new(alpha, k).required(r);
    out.push(recheck::greater("alpha (47) printed", "alpha", alpha, p));
    out.push(recheck::greater("alpha (47) as (22)", "alpha", alpha, s));
    out
}
