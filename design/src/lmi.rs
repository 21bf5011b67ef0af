//! A small LMI builder on top of clarabel.
//!
//! Scalar decision variables are columns; matrix variables are affine expressions
//! `M(x) = M0 + sum_k x_k M_k` ([`Affine`]). A constraint `M(x) >= 0` on a symmetric `M` becomes a
//! `PSDTriangleConeT` row block in clarabel's form `A x + s = b, s in K`, with `s = svec(M(x))`:
//! upper triangle, column by column, off-diagonal entries times sqrt(2) (clarabel 0.11,
//! `algebra/dense/matrix_math.rs::mat_to_svec`). So `b = svec(M0)` and column k of `A` is
//! `-svec(M_k)`. 1 x 1 constraints go to the nonnegative cone.

pub use crate::affine::Affine;
use crate::conic::Conic;
pub use crate::conic::{SdpSize, SdpSolution, SdpStatus};
use clarabel::solver::SupportedConeT;
use nalgebra::DMatrix;
use std::collections::BTreeMap;

/// A named constraint `M(x) >= 0` (or `M(x) = 0` when `equality`).
#[derive(Debug, Clone)]
struct Lmi {
    name: String,
    m: Affine,
    equality: bool,
}

/// A semidefinite program: minimise `c' x` subject to named LMIs `M_j(x) >= 0`.
#[derive(Debug, Clone, Default)]
pub struct Sdp {
    nvars: usize,
    lmis: Vec<Lmi>,
    objective: BTreeMap<usize, f64>,
    /// The direct solver: faer (true) or QDLDL; None: chosen by the largest cone's side.
    faer: Option<bool>,
}

impl Sdp {
    pub fn new() -> Sdp {
        Sdp::default()
    }

    pub fn nvars(&self) -> usize {
        self.nvars
    }

    fn var(&mut self) -> usize {
        self.nvars += 1;
        self.nvars - 1
    }

    /// A free scalar variable (1 x 1).
    pub fn scalar(&mut self) -> Affine {
        let k = self.var();
        let mut e = Affine::zeros(1, 1);
        e.terms.insert(k, DMatrix::from_element(1, 1, 1.0));
        e
    }

    /// A free symmetric n x n matrix variable: n(n+1)/2 scalars, basis E_ii and E_ij + E_ji.
    pub fn symmetric(&mut self, n: usize) -> Affine {
        let mut e = Affine::zeros(n, n);
        for c in 0..n {
            for r in 0..=c {
                let k = self.var();
                let mut m = DMatrix::zeros(n, n);
                m[(r, c)] = 1.0;
                m[(c, r)] = 1.0;
                e.terms.insert(k, m);
            }
        }
        e
    }

    /// A free rows x cols matrix variable.
    pub fn matrix(&mut self, rows: usize, cols: usize) -> Affine {
        let mut e = Affine::zeros(rows, cols);
        for c in 0..cols {
            for r in 0..rows {
                let k = self.var();
                let mut m = DMatrix::zeros(rows, cols);
                m[(r, c)] = 1.0;
                e.terms.insert(k, m);
            }
        }
        e
    }

    /// `m >= 0` (positive semidefinite). `m` must be symmetric: an asymmetric one is a bug in
    /// the caller's assembly, so it panics rather than being silently symmetrised.
    pub fn psd(&mut self, name: impl Into<String>, m: Affine) {
        let name = name.into();
        assert_eq!(m.nrows(), m.ncols(), "LMI {name}: not square");
        let asym = m.asymmetry();
        assert!(
            asym <= 1e-12 * m.scale_norm(),
            "LMI {name}: assembled matrix is not symmetric (asymmetry {asym:e})"
        );
        if m.nrows() > 0 {
            self.lmis.push(Lmi {
                name,
                m,
                equality: false,
            });
        }
    }

    /// `m = 0`, entry by entry (any shape).
    pub fn eq(&mut self, name: impl Into<String>, m: Affine) {
        if m.nrows() * m.ncols() > 0 {
            self.lmis.push(Lmi {
                name: name.into(),
                m,
                equality: true,
            });
        }
    }

    /// `m <= 0`.
    pub fn nsd(&mut self, name: impl Into<String>, m: Affine) {
        self.psd(name, m.scale(-1.0));
    }

    /// Minimise the 1 x 1 expression `e` (its constant is irrelevant).
    pub fn minimize(&mut self, e: &Affine) {
        assert_eq!(e.shape(), (1, 1), "objective must be 1 x 1");
        self.objective = e.terms.iter().map(|(k, m)| (*k, m[(0, 0)])).collect();
    }

    /// Solve with faer's supernodal LDL (true) or QDLDL (false) instead of choosing by the
    /// largest cone's side (for a formulation whose cone sides do not tell the size).
    pub fn use_faer(&mut self, faer: bool) {
        self.faer = Some(faer);
    }

    /// Names of the constraints, in insertion order.
    pub fn constraint_names(&self) -> Vec<&str> {
        self.lmis.iter().map(|l| l.name.as_str()).collect()
    }

    pub fn solve(&self) -> SdpSolution {
        self.solve_filtered(|_| true)
    }

    /// The conic sizes of the problem clarabel would get, without building it.
    pub fn size(&self) -> SdpSize {
        let mut z = SdpSize {
            vars: self.nvars,
            ..SdpSize::default()
        };
        for l in &self.lmis {
            let (r, c) = l.m.shape();
            match (l.equality, r) {
                (true, _) => z.zero += r * c,
                (false, 1) => z.nonneg += 1,
                (false, d) => z.psd.push(d),
            }
        }
        z
    }

    /// Solve with only the constraints whose name passes `keep` (for infeasibility diagnosis).
    pub fn solve_filtered(&self, keep: impl Fn(&str) -> bool) -> SdpSolution {
        let t0 = std::time::Instant::now();
        let conic = self.conic(keep);
        let build_time = t0.elapsed().as_secs_f64();
        let mut sol = conic.solve();
        sol.build_time = build_time;
        sol
    }

    /// The conic problem exactly as clarabel gets it, as JSON (for solving it elsewhere:
    /// bench/python/conic_solve.py): `vars`, `rows`, A as triplets `a_rows`, `a_cols`,
    /// `a_vals`, `b`, `q`, `cones` (`{"kind": "zero" | "nonneg" | "psd", "size": k}`, in row order;
    /// a psd cone of side k takes k(k+1)/2 rows, svec order).
    pub fn conic_json(&self) -> serde_json::Value {
        let c = self.conic(|_| true);
        let cones: Vec<serde_json::Value> = c
            .cones
            .iter()
            .map(|k| {
                let (kind, size) = match k {
                    SupportedConeT::ZeroConeT(n) => ("zero", *n),
                    SupportedConeT::NonnegativeConeT(n) => ("nonneg", *n),
                    SupportedConeT::PSDTriangleConeT(n) => ("psd", *n),
                    _ => unreachable!("the builder makes no other cone"),
                };
                serde_json::json!({"kind": kind, "size": size})
            })
            .collect();
        serde_json::json!({
            "vars": c.nvars,
            "rows": c.rows,
            "a_rows": c.ri,
            "a_cols": c.ci,
            "a_vals": c.vals,
            "b": c.b,
            "q": c.q,
            "cones": cones,
        })
    }

    /// clarabel's form `min q'x, A x + s = b, s in K` of the kept constraints.
    fn conic(&self, keep: impl Fn(&str) -> bool) -> Conic {
        let n = self.nvars;
        let mut c = Conic {
            nvars: n,
            size: SdpSize {
                vars: n,
                ..SdpSize::default()
            },
            ..Conic::default()
        };
        for lmi in self.lmis.iter().filter(|l| keep(&l.name)) {
            if lmi.equality {
                c.push_equality(&lmi.m);
            } else {
                c.push_psd(&lmi.m);
            }
        }
        c.faer = self.faer;
        c.q = vec![0.0; n];
        for (k, v) in &self.objective {
            c.q[*k] = *v;
        }
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::mat;

    #[test]
    fn min_t_with_2x2_lmi() {
        // [[t, 1], [1, t]] >= 0  <=>  t >= 1.
        let mut sdp = Sdp::new();
        let t = sdp.scalar();
        let m = Affine::blocks(&[
            vec![t.clone(), Affine::constant(mat(&[&[1.0]]))],
            vec![Affine::constant(mat(&[&[1.0]])), t.clone()],
        ]);
        sdp.psd("m", m);
        sdp.minimize(&t);
        let s = sdp.solve();
        assert_eq!(s.status, SdpStatus::Solved);
        assert!((s.scalar(&t) - 1.0).abs() < 1e-6, "t = {}", s.scalar(&t));
    }

    #[test]
    fn trace_of_psd_majorant_is_sum_of_positive_eigenvalues() {
        // min tr X s.t. X >= A, X >= 0: optimum = sum of positive eigenvalues of A (3 for
        // eig(A) = {3, -1}). A wrong sqrt(2) scaling of off-diagonals changes this value.
        let a = mat(&[&[1.0, 2.0], &[2.0, 1.0]]);
        let mut sdp = Sdp::new();
        let x = sdp.symmetric(2);
        sdp.psd("x-a", x.sub(&Affine::constant(a.clone())));
        sdp.psd("x", x.clone());
        let tr = x
            .lmul(&mat(&[&[1.0, 0.0]]))
            .rmul(&mat(&[&[1.0], &[0.0]]))
            .add(&x.lmul(&mat(&[&[0.0, 1.0]])).rmul(&mat(&[&[0.0], &[1.0]])));
        sdp.minimize(&tr);
        let s = sdp.solve();
        assert_eq!(s.status, SdpStatus::Solved);
        let xv = s.value(&x);
        assert!((xv.trace() - 3.0).abs() < 1e-6, "tr X = {}", xv.trace());
        // X = projection of A on the PSD cone = 3/2 [[1,1],[1,1]].
        assert!((xv[(0, 1)] - 1.5).abs() < 1e-5, "X = {xv}");
    }

    #[test]
    fn infeasible_and_filtered() {
        // x >= 1 and x <= 0 is infeasible; without the second it is solvable.
        let mut sdp = Sdp::new();
        let x = sdp.scalar();
        sdp.psd("x>=1", x.sub(&Affine::constant(mat(&[&[1.0]]))));
        sdp.nsd("x<=0", x.clone());
        sdp.minimize(&x);
        assert!(sdp.solve().status.is_infeasible());
        let s = sdp.solve_filtered(|n| n != "x<=0");
        assert!(s.status.has_solution());
        assert!((s.scalar(&x) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn rectangular_matrix_variable_in_schur_complement() {
        // min t s.t. [[I, S'], [S, t]] >= 0, S (1x2) with S e1 = 3, S e2 = 4 -> t = |S|^2 = 25.
        let mut sdp = Sdp::new();
        let s = sdp.matrix(1, 2);
        let t = sdp.scalar();
        sdp.psd(
            "schur",
            Affine::blocks(&[
                vec![Affine::scaled_identity(2, 1.0), s.t()],
                vec![s.clone(), t.clone()],
            ]),
        );
        let e1 = s.rmul(&mat(&[&[1.0], &[0.0]]));
        let e2 = s.rmul(&mat(&[&[0.0], &[1.0]]));
        for (name, e, v) in [("e1", e1, 3.0), ("e2", e2, 4.0)] {
            sdp.eq(name, e.sub(&Affine::constant(mat(&[&[v]]))));
        }
        sdp.minimize(&t);
        let sol = sdp.solve();
        assert!(sol.status.has_solution(), "{:?}", sol.status);
        assert!(
            (sol.scalar(&t) - 25.0).abs() < 1e-5,
            "t = {}",
            sol.scalar(&t)
        );
    }
}
