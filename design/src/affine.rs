//! Affine matrix expressions `M0 + sum_k x_k M_k` in the scalar decision variables of an SDP.

use nalgebra::DMatrix;
use std::collections::BTreeMap;

/// An affine matrix expression `M0 + sum_k x_k M_k` in the scalar variables `x`.
#[derive(Debug, Clone)]
pub struct Affine {
    pub(crate) constant: DMatrix<f64>,
    pub(crate) terms: BTreeMap<usize, DMatrix<f64>>,
}

impl Affine {
    pub fn constant(m: DMatrix<f64>) -> Affine {
        Affine {
            constant: m,
            terms: BTreeMap::new(),
        }
    }

    pub fn zeros(rows: usize, cols: usize) -> Affine {
        Affine::constant(DMatrix::zeros(rows, cols))
    }

    /// `c I` (n x n).
    pub fn scaled_identity(n: usize, c: f64) -> Affine {
        Affine::constant(DMatrix::identity(n, n) * c)
    }

    pub fn nrows(&self) -> usize {
        self.constant.nrows()
    }

    pub fn ncols(&self) -> usize {
        self.constant.ncols()
    }

    pub(crate) fn shape(&self) -> (usize, usize) {
        self.constant.shape()
    }

    fn map(&self, f: impl Fn(&DMatrix<f64>) -> DMatrix<f64>) -> Affine {
        Affine {
            constant: f(&self.constant),
            terms: self.terms.iter().map(|(k, m)| (*k, f(m))).collect(),
        }
    }

    pub fn add(&self, other: &Affine) -> Affine {
        assert_eq!(self.shape(), other.shape(), "Affine::add: shapes differ");
        let mut out = self.clone();
        out.constant += &other.constant;
        for (k, m) in &other.terms {
            match out.terms.get_mut(k) {
                Some(t) => *t += m,
                None => {
                    out.terms.insert(*k, m.clone());
                }
            }
        }
        out
    }

    pub fn sub(&self, other: &Affine) -> Affine {
        self.add(&other.scale(-1.0))
    }

    pub fn scale(&self, c: f64) -> Affine {
        self.map(|m| m * c)
    }

    /// `L M(x)`.
    pub fn lmul(&self, l: &DMatrix<f64>) -> Affine {
        assert_eq!(l.ncols(), self.nrows(), "Affine::lmul: inner sizes differ");
        self.map(|m| l * m)
    }

    /// `M(x) R`.
    pub fn rmul(&self, r: &DMatrix<f64>) -> Affine {
        assert_eq!(self.ncols(), r.nrows(), "Affine::rmul: inner sizes differ");
        self.map(|m| m * r)
    }

    pub fn t(&self) -> Affine {
        self.map(|m| m.transpose())
    }

    /// `M + M'`, the paper's `M + (*)`.
    pub fn plus_t(&self) -> Affine {
        self.add(&self.t())
    }

    /// `e I_n` for a 1 x 1 expression `e`.
    pub fn times_identity(&self, n: usize) -> Affine {
        assert_eq!(
            self.shape(),
            (1, 1),
            "times_identity needs a 1 x 1 expression"
        );
        self.map(|m| DMatrix::identity(n, n) * m[(0, 0)])
    }

    /// The trace, a 1 x 1 expression.
    pub fn trace(&self) -> Affine {
        self.map(|m| DMatrix::from_element(1, 1, m.trace()))
    }

    /// Assemble a block matrix; every row of blocks must have the same heights, columns the same widths.
    pub fn blocks(grid: &[Vec<Affine>]) -> Affine {
        let heights: Vec<usize> = grid.iter().map(|row| row[0].nrows()).collect();
        let widths: Vec<usize> = grid[0].iter().map(|b| b.ncols()).collect();
        let (h, w) = (heights.iter().sum(), widths.iter().sum());
        let mut out = Affine::zeros(h, w);
        let mut r0 = 0;
        for (i, row) in grid.iter().enumerate() {
            assert_eq!(
                row.len(),
                widths.len(),
                "Affine::blocks: ragged block row {i}"
            );
            let mut c0 = 0;
            for (j, b) in row.iter().enumerate() {
                assert_eq!(
                    b.shape(),
                    (heights[i], widths[j]),
                    "Affine::blocks: block ({i},{j}) has the wrong size"
                );
                out.constant
                    .view_mut((r0, c0), b.shape())
                    .copy_from(&b.constant);
                for (k, m) in &b.terms {
                    out.terms
                        .entry(*k)
                        .or_insert_with(|| DMatrix::zeros(h, w))
                        .view_mut((r0, c0), b.shape())
                        .copy_from(m);
                }
                c0 += widths[j];
            }
            r0 += heights[i];
        }
        out
    }

    /// Value at `x`.
    pub fn eval(&self, x: &[f64]) -> DMatrix<f64> {
        let mut m = self.constant.clone();
        for (k, t) in &self.terms {
            m += t * x[*k];
        }
        m
    }

    /// Largest asymmetry of the constant and coefficient matrices (0 for a symmetric expression).
    pub(crate) fn asymmetry(&self) -> f64 {
        std::iter::once(&self.constant)
            .chain(self.terms.values())
            .map(|m| (m - m.transpose()).amax())
            .fold(0.0, f64::max)
    }

    pub(crate) fn scale_norm(&self) -> f64 {
        std::iter::once(&self.constant)
            .chain(self.terms.values())
            .map(|m| m.amax())
            .fold(1.0, f64::max)
    }
}
