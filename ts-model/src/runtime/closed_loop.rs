//! The closed loop of the paper, simulated monolithically as a co-simulation master would:
//! at each communication point t_k read y_k = C x(t_k), compute u_k = -K_z(y_k) x_hat(t_k) (34),
//! then step the plant (1) and the observer (31) over [t_k, t_k + h] with u_k, y_k held.

use super::{Injection, ObserverController, ParamError, PlantError, PlantIntegrator, StepError};
/// Moved to [`crate::design_file`]; re-exported for the callers in other crates.
pub use crate::design_file::published_gains;
use crate::design_file::ControllerGains;
use crate::TsModel;

/// Options of [`simulate`]; `Default` is the paper's Fig. 1 run with a 1 ms communication step.
#[derive(Debug, Clone, PartialEq)]
pub struct MonolithicOptions {
    /// Communication step (zero-order hold of u and y).
    pub h: f64,
    /// End time.
    pub t_end: f64,
    /// Plant initial state; `None`: the model file's plant x0.
    pub x0: Option<Vec<f64>>,
    /// Observer initial state; `None`: zeros.
    pub x_hat0: Option<Vec<f64>>,
    /// Discretisation of the injection.
    pub injection: Injection,
    /// Internal step of the observer.
    pub observer_dt: f64,
    /// Boundary-layer width of the injection (used by [`Injection::BoundaryLayer`]).
    pub eps: f64,
    /// RK4 sub-step of the plant.
    pub plant_dt: f64,
    /// Plant parameters to override, by name (e.g. `("c", -0.5)` for xi = -0.5 x2).
    pub parameters: Vec<(String, f64)>,
}

impl Default for MonolithicOptions {
    fn default() -> Self {
        MonolithicOptions {
            h: 1e-3,
            t_end: 10.0,
            x0: None,
            x_hat0: None,
            injection: Injection::default(),
            observer_dt: super::observer::DEFAULT_DT,
            eps: super::observer::DEFAULT_EPS,
            plant_dt: super::plant::DEFAULT_DT,
            parameters: Vec::new(),
        }
    }
}

/// Sampled trajectories; row k of `x`, `x_hat` is the state at `t[k]`, row k of `u` the input
/// held over [t[k], t[k+1]) (the last row: the input computed at t_end).
#[derive(Debug, Clone, PartialEq)]
pub struct MonolithicRun {
    /// n_x.
    pub nx: usize,
    /// n_u.
    pub nu: usize,
    /// Sample times.
    pub t: Vec<f64>,
    /// Plant states, row-major (one row of n_x per sample).
    pub x: Vec<f64>,
    /// Observer estimates, row-major.
    pub x_hat: Vec<f64>,
    /// Inputs, row-major (one row of n_u per sample).
    pub u: Vec<f64>,
}

impl MonolithicRun {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// No samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
    /// x at sample k.
    pub fn x_at(&self, k: usize) -> &[f64] {
        &self.x[k * self.nx..(k + 1) * self.nx]
    }
    /// x_hat at sample k.
    pub fn x_hat_at(&self, k: usize) -> &[f64] {
        &self.x_hat[k * self.nx..(k + 1) * self.nx]
    }
    /// u at sample k.
    pub fn u_at(&self, k: usize) -> &[f64] {
        &self.u[k * self.nu..(k + 1) * self.nu]
    }

    /// CSV with header `t,<states>,<states>_hat,<inputs>`.
    pub fn to_csv(&self, state_names: &[String], input_names: &[String]) -> String {
        let mut out = String::from("t");
        for n in state_names {
            out += &format!(",{n}");
        }
        for n in state_names {
            out += &format!(",{n}_hat");
        }
        for n in input_names {
            out += &format!(",{n}");
        }
        out.push('\n');
        for k in 0..self.len() {
            out += &format!("{:.17e}", self.t[k]);
            for v in self
                .x_at(k)
                .iter()
                .chain(self.x_hat_at(k))
                .chain(self.u_at(k))
            {
                out += &format!(",{v:.17e}");
            }
            out.push('\n');
        }
        out
    }
}

/// Why [`simulate`] stopped.
#[allow(missing_docs)] // The variants' fields are named by their messages.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error(transparent)]
    Plant(#[from] PlantError),
    #[error(transparent)]
    Params(#[from] ParamError),
    #[error("{what} at t = {t}: {source}")]
    Step {
        t: f64,
        what: &'static str,
        source: StepError,
    },
    #[error("simulation options: {0}")]
    Options(String),
}

/// Run the closed loop (1) + (31) + (34) from t = 0 to `opts.t_end`.
pub fn simulate(
    model: &TsModel,
    gains: &ControllerGains,
    opts: &MonolithicOptions,
) -> Result<MonolithicRun, SimError> {
    if !(opts.h.is_finite() && opts.h > 0.0 && opts.t_end.is_finite() && opts.t_end >= 0.0) {
        return Err(SimError::Options(format!(
            "need h > 0 and t_end >= 0, got h = {}, t_end = {}",
            opts.h, opts.t_end
        )));
    }
    let mut plant = PlantIntegrator::new(model)?;
    plant.set_dt(opts.plant_dt)?;
    for (name, value) in &opts.parameters {
        plant.set_parameter(name, *value)?;
    }
    let mut oc = ObserverController::new(model, gains)?;
    oc.params.injection = opts.injection;
    oc.params.dt = opts.observer_dt;
    oc.params.eps = opts.eps;
    oc.prepare()?;

    let (nx, nu, ny) = (model.nx(), model.nu(), model.ny());
    let mut x = opts.x0.clone().unwrap_or_else(|| plant.x0().to_vec());
    let mut x_hat = opts.x_hat0.clone().unwrap_or_else(|| vec![0.0; nx]);
    if x.len() != nx || x_hat.len() != nx {
        return Err(SimError::Options(format!(
            "x0 has {} and x_hat0 {} values, the model has {nx} states",
            x.len(),
            x_hat.len()
        )));
    }
    let steps = super::substeps(opts.t_end, opts.h);
    let steps = if opts.t_end == 0.0 { 0 } else { steps };
    let mut tr = MonolithicRun {
        nx,
        nu,
        t: Vec::with_capacity(steps + 1),
        x: Vec::with_capacity((steps + 1) * nx),
        x_hat: Vec::with_capacity((steps + 1) * nx),
        u: Vec::with_capacity((steps + 1) * nu),
    };
    let mut y = vec![0.0; ny];
    let mut u = vec![0.0; nu];
    for k in 0..=steps {
        // t_k = k h without accumulating rounding; the last interval ends exactly at t_end.
        let t = (k as f64 * opts.h).min(opts.t_end);
        let at = |what, source| SimError::Step { t, what, source };
        plant
            .output(&x, &mut y)
            .map_err(|e| at("plant output", e))?;
        oc.control(&y, &x_hat, &mut u)
            .map_err(|e| at("controller (34)", e))?;
        tr.t.push(t);
        tr.x.extend_from_slice(&x);
        tr.x_hat.extend_from_slice(&x_hat);
        tr.u.extend_from_slice(&u);
        if k == steps {
            break;
        }
        let h = ((k + 1) as f64 * opts.h).min(opts.t_end) - t;
        plant.step(&mut x, &u, h).map_err(|e| at("plant (1)", e))?;
        oc.step(&mut x_hat, &y, &u, h)
            .map_err(|e| at("observer (31)", e))?;
    }
    Ok(tr)
}
