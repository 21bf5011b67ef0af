//! The (55) instances as LMIs of the builder, in one of two exact forms.
//!
//! Full: every instance `N_il = -(2/(s-1) F_ii + F_il + F_li) - delta I >= 0` as one cone of
//! side 3 n_x. Reduced (above [`REDUCED_FROM_ROWS`] rows): in every instance the (1,3) block
//! `Q = -w k8 H` and the (3,3) block `mu' I = (w mu - delta) I` are the same (w = 2/(s-1) + 2)
//! and the (2,3) block is zero, so by the Schur complement
//! `N_il >= 0  <=>  mu' > 0 and N_il[1..2, 1..2] - [[Q Q' / mu', 0], [0, 0]] >= 0`.
//! One shared `Z` with `[[Z, Q], [Q', mu' I]] >= 0` (i.e. `Z >= Q Q' / mu'`) and every
//! instance's upper 2 x 2 blocks `N_il[1..2, 1..2] - [[Z, 0], [0, 0]] >= 0` (side 2 n_x) have
//! the same (H, S_l, mu) as their feasible set: given a solution of (55) take `Z = Q Q' / mu'`;
//! given a reduced solution, `Z >= Q Q' / mu'` gives (55). The re-check is on (55) itself.

use super::{cond_name, gram_inv, pairs, Block22, ControllerProblem};
use crate::lmi::{Affine, Sdp};
use nalgebra::DMatrix;

/// The full form's (55) rows above which the reduced form is used: the same limit as the
/// max-margin re-solve's (`MARGIN_RESOLVE_MAX_ROWS`), so the examples (paper: 84 rows,
/// three_state: 720) keep the full form and their designs byte for byte, and a design solved
/// in the reduced form never re-solves for the margin under `MarginSolve::Auto`.
pub const REDUCED_FROM_ROWS: usize = crate::MARGIN_RESOLVE_MAX_ROWS;

/// The number of (55) instances.
pub(super) fn instances(s: usize) -> usize {
    if s == 1 {
        1
    } else {
        s * s
    }
}

fn tri(d: usize) -> usize {
    d * (d + 1) / 2
}

/// The reduced form up to this n_x: measured faster at n_x = 2 (s = 8..64), 8, 12 and 14
/// (s = 2), slower at n_x = 16, where clarabel's chordal decomposition of the full form does
/// better (BENCHMARKS.md, "Design at scale").
pub const REDUCED_UP_TO_NX: usize = 14;

/// From this n_x on the controller SDP is solved with faer: the full form's cones have side
/// >= 30 there (`conic::FAER_FROM_SIDE`); the reduced form keeps the same choice.
const FAER_FROM_NX: usize = 10;

/// Whether (55) for `nx` states and `s` rules is solved in the reduced form.
pub fn reduced(nx: usize, s: usize) -> bool {
    instances(s) * tri(3 * nx) > REDUCED_FROM_ROWS && nx <= REDUCED_UP_TO_NX
}

/// Rows the full form has more than the reduced one (0 when the full form is used).
pub(super) fn rows_saved(nx: usize, s: usize) -> usize {
    if reduced(nx, s) {
        instances(s) * (tri(3 * nx) - tri(2 * nx)) - tri(2 * nx)
    } else {
        0
    }
}

/// `F_il` as an affine expression in the builder.
fn f_il_affine(
    p: &ControllerProblem,
    i: usize,
    l: usize,
    h: &Affine,
    s: &[Affine],
    mu: &Affine,
) -> Affine {
    let n = h.nrows();
    let (a, b) = &p.rules[i];
    let mu_i = mu.times_identity(n);
    let gamma = h.lmul(a).sub(&s[l].lmul(b)).plus_t().add(&mu_i);
    let x22 = match p.block22 {
        Block22::Sound => h
            .rmul(&p.w)
            .plus_t()
            .scale(-p.lambda)
            .add(&Affine::scaled_identity(n, p.lambda)),
        Block22::Corrected => h
            .rmul(&p.t.transpose())
            .plus_t()
            .scale(-p.lambda)
            .add(&Affine::scaled_identity(n, p.lambda)),
        Block22::Printed => {
            let m = h
                .rmul(&p.t.transpose())
                .scale(-p.lambda)
                .add(&h.lmul(&p.t).scale(p.lambda))
                .add(&Affine::scaled_identity(n, p.lambda));
            // Only the symmetric part enters x' M x.
            m.plus_t().scale(0.5)
        }
        Block22::Gram => h
            .scale(-2.0 * p.lambda)
            .add(&Affine::constant(gram_inv(&p.t) * p.lambda)),
    };
    let bs = s[l].lmul(b);
    let hk = h.scale(p.k8);
    let z = Affine::zeros(n, n);
    Affine::blocks(&[
        vec![gamma, bs.clone(), hk.clone()],
        vec![bs.t(), x22, z.clone()],
        vec![hk.t(), z, mu_i.scale(-1.0)],
    ])
}

/// The `nr x nc` block of `m` at `(r0, c0)`; terms that vanish on it are dropped.
fn block(m: &Affine, (r0, c0): (usize, usize), (nr, nc): (usize, usize)) -> Affine {
    let mut out = Affine::constant(m.constant.view((r0, c0), (nr, nc)).into_owned());
    for (k, t) in &m.terms {
        let b = t.view((r0, c0), (nr, nc));
        if b.iter().any(|v| *v != 0.0) {
            out.terms.insert(*k, b.into_owned());
        }
    }
    out
}

/// Every (55) instance `<= -delta I` (or `<= -d I` with the margin variable d), H > 0, mu > 0,
/// in the form [`reduced`] chooses.
pub(super) fn add_conditions_55(
    p: &ControllerProblem,
    sdp: &mut Sdp,
    h: &Affine,
    mu: &Affine,
    s: &[Affine],
    margin: Option<&Affine>,
) {
    let reduce = reduced(h.nrows(), p.rules.len());
    if reduce {
        sdp.use_faer(h.nrows() >= FAER_FROM_NX);
    }
    add_conditions(p, sdp, (h, mu, s), margin, reduce);
}

fn add_conditions(
    p: &ControllerProblem,
    sdp: &mut Sdp,
    (h, mu, s): (&Affine, &Affine, &[Affine]),
    margin: Option<&Affine>,
    reduce: bool,
) {
    let n = h.nrows();
    let ns = p.rules.len();
    let big = 3 * n;
    let rhs = match margin {
        Some(d) => d.times_identity(big),
        None => Affine::scaled_identity(big, p.delta),
    };
    let z = if reduce {
        Affine::blocks(&[
            vec![sdp.symmetric(n), Affine::zeros(n, n)],
            vec![Affine::zeros(n, n), Affine::zeros(n, n)],
        ])
    } else {
        Affine::zeros(0, 0)
    };
    let mut shared = None;
    for (i, l) in pairs(ns) {
        // The LMI's own combination, not the re-check's `combine55`: the two stay independent.
        let m = if ns == 1 {
            f_il_affine(p, 0, 0, h, s, mu)
        } else {
            f_il_affine(p, i, i, h, s, mu)
                .scale(2.0 / (ns as f64 - 1.0))
                .add(&f_il_affine(p, i, l, h, s, mu))
                .add(&f_il_affine(p, l, i, h, s, mu))
        };
        let m = m.add(&rhs);
        if !reduce {
            sdp.nsd(cond_name(ns, i, l), m);
            continue;
        }
        // -m = [[-P, Q], [Q', mu' I]] with Q's lower half (the (2,3) block) zero.
        let upper = block(&m, (0, 0), (2 * n, 2 * n));
        sdp.nsd(cond_name(ns, i, l), upper.add(&z));
        shared.get_or_insert_with(|| {
            let q = block(&m, (0, 2 * n), (n, n)).scale(-1.0);
            let r = block(&m, (2 * n, 2 * n), (n, n)).scale(-1.0);
            (q, r)
        });
    }
    if let Some((q, r)) = shared {
        let zz = block(&z, (0, 0), (n, n));
        sdp.psd(
            "(55) shared (3,3) block: [[Z, Q], [Q', mu' I]] >= 0",
            Affine::blocks(&[vec![zz, q.clone()], vec![q.t(), r]]),
        );
    }
    sdp.psd("H > 0", h.sub(&Affine::scaled_identity(n, p.delta)));
    sdp.psd(
        "mu > 0",
        mu.sub(&Affine::constant(DMatrix::from_element(1, 1, p.delta))),
    );
}

#[cfg(test)]
mod tests {
    use super::super::{add_objective, recheck_gains, ControllerTask};
    use super::*;
    use crate::linalg::mat;
    use ts_model::model::Objective;

    /// Three rules, n_x = 2, n_u = 1: min-gain's optimum in both forms, and each re-checked.
    #[test]
    fn both_forms_have_the_same_min_gain_optimum() {
        let rules = (0..3)
            .map(|i| {
                let a = mat(&[&[0.0, 1.0], &[-1.0 - 0.5 * i as f64, -1.0 + 0.3 * i as f64]]);
                (a, mat(&[&[0.0], &[1.0]]))
            })
            .collect();
        let eye = DMatrix::identity(2, 2);
        let p = ControllerProblem {
            rules,
            t: eye.clone(),
            w: eye,
            lambda: 1.0,
            k8: 0.2,
            delta: 1e-4,
            block22: Block22::Sound,
        };
        let mut optima = Vec::new();
        for reduce in [false, true] {
            let mut sdp = Sdp::new();
            let h = sdp.symmetric(2);
            let mu = sdp.scalar();
            let s: Vec<Affine> = (0..3).map(|_| sdp.matrix(1, 2)).collect();
            add_conditions(&p, &mut sdp, (&h, &mu, &s), None, reduce);
            let o = Objective::MinGain;
            add_objective(
                &mut sdp,
                &ControllerTask::Synthesize(o),
                Some(o),
                &h,
                &s,
                None,
            );
            let side = if reduce { 4 } else { 6 };
            assert_eq!(
                sdp.size().psd.iter().filter(|d| **d == side).count(),
                9 + reduce as usize
            );
            let sol = sdp.solve();
            assert!(sol.status.has_solution(), "{:?}", sol.status);
            let hv = sol.value(&h);
            let h_inv = hv.clone().try_inverse().expect("H > 0");
            let k: Vec<DMatrix<f64>> = s.iter().map(|sl| sol.value(sl) * &h_inv).collect();
            let checks = recheck_gains(&p, &hv, sol.scalar(&mu), &k);
            assert!(checks.iter().all(|c| c.passed), "{checks:?}");
            optima.push(sol.objective);
        }
        let (full, red) = (optima[0], optima[1]);
        assert!(
            (full - red).abs() <= 1e-6 * full.abs().max(1.0),
            "{full} vs {red}"
        );
    }

    #[test]
    fn the_examples_keep_the_full_form() {
        // paper n_x = 2, s = 2: 4 x 21 rows; three_state n_x = 3, s = 4? 16 x 45 = 720 rows.
        assert!(!reduced(2, 2) && !reduced(3, 4) && !reduced(2, 4) && !reduced(6, 2));
        assert!(reduced(8, 2) && reduced(2, 8) && reduced(14, 2) && reduced(2, 64));
        assert!(!reduced(16, 2) && !reduced(20, 2));
        assert_eq!(rows_saved(2, 2), 0);
        // s = 64, n_x = 2: 4096 x (21 - 10) - 10.
        assert_eq!(rows_saved(2, 64), 4096 * 11 - 10);
    }
}
