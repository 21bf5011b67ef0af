//! The model error psi (3) = f(x, u) - sum_i h_i(z) (A_i x + B_i u), maximised over the region
//! grid. y = C x, z and h_i come from the model's [`Schedule`].

use crate::model::PlantSpec;
use crate::region::for_each_point;
use crate::{Schedule, TsModel};

/// A grid point of the region.
#[derive(Debug, Clone, PartialEq)]
pub struct GridPoint {
    /// The state.
    pub x: Vec<f64>,
    /// The input.
    pub u: Vec<f64>,
}

/// max |psi| over the grid of `[region]`, per component and in the Euclidean norm.
#[derive(Debug, Clone, PartialEq)]
pub struct PsiReport {
    /// max over the grid of |psi_k|, k = 0..n_x.
    pub max_abs: Vec<f64>,
    /// Where each component's maximum is attained.
    pub argmax: Vec<GridPoint>,
    /// max over the grid of ||psi||_2.
    pub max_norm: f64,
    /// Where [`PsiReport::max_norm`] is attained.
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
    // A validated model always has a schedule; one that does not fit has no psi either.
    let mut ws = Workspace::new(model)?;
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
    schedule: Schedule,
    y: Vec<f64>,
    vals: Vec<f64>,
}

impl Workspace {
    fn new(m: &TsModel) -> Option<Self> {
        let np = m.plant.as_ref().map_or(0, |p| p.parameters.len());
        Some(Workspace {
            schedule: Schedule::new(m).ok()?,
            y: vec![0.0; m.ny()],
            vals: vec![0.0; m.nx() + m.nu() + np],
        })
    }

    /// (3) at (x, u), with z computed from y = C x; NaN where h(z) is not finite.
    fn psi(&mut self, m: &TsModel, plant: &PlantSpec, x: &[f64], u: &[f64], out: &mut [f64]) {
        self.schedule.output(x, &mut self.y);
        if self.schedule.update(&self.y).is_err() {
            out.fill(f64::NAN);
            return;
        }
        plant.values_into(x, u, &mut self.vals);
        for (k, o) in out.iter_mut().enumerate() {
            let mut ts = 0.0;
            for (rule, h) in m.rules.iter().zip(self.schedule.h()) {
                let ax: f64 = (0..x.len()).map(|j| rule.a[(k, j)] * x[j]).sum();
                let bu: f64 = (0..u.len()).map(|j| rule.b[(k, j)] * u[j]).sum();
                ts += h * (ax + bu);
            }
            *o = plant.f[k].eval(&self.vals) - ts;
        }
    }
}
