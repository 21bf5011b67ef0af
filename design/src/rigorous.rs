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

use crate::error::DesignError;
use crate::interval::{norm_down, norm_up, spectral_up, Dual, IScalar, Interval, Jet2};
use nalgebra::DMatrix;
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use ts_model::expr::{Expr, ExprScalar};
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

// ------------------------------------------------------------------ the model, bound by name

struct Bound<'a> {
    expr: &'a Expr,
    idx: Vec<usize>,
}

struct Setup<'a> {
    nx: usize,
    nu: usize,
    ny: usize,
    n1: usize,
    nxi: usize,
    s: usize,
    premise: Vec<Bound<'a>>,
    member: Vec<Bound<'a>>,
    f: Vec<Bound<'a>>,
    xi: Vec<Bound<'a>>,
    c: DMatrix<f64>,
    r: DMatrix<f64>,
    t: DMatrix<f64>,
    a: Vec<DMatrix<f64>>,
    b: Vec<DMatrix<f64>>,
    params: Vec<f64>,
    /// env layout: x, u, y, z, parameters.
    oy: usize,
    oz: usize,
    op: usize,
    xbox: Vec<[f64; 2]>,
    ubox: Vec<[f64; 2]>,
}

impl<'a> Setup<'a> {
    fn new(model: &'a TsModel, t: &DMatrix<f64>, n1: usize) -> Result<Setup<'a>, DesignError> {
        let region = model.region.as_ref().ok_or_else(|| {
            DesignError::Bounds("rigorous bounds need the model's [region]".into())
        })?;
        let plant = model.plant.as_ref().ok_or_else(|| {
            DesignError::Bounds("rigorous bounds need the model's [plant] (f, xi)".into())
        })?;
        let (nx, nu, ny) = (model.nx(), model.nu(), model.ny());
        if region.x.len() != nx || (!region.u.is_empty() && region.u.len() != nu) {
            return Err(DesignError::Bounds(format!(
                "region has {} state and {} input ranges, the model {nx} states and {nu} inputs",
                region.x.len(),
                region.u.len()
            )));
        }
        if t.shape() != (nx, nx) || n1 > nx {
            return Err(DesignError::Bounds(format!(
                "T is {}x{} and n1 = {n1}, the model has {nx} states",
                t.nrows(),
                t.ncols()
            )));
        }
        if plant.f.len() != nx || plant.xi.len() != model.r.ncols() {
            return Err(DesignError::Bounds(format!(
                "plant has {} f and {} xi expressions; the model needs {nx} and {}",
                plant.f.len(),
                plant.xi.len(),
                model.r.ncols()
            )));
        }
        for (k, iv) in region.x.iter().chain(&region.u).enumerate() {
            if !(iv[0].is_finite() && iv[1].is_finite() && iv[0] <= iv[1]) {
                return Err(DesignError::Bounds(format!(
                    "region range {k} = {iv:?} is not a finite [lo, hi]"
                )));
            }
        }
        let mut names: Vec<&str> = Vec::new();
        names.extend(model.state_names.iter().map(String::as_str));
        names.extend(model.input_names.iter().map(String::as_str));
        names.extend(model.output_names.iter().map(String::as_str));
        names.extend(model.premise_names.iter().map(String::as_str));
        names.extend(plant.parameters.iter().map(|p| p.0.as_str()));
        let bind = |e: &'a Expr, what: &str| -> Result<Bound<'a>, DesignError> {
            let idx = e
                .variables()
                .iter()
                .map(|v| {
                    names.iter().position(|n| n == v).ok_or_else(|| {
                        DesignError::Bounds(format!(
                            "{what} \"{}\" uses variable \"{v}\" that is none of {names:?}",
                            e.source()
                        ))
                    })
                })
                .collect::<Result<_, _>>()?;
            Ok(Bound { expr: e, idx })
        };
        let premise = model
            .premise
            .iter()
            .map(|e| bind(e, "premise"))
            .collect::<Result<_, _>>()?;
        let member = model
            .rules
            .iter()
            .map(|r| bind(&r.membership, "membership"))
            .collect::<Result<_, _>>()?;
        let f = plant
            .f
            .iter()
            .map(|e| bind(e, "plant f"))
            .collect::<Result<_, _>>()?;
        let xi = plant
            .xi
            .iter()
            .map(|e| bind(e, "plant xi"))
            .collect::<Result<_, _>>()?;
        let nz = model.premise.len();
        Ok(Setup {
            nx,
            nu,
            ny,
            n1,
            nxi: plant.xi.len(),
            s: model.rules.len(),
            premise,
            member,
            f,
            xi,
            c: model.c.clone(),
            r: model.r.clone(),
            t: t.clone(),
            a: model.rules.iter().map(|r| r.a.clone()).collect(),
            b: model.rules.iter().map(|r| r.b.clone()).collect(),
            params: plant.parameters.iter().map(|p| p.1).collect(),
            oy: nx + nu,
            oz: nx + nu + ny,
            op: nx + nu + ny + nz,
            xbox: region.x.clone(),
            ubox: if region.u.is_empty() {
                vec![[0.0, 0.0]; nu]
            } else {
                region.u.clone()
            },
        })
    }
}

// ------------------------------------------------------------------ evaluation over a scalar

/// Buffers of one evaluation (reused: nothing is allocated per box once they have grown).
struct Work<S> {
    env: Vec<S>,
    vals: Vec<S>,
    stack: Vec<S>,
    m: Vec<S>,
    h: Vec<S>,
    psi: Vec<S>,
    xi: Vec<S>,
    g: Vec<S>,
    rxi: Vec<S>,
}

impl<S: IScalar> Work<S> {
    fn new(st: &Setup) -> Self {
        let mut env = vec![S::constant(0.0); st.op + st.params.len()];
        for (k, p) in st.params.iter().enumerate() {
            env[st.op + k] = S::constant(*p);
        }
        Work {
            env,
            vals: Vec::with_capacity(16),
            stack: Vec::with_capacity(ts_model::expr::STACK_SIZE),
            m: vec![S::constant(0.0); st.s],
            h: vec![S::constant(0.0); st.s],
            psi: vec![S::constant(0.0); st.nx],
            xi: vec![S::constant(0.0); st.nxi],
            g: vec![S::constant(0.0); st.nx],
            rxi: vec![S::constant(0.0); st.nx],
        }
    }

    fn eval(&mut self, b: &Bound) -> S {
        self.vals.clear();
        for &k in &b.idx {
            self.vals.push(self.env[k]);
        }
        b.expr.eval_with(&self.vals, &mut self.stack)
    }

    /// psi, xi, R xi and g at `vars` = (x, u).
    fn evaluate(&mut self, st: &Setup, vars: &[S]) {
        let (nx, nu) = (st.nx, st.nu);
        self.env[..nx + nu].copy_from_slice(vars);
        for r in 0..st.ny {
            let mut y = S::constant(0.0);
            for c in 0..nx {
                if st.c[(r, c)] != 0.0 {
                    y = y.add(&vars[c].scale(st.c[(r, c)]));
                }
            }
            self.env[st.oy + r] = y;
        }
        for k in 0..st.premise.len() {
            self.env[st.oz + k] = self.eval(&st.premise[k]);
        }
        for i in 0..st.s {
            self.m[i] = IScalar::clamp01(&self.eval(&st.member[i]));
        }
        self.normalise(st.s);
        for k in 0..nx {
            let mut lin = S::constant(0.0);
            for i in 0..st.s {
                let mut row = S::constant(0.0);
                for j in 0..nx {
                    if st.a[i][(k, j)] != 0.0 {
                        row = row.add(&vars[j].scale(st.a[i][(k, j)]));
                    }
                }
                for j in 0..nu {
                    if st.b[i][(k, j)] != 0.0 {
                        row = row.add(&vars[nx + j].scale(st.b[i][(k, j)]));
                    }
                }
                lin = lin.add(&self.h[i].mul(&row));
            }
            let f = self.eval(&st.f[k]);
            self.psi[k] = f.sub(&lin);
        }
        for j in 0..st.nxi {
            self.xi[j] = self.eval(&st.xi[j]);
        }
        for k in 0..nx {
            let mut rx = S::constant(0.0);
            for j in 0..st.nxi {
                if st.r[(k, j)] != 0.0 {
                    rx = rx.add(&self.xi[j].scale(st.r[(k, j)]));
                }
            }
            self.rxi[k] = rx;
            self.g[k] = self.psi[k].add(&rx);
        }
    }

    /// h_i = m_i / sum_j m_j, 1/s when the sum is 0 (the runtime's rule).
    fn normalise(&mut self, s: usize) {
        let mut sum = S::constant(0.0);
        for m in &self.m {
            sum = sum.add(m);
        }
        let sv = sum.value();
        if sv.is_nan() {
            for h in self.h.iter_mut() {
                *h = S::from_interval(Interval::NAN);
            }
        } else if sv.lo > 0.0 {
            for i in 0..s {
                let h = self.m[i].div(&sum);
                // m_i / (m_i + rest) is increasing in m_i, decreasing in the rest.
                let mi = self.m[i].value();
                let mut rest = Interval::ZERO;
                for (j, m) in self.m.iter().enumerate() {
                    if j != i {
                        rest = rest.add(&m.value());
                    }
                }
                let p = Interval::point;
                let lo = p(mi.lo).div(&p(mi.lo).add(&p(rest.hi))).lo;
                let hi = p(mi.hi).div(&p(mi.hi).add(&p(rest.lo))).hi;
                let tight = if lo <= hi && !lo.is_nan() && !hi.is_nan() {
                    Interval::new(lo.max(0.0), hi.min(1.0))
                } else {
                    Interval::new(0.0, 1.0)
                };
                let v = h.value().intersect(&tight);
                self.h[i] = h.with_value(v);
            }
        } else if sv.is_zero() {
            let v = Interval::ONE.div(&Interval::point(s as f64));
            for h in self.h.iter_mut() {
                *h = S::from_interval(v);
            }
        } else {
            // The sum may vanish on the box: h jumps to 1/s there.
            for i in 0..s {
                self.h[i] = S::jump(Interval::new(0.0, 1.0), &self.m);
            }
        }
    }
}

// ------------------------------------------------------------------ degree in u (symbolic)

/// How an expression depends on u: not at all, affinely (coefficients in x), or otherwise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Deg {
    Const,
    Affine,
    Other,
}

impl Deg {
    fn smooth(&self) -> Deg {
        if *self == Deg::Const {
            Deg::Const
        } else {
            Deg::Other
        }
    }
}

impl ExprScalar for Deg {
    fn constant(_: f64) -> Self {
        Deg::Const
    }
    fn neg(&self) -> Self {
        *self
    }
    fn add(&self, b: &Self) -> Self {
        (*self).max(*b)
    }
    fn sub(&self, b: &Self) -> Self {
        (*self).max(*b)
    }
    fn mul(&self, b: &Self) -> Self {
        match (*self, *b) {
            (Deg::Const, d) | (d, Deg::Const) => d,
            _ => Deg::Other,
        }
    }
    fn div(&self, b: &Self) -> Self {
        if *b == Deg::Const {
            *self
        } else {
            Deg::Other
        }
    }
    fn pow(&self, b: &Self) -> Self {
        Ord::max(*self, *b).smooth()
    }
    fn atan2(&self, b: &Self) -> Self {
        Ord::max(*self, *b).smooth()
    }
    fn min(&self, b: &Self) -> Self {
        Ord::max(*self, *b).smooth()
    }
    fn max(&self, b: &Self) -> Self {
        Ord::max(*self, *b).smooth()
    }
    fn sin(&self) -> Self {
        self.smooth()
    }
    fn cos(&self) -> Self {
        self.smooth()
    }
    fn tan(&self) -> Self {
        self.smooth()
    }
    fn asin(&self) -> Self {
        self.smooth()
    }
    fn acos(&self) -> Self {
        self.smooth()
    }
    fn atan(&self) -> Self {
        self.smooth()
    }
    fn sinh(&self) -> Self {
        self.smooth()
    }
    fn cosh(&self) -> Self {
        self.smooth()
    }
    fn tanh(&self) -> Self {
        self.smooth()
    }
    fn exp(&self) -> Self {
        self.smooth()
    }
    fn ln(&self) -> Self {
        self.smooth()
    }
    fn log10(&self) -> Self {
        self.smooth()
    }
    fn sqrt(&self) -> Self {
        self.smooth()
    }
    fn abs(&self) -> Self {
        self.smooth()
    }
    fn sign(&self) -> Self {
        self.smooth()
    }
    fn floor(&self) -> Self {
        self.smooth()
    }
    fn ceil(&self) -> Self {
        self.smooth()
    }
}

/// True when psi and xi are affine in u for every x (so their norms are convex in u).
fn affine_in_u(st: &Setup) -> bool {
    let mut env = vec![Deg::Const; st.op + st.params.len()];
    for k in 0..st.nu {
        env[st.nx + k] = Deg::Affine;
    }
    let mut stack = Vec::new();
    let mut ev = |b: &Bound, env: &[Deg]| {
        let vals: Vec<Deg> = b.idx.iter().map(|&k| env[k]).collect();
        b.expr.eval_with(&vals, &mut stack)
    };
    for k in 0..st.premise.len() {
        env[st.oz + k] = ev(&st.premise[k], &env);
    }
    let h = st
        .member
        .iter()
        .map(|m| ev(m, &env))
        .max()
        .unwrap_or(Deg::Const)
        .smooth();
    let lin = if st.b.iter().any(|b| b.iter().any(|v| *v != 0.0)) {
        Deg::Affine
    } else {
        Deg::Const
    };
    let ts = h.mul(&lin);
    st.f.iter()
        .all(|f| Ord::max(ev(f, &env), ts) <= Deg::Affine)
        && st.xi.iter().all(|x| ev(x, &env) <= Deg::Affine)
}

// ------------------------------------------------------------------ per-box bounds

/// Upper bounds on one box (+inf when an enclosure is undefined or unbounded).
#[derive(Debug, Clone, Copy, Default)]
struct Leaf {
    k6: f64,
    k7: f64,
    /// k8, mixed: ||J_x g(B)|| if 0 in B_x, else sup ||g(B)|| / min ||x||.
    m8: f64,
    /// k8, global mean value: ||J_x g(B)||.
    g8: f64,
    /// k8 split: ||R J_x xi(B)|| and psi's mixed term.
    a8: f64,
    p8: f64,
    k1: f64,
    /// Sampled at the centre (estimates from below of the suprema).
    lb6: f64,
    lb7: f64,
    lb8: f64,
    lb1: f64,
    /// Bisection axis.
    axis: usize,
}

fn fin(v: f64) -> f64 {
    if v.is_nan() {
        f64::INFINITY
    } else {
        v
    }
}

/// What a box evaluation provides: value, gradient and (second order) Hessian enclosures.
trait BoxScalar: IScalar {
    fn var(v: Interval, k: usize) -> Self;
    fn grad(&self, k: usize) -> Interval;
    fn hess(&self, i: usize, j: usize) -> Option<Interval>;
}

impl<const N: usize> BoxScalar for Dual<N> {
    fn var(v: Interval, k: usize) -> Self {
        Dual::var(v, k)
    }
    fn grad(&self, k: usize) -> Interval {
        self.g[k]
    }
    fn hess(&self, _: usize, _: usize) -> Option<Interval> {
        None
    }
}

impl<const N: usize> BoxScalar for Jet2<N> {
    fn var(v: Interval, k: usize) -> Self {
        Jet2::var(v, k)
    }
    fn grad(&self, k: usize) -> Interval {
        self.g[k]
    }
    fn hess(&self, i: usize, j: usize) -> Option<Interval> {
        Some(Jet2::hess(self, i, j))
    }
}

struct Assess<'s, 'a, const N: usize, B> {
    st: &'s Setup<'a>,
    /// At the centre: value and J(c) (a point evaluation with gradients).
    pw: Work<Dual<N>>,
    /// Over the box.
    dw: Work<B>,
    pvars: Vec<Dual<N>>,
    dvars: Vec<B>,
    r: Vec<f64>,
    /// Magnitude scratch.
    mag: Vec<f64>,
    /// Refined Jacobians (rows x d) of psi, g, R xi, xi.
    jpsi: Vec<Interval>,
    jg: Vec<Interval>,
    jrxi: Vec<Interval>,
    jxi: Vec<Interval>,
    /// C_S^-1 (|S| x n_y) and the states S that C reads, for k1.
    cinv: Option<(Vec<usize>, Vec<Interval>)>,
    jy: Vec<Interval>,
}

impl<'s, 'a, const N: usize, B: BoxScalar> Assess<'s, 'a, N, B> {
    fn new(st: &'s Setup<'a>, cinv: Option<(Vec<usize>, Vec<Interval>)>) -> Self {
        let d = st.nx + st.nu;
        let cap = st.nx.max(st.nxi) * d;
        Assess {
            st,
            pw: Work::new(st),
            dw: Work::new(st),
            pvars: vec![Dual::constant(0.0); d],
            dvars: vec![B::constant(0.0); d],
            r: vec![0.0; d],
            mag: Vec::with_capacity(cap),
            jpsi: Vec::with_capacity(cap),
            jg: Vec::with_capacity(cap),
            jrxi: Vec::with_capacity(cap),
            jxi: Vec::with_capacity(cap),
            cinv,
            jy: Vec::with_capacity(st.nxi * st.ny),
        }
    }

    /// Evaluation over the box [lo, hi] (derivatives w.r.t. all n_x + n_u variables).
    fn dual(&mut self, lo: &[f64], hi: &[f64]) {
        for k in 0..lo.len() {
            self.dvars[k] = B::var(Interval::new(lo[k], hi[k]), k);
        }
        self.dw.evaluate(self.st, &self.dvars);
    }

    /// Evaluation at a point, with gradients.
    fn point(&mut self, p: &[f64]) {
        for k in 0..p.len() {
            self.pvars[k] = Dual::var(Interval::point(p[k]), k);
        }
        self.pw.evaluate(self.st, &self.pvars);
    }

    /// J(B), intersected with J(c) + H(B) (B - c) when the Hessian is known (mean value on
    /// the gradient), rows x d into `out`.
    fn refine_jac(qc: &[Dual<N>], qb: &[B], r: &[f64], out: &mut Vec<Interval>) {
        out.clear();
        let d = r.len();
        for (pc, pb) in qc.iter().zip(qb) {
            for j in 0..d {
                let natural = pb.grad(j);
                let mut second = pc.g[j];
                let mut ok = true;
                for (i, ri) in r.iter().enumerate() {
                    if *ri > 0.0 {
                        match pb.hess(j, i) {
                            Some(h) => {
                                let m = h.mag();
                                second = second.add(&Interval::new(-m, m).scale(*ri));
                            }
                            None => {
                                ok = false;
                                break;
                            }
                        }
                    }
                }
                out.push(if ok {
                    natural.intersect(&second)
                } else {
                    natural
                });
            }
        }
    }

    /// Enclosures of the rows of T q (or q) on the box: the natural one, the centered form
    /// q(c) + J(B) (B - c), and with the Hessian the second-order form q(c) + J(c) (B - c) +
    /// (B - c)' H(B) (B - c) / 2, intersected; their magnitudes into `out`.
    #[allow(clippy::too_many_arguments)]
    fn centered(
        qc: &[Dual<N>],
        qb: &[B],
        jac: &[Interval],
        t: Option<&DMatrix<f64>>,
        r: &[f64],
        rows: std::ops::Range<usize>,
        out: &mut Vec<f64>,
    ) {
        out.clear();
        let n = qc.len();
        let d = r.len();
        let second_order = qb.first().is_some_and(|q| q.hess(0, 0).is_some());
        for k in rows {
            let tk = |j: usize| match t {
                Some(t) => t[(k, j)],
                None => {
                    if j == k {
                        1.0
                    } else {
                        0.0
                    }
                }
            };
            let (mut vc, mut vb) = (Interval::ZERO, Interval::ZERO);
            let mut first = Interval::ZERO;
            let mut lin = Interval::ZERO;
            for j in 0..n {
                let c = tk(j);
                if c == 0.0 {
                    continue;
                }
                vc = vc.add(&qc[j].v.scale(c));
                vb = vb.add(&qb[j].value().scale(c));
            }
            for i in 0..d {
                if r[i] == 0.0 {
                    continue;
                }
                let (mut gb, mut gc) = (Interval::ZERO, Interval::ZERO);
                for j in 0..n {
                    let c = tk(j);
                    if c != 0.0 {
                        gb = gb.add(&jac[j * d + i].scale(c));
                        gc = gc.add(&qc[j].g[i].scale(c));
                    }
                }
                let ri = Interval::new(-r[i], r[i]);
                first = first.add(&ri.mul(&Interval::point(gb.mag())));
                lin = lin.add(&ri.mul(&Interval::point(gc.mag())));
            }
            let mut enc = vc.add(&first).intersect(&vb);
            if second_order {
                let mut quad = Interval::ZERO;
                for i in 0..d {
                    if r[i] == 0.0 {
                        continue;
                    }
                    for l in i..d {
                        if r[l] == 0.0 {
                            continue;
                        }
                        let mut h = Interval::ZERO;
                        for j in 0..n {
                            let c = tk(j);
                            if c != 0.0 {
                                h = h.add(&qb[j].hess(i, l).unwrap_or(Interval::ENTIRE).scale(c));
                            }
                        }
                        // d_i^2 in [0, r_i^2]; 2 d_i d_l in [-2 r_i r_l, 2 r_i r_l].
                        let span = if i == l {
                            Interval::new(0.0, crate::interval::mul_bounds(r[i], r[i]).1)
                        } else {
                            let m = crate::interval::mul_bounds(r[i], r[l]).1;
                            Interval::new(-m, m).scale(2.0)
                        };
                        quad = quad.add(&h.mul(&span));
                    }
                }
                let so = vc.add(&lin).add(&quad.scale(0.5));
                enc = enc.intersect(&so);
            }
            out.push(enc.mag());
        }
    }

    /// Upper bound of ||J[:, 0..nx]|| for a refined Jacobian (rows x d).
    fn jac_norm(jac: &[Interval], rows: usize, d: usize, nx: usize, mag: &mut Vec<f64>) -> f64 {
        mag.clear();
        for k in 0..rows {
            for j in 0..nx {
                mag.push(jac[k * d + j].mag());
            }
        }
        fin(spectral_up(mag, rows, nx))
    }

    fn assess(&mut self, lo: &[f64], hi: &[f64]) -> Leaf {
        let st = self.st;
        let (nx, d) = (st.nx, st.nx + st.nu);
        let mut c = [0.0f64; N];
        for k in 0..d {
            c[k] = if lo[k] == hi[k] {
                lo[k]
            } else {
                (lo[k] + 0.5 * (hi[k] - lo[k])).clamp(lo[k], hi[k])
            };
            // Radius rounded up: max(hi - c, c - lo).
            let a = crate::interval::add_bounds(hi[k], -c[k]).1;
            let b = crate::interval::add_bounds(c[k], -lo[k]).1;
            self.r[k] = a.max(b).max(0.0);
        }
        self.point(&c[..d]);
        self.dual(lo, hi);
        Self::refine_jac(&self.pw.psi, &self.dw.psi, &self.r, &mut self.jpsi);
        Self::refine_jac(&self.pw.g, &self.dw.g, &self.r, &mut self.jg);
        Self::refine_jac(&self.pw.rxi, &self.dw.rxi, &self.r, &mut self.jrxi);
        Self::refine_jac(&self.pw.xi, &self.dw.xi, &self.r, &mut self.jxi);
        let mut leaf = Leaf::default();

        // k6, k7: T psi (22).
        let mut m = std::mem::take(&mut self.mag);
        let (pc, pb, t, r) = (&self.pw.psi, &self.dw.psi, Some(&st.t), &self.r);
        Self::centered(pc, pb, &self.jpsi, t, r, 0..st.n1, &mut m);
        leaf.k6 = fin(norm_up(m.iter().copied()));
        Self::centered(pc, pb, &self.jpsi, t, r, st.n1..nx, &mut m);
        leaf.k7 = fin(norm_up(m.iter().copied()));
        let tpsi_mid = |rows: std::ops::Range<usize>, pw: &Work<Dual<N>>| {
            norm_down(rows.map(|k| {
                (0..nx)
                    .map(|j| st.t[(k, j)] * pw.psi[j].v.mid())
                    .sum::<f64>()
            }))
        };
        leaf.lb6 = tpsi_mid(0..st.n1, &self.pw);
        leaf.lb7 = tpsi_mid(st.n1..nx, &self.pw);

        // k8 (50).
        let contains0 = (0..nx).all(|k| lo[k] <= 0.0 && 0.0 <= hi[k]);
        let xmin = norm_down((0..nx).map(|k| Interval::new(lo[k], hi[k]).mig()));
        let lg = Self::jac_norm(&self.jg, nx, d, nx, &mut m);
        let lpsi = Self::jac_norm(&self.jpsi, nx, d, nx, &mut m);
        leaf.a8 = Self::jac_norm(&self.jrxi, nx, d, nx, &mut m);
        leaf.g8 = lg;
        let ratio = |mags: &[f64]| {
            if xmin > 0.0 {
                let n = norm_up(mags.iter().copied());
                fin(Interval::point(n).div(&Interval::point(xmin)).hi)
            } else {
                f64::INFINITY
            }
        };
        if contains0 {
            leaf.m8 = lg;
            leaf.p8 = lpsi;
        } else {
            Self::centered(&self.pw.g, &self.dw.g, &self.jg, None, r, 0..nx, &mut m);
            leaf.m8 = ratio(&m);
            Self::centered(
                &self.pw.psi,
                &self.dw.psi,
                &self.jpsi,
                None,
                r,
                0..nx,
                &mut m,
            );
            leaf.p8 = ratio(&m);
        }
        let cx = (0..nx).map(|k| c[k] * c[k]).sum::<f64>().sqrt();
        if cx > 0.0 {
            leaf.lb8 = (0..nx)
                .map(|k| self.pw.g[k].v.mid().powi(2))
                .sum::<f64>()
                .sqrt()
                / cx;
        }

        // k1: J_y xi = J_S xi C_S^-1.
        if let Some((sel, cinv)) = &self.cinv {
            let ny = st.ny;
            self.jy.clear();
            for q in 0..st.nxi {
                for col in 0..ny {
                    let mut acc = Interval::ZERO;
                    for (a, &k) in sel.iter().enumerate() {
                        acc = acc.add(&self.jxi[q * d + k].mul(&cinv[a * ny + col]));
                    }
                    self.jy.push(acc);
                }
            }
            m.clear();
            m.extend(self.jy.iter().map(|v| v.mag()));
            leaf.k1 = fin(spectral_up(&m, st.nxi, ny));
            let y = (0..ny)
                .map(|r| (0..nx).map(|k| st.c[(r, k)] * c[k]).sum::<f64>().powi(2))
                .sum::<f64>()
                .sqrt();
            if y > 0.0 {
                leaf.lb1 = self
                    .pw
                    .xi
                    .iter()
                    .map(|v| v.v.mid().powi(2))
                    .sum::<f64>()
                    .sqrt()
                    / y;
            }
        }

        // Bisect where the centered form loses most: radius times the gradient's column size.
        let mut best = (f64::NEG_INFINITY, 0usize);
        for k in 0..d {
            if hi[k] > lo[k] {
                let col: f64 = (0..nx)
                    .map(|q| fin(self.jg[q * d + k].mag()) + fin(self.jpsi[q * d + k].mag()))
                    .sum();
                let score = self.r[k] * (1.0 + col.min(1e300));
                if score > best.0 {
                    best = (score, k);
                }
            }
        }
        leaf.axis = best.1;
        self.mag = m;
        leaf
    }
}

// ------------------------------------------------------------------ proofs at x = 0

/// Which vector must vanish at x = 0 (or at y = 0 for xi).
#[derive(Clone, Copy)]
enum Which {
    Psi,
    Rxi,
    G,
    Xi,
}

fn pick<S: Copy>(w: &Work<S>, which: Which) -> &[S] {
    match which {
        Which::Psi => &w.psi,
        Which::Rxi => &w.rxi,
        Which::G => &w.g,
        Which::Xi => &w.xi,
    }
}

/// Proves q(x0, u) = 0 for all u in U, x0 in the box [x_lo, x_hi] given that q does not depend
/// on the coordinates where x_lo < x_hi: q(x*, u*) == [0, 0] at one point and J_u q == [0, 0]
/// on the box (mean value in u), or, when q is affine in u, q == [0, 0] at U's vertices.
fn vanishes<const N: usize, B: BoxScalar>(
    a: &mut Assess<N, B>,
    which: Which,
    x_lo: &[f64],
    x_hi: &[f64],
    vertices: Option<&[Vec<f64>]>,
) -> bool {
    let st = a.st;
    let (nx, nu) = (st.nx, st.nu);
    let mut lo: Vec<f64> = x_lo.to_vec();
    let mut hi: Vec<f64> = x_hi.to_vec();
    lo.extend(st.ubox.iter().map(|u| u[0]));
    hi.extend(st.ubox.iter().map(|u| u[1]));
    let mid: Vec<f64> = lo
        .iter()
        .zip(&hi)
        .map(|(l, h)| (l + 0.5 * (h - l)).clamp(*l, *h))
        .collect();
    a.point(&mid);
    let at_point = pick(&a.pw, which).iter().all(|v| v.v.is_zero());
    a.dual(&lo, &hi);
    let ju_zero = pick(&a.dw, which)
        .iter()
        .all(|q| (nx..nx + nu).all(|k| q.grad(k).is_zero()));
    if at_point && ju_zero {
        return true;
    }
    if let Some(vs) = vertices {
        return vs.iter().all(|uv| {
            let mut p = mid[..nx].to_vec();
            p.extend(uv);
            a.point(&p);
            pick(&a.pw, which).iter().all(|v| v.v.is_zero())
        });
    }
    false
}

// ------------------------------------------------------------------ branch and bound

#[derive(PartialEq)]
struct Prio(f64, usize);
impl Eq for Prio {}
impl PartialOrd for Prio {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Prio {
    fn cmp(&self, o: &Self) -> Ordering {
        self.0.total_cmp(&o.0).then(o.1.cmp(&self.1))
    }
}

/// Rigorous enclosure of C_S^-1 for the states S that C reads (|S| = n_y), or why not.
fn c_inverse(st: &Setup) -> Result<(Vec<usize>, Vec<Interval>), String> {
    let (ny, nx) = (st.ny, st.nx);
    let sel: Vec<usize> = (0..nx)
        .filter(|&k| (0..ny).any(|r| st.c[(r, k)] != 0.0))
        .collect();
    if sel.len() != ny {
        return Err(format!(
            "C reads {} states for {ny} outputs: xi's dependence on ker C cannot be excluded",
            sel.len()
        ));
    }
    let cs = DMatrix::from_fn(ny, ny, |r, a| st.c[(r, sel[a])]);
    let x = cs
        .clone()
        .try_inverse()
        .ok_or("C restricted to the states it reads is singular")?;
    // E = I - X C_S; ||C_S^-1 - X||_inf <= ||X||_inf beta / (1 - beta), beta = ||E||_inf.
    let mut beta = 0.0f64;
    for i in 0..ny {
        let mut row = 0.0f64;
        for j in 0..ny {
            let mut e = Interval::point(if i == j { 1.0 } else { 0.0 });
            for k in 0..ny {
                e = e.sub(&Interval::point(x[(i, k)]).mul(&Interval::point(cs[(k, j)])));
            }
            row = crate::interval::add_bounds(row, e.mag()).1;
        }
        beta = beta.max(row);
    }
    if !(beta < 0.5) {
        return Err(format!("C_S^-1 could not be verified (residual {beta:e})"));
    }
    let xinf = (0..ny)
        .map(|i| crate::interval::sum_up((0..ny).map(|j| x[(i, j)].abs())))
        .fold(0.0, f64::max);
    let delta = if beta == 0.0 {
        0.0
    } else {
        Interval::point(xinf)
            .mul(&Interval::point(beta))
            .div(&Interval::ONE.sub(&Interval::point(beta)))
            .hi
    };
    let cinv = (0..ny * ny)
        .map(|k| {
            let v = x[(k / ny, k % ny)];
            Interval::point(v).add(&Interval::new(-delta, delta))
        })
        .collect();
    Ok((sel, cinv))
}

fn y_max(st: &Setup) -> f64 {
    let (nx, ny) = (st.nx, st.ny);
    let norm = |xs: &[Interval]| {
        norm_up((0..ny).map(|r| {
            let mut y = Interval::ZERO;
            for c in 0..nx {
                y = y.add(&xs[c].scale(st.c[(r, c)]));
            }
            y.mag()
        }))
    };
    if nx <= 16 {
        // ||C x|| is convex: its maximum over the box is at a vertex.
        let mut v = vec![Interval::ZERO; nx];
        (0..1usize << nx)
            .map(|bits| {
                for k in 0..nx {
                    v[k] = Interval::point(st.xbox[k][(bits >> k) & 1]);
                }
                norm(&v)
            })
            .fold(0.0, f64::max)
    } else {
        let v: Vec<Interval> = st.xbox.iter().map(|b| Interval::new(b[0], b[1])).collect();
        norm(&v)
    }
}

fn run<const N: usize, B: BoxScalar>(st: &Setup, opts: &Options) -> Result<Rigorous, DesignError> {
    let (nx, nu) = (st.nx, st.nu);
    let d = nx + nu;
    let affine = affine_in_u(st);
    let vertices: Option<Vec<Vec<f64>>> = if affine && nu <= 8 {
        Some(
            (0..1usize << nu)
                .map(|bits| (0..nu).map(|k| st.ubox[k][(bits >> k) & 1]).collect())
                .collect::<Vec<Vec<f64>>>(),
        )
    } else {
        None
    };
    let cinv = c_inverse(st);
    let mut a = Assess::<N, B>::new(st, cinv.clone().ok());
    let mut boxes = 0usize;

    // Preconditions of the mean-value arguments.
    let zero_in_x = st.xbox.iter().all(|b| b[0] <= 0.0 && 0.0 <= b[1]);
    let zeros = vec![0.0; nx];
    let mut k8_why: Option<String> = None;
    let (mut g0, mut psi0, mut rxi0) = (false, false, false);
    if !zero_in_x {
        k8_why = Some(format!(
            "not provable: the region's x box {:?} does not contain x = 0",
            st.xbox
        ));
    } else {
        let v = vertices.as_deref();
        g0 = vanishes(&mut a, Which::G, &zeros, &zeros, v);
        psi0 = vanishes(&mut a, Which::Psi, &zeros, &zeros, v);
        rxi0 = vanishes(&mut a, Which::Rxi, &zeros, &zeros, v);
        boxes += 3;
        if !(g0 || (psi0 && rxi0)) {
            k8_why = Some("not provable: g(0, u) = psi + R xi at x = 0 is not proved zero".into());
        }
    }
    let mut k1_why: Option<String> = cinv.as_ref().err().map(|e| format!("not provable: {e}"));
    if k1_why.is_none() {
        let sel = &cinv.as_ref().unwrap().0;
        let (mut xl, mut xh) = (vec![0.0; nx], vec![0.0; nx]);
        for k in 0..nx {
            if !sel.contains(&k) {
                xl[k] = st.xbox[k][0];
                xh[k] = st.xbox[k][1];
            }
        }
        // xi must not depend on the unread states anywhere in the region.
        let mut lo: Vec<f64> = st.xbox.iter().map(|b| b[0]).collect();
        let mut hi: Vec<f64> = st.xbox.iter().map(|b| b[1]).collect();
        lo.extend(st.ubox.iter().map(|u| u[0]));
        hi.extend(st.ubox.iter().map(|u| u[1]));
        a.dual(&lo, &hi);
        boxes += 1;
        let unread = (0..nx).filter(|k| !sel.contains(k)).collect::<Vec<_>>();
        if !a
            .dw
            .xi
            .iter()
            .all(|q| unread.iter().all(|&k| q.grad(k).is_zero()))
        {
            k1_why = Some("not provable: xi depends on states C does not read".into());
        } else if !sel
            .iter()
            .all(|&k| st.xbox[k][0] <= 0.0 && 0.0 <= st.xbox[k][1])
        {
            k1_why = Some("not provable: the region does not contain y = 0".into());
        } else if !vanishes(&mut a, Which::Xi, &xl, &xh, vertices.as_deref()) {
            k1_why = Some("not provable: xi is not proved zero at y = 0".into());
        }
        boxes += 2;
    }
    // The k8 driver for the branch and bound: the split argument if it applies.
    let k8_split = psi0 && rxi0;

    // Boxes: flat storage, 2d numbers per slot.
    let mut store: Vec<f64> = Vec::with_capacity(2 * d * opts.budget.min(1 << 15));
    let mut leaves: Vec<Leaf> = Vec::with_capacity(opts.budget.min(1 << 15));
    let mut heap: BinaryHeap<Prio> = BinaryHeap::with_capacity(opts.budget.min(1 << 15));
    let mut lb = [0.0f64; 4];
    let tol = |l: f64| opts.abs_tol + opts.rel_tol * l;
    let prio = |lf: &Leaf, lb: &[f64; 4]| -> f64 {
        let e6 = (lf.k6 - lb[0]) / tol(lb[0]);
        let e7 = (lf.k7 - lb[1]) / tol(lb[1]);
        let e8 = if k8_why.is_some() {
            0.0
        } else {
            let v = if k8_split { lf.a8 + lf.p8 } else { lf.m8 };
            (v - lb[2]) / tol(lb[2])
        };
        let e1 = if k1_why.is_some() {
            0.0
        } else {
            (lf.k1 - lb[3]) / tol(lb[3])
        };
        let p = e6.max(e7).max(e8).max(e1);
        if p.is_nan() {
            f64::INFINITY
        } else {
            p
        }
    };
    let mut init: Vec<(Vec<f64>, Vec<f64>)> = Vec::new();
    let xl: Vec<f64> = st.xbox.iter().map(|b| b[0]).collect();
    let xh: Vec<f64> = st.xbox.iter().map(|b| b[1]).collect();
    match &vertices {
        Some(vs) => {
            for v in vs {
                let mut l = xl.clone();
                l.extend(v);
                let mut h = xh.clone();
                h.extend(v);
                init.push((l, h));
            }
        }
        None => {
            let mut l = xl.clone();
            l.extend(st.ubox.iter().map(|u| u[0]));
            let mut h = xh.clone();
            h.extend(st.ubox.iter().map(|u| u[1]));
            init.push((l, h));
        }
    }
    let absorb = |lf: &Leaf, lb: &mut [f64; 4]| {
        lb[0] = lb[0].max(lf.lb6);
        lb[1] = lb[1].max(lf.lb7);
        lb[2] = lb[2].max(lf.lb8);
        lb[3] = lb[3].max(lf.lb1);
    };
    for (l, h) in &init {
        let lf = a.assess(l, h);
        boxes += 1;
        absorb(&lf, &mut lb);
        let slot = leaves.len();
        store.extend(l);
        store.extend(h);
        leaves.push(lf);
        heap.push(Prio(prio(&lf, &lb), slot));
    }
    let mut lo = vec![0.0; d];
    let mut hi = vec![0.0; d];
    let mut converged = false;
    while boxes + 2 <= opts.budget {
        let Some(top) = heap.pop() else { break };
        let slot = top.1;
        // Priorities only fall as the sampled maxima grow: a stale one is an overestimate.
        let p = prio(&leaves[slot], &lb);
        if p <= 1.0 {
            heap.push(Prio(p, slot));
            if top.0 <= 1.0 {
                converged = true;
                break;
            }
            continue;
        }
        let axis = leaves[slot].axis;
        lo.copy_from_slice(&store[2 * d * slot..2 * d * slot + d]);
        hi.copy_from_slice(&store[2 * d * slot + d..2 * d * (slot + 1)]);
        if hi[axis] <= lo[axis] {
            // Nothing left to split (a degenerate box): keep it as it is.
            heap.push(Prio(f64::NEG_INFINITY, slot));
            continue;
        }
        let cut = (lo[axis] + 0.5 * (hi[axis] - lo[axis])).clamp(lo[axis], hi[axis]);
        let old_hi = hi[axis];
        // Child 1 reuses the slot, child 2 is appended.
        hi[axis] = cut;
        let l1 = a.assess(&lo, &hi);
        store[2 * d * slot + d + axis] = cut;
        hi[axis] = old_hi;
        lo[axis] = cut;
        let l2 = a.assess(&lo, &hi);
        boxes += 2;
        absorb(&l1, &mut lb);
        absorb(&l2, &mut lb);
        leaves[slot] = l1;
        let s2 = leaves.len();
        store.extend_from_slice(&lo);
        store.extend_from_slice(&hi);
        leaves.push(l2);
        heap.push(Prio(prio(&l1, &lb), slot));
        heap.push(Prio(prio(&l2, &lb), s2));
    }
    if heap.peek().is_some_and(|p| p.0 <= 1.0) {
        converged = true;
    }

    let maxof = |f: fn(&Leaf) -> f64| leaves.iter().map(f).fold(0.0f64, |a, b| a.max(fin(b)));
    let nboxes = leaves.len();
    let how = format!(
        "interval centered form, branch and bound: {nboxes} sub-boxes{}{}",
        match &vertices {
            Some(vs) => format!(
                ", u at the {} vertices of U (psi, xi affine in u)",
                vs.len()
            ),
            None => String::new(),
        },
        if converged {
            format!(
                ", within {:e} + {:e} x sampled max",
                opts.abs_tol, opts.rel_tol
            )
        } else {
            ", budget spent".to_string()
        }
    );
    let bound = |v: f64, m: String| RigorousBound {
        value: v,
        method: if v.is_finite() {
            m
        } else {
            format!("{m}; unbounded enclosure (undefined or unbounded expression on some box)")
        },
    };
    let k6 = bound(maxof(|l| l.k6), how.clone());
    let k7 = bound(maxof(|l| l.k7), how.clone());
    let k8 = match &k8_why {
        Some(why) => RigorousBound {
            value: f64::INFINITY,
            method: why.clone(),
        },
        None => {
            let mut best = (f64::INFINITY, String::new());
            if g0 {
                let m = maxof(|l| l.m8);
                let g = maxof(|l| l.g8);
                best = if m <= g {
                    (
                        m,
                        "g(0,u) = 0; mean value on boxes at 0, ||g||/||x|| elsewhere".into(),
                    )
                } else {
                    (g, "g(0,u) = 0; mean value, sup ||J_x g||".into())
                };
            }
            if psi0 && rxi0 {
                let s = crate::interval::add_bounds(maxof(|l| l.a8), maxof(|l| l.p8)).1;
                if s < best.0 {
                    best = (
                        s,
                        "psi(0,u) = R xi(0,u) = 0; sup ||R J_x xi|| + psi's (mean value at 0, ||psi||/||x|| elsewhere)".into(),
                    );
                }
            }
            bound(best.0, format!("{}; {how}", best.1))
        }
    };
    let k1 = match &k1_why {
        Some(why) => RigorousBound {
            value: f64::INFINITY,
            method: why.clone(),
        },
        None => bound(
            maxof(|l| l.k1),
            format!("xi(0_y, u) = 0, mean value: sup ||J_S xi C_S^-1||; {how}"),
        ),
    };
    Ok(Rigorous {
        k1,
        k6,
        k7,
        k8,
        y_max: y_max(st),
        boxes: boxes.max(nboxes),
    })
}
