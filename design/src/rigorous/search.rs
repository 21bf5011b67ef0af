//! The driver: u's vertices when psi and xi are affine in u, the proofs at zero, then branch
//! and bound over sub-boxes: the box whose bound is furthest above the sampled maxima (in
//! tolerances) is bisected, until every box is within tolerance or the budget is spent.

use super::assess::{Assess, Leaf};
use super::c_map::c_inverse;
use super::conclude::conclude;
use super::degree::affine_in_u;
use super::enclose::BoxScalar;
use super::setup::Setup;
use super::vanish::at_zero;
use super::{Options, Rigorous};
use crate::error::DesignError;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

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

/// The bounds the search refines and its tolerances.
struct Goals {
    /// k8 is provable (its preconditions hold).
    k8_open: bool,
    /// k1 is provable.
    k1_open: bool,
    /// k8 by the split argument (psi and R xi vanish at 0) rather than g's.
    k8_split: bool,
    abs_tol: f64,
    rel_tol: f64,
}

impl Goals {
    fn tol(&self, l: f64) -> f64 {
        self.abs_tol + self.rel_tol * l
    }

    /// How many tolerances the box's worst bound lies above the sampled maxima `lb`.
    fn prio(&self, lf: &Leaf, lb: &[f64; 4]) -> f64 {
        let e6 = (lf.k6 - lb[0]) / self.tol(lb[0]);
        let e7 = (lf.k7 - lb[1]) / self.tol(lb[1]);
        let e8 = if !self.k8_open {
            0.0
        } else {
            let v = if self.k8_split { lf.a8 + lf.p8 } else { lf.m8 };
            (v - lb[2]) / self.tol(lb[2])
        };
        let e1 = if !self.k1_open {
            0.0
        } else {
            (lf.k1 - lb[3]) / self.tol(lb[3])
        };
        let p = e6.max(e7).max(e8).max(e1);
        if p.is_nan() {
            f64::INFINITY
        } else {
            p
        }
    }
}

/// The sub-boxes and their bounds.
pub(super) struct Tree {
    d: usize,
    /// Flat storage, 2d numbers per slot: lo, then hi.
    store: Vec<f64>,
    pub(super) leaves: Vec<Leaf>,
    heap: BinaryHeap<Prio>,
    /// Sampled maxima of k6, k7, k8, k1 (box centres).
    lb: [f64; 4],
    /// Box evaluations so far.
    pub(super) boxes: usize,
}

impl Tree {
    fn new(d: usize, budget: usize, boxes: usize) -> Tree {
        Tree {
            d,
            store: Vec::with_capacity(2 * d * budget.min(1 << 15)),
            leaves: Vec::with_capacity(budget.min(1 << 15)),
            heap: BinaryHeap::with_capacity(budget.min(1 << 15)),
            lb: [0.0f64; 4],
            boxes,
        }
    }

    fn absorb(&mut self, lf: &Leaf) {
        self.lb[0] = self.lb[0].max(lf.lb6);
        self.lb[1] = self.lb[1].max(lf.lb7);
        self.lb[2] = self.lb[2].max(lf.lb8);
        self.lb[3] = self.lb[3].max(lf.lb1);
    }

    /// Evaluates the initial boxes, each in a new slot.
    fn start<const N: usize, B: BoxScalar>(
        &mut self,
        a: &mut Assess<N, B>,
        goals: &Goals,
        init: &[(Vec<f64>, Vec<f64>)],
    ) {
        for (l, h) in init {
            let lf = a.assess(l, h);
            self.boxes += 1;
            self.absorb(&lf);
            let slot = self.leaves.len();
            self.store.extend(l);
            self.store.extend(h);
            self.leaves.push(lf);
            self.heap.push(Prio(goals.prio(&lf, &self.lb), slot));
        }
    }

    /// Bisects the worst box until all are within tolerance (true) or the budget is spent.
    fn search<const N: usize, B: BoxScalar>(
        &mut self,
        a: &mut Assess<N, B>,
        goals: &Goals,
        budget: usize,
    ) -> bool {
        let mut lo = vec![0.0; self.d];
        let mut hi = vec![0.0; self.d];
        while self.boxes + 2 <= budget {
            let Some(top) = self.heap.pop() else { break };
            let slot = top.1;
            // Priorities only fall as the sampled maxima grow: a stale one is an overestimate.
            let p = goals.prio(&self.leaves[slot], &self.lb);
            if p <= 1.0 {
                self.heap.push(Prio(p, slot));
                if top.0 <= 1.0 {
                    return true;
                }
                continue;
            }
            self.bisect(a, goals, slot, &mut lo, &mut hi);
        }
        self.heap.peek().is_some_and(|p| p.0 <= 1.0)
    }

    /// Splits the box in `slot` at the middle of its axis: child 1 reuses the slot, child 2 is
    /// appended (`lo`, `hi`: scratch).
    fn bisect<const N: usize, B: BoxScalar>(
        &mut self,
        a: &mut Assess<N, B>,
        goals: &Goals,
        slot: usize,
        lo: &mut [f64],
        hi: &mut [f64],
    ) {
        let d = self.d;
        let axis = self.leaves[slot].axis;
        lo.copy_from_slice(&self.store[2 * d * slot..2 * d * slot + d]);
        hi.copy_from_slice(&self.store[2 * d * slot + d..2 * d * (slot + 1)]);
        if hi[axis] <= lo[axis] {
            // Nothing left to split (a degenerate box): keep it as it is.
            self.heap.push(Prio(f64::NEG_INFINITY, slot));
            return;
        }
        let cut = (lo[axis] + 0.5 * (hi[axis] - lo[axis])).clamp(lo[axis], hi[axis]);
        let old_hi = hi[axis];
        hi[axis] = cut;
        let l1 = a.assess(lo, hi);
        self.store[2 * d * slot + d + axis] = cut;
        hi[axis] = old_hi;
        lo[axis] = cut;
        let l2 = a.assess(lo, hi);
        self.boxes += 2;
        self.absorb(&l1);
        self.absorb(&l2);
        self.leaves[slot] = l1;
        let s2 = self.leaves.len();
        self.store.extend_from_slice(lo);
        self.store.extend_from_slice(hi);
        self.leaves.push(l2);
        self.heap.push(Prio(goals.prio(&l1, &self.lb), slot));
        self.heap.push(Prio(goals.prio(&l2, &self.lb), s2));
    }
}

/// U's vertices when psi and xi are affine in u (and n_u <= 8), else None.
fn u_vertices(st: &Setup) -> Option<Vec<Vec<f64>>> {
    let nu = st.nu;
    if affine_in_u(st) && nu <= 8 {
        Some(
            (0..1usize << nu)
                .map(|bits| (0..nu).map(|k| st.ubox[k][(bits >> k) & 1]).collect())
                .collect::<Vec<Vec<f64>>>(),
        )
    } else {
        None
    }
}

/// The region's x box times each vertex of U, or times U.
fn initial_boxes(st: &Setup, vertices: Option<&[Vec<f64>]>) -> Vec<(Vec<f64>, Vec<f64>)> {
    let mut init: Vec<(Vec<f64>, Vec<f64>)> = Vec::new();
    let xl: Vec<f64> = st.xbox.iter().map(|b| b[0]).collect();
    let xh: Vec<f64> = st.xbox.iter().map(|b| b[1]).collect();
    match vertices {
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
    init
}

/// k1, k6, k7, k8 on the region: the proofs at zero, branch and bound, the bounds stated.
pub(super) fn run<const N: usize, B: BoxScalar>(
    st: &Setup,
    opts: &Options,
) -> Result<Rigorous, DesignError> {
    let vertices = u_vertices(st);
    let cinv = c_inverse(st);
    let mut a = Assess::<N, B>::new(st, cinv.clone().ok());
    let z = at_zero(&mut a, &cinv, vertices.as_deref());
    let goals = Goals {
        k8_open: z.k8_why.is_none(),
        k1_open: z.k1_why.is_none(),
        k8_split: z.psi0 && z.rxi0,
        abs_tol: opts.abs_tol,
        rel_tol: opts.rel_tol,
    };
    let mut tree = Tree::new(st.nx + st.nu, opts.budget, z.boxes);
    tree.start(&mut a, &goals, &initial_boxes(st, vertices.as_deref()));
    let converged = tree.search(&mut a, &goals, opts.budget);
    Ok(conclude(
        st,
        opts,
        &tree,
        &z,
        vertices.as_deref(),
        converged,
    ))
}
