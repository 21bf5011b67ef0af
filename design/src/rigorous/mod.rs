//! Rigorous (proved) upper bounds of the Theorem's constants k1, k6, k7, k8 on the model's
//! region, with interval arithmetic and interval AD ([`crate::interval`]); [`crate::bounds`]
//! only samples them.
//!
//! - psi (3) = f(x, u) - sum_i h_i(z) (A_i x + B_i u) with the runtime's memberships
//!   m_i = clamp(membership_i(z), 0, 1), h_i = m_i / sum_j m_j (1/s if the sum is 0), z from
//!   y = C x; g = psi + R xi.
//! - k6 >= sup ||(T psi)^11||, k7 >= sup ||(T psi)^21|| (22): on each sub-box B the centered
//!   form T psi(c) + T J(B) (B - c), intersected with the natural enclosure.
//! - k8 >= sup ||g|| / ||x|| (50): g(0, u) = 0 proved, then the mean value theorem along
//!   (0, u) -> (x, u); three partitions-level arguments, the smallest wins (see `K8`).
//! - k1 >= sup ||xi|| / ||y||: xi must not depend on the states C does not read and vanish at
//!   y = 0; then xi = (int J_S xi) C_S^-1 y.
//!
//! Sub-boxes come from branch and bound: the box whose bound is furthest above the sampled
//! lower bound (box centres) is bisected, until every box is within tolerance or the budget of
//! boxes is spent. When psi and xi are affine in u (checked symbolically, `Deg`), every norm
//! above is convex in u, so u runs over the vertices of U only.
//!
//! In the proof's order: `setup` (the model bound by name), `work` (one evaluation of psi, xi,
//! g), `degree` (affine in u?), `c_map` (C_S^-1, max ||C x||), `vanish` (the proofs at x = 0
//! and y = 0), `enclose` and `assess` (the bounds on one box), `search` (branch and bound, the
//! driver), `conclude` (the bounds stated with their methods).

mod assess;
mod c_map;
mod conclude;
mod degree;
mod enclose;
mod search;
mod setup;
mod vanish;
mod work;

use crate::error::DesignError;
use crate::interval::{Dual, Jet2};
use nalgebra::DMatrix;
use search::run;
pub(crate) use setup::check_region;
use setup::Setup;
use ts_model::TsModel;

/// A proved upper bound (possibly infinite) and how it was obtained.
#[derive(Debug, Clone, PartialEq)]
pub struct RigorousBound {
    /// The bound.
    pub value: f64,
    /// How it was proved.
    pub method: String,
}

/// The rigorous constants of the Theorem on the model's region.
#[derive(Debug, Clone, PartialEq)]
pub struct Rigorous {
    /// `||xi|| <= k1 ||y||`.
    pub k1: RigorousBound,
    /// `||psi^11|| <= k6` (22).
    pub k6: RigorousBound,
    /// `||psi^21|| <= k7` (22).
    pub k7: RigorousBound,
    /// `||psi + R xi|| <= k8 ||x||` (50).
    pub k8: RigorousBound,
    /// max over the region's x box of ||C x|| (rounded up).
    pub y_max: f64,
    /// Sub-boxes evaluated.
    pub boxes: usize,
}

/// Branch and bound settings.
#[derive(Debug, Clone, Copy)]
pub struct Options {
    /// Sub-boxes evaluated at most (each costs a point evaluation with gradients and a box
    /// evaluation with gradients and, up to 8 variables, Hessians). 0: automatic,
    /// [`AUTO_WORK`] / (enclosures per scalar), about 1000 boxes (~40 ms) for the paper example.
    pub budget: usize,
    /// Stop when every box's bound is within abs_tol + rel_tol * (sampled maximum).
    pub abs_tol: f64,
    /// See `abs_tol`.
    pub rel_tol: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            budget: 0,
            abs_tol: 2e-4,
            rel_tol: 2e-4,
        }
    }
}

/// Work of the automatic budget: boxes x (1 + d + d (d + 1) / 2) with second order,
/// boxes x (1 + d) / 4 with first order (cheaper per variable), d = n_x + n_u. Measured CPU
/// time on this machine: paper example (d = 3) about 30 ms, n_x = 8 (d = 9) about 0.5 s.
pub const AUTO_WORK: usize = 6_000;

fn auto_budget(d: usize) -> usize {
    let per = if d <= 8 {
        1 + d + d * (d + 1) / 2
    } else {
        (1 + d).div_ceil(4)
    };
    (AUTO_WORK / per).clamp(200, 200_000)
}

/// [`rigorous_with`] with the default [`Options`].
///
/// A model without `[region]` or `[plant]` is an error ([`DesignError::Bounds`]): nothing can
/// be proved about it.
pub fn rigorous(model: &TsModel, t: &DMatrix<f64>, n1: usize) -> Result<Rigorous, DesignError> {
    rigorous_with(model, t, n1, &Options::default())
}

/// k1, k6, k7, k8 proved by interval arithmetic over sub-boxes of the region, with `opts`.
pub fn rigorous_with(
    model: &TsModel,
    t: &DMatrix<f64>,
    n1: usize,
    opts: &Options,
) -> Result<Rigorous, DesignError> {
    let setup = Setup::new(model, t, n1)?;
    let d = setup.nx + setup.nu;
    let mut opts = *opts;
    if opts.budget == 0 {
        opts.budget = auto_budget(d);
    }
    let opts = &opts;
    match d {
        // Second order (Hessians) up to 8 variables, first order beyond.
        0..=2 => run::<2, Jet2<2>>(&setup, opts),
        3 => run::<3, Jet2<3>>(&setup, opts),
        4 => run::<4, Jet2<4>>(&setup, opts),
        5..=6 => run::<6, Jet2<6>>(&setup, opts),
        7..=8 => run::<8, Jet2<8>>(&setup, opts),
        9..=12 => run::<12, Dual<12>>(&setup, opts),
        13..=16 => run::<16, Dual<16>>(&setup, opts),
        17..=24 => run::<24, Dual<24>>(&setup, opts),
        25..=32 => run::<32, Dual<32>>(&setup, opts),
        _ => Err(DesignError::Bounds(format!(
            "rigorous bounds support n_x + n_u <= 32, the model has {d}"
        ))),
    }
}
