//! Checks on an assembled model: C full row rank, A_s Hurwitz, memberships a partition of unity.

use super::convert::{bad, Bad};
use crate::region::for_each_point;
use crate::TsModel;
use nalgebra::DMatrix;

/// Tolerance of the partition-of-unity check (2): h_i in [0, 1], sum h_i = 1.
pub const MEMBERSHIP_TOL: f64 = 1e-9;

/// Output box sampled for the memberships when the file has no `[region]`.
pub const DEFAULT_Y_BOX: [f64; 2] = [-10.0, 10.0];

/// Largest n_y whose default y grid stays near 1e5 points.
const MAX_DEFAULT_NY: usize = 16;

pub(super) fn check(m: &TsModel) -> Result<(), Bad> {
    c_full_row_rank(&m.c)?;
    hurwitz(&m.design.a_s, "design.As")?;
    partition_of_unity(m)
}

fn c_full_row_rank(c: &DMatrix<f64>) -> Result<(), Bad> {
    // Needed for T of (9)-(10): C T^-1 = [0 I].
    let Some(svd) = nalgebra::SVD::try_new(c.clone(), false, false, f64::EPSILON, 10_000) else {
        return bad("C", "singular value decomposition did not converge");
    };
    let sv = svd.singular_values;
    let max = sv.max();
    let tol = max * (c.nrows().max(c.ncols()) as f64) * f64::EPSILON;
    let rank = sv.iter().filter(|&&s| s > tol && s > 0.0).count();
    if rank < c.nrows() {
        let list: Vec<String> = sv.iter().map(|s| format!("{s:.3e}")).collect();
        return bad(
            "C",
            format!(
                "must have full row rank (n_y = {}), found rank {rank} (singular values {})",
                c.nrows(),
                list.join(", ")
            ),
        );
    }
    Ok(())
}

fn hurwitz(a: &DMatrix<f64>, field: &str) -> Result<(), Bad> {
    // (20) has a solution P21 > 0 only for Hurwitz A_s.
    let Some(schur) = nalgebra::Schur::try_new(a.clone(), f64::EPSILON, 10_000) else {
        return bad(field, "eigenvalue computation did not converge");
    };
    if let Some(l) = schur.complex_eigenvalues().iter().find(|l| l.re >= 0.0) {
        return bad(
            field,
            format!("must be Hurwitz, has eigenvalue {:.6} + {:.6}i", l.re, l.im),
        );
    }
    Ok(())
}

fn fmt_vec(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x:.6}")).collect();
    format!("[{}]", parts.join(", "))
}

/// (2): h_i(z) in [0, 1] and sum h_i(z) = 1, sampled through y = C x on the region's x grid,
/// or on a y grid over [`DEFAULT_Y_BOX`] when there is no region.
fn partition_of_unity(m: &TsModel) -> Result<(), Bad> {
    let (nx, ny) = (m.nx(), m.ny());
    let mut y = vec![0.0; ny];
    let mut z = vec![0.0; m.premise.len()];
    let mut h = vec![0.0; m.s()];
    let mut first_bad: Option<Bad> = None;
    let (where_, axes, points, through_c) = match &m.region {
        Some(r) => ("on region.x".to_string(), r.x.clone(), r.points, true),
        None if ny > MAX_DEFAULT_NY => {
            return bad(
                "region",
                format!(
                    "required to check the memberships of a model with n_y = {ny} > \
                     {MAX_DEFAULT_NY} outputs (the default y grid would be too large)"
                ),
            )
        }
        None => {
            // At most ~1e5 samples (2 per axis at n_y = 16).
            let p = ((1e5f64).powf(1.0 / ny as f64).floor() as usize).clamp(2, 201);
            let txt = format!(
                "on y in [{}, {}] (no [region] given)",
                DEFAULT_Y_BOX[0], DEFAULT_Y_BOX[1]
            );
            (txt, vec![DEFAULT_Y_BOX; ny], p, false)
        }
    };
    debug_assert!(!through_c || axes.len() == nx);
    for_each_point(&axes, points, |p| {
        if first_bad.is_some() {
            return;
        }
        if through_c {
            m.output_into(p, &mut y);
        } else {
            y.copy_from_slice(p);
        }
        m.premise_into(&y, &mut z);
        m.memberships_into(&z, &mut h);
        let at = || format!("at z = {} (y = {}) {where_}", fmt_vec(&z), fmt_vec(&y));
        for (i, hi) in h.iter().enumerate() {
            if !(-MEMBERSHIP_TOL..=1.0 + MEMBERSHIP_TOL).contains(hi) {
                first_bad = Some(Bad {
                    field: format!("rules[{i}].membership"),
                    message: format!("h = {hi} {}: memberships must stay in [0, 1] (2)", at()),
                });
                return;
            }
        }
        let sum: f64 = h.iter().sum();
        if (sum - 1.0).abs() > MEMBERSHIP_TOL {
            first_bad = Some(Bad {
                field: "rules".into(),
                message: format!(
                    "memberships sum to {sum} (off by {:.3e}) {}, expected 1 \
                     (tolerance {MEMBERSHIP_TOL:e}) (2)",
                    sum - 1.0,
                    at()
                ),
            });
        }
    });
    match first_bad {
        Some(b) => Err(b),
        None => Ok(()),
    }
}
