//! The conic form clarabel solves, `min q'x, A x + s = b, s in K`, built from the LMIs of
//! [`crate::lmi::Sdp`], and the solver's settings.

use crate::affine::Affine;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::DMatrix;

/// The sizes of one conic problem: what memory and time grow with.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize)]
pub struct SdpSize {
    /// Scalar decision variables (columns of A).
    pub vars: usize,
    /// Rows of the zero cone (equalities).
    pub zero: usize,
    /// Rows of the nonnegative cone (1 x 1 constraints).
    pub nonneg: usize,
    /// Side of each PSD cone.
    pub psd: Vec<usize>,
}

impl SdpSize {
    /// Rows of A: one per cone entry (a d x d PSD cone has d(d+1)/2).
    pub fn rows(&self) -> usize {
        self.zero + self.nonneg + self.psd.iter().map(|d| d * (d + 1) / 2).sum::<usize>()
    }
}

/// Cones of this side and larger are solved with faer's supernodal LDL instead of QDLDL: their
/// dense KKT blocks (side^4 / 4 entries) are where the time goes, and faer factors them 3x
/// faster from n_x = 12 (side 36) on; below, QDLDL is as fast and keeps the small designs (the
/// examples) exactly as they were (BENCHMARKS.md, "Design at scale").
const FAER_FROM_SIDE: usize = 30;

/// clarabel's defaults (tolerances 1e-8, presolve, equilibration, chordal decomposition with
/// clique-graph merging) except the iteration limit and the direct solver (`faer`, else by the
/// largest cone's side).
fn settings(size: &SdpSize, faer: Option<bool>) -> DefaultSettings<f64> {
    let largest = size.psd.iter().copied().max().unwrap_or(0);
    let big = faer.unwrap_or(largest >= FAER_FROM_SIDE);
    DefaultSettings {
        verbose: false,
        max_iter: 500,
        direct_solve_method: if big { "faer" } else { "qdldl" }.to_string(),
        ..DefaultSettings::default()
    }
}

/// The conic data handed to clarabel.
#[derive(Debug, Default)]
pub(crate) struct Conic {
    pub(crate) nvars: usize,
    pub(crate) rows: usize,
    pub(crate) ri: Vec<usize>,
    pub(crate) ci: Vec<usize>,
    pub(crate) vals: Vec<f64>,
    pub(crate) b: Vec<f64>,
    pub(crate) q: Vec<f64>,
    pub(crate) cones: Vec<SupportedConeT<f64>>,
    pub(crate) size: SdpSize,
    pub(crate) faer: Option<bool>,
}

impl Conic {
    /// `s = b - A x = vec(M(x))` in the zero cone.
    pub(crate) fn push_equality(&mut self, m: &Affine) {
        let (nr, nc) = m.shape();
        for c in 0..nc {
            for r in 0..nr {
                self.push_row(m, r, c, 1.0);
            }
        }
        self.cones.push(SupportedConeT::ZeroConeT(nr * nc));
        self.size.zero += nr * nc;
    }

    /// `s = svec(M(x))`: upper triangle, column by column, off-diagonals times sqrt(2).
    pub(crate) fn push_psd(&mut self, m: &Affine) {
        let d = m.nrows();
        for c in 0..d {
            for r in 0..=c {
                let w = if r == c {
                    1.0
                } else {
                    std::f64::consts::SQRT_2
                };
                self.push_row(m, r, c, w);
            }
        }
        if d == 1 {
            self.cones.push(SupportedConeT::NonnegativeConeT(1));
            self.size.nonneg += 1;
        } else {
            self.cones.push(SupportedConeT::PSDTriangleConeT(d));
            self.size.psd.push(d);
        }
    }

    /// One row: `b = w M0[r, c]`, `A[row, k] = -w M_k[r, c]`.
    fn push_row(&mut self, m: &Affine, r: usize, c: usize, w: f64) {
        self.b.push(w * m.constant[(r, c)]);
        for (k, t) in &m.terms {
            let v = t[(r, c)];
            if v != 0.0 {
                self.ri.push(self.rows);
                self.ci.push(*k);
                self.vals.push(-w * v);
            }
        }
        self.rows += 1;
    }

    pub(crate) fn solve(self) -> SdpSolution {
        let n = self.nvars;
        crate::blas::single_thread();
        let a = CscMatrix::new_from_triplets(self.rows, n, self.ri, self.ci, self.vals);
        let p = CscMatrix::zeros((n, n));
        let settings = settings(&self.size, self.faer);
        let failed = |why: String, size: SdpSize| SdpSolution {
            status: SdpStatus::Failed,
            solver_status: why,
            x: vec![0.0; n],
            objective: f64::NAN,
            iterations: 0,
            solve_time: 0.0,
            build_time: 0.0,
            size,
        };
        let mut solver = match DefaultSolver::new(&p, &self.q, &a, &self.b, &self.cones, settings) {
            Ok(s) => s,
            Err(e) => return failed(format!("setup error: {e}"), self.size),
        };
        solver.solve();
        let sol = &solver.solution;
        let status = match sol.status {
            SolverStatus::Solved => SdpStatus::Solved,
            SolverStatus::AlmostSolved => SdpStatus::AlmostSolved,
            SolverStatus::PrimalInfeasible => SdpStatus::Infeasible,
            SolverStatus::AlmostPrimalInfeasible => SdpStatus::AlmostInfeasible,
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
                SdpStatus::Unbounded
            }
            _ => SdpStatus::Failed,
        };
        SdpSolution {
            status,
            solver_status: format!("{:?}", sol.status),
            x: sol.x.clone(),
            objective: sol.obj_val,
            iterations: sol.iterations,
            solve_time: sol.solve_time,
            build_time: 0.0,
            size: self.size,
        }
    }
}

/// How a solve ended, reduced to what the design needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SdpStatus {
    /// Solved to clarabel's tolerances.
    Solved,
    /// Solved to clarabel's reduced tolerances.
    AlmostSolved,
    /// A certificate of primal infeasibility.
    Infeasible,
    /// Infeasible to the reduced tolerances.
    AlmostInfeasible,
    /// A certificate of dual infeasibility.
    Unbounded,
    /// Iteration/time limit, numerical error, no progress.
    Failed,
}

impl SdpStatus {
    /// Solved or almost solved: `x` is a solution.
    pub fn has_solution(self) -> bool {
        matches!(self, SdpStatus::Solved | SdpStatus::AlmostSolved)
    }
    /// Infeasible or almost infeasible.
    pub fn is_infeasible(self) -> bool {
        matches!(self, SdpStatus::Infeasible | SdpStatus::AlmostInfeasible)
    }
}

/// A solve's outcome.
#[derive(Debug, Clone)]
pub struct SdpSolution {
    /// How the solve ended.
    pub status: SdpStatus,
    /// clarabel's own status name, for reports.
    pub solver_status: String,
    /// The scalar decision variables at the solution.
    pub x: Vec<f64>,
    /// `c' x` at the solution.
    pub objective: f64,
    /// Interior-point iterations.
    pub iterations: u32,
    /// clarabel's setup and solve (s).
    pub solve_time: f64,
    /// Building the conic data from the LMIs (s).
    pub build_time: f64,
    /// The conic problem's sizes.
    pub size: SdpSize,
}

impl SdpSolution {
    /// The value of `e` at the solution.
    pub fn value(&self, e: &Affine) -> DMatrix<f64> {
        e.eval(&self.x)
    }
    /// The value of a 1 x 1 `e` at the solution.
    pub fn scalar(&self, e: &Affine) -> f64 {
        e.eval(&self.x)[(0, 0)]
    }
}
