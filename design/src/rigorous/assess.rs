//! The bounds on one sub-box B, in the proof's order: T psi for k6, k7 (22), g = psi + R xi
//! for k8 (50), J_y xi for k1, and the axis to bisect next.

use super::enclose::{centered, fin, jac_norm, refine_jac, BoxScalar};
use super::setup::Setup;
use super::work::Work;
use crate::interval::{add_bounds, norm_down, norm_up, spectral_up, Dual, Interval};
use ts_model::expr::ExprScalar;

/// Upper bounds on one box (+inf when an enclosure is undefined or unbounded).
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Leaf {
    pub(super) k6: f64,
    pub(super) k7: f64,
    /// k8, mixed: ||J_x g(B)|| if 0 in B_x, else sup ||g(B)|| / min ||x||.
    pub(super) m8: f64,
    /// k8, global mean value: ||J_x g(B)||.
    pub(super) g8: f64,
    /// k8 split: ||R J_x xi(B)|| and psi's mixed term.
    pub(super) a8: f64,
    pub(super) p8: f64,
    pub(super) k1: f64,
    /// Sampled at the centre (estimates from below of the suprema).
    pub(super) lb6: f64,
    pub(super) lb7: f64,
    pub(super) lb8: f64,
    pub(super) lb1: f64,
    /// Bisection axis.
    pub(super) axis: usize,
}

pub(super) struct Assess<'s, 'a, const N: usize, B> {
    pub(super) st: &'s Setup<'a>,
    /// At the centre: value and J(c) (a point evaluation with gradients).
    pub(super) pw: Work<Dual<N>>,
    /// Over the box.
    pub(super) dw: Work<B>,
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
    pub(super) fn new(st: &'s Setup<'a>, cinv: Option<(Vec<usize>, Vec<Interval>)>) -> Self {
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
    pub(super) fn dual(&mut self, lo: &[f64], hi: &[f64]) {
        for k in 0..lo.len() {
            self.dvars[k] = B::var(Interval::new(lo[k], hi[k]), k);
        }
        self.dw.evaluate(self.st, &self.dvars);
    }

    /// Evaluation at a point, with gradients.
    pub(super) fn point(&mut self, p: &[f64]) {
        for k in 0..p.len() {
            self.pvars[k] = Dual::var(Interval::point(p[k]), k);
        }
        self.pw.evaluate(self.st, &self.pvars);
    }

    /// Every bound on the box [lo, hi].
    pub(super) fn assess(&mut self, lo: &[f64], hi: &[f64]) -> Leaf {
        let d = self.st.nx + self.st.nu;
        let c = self.centre(lo, hi);
        self.point(&c[..d]);
        self.dual(lo, hi);
        refine_jac(&self.pw.psi, &self.dw.psi, &self.r, &mut self.jpsi);
        refine_jac(&self.pw.g, &self.dw.g, &self.r, &mut self.jg);
        refine_jac(&self.pw.rxi, &self.dw.rxi, &self.r, &mut self.jrxi);
        refine_jac(&self.pw.xi, &self.dw.xi, &self.r, &mut self.jxi);
        let mut leaf = Leaf::default();
        self.k6_k7(&mut leaf);
        self.k8(&mut leaf, lo, hi, &c);
        self.k1(&mut leaf, &c);
        leaf.axis = self.axis(lo, hi);
        leaf
    }

    /// The box's centre c, and its radius (rounded up: max(hi - c, c - lo)) into `self.r`.
    fn centre(&mut self, lo: &[f64], hi: &[f64]) -> [f64; N] {
        let mut c = [0.0f64; N];
        for k in 0..self.st.nx + self.st.nu {
            c[k] = if lo[k] == hi[k] {
                lo[k]
            } else {
                (lo[k] + 0.5 * (hi[k] - lo[k])).clamp(lo[k], hi[k])
            };
            let a = add_bounds(hi[k], -c[k]).1;
            let b = add_bounds(c[k], -lo[k]).1;
            self.r[k] = a.max(b).max(0.0);
        }
        c
    }

    /// k6, k7: the rows of T psi (22), split at n1.
    fn k6_k7(&mut self, leaf: &mut Leaf) {
        let st = self.st;
        let nx = st.nx;
        let m = &mut self.mag;
        let (pc, pb, t, r) = (&self.pw.psi, &self.dw.psi, Some(&st.t), &self.r);
        centered(pc, pb, &self.jpsi, t, r, 0..st.n1, m);
        leaf.k6 = fin(norm_up(m.iter().copied()));
        centered(pc, pb, &self.jpsi, t, r, st.n1..nx, m);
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
    }

    /// k8 (50): the Jacobians of g, psi and R xi in x; away from x = 0 also sup ||g|| / min ||x||.
    fn k8(&mut self, leaf: &mut Leaf, lo: &[f64], hi: &[f64], c: &[f64; N]) {
        let st = self.st;
        let (nx, d) = (st.nx, st.nx + st.nu);
        let m = &mut self.mag;
        let r = &self.r;
        let contains0 = (0..nx).all(|k| lo[k] <= 0.0 && 0.0 <= hi[k]);
        let xmin = norm_down((0..nx).map(|k| Interval::new(lo[k], hi[k]).mig()));
        let lg = jac_norm(&self.jg, nx, d, nx, m);
        let lpsi = jac_norm(&self.jpsi, nx, d, nx, m);
        leaf.a8 = jac_norm(&self.jrxi, nx, d, nx, m);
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
            centered(&self.pw.g, &self.dw.g, &self.jg, None, r, 0..nx, m);
            leaf.m8 = ratio(m);
            centered(&self.pw.psi, &self.dw.psi, &self.jpsi, None, r, 0..nx, m);
            leaf.p8 = ratio(m);
        }
        let cx = (0..nx).map(|k| c[k] * c[k]).sum::<f64>().sqrt();
        if cx > 0.0 {
            leaf.lb8 = (0..nx)
                .map(|k| self.pw.g[k].v.mid().powi(2))
                .sum::<f64>()
                .sqrt()
                / cx;
        }
    }

    /// k1: J_y xi = J_S xi C_S^-1 (when C_S^-1 is enclosed).
    fn k1(&mut self, leaf: &mut Leaf, c: &[f64; N]) {
        let st = self.st;
        let (nx, d) = (st.nx, st.nx + st.nu);
        let Some((sel, cinv)) = &self.cinv else {
            return;
        };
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
        let m = &mut self.mag;
        m.clear();
        m.extend(self.jy.iter().map(|v| v.mag()));
        leaf.k1 = fin(spectral_up(m, st.nxi, ny));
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

    /// Bisect where the centered form loses most: radius times the gradient's column size.
    fn axis(&self, lo: &[f64], hi: &[f64]) -> usize {
        let (nx, d) = (self.st.nx, self.st.nx + self.st.nu);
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
        best.1
    }
}
