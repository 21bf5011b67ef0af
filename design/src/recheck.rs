//! Independent re-check (issue item 7): every LMI block assembled with plain nalgebra at the
//! returned solution (never from the solver's slacks), judged by its extreme eigenvalue.
//!
//! A condition `M <= -delta I` passes when `lambda_max(M) <= -delta / 2`: half the margin the
//! solver was asked for, so solver tolerance cannot turn a boundary point into a certificate.

use crate::linalg::sym_eig_range;
use nalgebra::DMatrix;
use serde::Serialize;

/// One condition at the solution.
#[derive(Debug, Clone, Serialize)]
pub struct Check {
    /// Equation and instance, e.g. "(55) i=1 l=2".
    pub name: String,
    /// What is required, e.g. "<= -delta I" or "alpha > 9.1".
    pub requirement: String,
    /// Extreme eigenvalue (largest for `<=`, smallest for `>=`) or the scalar's value.
    pub value: f64,
    /// Distance to violation (positive: satisfied).
    pub margin: f64,
    /// The condition holds (with its margin).
    pub passed: bool,
}

/// `m <= -delta I`.
pub fn nsd(name: impl Into<String>, m: &DMatrix<f64>, delta: f64) -> Check {
    let (_, hi) = sym_eig_range(m);
    let requirement = format!("<= -{delta:e} I");
    Check::judged(name, requirement, hi, -hi, hi <= -0.5 * delta)
}

/// `m >= delta I`.
pub fn psd(name: impl Into<String>, m: &DMatrix<f64>, delta: f64) -> Check {
    let (lo, _) = sym_eig_range(m);
    Check::judged(name, format!(">= {delta:e} I"), lo, lo, lo >= 0.5 * delta)
}

/// `lhs > rhs` for scalars.
pub fn greater(name: impl Into<String>, what: &str, lhs: f64, rhs: f64) -> Check {
    let requirement = format!("{what} > {rhs:.6}");
    Check::judged(name, requirement, lhs, lhs - rhs, lhs > rhs)
}

impl Check {
    fn judged(
        name: impl Into<String>,
        requirement: String,
        value: f64,
        margin: f64,
        passed: bool,
    ) -> Check {
        Check {
            name: name.into(),
            requirement,
            value,
            margin,
            passed,
        }
    }
}

/// Symmetric block matrix from its upper blocks (`grid[i][j]` for j >= i; lower = transposes).
pub fn sym_blocks(grid: &[Vec<Option<DMatrix<f64>>>], sizes: &[usize]) -> DMatrix<f64> {
    let n: usize = sizes.iter().sum();
    let mut m = DMatrix::zeros(n, n);
    let offs: Vec<usize> = sizes
        .iter()
        .scan(0, |acc, s| {
            let o = *acc;
            *acc += s;
            Some(o)
        })
        .collect();
    for (i, row) in grid.iter().enumerate() {
        for (j, b) in row.iter().enumerate().skip(i) {
            if let Some(b) = b {
                m.view_mut((offs[i], offs[j]), (sizes[i], sizes[j]))
                    .copy_from(b);
                if i != j {
                    m.view_mut((offs[j], offs[i]), (sizes[j], sizes[i]))
                        .copy_from(&b.transpose());
                }
            }
        }
    }
    m
}
