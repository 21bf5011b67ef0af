//! The bounds stated: the maximum over the sub-boxes of each, the smallest of k8's arguments,
//! and how each was proved (or why it could not be).

use super::assess::Leaf;
use super::c_map::y_max;
use super::enclose::fin;
use super::search::Tree;
use super::setup::Setup;
use super::vanish::AtZero;
use super::{Options, Rigorous, RigorousBound};
use crate::interval::add_bounds;

/// The search's result as k1, k6, k7, k8 with their methods.
pub(super) fn conclude(
    st: &Setup,
    opts: &Options,
    tree: &Tree,
    z: &AtZero,
    vertices: Option<&[Vec<f64>]>,
    converged: bool,
) -> Rigorous {
    let leaves = &tree.leaves;
    let maxof = |f: fn(&Leaf) -> f64| leaves.iter().map(f).fold(0.0f64, |a, b| a.max(fin(b)));
    let nboxes = leaves.len();
    let how = format!(
        "interval centered form, branch and bound: {nboxes} sub-boxes{}{}",
        match vertices {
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
    let k6 = bound(maxof(|l| l.k6), how.clone());
    let k7 = bound(maxof(|l| l.k7), how.clone());
    let k8 = match &z.k8_why {
        Some(why) => RigorousBound {
            value: f64::INFINITY,
            method: why.clone(),
        },
        None => k8_bound(z, &maxof, &how),
    };
    let k1 = match &z.k1_why {
        Some(why) => RigorousBound {
            value: f64::INFINITY,
            method: why.clone(),
        },
        None => bound(
            maxof(|l| l.k1),
            format!("xi(0_y, u) = 0, mean value: sup ||J_S xi C_S^-1||; {how}"),
        ),
    };
    Rigorous {
        k1,
        k6,
        k7,
        k8,
        y_max: y_max(st),
        boxes: tree.boxes.max(nboxes),
    }
}

/// A bound and its method; an infinite one says why.
fn bound(v: f64, m: String) -> RigorousBound {
    RigorousBound {
        value: v,
        method: if v.is_finite() {
            m
        } else {
            format!("{m}; unbounded enclosure (undefined or unbounded expression on some box)")
        },
    }
}

/// k8 (50): the smallest of the arguments whose preconditions were proved.
fn k8_bound(z: &AtZero, maxof: &dyn Fn(fn(&Leaf) -> f64) -> f64, how: &str) -> RigorousBound {
    let mut best = (f64::INFINITY, String::new());
    if z.g0 {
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
    if z.psi0 && z.rxi0 {
        let s = add_bounds(maxof(|l| l.a8), maxof(|l| l.p8)).1;
        if s < best.0 {
            best = (
                s,
                "psi(0,u) = R xi(0,u) = 0; sup ||R J_x xi|| + psi's (mean value at 0, ||psi||/||x|| elsewhere)".into(),
            );
        }
    }
    bound(best.0, format!("{}; {how}", best.1))
}
