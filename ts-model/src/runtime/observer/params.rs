//! The observer's tunable parameters and their validation: G1, G2 (32), K_i (34), alpha and P21
//! of (19), the injection's discretisation, dt, eps, the divergence limit.

use super::super::first_non_finite;
use super::super::linalg::sym_eigen;
use crate::design_file::{ControllerGains, Rows};

/// Default internal step of the observer: 10 sub-steps per 1 ms communication step.
pub const DEFAULT_DT: f64 = 1e-4;
/// Default width of the boundary layer of [`Injection::BoundaryLayer`].
pub const DEFAULT_EPS: f64 = 1e-3;
/// Default state norm beyond which a step is refused as diverging.
pub const DEFAULT_MAX_NORM: f64 = 1e10;

/// Tolerance of C G2 = I, needed by the implicit injection (G2 = T^-1 [0; I], (32)).
const CG2_TOL: f64 = 1e-9;
/// Relative tolerance of P21 = P21'.
const P21_SYMMETRY_TOL: f64 = 1e-9;
/// Smallest eigenvalue ratio of P21 before it counts as singular.
const P21_CONDITION_MIN: f64 = 1e-12;

/// Time discretisation of the set-valued injection -G2 N of (31) (docs/readings.md R18).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Injection {
    /// Forward Euler including the sign term: chatters with amplitude ~ alpha * dt.
    Explicit = 0,
    /// Explicit predictor for the linear part, the sign term solved implicitly in the next
    /// output error (Acary & Brogliato): chattering-free, y_hat = y exactly while sliding.
    #[default]
    Implicit = 1,
    /// Forward Euler with e/max(||e||, eps) in place of e/||e||: smooth, O(eps) offset. Inside
    /// the layer the injection is linear with gain ~ alpha/eps, so Euler is stable there only
    /// for dt < 2 eps / (alpha ||P21|| ||P21^-1||); with a larger dt it chatters like `Explicit`.
    BoundaryLayer = 2,
    /// The Filippov solution of (31) with y, A_z, B_z u held (n_y = 1): each mode's affine flow
    /// summed to rounding, the switching times found as roots (observer/exact.rs); dt unused.
    Exact = 3,
}

impl Injection {
    /// Every discretisation, in the order of their codes.
    pub const ALL: [Injection; 4] = [
        Injection::Explicit,
        Injection::Implicit,
        Injection::BoundaryLayer,
        Injection::Exact,
    ];

    /// The schemes that split a step into sub-steps of dt (all but [`Injection::Exact`]): the
    /// ones the C reference of the benchmarks also implements.
    pub const SUBSTEPPED: [Injection; 3] = [
        Injection::Explicit,
        Injection::Implicit,
        Injection::BoundaryLayer,
    ];

    /// The integer used for the FMU parameter.
    pub fn code(self) -> i32 {
        self as i32
    }

    /// The discretisation of an FMU parameter value, if it names one.
    pub fn from_code(code: i32) -> Option<Injection> {
        Injection::ALL.into_iter().find(|i| i.code() == code)
    }

    /// The name used in documentation and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Injection::Explicit => "explicit",
            Injection::Implicit => "implicit",
            Injection::BoundaryLayer => "boundary-layer",
            Injection::Exact => "exact",
        }
    }
}

/// The tunable parameters, flat and row-major. Writing them has no effect until
/// [`super::ObserverController::prepare`] accepted them.
#[derive(Debug, Clone, PartialEq)]
pub struct ObserverParams {
    /// G1 (n_x x n_y) of (31)-(32).
    pub g1: Vec<f64>,
    /// G2 (n_x x n_y) of (31)-(32).
    pub g2: Vec<f64>,
    /// K_1..K_s (each n_u x n_x) of (34), rule after rule.
    pub k: Vec<f64>,
    /// alpha > 0 of (19); 0 switches the injection off (a Luenberger observer).
    pub alpha: f64,
    /// P^21 (n_y x n_y, symmetric positive definite) of (19)-(20).
    pub p21: Vec<f64>,
    /// How the injection is discretised.
    pub injection: Injection,
    /// Internal step: a communication step h is split into ceil(h/dt) equal sub-steps.
    pub dt: f64,
    /// Boundary-layer width for [`Injection::BoundaryLayer`].
    pub eps: f64,
    /// A step whose state reaches this norm is refused as diverging.
    pub max_norm: f64,
}

/// Parameters (or gains) that cannot be used, naming the matrix and the problem.
#[allow(missing_docs)] // The variants' fields are named by their messages.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    #[error("{name} must be {rows} x {cols} ({} entries), got {got} entries", rows * cols)]
    Size {
        name: &'static str,
        rows: usize,
        cols: usize,
        got: usize,
    },
    #[error("{name}[{index}] = {value} is not finite")]
    NonFinite {
        name: &'static str,
        index: usize,
        value: f64,
    },
    #[error("P21 is not symmetric: P21[{i}][{j}] = {a} but P21[{j}][{i}] = {b}")]
    P21NotSymmetric { i: usize, j: usize, a: f64, b: f64 },
    #[error("P21 is not positive definite (smallest eigenvalue {min_eig:e}); (19)-(20) need P21 = P21' > 0")]
    P21NotPositiveDefinite { min_eig: f64 },
    #[error("P21 is numerically singular (eigenvalues {min_eig:e} .. {max_eig:e})")]
    P21Singular { min_eig: f64, max_eig: f64 },
    #[error("the eigen-decomposition of P21 did not converge")]
    P21Eigen,
    #[error(
        "C G2 must be the identity for the implicit injection (G2 = T^-1 [0; I], (32)), \
         but (C G2)[{i}][{j}] = {value}"
    )]
    CG2NotIdentity { i: usize, j: usize, value: f64 },
    #[error("{name} = {value} is out of range: {requirement}")]
    Range {
        name: &'static str,
        value: f64,
        requirement: &'static str,
    },
    #[error("{0}")]
    Model(String),
}

/// Sizes the parameters must fit.
#[derive(Debug, Clone, Copy)]
pub(super) struct Sizes {
    pub nx: usize,
    pub ny: usize,
    pub nu: usize,
    pub s: usize,
}

impl ObserverParams {
    /// A gain set of design.json, flattened, with the default injection, dt, eps and limit.
    pub(super) fn from_gains(
        gains: &ControllerGains,
        n: Sizes,
        model: &str,
    ) -> Result<ObserverParams, ParamError> {
        let (mut g1, mut g2, mut k, mut p21) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        flatten("G1", &gains.g1, n.nx, n.ny, &mut g1)?;
        flatten("G2", &gains.g2, n.nx, n.ny, &mut g2)?;
        flatten("P21", &gains.p21, n.ny, n.ny, &mut p21)?;
        if gains.k.len() != n.s {
            return Err(ParamError::Model(format!(
                "model {model} has {} rules but the gain set has {} matrices K_i",
                n.s,
                gains.k.len()
            )));
        }
        for ki in &gains.k {
            flatten("K_i", ki, n.nu, n.nx, &mut k)?;
        }
        Ok(ObserverParams {
            g1,
            g2,
            k,
            alpha: gains.alpha,
            p21,
            injection: Injection::default(),
            dt: DEFAULT_DT,
            eps: DEFAULT_EPS,
            max_norm: DEFAULT_MAX_NORM,
        })
    }

    /// Every matrix has its size and finite entries.
    pub(super) fn check_shapes_and_finite(&self, n: Sizes) -> Result<(), ParamError> {
        for (name, v, rows, cols) in [
            ("G1", &self.g1, n.nx, n.ny),
            ("G2", &self.g2, n.nx, n.ny),
            ("K", &self.k, n.s * n.nu, n.nx),
            ("P21", &self.p21, n.ny, n.ny),
        ] {
            if v.len() != rows * cols {
                return Err(ParamError::Size {
                    name,
                    rows,
                    cols,
                    got: v.len(),
                });
            }
            check_params_finite(name, v)?;
        }
        Ok(())
    }

    /// alpha >= 0, dt > 0, eps > 0 (finite), max_norm > 0.
    pub(super) fn check_scalars(&self) -> Result<(), ParamError> {
        let range = |name, value, requirement| {
            Err(ParamError::Range {
                name,
                value,
                requirement,
            })
        };
        if !(self.alpha.is_finite() && self.alpha >= 0.0) {
            return range("alpha", self.alpha, "finite and >= 0");
        }
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return range("dt", self.dt, "finite and > 0");
        }
        if !(self.eps.is_finite() && self.eps > 0.0) {
            return range("eps", self.eps, "finite and > 0");
        }
        if self.max_norm.is_nan() || self.max_norm <= 0.0 {
            return range("max_norm", self.max_norm, "> 0");
        }
        Ok(())
    }

    /// The implicit solve uses e_{k+1} = r - C G2 M s with C G2 = I, the exact one the sliding
    /// motion on e = 0; the exact one also needs n_y = 1.
    pub(super) fn check_cg2_identity(&self, c: &[f64], n: Sizes) -> Result<(), ParamError> {
        if self.injection == Injection::Exact && n.ny != 1 {
            return Err(ParamError::Range {
                name: "injection",
                value: Injection::Exact.code() as f64,
                requirement: "the exact injection needs one measured output (n_y = 1)",
            });
        }
        if !matches!(self.injection, Injection::Implicit | Injection::Exact) {
            return Ok(());
        }
        let (nx, ny) = (n.nx, n.ny);
        for i in 0..ny {
            for j in 0..ny {
                let cg2: f64 = (0..nx).map(|l| c[i * nx + l] * self.g2[l * ny + j]).sum();
                let target = if i == j { 1.0 } else { 0.0 };
                if (cg2 - target).abs() > CG2_TOL {
                    return Err(ParamError::CG2NotIdentity { i, j, value: cg2 });
                }
            }
        }
        Ok(())
    }

    /// Copy into `self` field by field: the derived clone_from would reallocate,
    /// Vec::clone_from with equal lengths reuses the buffers (prepare() is allocation-free).
    pub(super) fn commit_from(&mut self, p: &ObserverParams) {
        self.g1.clone_from(&p.g1);
        self.g2.clone_from(&p.g2);
        self.k.clone_from(&p.k);
        self.p21.clone_from(&p.p21);
        (self.alpha, self.injection, self.dt, self.eps, self.max_norm) =
            (p.alpha, p.injection, p.dt, p.eps, p.max_norm);
        debug_assert_eq!(self, p, "a field is missing from the commit");
    }
}

/// M = alpha ||P21|| P21^-1 = V diag(mu) V' (n_y x n_y), the injection gain of (19), with its
/// eigen-decomposition (the implicit solve works in the eigenbasis).
#[derive(Debug, Clone)]
pub(super) struct InjectionGain {
    pub m: Vec<f64>,
    pub vecs: Vec<f64>,
    pub mu: Vec<f64>,
}

impl InjectionGain {
    pub(super) fn zeros(ny: usize) -> InjectionGain {
        InjectionGain {
            m: vec![0.0; ny * ny],
            vecs: vec![0.0; ny * ny],
            mu: vec![0.0; ny],
        }
    }

    /// Compute M from P21 and alpha into `self` (the scratch of prepare()), checking that P21 is
    /// symmetric, positive definite and not numerically singular. `sym` is n_y x n_y scratch.
    pub(super) fn compute(
        &mut self,
        p21: &[f64],
        alpha: f64,
        ny: usize,
        sym: &mut [f64],
    ) -> Result<(), ParamError> {
        let scale = p21.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for i in 0..ny {
            for j in i + 1..ny {
                let (a, b) = (p21[i * ny + j], p21[j * ny + i]);
                if (a - b).abs() > P21_SYMMETRY_TOL * scale {
                    return Err(ParamError::P21NotSymmetric { i, j, a, b });
                }
            }
        }
        for i in 0..ny {
            for j in 0..ny {
                sym[i * ny + j] = 0.5 * (p21[i * ny + j] + p21[j * ny + i]);
            }
        }
        if !sym_eigen(sym, ny, &mut self.vecs, &mut self.mu) {
            return Err(ParamError::P21Eigen);
        }
        let min_eig = self.mu.iter().copied().fold(f64::INFINITY, f64::min);
        let max_eig = self.mu.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if min_eig <= 0.0 {
            return Err(ParamError::P21NotPositiveDefinite { min_eig });
        }
        if min_eig < P21_CONDITION_MIN * max_eig {
            return Err(ParamError::P21Singular { min_eig, max_eig });
        }
        // ||P21|| = largest eigenvalue (spectral norm of an SPD matrix); P21^-1 shares V.
        for l in 0..ny {
            self.mu[l] = alpha * max_eig / self.mu[l];
        }
        for i in 0..ny {
            for j in 0..ny {
                self.m[i * ny + j] = (0..ny)
                    .map(|l| self.vecs[i * ny + l] * self.mu[l] * self.vecs[j * ny + l])
                    .sum();
            }
        }
        Ok(())
    }

    pub(super) fn copy_from(&mut self, o: &InjectionGain) {
        self.m.copy_from_slice(&o.m);
        self.vecs.copy_from_slice(&o.vecs);
        self.mu.copy_from_slice(&o.mu);
    }
}

/// Rows -> row-major, checking the shape.
fn flatten(
    name: &'static str,
    m: &Rows,
    rows: usize,
    cols: usize,
    out: &mut Vec<f64>,
) -> Result<(), ParamError> {
    let got: usize = m.iter().map(Vec::len).sum();
    if m.len() != rows || m.iter().any(|r| r.len() != cols) {
        return Err(ParamError::Size {
            name,
            rows,
            cols,
            got,
        });
    }
    out.extend(m.iter().flatten());
    Ok(())
}

fn check_params_finite(name: &'static str, v: &[f64]) -> Result<(), ParamError> {
    match first_non_finite(v) {
        Some((index, value)) => Err(ParamError::NonFinite { name, index, value }),
        None => Ok(()),
    }
}
