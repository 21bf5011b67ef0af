//! The model error psi (3) = f(x, u) - sum_i h_i(z) (A_i x + B_i u), maximised over the region
//! grid, and the evaluation helpers it needs (y = C x, z, h_i, plant variables).

use crate::model::Plant;
use crate::TsModel;

/// A grid point of the region.
#[derive(Debug, Clone, PartialEq)]
pub struct GridPoint {
    pub x: Vec<f64>,
    pub u: Vec<f64>,
}

/// max |psi| over the grid of `[region]`, per component and in the Euclidean norm.
#[derive(Debug, Clone, PartialEq)]
pub struct PsiReport {
    /// max over the grid of |psi_k|, k = 0..n_x.
    pub max_abs: Vec<f64>,
    /// Where each component's maximum is attained.
    pub argmax: Vec<GridPoint>,
    /// max over the grid of ||psi||_2 and where.
    pub max_norm: f64,
    pub argmax_norm: GridPoint,
    /// Grid points evaluated (points^(n_x + n_u)).
    pub samples: usize,
}

/// psi (3) on the region grid; None without `[plant]` or `[region]`.
///
/// A NaN anywhere (e.g. sqrt of a negative state) makes the maximum NaN at that point: the
/// TS model does not describe the plant there.
pub fn max_psi(model: &TsModel) -> Option<PsiReport> {
    let plant = model.plant.as_ref()?;
    let region = model.region.as_ref()?;
    let (nx, nu) = (model.nx(), model.nu());
    let axes: Vec<[f64; 2]> = region.x.iter().chain(&region.u).copied().collect();
    let mut ws = Workspace::new(model);
    let mut psi = vec![0.0; nx];
    let origin = GridPoint {
        x: vec![0.0; nx],
        u: vec![0.0; nu],
    };
    let mut rep = PsiReport {
        max_abs: vec![0.0; nx],
        argmax: vec![origin.clone(); nx],
        max_norm: 0.0,
        argmax_norm: origin,
        samples: 0,
    };
    let point = |p: &[f64]| GridPoint {
        x: p[..nx].to_vec(),
        u: p[nx..].to_vec(),
    };
    for_each_point(&axes, region.points, |p| {
        let (x, u) = p.split_at(nx);
        ws.psi(model, plant, x, u, &mut psi);
        rep.samples += 1;
        for (k, v) in psi.iter().enumerate() {
            if exceeds(v.abs(), rep.max_abs[k]) {
                rep.max_abs[k] = v.abs();
                rep.argmax[k] = point(p);
            }
        }
        let norm = psi.iter().map(|v| v * v).sum::<f64>().sqrt();
        if exceeds(norm, rep.max_norm) {
            rep.max_norm = norm;
            rep.argmax_norm = point(p);
        }
    });
    Some(rep)
}

/// A new maximum; a NaN counts as one (and stays), so that it is reported, not skipped.
fn exceeds(v: f64, max: f64) -> bool {
    !max.is_nan() && (v.is_nan() || v > max)
}

/// Scratch buffers for one psi evaluation.
struct Workspace {
    y: Vec<f64>,
    z: Vec<f64>,
    h: Vec<f64>,
    vals: Vec<f64>,
}

impl Workspace {
    fn new(m: &TsModel) -> Self {
        let np = m.plant.as_ref().map_or(0, |p| p.parameters.len());
        Workspace {
            y: vec![0.0; m.ny()],
            z: vec![0.0; m.premise.len()],
            h: vec![0.0; m.s()],
            vals: vec![0.0; m.nx() + m.nu() + np],
        }
    }

    /// (3) at (x, u), with z computed from y = C x.
    fn psi(&mut self, m: &TsModel, plant: &Plant, x: &[f64], u: &[f64], out: &mut [f64]) {
        m.output_into(x, &mut self.y);
        m.premise_into(&self.y, &mut self.z);
        m.weights_into(&self.z, &mut self.h);
        plant.values_into(x, u, &mut self.vals);
        for (k, o) in out.iter_mut().enumerate() {
            let mut ts = 0.0;
            for (rule, h) in m.rules.iter().zip(&self.h) {
                let ax: f64 = (0..x.len()).map(|j| rule.a[(k, j)] * x[j]).sum();
                let bu: f64 = (0..u.len()).map(|j| rule.b[(k, j)] * u[j]).sum();
                ts += h * (ax + bu);
            }
            *o = plant.f[k].eval(&self.vals) - ts;
        }
    }
}

impl TsModel {
    /// y = C x (1).
    pub fn output_into(&self, x: &[f64], y: &mut [f64]) {
        for (i, yi) in y.iter_mut().enumerate() {
            *yi = (0..x.len()).map(|j| self.c[(i, j)] * x[j]).sum();
        }
    }

    /// Premise variables z from the measured outputs y.
    pub fn premise_into(&self, y: &[f64], z: &mut [f64]) {
        for (zk, e) in z.iter_mut().zip(&self.premise) {
            *zk = e.eval(y);
        }
    }

    /// The weights h_i(z) the runtime uses: the raw memberships made convex by
    /// [`crate::model::normalize_memberships`]. A non-finite raw membership makes every weight
    /// NaN (so that whatever is computed from them is NaN and reported, not a number).
    pub fn weights_into(&self, z: &[f64], h: &mut [f64]) {
        self.memberships_into(z, h);
        if crate::model::normalize_memberships(h).is_err() {
            h.fill(f64::NAN);
        }
    }

    /// Raw memberships h_i(z) of (2), as the model file defines them (what the file checks test;
    /// the runtime uses [`TsModel::weights_into`]).
    pub fn memberships_into(&self, z: &[f64], h: &mut [f64]) {
        for (hi, rule) in h.iter_mut().zip(&self.rules) {
            *hi = rule.membership.eval(z);
        }
    }

    /// Names bound to the plant's f and xi expressions, in order: states, inputs, parameters.
    pub fn plant_variables(&self) -> Vec<&str> {
        let params = self
            .plant
            .iter()
            .flat_map(|p| p.parameters.iter().map(|(n, _)| n.as_str()));
        self.state_names
            .iter()
            .chain(&self.input_names)
            .map(String::as_str)
            .chain(params)
            .collect()
    }
}

impl Plant {
    /// Length of the value vector of f and xi: n_x + n_u + parameters.
    pub fn n_values(&self, nu: usize) -> usize {
        self.x0.len() + nu + self.parameters.len()
    }

    /// Fill `vals` = [x, u, parameters] (length [`Plant::n_values`]) for f and xi.
    pub fn values_into(&self, x: &[f64], u: &[f64], vals: &mut [f64]) {
        let params = self.parameters.iter().map(|(_, v)| *v);
        for (slot, v) in vals
            .iter_mut()
            .zip(x.iter().chain(u).copied().chain(params))
        {
            *slot = v;
        }
    }
}

/// Call `f` on every point of the grid with `points` values per axis over `axes` ([lo, hi] each),
/// endpoints included. A degenerate axis (lo = hi) contributes one value. Odometer order, no
/// allocation per point.
pub fn for_each_point(axes: &[[f64; 2]], points: usize, mut f: impl FnMut(&[f64])) {
    let points = points.max(2);
    let n_on = |a: &[f64; 2]| if a[0] == a[1] { 1 } else { points };
    let value = |a: &[f64; 2], i: usize, n: usize| {
        if n == 1 {
            a[0]
        } else {
            a[0] + (a[1] - a[0]) * i as f64 / (n - 1) as f64
        }
    };
    let mut idx = vec![0usize; axes.len()];
    let mut p: Vec<f64> = axes.iter().map(|a| a[0]).collect();
    loop {
        f(&p);
        // Advance the odometer; done when every digit wrapped.
        let mut k = 0;
        loop {
            if k == axes.len() {
                return;
            }
            let n = n_on(&axes[k]);
            idx[k] += 1;
            if idx[k] < n {
                p[k] = value(&axes[k], idx[k], n);
                break;
            }
            idx[k] = 0;
            p[k] = axes[k][0];
            k += 1;
        }
    }
}
