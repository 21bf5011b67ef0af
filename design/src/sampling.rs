//! The sampled maxima of the bounds on the region grid (lower estimates of the suprema, used to
//! flag a violated stated bound, never as a certificate). One [`Sampler`] holds every buffer the
//! grid loops need, allocated once: a point costs no allocation but the SVDs of the k2..k5
//! blocks.

use crate::error::DesignError;
use crate::linalg::norm2_view;
use crate::transform::{DominantModel, Transform};
use nalgebra::DMatrix;
use ts_model::expr::Expr;
use ts_model::model::{PlantSpec, Region};
use ts_model::TsModel;

/// Values for an expression's variables, looked up by name (robust to the parser's order).
struct Binder {
    names: Vec<String>,
}

impl Binder {
    fn index(&self, e: &Expr, what: &str) -> Result<Vec<usize>, DesignError> {
        e.variables()
            .iter()
            .map(|v| {
                self.names.iter().position(|n| n == v).ok_or_else(|| {
                    DesignError::Bounds(format!(
                        "{what} \"{}\" uses variable \"{v}\" that is none of {:?}",
                        e.source(),
                        self.names
                    ))
                })
            })
            .collect()
    }

    fn all(&self, es: &[Expr], what: &str) -> Result<Vec<Vec<usize>>, DesignError> {
        es.iter().map(|e| self.index(e, what)).collect()
    }
}

fn eval(e: &Expr, idx: &[usize], env: &[f64], buf: &mut Vec<f64>) -> f64 {
    buf.clear();
    buf.extend(idx.iter().map(|&k| env[k]));
    e.eval(buf)
}

/// Grid of a box: `points` per axis (>= 2 includes both ends), capped so the total stays near
/// `cap`. Point k has coordinate j at `axis[j][(k / per^j) % per]`.
pub(crate) struct Grid {
    axis: Vec<Vec<f64>>,
    per: usize,
    /// Number of points.
    pub total: usize,
}

impl Grid {
    pub(crate) fn new(ranges: &[[f64; 2]], points: usize, cap: usize) -> Grid {
        let d = ranges.len();
        if d == 0 {
            return Grid {
                axis: Vec::new(),
                per: 1,
                total: 1,
            };
        }
        let per = ((cap as f64).powf(1.0 / d as f64).floor() as usize).clamp(2, points.max(2));
        let axis = ranges
            .iter()
            .map(|[lo, hi]| {
                (0..per)
                    .map(|k| lo + (hi - lo) * k as f64 / (per - 1) as f64)
                    .collect()
            })
            .collect();
        Grid {
            axis,
            per,
            total: per.pow(d as u32),
        }
    }

    /// Point `k` into `out` (one entry per axis).
    pub(crate) fn point(&self, mut k: usize, out: &mut [f64]) {
        for (o, axis) in out.iter_mut().zip(&self.axis) {
            *o = axis[k % self.per];
            k /= self.per;
        }
    }
}

/// The grid points' buffers: env (x, u, y, z, parameters), memberships, A_z, B_z and the
/// products of the loops.
pub(crate) struct Sampler<'m> {
    model: &'m TsModel,
    binder: Binder,
    env: Vec<f64>,
    buf: Vec<f64>,
    premise_idx: Vec<Vec<usize>>,
    member_idx: Vec<Vec<usize>>,
    /// Offsets of y, z in env (x at 0, u at n_x).
    oy: usize,
    oz: usize,
    h: Vec<f64>,
    az: DMatrix<f64>,
    bz: DMatrix<f64>,
}

impl<'m> Sampler<'m> {
    pub(crate) fn new(model: &'m TsModel) -> Result<Sampler<'m>, DesignError> {
        let (nx, nu, ny) = (model.nx(), model.nu(), model.ny());
        let params: &[(String, f64)] = model
            .plant
            .as_ref()
            .map_or(&[], |p| p.parameters.as_slice());
        let mut names: Vec<String> = Vec::new();
        names.extend(model.state_names.iter().cloned());
        names.extend(model.input_names.iter().cloned());
        names.extend(model.output_names.iter().cloned());
        names.extend(model.premise_names.iter().cloned());
        names.extend(params.iter().map(|p| p.0.clone()));
        let binder = Binder { names };
        let nz = model.premise_names.len();
        let op = nx + nu + ny + nz;
        let mut env = vec![0.0; op + params.len()];
        for (k, p) in params.iter().enumerate() {
            env[op + k] = p.1;
        }
        let premise_idx = binder.all(&model.premise, "premise")?;
        let member_idx = model
            .rules
            .iter()
            .map(|r| binder.index(&r.membership, "membership"))
            .collect::<Result<_, _>>()?;
        Ok(Sampler {
            model,
            binder,
            env,
            buf: Vec::new(),
            premise_idx,
            member_idx,
            oy: nx + nu,
            oz: nx + nu + ny,
            h: vec![0.0; model.s()],
            az: DMatrix::zeros(nx, nx),
            bz: DMatrix::zeros(nx, nu),
        })
    }

    /// y, z and h(z) for the x (and u) in env; then A_z (and B_z with `with_b`).
    fn schedule(&mut self, with_b: bool) {
        let (m, nx) = (self.model, self.model.nx());
        let env = &mut self.env;
        for r in 0..m.ny() {
            env[self.oy + r] = (0..nx).map(|c| m.c[(r, c)] * env[c]).sum();
        }
        for (k, e) in m.premise.iter().enumerate() {
            env[self.oz + k] = eval(e, &self.premise_idx[k], env, &mut self.buf);
        }
        for ((h, r), idx) in self.h.iter_mut().zip(&m.rules).zip(&self.member_idx) {
            *h = eval(&r.membership, idx, env, &mut self.buf).clamp(0.0, 1.0);
        }
        // Clamped and renormalised, as at run time (docs/certificate.md, section 0).
        let sum: f64 = self.h.iter().sum();
        let n = self.h.len() as f64;
        for h in &mut self.h {
            *h = if sum > 0.0 { *h / sum } else { 1.0 / n };
        }
        self.az.fill(0.0);
        for (hi, r) in self.h.iter().zip(&m.rules) {
            self.az.zip_apply(&r.a, |acc, a| *acc += a * *hi);
        }
        if with_b {
            self.bz.fill(0.0);
            for (hi, r) in self.h.iter().zip(&m.rules) {
                self.bz.zip_apply(&r.b, |acc, b| *acc += b * *hi);
            }
        }
    }

    /// Sampled `max ||block(T (A_z - A_j) T^-1)||` over x (k2..k5); the mismatch depends on
    /// z = z(Cx) only.
    pub(crate) fn k25(
        &mut self,
        tr: &Transform,
        dom: &DominantModel,
        grid: &Grid,
    ) -> Result<[f64; 4], DesignError> {
        let (nx, n1, ny) = (self.model.nx(), tr.n1, tr.ny);
        let mut d = DMatrix::zeros(nx, nx);
        let mut td = DMatrix::zeros(nx, nx);
        let mut v = DMatrix::zeros(nx, nx);
        let mut k25 = [0.0f64; 4];
        let mut last_h: Vec<f64> = Vec::new();
        for p in 0..grid.total {
            grid.point(p, &mut self.env[..nx]);
            self.schedule(false);
            // A_z, so every block's norm, is a function of the memberships: a point with the
            // same memberships, bit for bit, as the last one computed adds nothing to the
            // maxima (when z depends on a later axis than the first, which varies fastest,
            // runs of consecutive points share them).
            let same = self.h.len() == last_h.len()
                && self
                    .h
                    .iter()
                    .zip(&last_h)
                    .all(|(a, b)| a.to_bits() == b.to_bits());
            if same {
                continue;
            }
            last_h.clone_from(&self.h);
            d.copy_from(&self.az);
            d -= &dom.a;
            tr.t.mul_to(&d, &mut td);
            td.mul_to(&tr.t_inv, &mut v);
            let blocks = [
                v.view((0, 0), (n1, n1)),
                v.view((0, n1), (n1, ny)),
                v.view((n1, 0), (ny, n1)),
                v.view((n1, n1), (ny, ny)),
            ];
            for (k, blk) in blocks.into_iter().enumerate() {
                let nv = norm2_view(blk);
                if !nv.is_finite() {
                    return Err(DesignError::Bounds(format!(
                        "memberships are not finite at x = {:?}: h = {:?}",
                        &self.env[..nx],
                        self.h
                    )));
                }
                k25[k] = k25[k].max(nv);
            }
        }
        Ok(k25)
    }

    /// Sampled maxima of k1, k6, k7, k8 over the (x, u) grid of the region.
    pub(crate) fn plant(
        &mut self,
        tr: &Transform,
        plant: &PlantSpec,
        region: &Region,
        cap: usize,
    ) -> Result<(usize, [f64; 4]), DesignError> {
        let m = self.model;
        let (nx, nu, nxi) = (m.nx(), m.nu(), m.r.ncols());
        let f_idx = self.binder.all(&plant.f, "plant f")?;
        let xi_idx = self.binder.all(&plant.xi, "plant xi")?;
        if plant.f.len() != nx || plant.xi.len() != nxi {
            return Err(DesignError::Bounds(format!(
                "plant has {} f and {} xi expressions; the model needs {nx} and {nxi} (columns of R)",
                plant.f.len(),
                plant.xi.len(),
            )));
        }
        let mut ranges = region.x.clone();
        if region.u.is_empty() {
            ranges.extend(std::iter::repeat_n([0.0, 0.0], nu));
        } else {
            ranges.extend(region.u.iter().copied());
        }
        let grid = Grid::new(&ranges, region.points, cap);
        let mut xu = vec![0.0; nx + nu];
        let mut x = DMatrix::zeros(nx, 1);
        let mut u = DMatrix::zeros(nu, 1);
        let mut f = DMatrix::zeros(nx, 1);
        let mut xi = DMatrix::zeros(nxi, 1);
        let (mut azx, mut bzu) = (DMatrix::zeros(nx, 1), DMatrix::zeros(nx, 1));
        let (mut tpsi, mut y) = (DMatrix::zeros(nx, 1), DMatrix::zeros(m.ny(), 1));
        let mut rxi = DMatrix::zeros(nx, 1);
        let (mut k1, mut k6, mut k7, mut k8) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        let tiny = 1e-9;
        for p in 0..grid.total {
            grid.point(p, &mut xu);
            self.env[..nx + nu].copy_from_slice(&xu);
            self.schedule(true);
            x.copy_from_slice(&xu[..nx]);
            u.copy_from_slice(&xu[nx..]);
            for ((o, e), i) in f.iter_mut().zip(&plant.f).zip(&f_idx) {
                *o = eval(e, i, &self.env, &mut self.buf);
            }
            for ((o, e), i) in xi.iter_mut().zip(&plant.xi).zip(&xi_idx) {
                *o = eval(e, i, &self.env, &mut self.buf);
            }
            // psi of (3), in f: f - A_z x - B_z u.
            self.az.mul_to(&x, &mut azx);
            self.bz.mul_to(&u, &mut bzu);
            f -= &azx;
            f -= &bzu;
            let psi = &f;
            if !psi.iter().chain(xi.iter()).all(|v| v.is_finite()) {
                return Err(DesignError::Bounds(format!(
                    "plant f or xi is not finite at (x, u) = {xu:?}"
                )));
            }
            tr.t.mul_to(psi, &mut tpsi);
            k6 = k6.max(tpsi.rows(0, tr.n1).norm());
            k7 = k7.max(tpsi.rows(tr.n1, tr.ny).norm());
            m.c.mul_to(&x, &mut y);
            if y.norm() > tiny {
                k1 = k1.max(xi.norm() / y.norm());
            }
            if x.norm() > tiny {
                m.r.mul_to(&xi, &mut rxi);
                rxi += psi;
                k8 = k8.max(rxi.norm() / x.norm());
            }
        }
        Ok((grid.total, [k1, k6, k7, k8]))
    }
}

#[cfg(test)]
mod tests {
    use super::{Grid, Sampler};
    use crate::transform::{DominantModel, Transform};
    use ts_model::synthetic::{model, Memberships};

    /// k2..k5 over a grid whose consecutive points share their memberships (z = x_4, the
    /// last axis) equal, to the bit, the maxima of the grid's points taken one at a time.
    #[test]
    fn k25_skips_only_points_that_repeat_the_memberships() {
        let m = model(4, 1, 3, 5, Memberships::Sinusoidal);
        let tr = Transform::new(&m.c, &m.r).unwrap();
        let dom = DominantModel::new(&m, &tr).unwrap();
        let ranges = m.region.as_ref().unwrap().x.clone();
        let grid = Grid::new(&ranges, 5, 10_000);
        assert_eq!(grid.total, 625);
        let mut sampler = Sampler::new(&m).unwrap();
        let all = sampler.k25(&tr, &dom, &grid).unwrap();
        let mut one_by_one = [0.0f64; 4];
        let mut x = vec![0.0; 4];
        for p in 0..grid.total {
            grid.point(p, &mut x);
            let point: Vec<[f64; 2]> = x.iter().map(|&v| [v, v]).collect();
            let k = sampler.k25(&tr, &dom, &Grid::new(&point, 2, 16)).unwrap();
            for (acc, v) in one_by_one.iter_mut().zip(k) {
                *acc = acc.max(v);
            }
        }
        assert!(all.iter().all(|v| *v > 0.0), "{all:?}");
        assert_eq!(all.map(f64::to_bits), one_by_one.map(f64::to_bits));
    }
}
