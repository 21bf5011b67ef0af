//! The linear dominant model (5)/(62) and the transformation T of (9)-(10).

use crate::error::DesignError;
use crate::linalg::{left_null, orthonormal_rows, rank, row_echelon, sym_sqrt};
use nalgebra::DMatrix;
use ts_model::model::Dominant;
use ts_model::TsModel;

/// `v = T x` with `C T^-1 = [0 I]` and `T R = [0; C R]` (10).
#[derive(Debug, Clone)]
pub struct Transform {
    pub t: DMatrix<f64>,
    pub t_inv: DMatrix<f64>,
    /// n_x - n_y: size of the unmeasured part v^11.
    pub n1: usize,
    pub ny: usize,
    /// `Omega = (C C')^-1`: the weight of e_v^21 in the observer's decay `lambda (|e^11|^2 +
    /// e^21' Omega e^21)`, so that the verdict does not depend on the scale of the outputs.
    pub omega: DMatrix<f64>,
    /// `W = (T' blkdiag(I, Omega) T)^(1/2)`, symmetric positive definite (docs/certificate.md,
    /// section 4); `(T'T)^(1/2)` when C has orthonormal rows.
    pub w: DMatrix<f64>,
}

/// Blocks of `T M T^-1` for the partition (unmeasured v^11, measured v^21) of (12)-(13).
#[derive(Debug, Clone)]
pub struct Blocks {
    pub a11: DMatrix<f64>,
    pub a12: DMatrix<f64>,
    pub a21: DMatrix<f64>,
    pub a22: DMatrix<f64>,
}

impl Transform {
    /// T = [N; C] with `N R = 0`: N is chosen in the row space of leftnull(R) so that [N; C] is
    /// invertible, which exists iff rank [leftnull(R); C] = n_x. Then `C T^-1 = [0 I]` (the C
    /// rows of `T T^-1 = I`) and `T R = [N R; C R] = [0; C R]`.
    pub fn new(c: &DMatrix<f64>, r: &DMatrix<f64>) -> Result<Transform, DesignError> {
        let (ny, nx) = c.shape();
        if r.nrows() != nx {
            return Err(DesignError::Input(format!(
                "R is {}x{} but C is {ny}x{nx}: R needs n_x = {nx} rows",
                r.nrows(),
                r.ncols()
            )));
        }
        if rank(c) < ny {
            return Err(DesignError::Input(format!(
                "C ({ny}x{nx}) has rank {} < n_y = {ny}",
                rank(c)
            )));
        }
        let n1 = nx - ny;
        let l = left_null(r);
        let mut lc = l.clone().resize_vertically(l.nrows() + ny, 0.0);
        lc.rows_mut(l.nrows(), ny).copy_from(c);
        let rk = rank(&lc);
        if rk < nx {
            return Err(DesignError::NoTransform(format!(
                "rank [leftnull(R); C] = {rk} < n_x = {nx}: leftnull(R) has {} rows (rank R = {}), \
                 so no N with N R = 0 completes C to an invertible T = [N; C]; the uncertainty \
                 enters directions that are not measured",
                l.nrows(),
                nx - l.nrows()
            )));
        }
        // Project leftnull(R) onto ker C, keep its n1 best-conditioned directions (SVD of
        // M = L (I - C^+ C)): N = W L with W M orthonormal, so [N; C] is well conditioned.
        let cct = c * c.transpose();
        let pc = c.transpose() * cct.clone().try_inverse().expect("C has full row rank") * c;
        let m = &l * (DMatrix::identity(nx, nx) - pc);
        let n = if n1 == 0 {
            DMatrix::zeros(0, nx)
        } else {
            let svd = m.clone().svd(true, false);
            let u = svd.u.expect("requested U");
            let mut idx: Vec<usize> = (0..svd.singular_values.len()).collect();
            idx.sort_by(|a, b| svd.singular_values[*b].total_cmp(&svd.singular_values[*a]));
            let mut w = DMatrix::zeros(n1, l.nrows());
            for (i, &k) in idx.iter().take(n1).enumerate() {
                let col = u.column(k) / svd.singular_values[k];
                w.row_mut(i).copy_from(&col.transpose());
            }
            // Orthonormal rows: ||e_v^11|| is then invariant under orthogonal changes of the
            // state coordinates (permutations, sign changes), so the verdict is too.
            orthonormal_rows(&row_echelon(&(w * &l)))
        };
        if n.nrows() != n1 {
            return Err(DesignError::NoTransform(format!(
                "could not pick {n1} independent rows of leftnull(R) outside the row space of C"
            )));
        }
        let mut t = n.resize_vertically(nx, 0.0);
        t.rows_mut(n1, ny).copy_from(c);
        let t_inv = t
            .clone()
            .try_inverse()
            .ok_or_else(|| DesignError::NoTransform(format!("T = [N; C] is singular: {t}")))?;
        let omega = cct.clone().try_inverse().expect("C has full row rank");
        let omega = (&omega + omega.transpose()) * 0.5;
        let mut weight = DMatrix::identity(nx, nx);
        weight.view_mut((n1, n1), (ny, ny)).copy_from(&omega);
        let w = sym_sqrt(&(t.transpose() * weight * &t));
        Ok(Transform {
            t,
            t_inv,
            n1,
            ny,
            omega,
            w,
        })
    }

    /// Blocks of `T a T^-1` (12).
    pub fn blocks(&self, a: &DMatrix<f64>) -> Blocks {
        let v = &self.t * a * &self.t_inv;
        let (n1, ny) = (self.n1, self.ny);
        Blocks {
            a11: v.view((0, 0), (n1, n1)).into_owned(),
            a12: v.view((0, n1), (n1, ny)).into_owned(),
            a21: v.view((n1, 0), (ny, n1)).into_owned(),
            a22: v.view((n1, n1), (ny, ny)).into_owned(),
        }
    }

    /// `(v^11, v^21)` of `T w` for a vector/matrix `w` with n_x rows.
    pub fn split(&self, w: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
        let v = &self.t * w;
        (
            v.rows(0, self.n1).into_owned(),
            v.rows(self.n1, self.ny).into_owned(),
        )
    }
}

/// Where A_j, B_j came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum DominantSource {
    /// `[design.dominant]` given in the model file.
    Given,
    /// The mean of the rules, as (62).
    MeanOfRules,
}

/// The linear dominant model (5) and its blocks `dominant.a11..a22` of `T A_j T^-1` (12).
#[derive(Debug, Clone)]
pub struct DominantModel {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub source: DominantSource,
    pub blocks: Blocks,
}

impl DominantModel {
    pub fn new(model: &TsModel, tr: &Transform) -> Result<DominantModel, DesignError> {
        let (nx, nu) = (model.nx(), model.nu());
        let (a, b, source) = match &model.design.dominant {
            Dominant::Given { a, b } => (a.clone(), b.clone(), DominantSource::Given),
            Dominant::MeanOfRules => {
                let s = model.s() as f64;
                let a = model
                    .rules
                    .iter()
                    .fold(DMatrix::zeros(nx, nx), |acc, r| acc + &r.a)
                    / s;
                let b = model
                    .rules
                    .iter()
                    .fold(DMatrix::zeros(nx, nu), |acc, r| acc + &r.b)
                    / s;
                (a, b, DominantSource::MeanOfRules)
            }
        };
        if a.shape() != (nx, nx) || b.shape() != (nx, nu) {
            return Err(DesignError::Input(format!(
                "design.dominant: A_j is {:?} and B_j is {:?}, expected ({nx}, {nx}) and ({nx}, {nu})",
                a.shape(),
                b.shape()
            )));
        }
        let blocks = tr.blocks(&a);
        Ok(DominantModel {
            a,
            b,
            source,
            blocks,
        })
    }
}
