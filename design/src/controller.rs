//! Controller: the LMIs (55)-(58) in `H = H' > 0, S_1..S_s, mu = 1/eps > 0`, `K_l = S_l H^-1`.
//!
//! Reading (docs/readings.md R11, R12, R13, R14): `F_il = [[Gamma_il, B_i S_l, H k8], [*, X, 0], [*, *, -mu I]]` with
//! `Gamma_il = (A_i H - B_i S_l) + (*) + mu I` ((53): no stray `B_z K_z H`) and the (2,2) block
//! `X = -lambda H T' - lambda T H + lambda I` (Property 2 with `A = lambda T H`, `B = lambda I`).
//! (55): `2/(s-1) F_ii + F_il + F_li <= -delta I` for all ordered (i, l); for s = 1, `F_11 <= -delta I`.

use crate::linalg::{fmt_rows, max_real_eig, norm2};
use crate::lmi::{Affine, Sdp, SdpSize, SdpSolution, SdpStatus};
use crate::recheck::{self, Check};
use nalgebra::DMatrix;
use serde::Serialize;
use ts_model::model::Objective;

mod form55;
use form55::add_conditions_55;
pub use form55::{reduced, REDUCED_FROM_ROWS};

/// The (2,2) block of (53)-(58).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Block22 {
    /// Sound (docs/certificate.md, section 4): Property 2 with `A = lambda W H`, `B = lambda I`,
    /// `W = (T'T)^(1/2)`: `-lambda (H W + W H) + lambda I`. Equal to `Corrected` for T = I; does
    /// not depend on how the model is written.
    #[default]
    Sound,
    /// The paper's form with the sign corrected: `-lambda H T' - lambda T H + lambda I`. Needs
    /// -T Hurwitz, so the same plant with permuted states or a negated sensor is refused.
    Corrected,
    /// As printed: `-lambda H T' + lambda T H + lambda I`. Only its symmetric part `lambda I`
    /// enters a quadratic form, so it is infeasible for any data (kept to show that).
    Printed,
    /// Not in the paper: Property 2 with `A = lambda H`, `B = lambda (T'T)^-1` bounds the same
    /// `-lambda H T'T H` of (52) by `-2 lambda H + lambda (T'T)^-1`. Equal to `Corrected` for
    /// T = I; unlike it, it does not need -T Hurwitz (e.g. a permuted C gives T = C).
    Gram,
}

/// The data of (55)-(58).
#[derive(Debug, Clone)]
pub struct ControllerProblem {
    /// (A_i, B_i) of the rules.
    pub rules: Vec<(DMatrix<f64>, DMatrix<f64>)>,
    pub t: DMatrix<f64>,
    /// `W = (T'T)^(1/2)`.
    pub w: DMatrix<f64>,
    pub lambda: f64,
    pub k8: f64,
    pub delta: f64,
    pub block22: Block22,
}

/// Synthesise gains with an objective, or verify given ones.
#[derive(Debug, Clone)]
pub enum ControllerTask {
    Synthesize(Objective),
    /// Find H, mu certifying these K_l (S_l = K_l H).
    Verify(Vec<DMatrix<f64>>),
    /// Find H <= h_bound I, mu certifying these K_l with the largest margin d (every (55)
    /// <= -d I): the margin that means something for given gains (docs/certificate.md).
    VerifyMaxMargin(Vec<DMatrix<f64>>, f64),
}

/// Outcome of (55)-(58).
#[derive(Debug, Clone)]
pub struct ControllerResult {
    /// "synthesize <objective>" or "verify".
    pub mode: String,
    pub objective: Option<Objective>,
    pub lambda: f64,
    pub k8: f64,
    pub delta: f64,
    pub block22: Block22,
    pub status: SdpStatus,
    pub solver_status: String,
    pub iterations: u32,
    /// clarabel's own solve time (s), without the model building.
    pub solve_time: f64,
    /// The SDP's sizes (variables, cones).
    pub size: SdpSize,
    /// Rows the SDP has with every (55) instance in its full form (side 3 n_x): what the
    /// size thresholds are stated in, whichever form was solved ([`reduced`]).
    pub full_rows: usize,
    pub h: Option<DMatrix<f64>>,
    pub mu: Option<f64>,
    pub k: Vec<DMatrix<f64>>,
    pub gain_norms: Vec<f64>,
    /// Re-check of every (55) instance and H > 0, mu > 0 with K_l as returned.
    pub checks: Vec<Check>,
    pub notes: Vec<String>,
    pub passed: bool,
}

fn block22_value(p: &ControllerProblem, h: &DMatrix<f64>) -> DMatrix<f64> {
    let (t, lambda) = (&p.t, p.lambda);
    let n = h.nrows();
    let i = DMatrix::<f64>::identity(n, n);
    let ht = h * t.transpose();
    match p.block22 {
        Block22::Sound => {
            let hw = h * &p.w;
            -(&hw * lambda) - hw.transpose() * lambda + i * lambda
        }
        Block22::Corrected => -(&ht * lambda) - ht.transpose() * lambda + i * lambda,
        // Symmetric part of -lambda H T' + lambda T H + lambda I.
        Block22::Printed => i * lambda,
        Block22::Gram => -(h * (2.0 * lambda)) + gram_inv(t) * lambda,
    }
}

/// `(T'T)^-1` (T is invertible by construction in (10)).
fn gram_inv(t: &DMatrix<f64>) -> DMatrix<f64> {
    let g = (t.transpose() * t).try_inverse().expect("T is invertible");
    (&g + g.transpose()) * 0.5
}

/// `F_il` of (56)/(58), assembled with nalgebra.
pub fn f_il(
    p: &ControllerProblem,
    i: usize,
    l: usize,
    h: &DMatrix<f64>,
    s: &[DMatrix<f64>],
    mu: f64,
) -> DMatrix<f64> {
    let n = h.nrows();
    let (a, b) = &p.rules[i];
    let eye = DMatrix::<f64>::identity(n, n);
    let g = a * h - b * &s[l];
    let gamma = &g + g.transpose() + &eye * mu;
    recheck::sym_blocks(
        &[
            vec![Some(gamma), Some(b * &s[l]), Some(h * p.k8)],
            vec![None, Some(block22_value(p, h)), None],
            vec![None, None, Some(-&eye * mu)],
        ],
        &[n, n, n],
    )
}

/// The (55) combination `2/(s-1) F_ii + F_il + F_li` for (i, l) (`F_11` alone when s = 1), of
/// the `F_il` that `f` gives, with nalgebra. The re-check's; the LMI builder (form55.rs) writes its
/// own, so that a slip in one is not repeated in the other.
fn combine55(
    ns: usize,
    (i, l): (usize, usize),
    f: impl Fn(usize, usize) -> DMatrix<f64>,
) -> DMatrix<f64> {
    if ns == 1 {
        return f(0, 0);
    }
    f(i, i) * (2.0 / (ns as f64 - 1.0)) + f(i, l) + f(l, i)
}

fn pairs(ns: usize) -> Vec<(usize, usize)> {
    if ns == 1 {
        return vec![(0, 0)];
    }
    (0..ns).flat_map(|i| (0..ns).map(move |l| (i, l))).collect()
}

fn cond_name(ns: usize, i: usize, l: usize) -> String {
    if ns == 1 {
        "(55) F_11".into()
    } else {
        format!("(55) i={} l={}", i + 1, l + 1)
    }
}

/// Necessary conditions that explain an infeasible (55)-(58).
pub fn necessary_conditions(p: &ControllerProblem) -> Vec<String> {
    let mut out = Vec::new();
    match p.block22 {
        Block22::Printed => out.push(format!(
            "the printed (2,2) block -lambda H T' + lambda T H + lambda I has symmetric part \
             lambda I = {} I > 0, so no F_il is negative definite for any data",
            p.lambda
        )),
        Block22::Corrected => {
            // -lambda (H T' + T H) + lambda I < 0 with H > 0 needs -T Hurwitz (Lyapunov).
            let re = max_real_eig(&(-&p.t));
            if re >= 0.0 {
                out.push(format!(
                    "the (2,2) block -lambda (H T' + T H) + lambda I < 0 with H > 0 needs -T \
                     Hurwitz, but -T has an eigenvalue with real part {re:.6} (T = {}); the \
                     sound reading (-lambda (H W + W H) + lambda I, W = (T'T)^1/2) does not need it",
                    fmt_rows(&p.t)
                ));
            }
        }
        Block22::Gram | Block22::Sound => {}
    }
    if p.lambda <= 0.0 {
        out.push(format!("lambda = {} must be positive", p.lambda));
    }
    out
}

/// The SDP of (55)-(58) for one task, with the expressions the results are read from.
pub struct Built {
    /// The LMIs, ready for the solver.
    pub sdp: Sdp,
    h: Affine,
    mu: Affine,
    s: Vec<Affine>,
    margin: Option<Affine>,
    objective: Option<Objective>,
    notes: Vec<String>,
}

/// Build (55)-(58) for `task` without solving it.
pub fn build(p: &ControllerProblem, task: &ControllerTask) -> Built {
    let n = p.t.nrows();
    let nu = p.rules[0].1.ncols();
    let ns = p.rules.len();
    let mut sdp = Sdp::new();
    let h = sdp.symmetric(n);
    let mu = sdp.scalar();
    let (s, objective) = match task {
        ControllerTask::Synthesize(o) => (
            (0..ns).map(|_| sdp.matrix(nu, n)).collect::<Vec<_>>(),
            Some(*o),
        ),
        ControllerTask::Verify(k) | ControllerTask::VerifyMaxMargin(k, _) => {
            (k.iter().map(|kl| h.lmul(kl)).collect(), None)
        }
    };
    let margin = match (objective, task) {
        (Some(Objective::MaxMargin), _) | (_, ControllerTask::VerifyMaxMargin(..)) => {
            Some(sdp.scalar())
        }
        _ => None,
    };
    add_conditions_55(p, &mut sdp, &h, &mu, &s, margin.as_ref());
    let notes = add_objective(&mut sdp, task, objective, &h, &s, margin.as_ref());
    Built {
        sdp,
        h,
        mu,
        s,
        margin,
        objective,
        notes,
    }
}

/// The objective of `task` and its normalisation; returns the note that names it.
fn add_objective(
    sdp: &mut Sdp,
    task: &ControllerTask,
    objective: Option<Objective>,
    h: &Affine,
    s: &[Affine],
    margin: Option<&Affine>,
) -> Vec<String> {
    let n = h.nrows();
    let one = |c: f64| Affine::constant(DMatrix::from_element(1, 1, c));
    let mut notes = Vec::new();
    match (objective, task) {
        (Some(Objective::MinGain), _) => {
            // [[H, S_l'], [S_l, t I]] >= 0 and H >= I give K_l K_l' <= K_l H K_l' <= t I.
            let t = sdp.scalar();
            sdp.psd("min-gain H >= I", h.sub(&Affine::scaled_identity(n, 1.0)));
            for (l, sl) in s.iter().enumerate() {
                sdp.psd(
                    format!("min-gain bound l={}", l + 1),
                    Affine::blocks(&[
                        vec![h.clone(), sl.t()],
                        vec![sl.clone(), t.times_identity(sl.nrows())],
                    ]),
                );
            }
            sdp.minimize(&t);
            notes.push("objective min-gain: minimise t with [[H, S_l'], [S_l, t I]] >= 0, H >= I, so ||K_l||^2 <= t".into());
        }
        (Some(Objective::MaxMargin), _) => {
            let d = margin.expect("margin variable");
            sdp.nsd(
                "max-margin H <= 100 I",
                h.sub(&Affine::scaled_identity(n, MAX_MARGIN_H)),
            );
            sdp.nsd("max-margin d <= 1e3", d.sub(&one(MARGIN_CAP)));
            sdp.minimize(&d.scale(-1.0));
            notes.push(
                "objective max-margin: maximise d with every (55) <= -d I, H <= 100 I".into(),
            );
        }
        (Some(Objective::Feasibility), _) => {
            notes.push("objective feasibility: no objective, margin delta".into())
        }
        (None, ControllerTask::VerifyMaxMargin(_, hb)) => {
            let d = margin.expect("margin variable");
            sdp.nsd(
                "verify-margin H <= h I",
                h.sub(&Affine::scaled_identity(n, *hb)),
            );
            sdp.nsd("verify-margin d <= 1e3", d.sub(&one(MARGIN_CAP)));
            sdp.minimize(&d.scale(-1.0));
            notes.push(format!(
                "verify max-margin: S_l = K_l H, maximise d with every (55) <= -d I, H <= {hb:.4e} I"
            ));
        }
        (None, _) => notes.push("verify: S_l = K_l H, find H > 0, mu > 0 with margin delta".into()),
    }
    notes
}

/// max-margin normalisation: the margin d of a homogeneous problem grows with H, so H is capped.
const MAX_MARGIN_H: f64 = 100.0;
/// Cap of the margin variable d (keeps the max-margin SDPs bounded).
const MARGIN_CAP: f64 = 1e3;

/// Build and solve (55)-(58); re-check with nalgebra.
pub fn solve(p: &ControllerProblem, task: &ControllerTask) -> ControllerResult {
    let built = build(p, task);
    let sol = built.sdp.solve();
    let objective = built.objective;
    let mut res = ControllerResult {
        mode: match task {
            ControllerTask::Synthesize(o) => format!("synthesize {}", objective_name(*o)),
            ControllerTask::Verify(_) => "verify".into(),
            ControllerTask::VerifyMaxMargin(..) => "verify max-margin".into(),
        },
        objective,
        lambda: p.lambda,
        k8: p.k8,
        delta: p.delta,
        block22: p.block22,
        status: sol.status,
        solver_status: sol.solver_status.clone(),
        iterations: sol.iterations,
        solve_time: sol.solve_time,
        size: sol.size.clone(),
        full_rows: sol.size.rows() + form55::rows_saved(p.t.nrows(), p.rules.len()),
        h: None,
        mu: None,
        k: Vec::new(),
        gain_norms: Vec::new(),
        checks: Vec::new(),
        notes: built.notes.clone(),
        passed: false,
    };
    if !sol.status.has_solution() {
        res.notes.extend(necessary_conditions(p));
        return res;
    }
    extract_gains(p, task, &built, &sol, &mut res);
    res
}

/// H, mu, K_l = S_l H^-1 from the solution, and the nalgebra re-check of every condition.
fn extract_gains(
    p: &ControllerProblem,
    task: &ControllerTask,
    built: &Built,
    sol: &SdpSolution,
    res: &mut ControllerResult,
) {
    let hv = sol.value(&built.h);
    let muv = sol.scalar(&built.mu);
    let k: Vec<DMatrix<f64>> = match task {
        ControllerTask::Verify(k) | ControllerTask::VerifyMaxMargin(k, _) => k.clone(),
        ControllerTask::Synthesize(_) => {
            let Some(h_inv) = hv.clone().try_inverse() else {
                res.notes.push("the returned H is singular".into());
                return;
            };
            built.s.iter().map(|sl| sol.value(sl) * &h_inv).collect()
        }
    };
    if let Some(d) = &built.margin {
        let dv = sol.scalar(d);
        if dv < p.delta {
            res.notes.push(format!(
                "max-margin: best margin d = {dv:e} < delta = {:e}",
                p.delta
            ));
        }
    }
    res.checks = recheck_gains(p, &hv, muv, &k);
    res.passed = res.checks.iter().all(|c| c.passed);
    res.gain_norms = k.iter().map(norm2).collect();
    res.h = Some(hv);
    res.mu = Some(muv);
    res.k = k;
}

/// Re-check every (55) instance, H > 0 and mu > 0 with `S_l = K_l H` recomputed from the gains.
pub fn recheck_gains(
    p: &ControllerProblem,
    h: &DMatrix<f64>,
    mu: f64,
    k: &[DMatrix<f64>],
) -> Vec<Check> {
    let ns = p.rules.len();
    let s: Vec<DMatrix<f64>> = k.iter().map(|kl| kl * h).collect();
    let mut out = vec![
        recheck::psd("H > 0", h, p.delta),
        recheck::greater("mu = 1/eps > 0", "mu", mu, 0.5 * p.delta),
    ];
    for (i, l) in pairs(ns) {
        out.push(recheck::nsd(
            cond_name(ns, i, l),
            &combine55(ns, (i, l), |i, l| f_il(p, i, l, h, &s, mu)),
            p.delta,
        ));
    }
    out
}

pub fn objective_name(o: Objective) -> &'static str {
    match o {
        Objective::Feasibility => "feasibility",
        Objective::MinGain => "min-gain",
        Objective::MaxMargin => "max-margin",
    }
}
