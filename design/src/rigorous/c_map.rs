//! y = C x: a proved enclosure of C_S^-1 (for k1) and the region's max ||C x||.

use super::setup::Setup;
use crate::interval::{add_bounds, norm_up, sum_up, Interval};
use nalgebra::DMatrix;

/// Rigorous enclosure of C_S^-1 for the states S that C reads (|S| = n_y), or why not.
pub(super) fn c_inverse(st: &Setup) -> Result<(Vec<usize>, Vec<Interval>), String> {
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
            row = add_bounds(row, e.mag()).1;
        }
        beta = beta.max(row);
    }
    if !(beta < 0.5) {
        return Err(format!("C_S^-1 could not be verified (residual {beta:e})"));
    }
    let xinf = (0..ny)
        .map(|i| sum_up((0..ny).map(|j| x[(i, j)].abs())))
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

pub(super) fn y_max(st: &Setup) -> f64 {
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
