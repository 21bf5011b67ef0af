//! The Fig. 1 closed loop (paper Section IV: x(0) = [1, 0.5], x_hat(0) = 0, published gains
//! (63)-(64), alpha = 16, xi = 0.5 x2, 10 s at h = 1 ms) recorded once by the runtime, then
//! replayed through each peer: the controller gets the recorded y_k at t_k, so every
//! implementation does the same work (the same reaching and sliding phases of the injection).
//!
//! Per communication step each controller computes its outputs at t_k, u_k = -K_z(y_k) x_hat_k
//! (34) and e_y = y_k - C x_hat_k, then integrates the observer (31) over [t_k, t_k + h] with
//! y_k, u_k held: the order of ts_model::runtime::closed_loop.

use crate::cref::RefOc;
use ts_model::design_file::ControllerGains;
use ts_model::runtime::closed_loop::{published_gains, simulate, MonolithicOptions};
use ts_model::runtime::{Injection, ObserverController, PlantIntegrator};
use ts_model::TsModel;

/// The recorded loop.
#[derive(Debug, Clone)]
pub struct Fig1 {
    pub model: TsModel,
    pub gains: ControllerGains,
    pub h: f64,
    /// y_k (n_y each) for k = 0..steps.
    pub ys: Vec<f64>,
    /// u_k (n_u each), for replaying the plant.
    pub us: Vec<f64>,
    /// t_k and h_k = t_{k+1} - t_k of the recorded grid: the plant (1) is open-loop unstable
    /// (growth ~e^{6t}), so its replay must use the very same step sizes to stay on the run.
    pub ts: Vec<f64>,
    pub hs: Vec<f64>,
    /// x(t_k) (n_x each), for timing plant steps with other settings from the recorded states.
    pub xs: Vec<f64>,
    pub x0: Vec<f64>,
    pub x_hat0: Vec<f64>,
}

impl Fig1 {
    /// Records the loop with the runtime's default observer (implicit injection, dt = 1e-4).
    pub fn record() -> Fig1 {
        let model = TsModel::paper();
        let gains = published_gains(&model).expect("paper.toml publishes (63)-(64)");
        let opts = MonolithicOptions::default();
        let tr = simulate(&model, &gains, &opts).expect("the Fig. 1 loop runs");
        let (ny, nu) = (model.ny(), model.nu());
        let steps = tr.len() - 1;
        let mut ys = Vec::with_capacity(steps * ny);
        let mut us = Vec::with_capacity(steps * nu);
        for k in 0..steps {
            let x = tr.x_at(k);
            for j in 0..ny {
                ys.push((0..model.nx()).map(|i| model.c[(j, i)] * x[i]).sum());
            }
            us.extend_from_slice(tr.u_at(k));
        }
        let ts = tr.t[..steps].to_vec();
        let xs = tr.x[..steps * model.nx()].to_vec();
        let hs = (0..steps).map(|k| tr.t[k + 1] - tr.t[k]).collect();
        Fig1 {
            x0: tr.x_at(0).to_vec(),
            x_hat0: tr.x_hat_at(0).to_vec(),
            model,
            gains,
            h: opts.h,
            ys,
            us,
            ts,
            hs,
            xs,
        }
    }

    pub fn steps(&self) -> usize {
        self.ys.len() / self.model.ny()
    }

    pub fn y(&self, k: usize) -> &[f64] {
        let ny = self.model.ny();
        &self.ys[k * ny..(k + 1) * ny]
    }

    pub fn u(&self, k: usize) -> &[f64] {
        let nu = self.model.nu();
        &self.us[k * nu..(k + 1) * nu]
    }

    /// The runtime's observer-controller with the given discretisation.
    pub fn runtime(&self, injection: Injection, dt: f64, eps: f64) -> ObserverController {
        let mut oc = ObserverController::new(&self.model, &self.gains).expect("published gains");
        oc.params.injection = injection;
        oc.params.dt = dt;
        oc.params.eps = eps;
        oc.prepare().expect("valid options");
        oc
    }

    pub fn c_ref(&self, injection: Injection, dt: f64, eps: f64) -> RefOc {
        RefOc::new(&self.model, &self.gains, injection, dt, eps).expect("paper model fits")
    }
}

/// Replays through the runtime; `seen(k, x_hat_{k+1}, u_k)` observes each step.
/// Returns sum of u_k, so the work cannot be optimised away.
pub fn runtime(
    fig: &Fig1,
    oc: &mut ObserverController,
    mut seen: impl FnMut(usize, &[f64], &[f64]),
) -> f64 {
    let (nx, nu, ny) = (oc.nx(), oc.nu(), oc.ny());
    let mut x_hat = fig.x_hat0.clone();
    let mut u = vec![0.0; nu];
    let mut e = vec![0.0; ny];
    let c: Vec<f64> = (0..ny)
        .flat_map(|j| (0..nx).map(move |i| (j, i)))
        .map(|ji| fig.model.c[ji])
        .collect();
    let mut acc = 0.0;
    for k in 0..fig.steps() {
        let y = fig.y(k);
        oc.control(y, &x_hat, &mut u).expect("finite");
        for (j, ej) in e.iter_mut().enumerate() {
            *ej = y[j] - (0..nx).map(|i| c[j * nx + i] * x_hat[i]).sum::<f64>();
        }
        oc.step(&mut x_hat, y, &u, fig.h).expect("finite");
        seen(k, &x_hat, &u);
        acc += u[0] + e[0];
    }
    acc
}

/// Replays through the C reference (same contract as [`runtime`]).
pub fn c_ref(fig: &Fig1, rc: &RefOc, mut seen: impl FnMut(usize, &[f64], &[f64])) -> f64 {
    let mut x_hat = fig.x_hat0.clone();
    let mut u = vec![0.0; fig.model.nu()];
    let mut e = [0.0];
    let mut acc = 0.0;
    for k in 0..fig.steps() {
        rc.comm_step(&mut x_hat, fig.y(k), fig.h, &mut u, &mut e);
        seen(k, &x_hat, &u);
        acc += u[0] + e[0];
    }
    acc
}

/// Replays the plant (1) with the recorded u_k; returns the final x1 + x2.
pub fn plant(fig: &Fig1, p: &mut PlantIntegrator) -> f64 {
    let mut x = fig.x0.clone();
    for k in 0..fig.steps() {
        p.step(&mut x, fig.u(k), fig.hs[k]).expect("finite");
    }
    x.iter().sum()
}

/// Steps the plant from each recorded x_k with u_k (so another sub-step size cannot drift off
/// the unstable open-loop trajectory); returns the sum of the end states.
pub fn plant_from_recorded(fig: &Fig1, p: &mut PlantIntegrator) -> f64 {
    let nx = fig.model.nx();
    let mut x = vec![0.0; nx];
    let mut acc = 0.0;
    for k in 0..fig.steps() {
        x.copy_from_slice(&fig.xs[k * nx..(k + 1) * nx]);
        p.step(&mut x, fig.u(k), fig.hs[k]).expect("finite");
        acc += x[0];
    }
    acc
}

/// max_i |a_i - b_i| of two replays' values; infinite when their lengths differ (then they did
/// not do the same work).
pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    if a.len() != b.len() {
        return f64::INFINITY;
    }
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}
