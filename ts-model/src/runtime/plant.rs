//! The nonlinear plant (1): x' = f(x, u) + R xi(x, u), y = C x, integrated by classic RK4.
//!
//! Accuracy: RK4 with fixed sub-steps dt is 4th order; the global error over a fixed horizon
//! is ~ C dt^4 (halving dt divides it by 15-16, tests/runtime/plant.rs). The default dt = 5e-4
//! (two sub-steps per 1 ms communication step) against a dt = 1e-5 reference
//! (`default_dt_meets_the_fine_reference`): the open loop over 0.5 s within 1.5e-10 relative,
//! the Fig. 1 closed loop within 3e-13; dt = 1e-4 costs 5x more for 1.6e-14, dt = 1e-3 leaves
//! 2.4e-9 on the open loop.
//! u is held over a step (zero-order hold), so the right-hand side is smooth within a step.

use super::linalg::{mat_vec_add, norm};
use super::{check_finite, check_len, substep_count, StepError};
use crate::expr::{Expr, Program};
use crate::TsModel;

/// Default RK4 sub-step (issue 13: 5x cheaper than 1e-4, accuracy in the module docs).
pub const DEFAULT_DT: f64 = 5e-4;

/// A plant that cannot be built or a parameter that cannot be set.
#[allow(missing_docs)] // The variants' fields are named by their messages.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlantError {
    #[error("model {0} has no [plant] section")]
    NoPlant(String),
    #[error("model {model}: {what}")]
    Shape { model: String, what: String },
    #[error("unknown plant parameter {name:?} (parameters: {known})")]
    UnknownParameter { name: String, known: String },
    #[error("plant parameter {name} = {value} is not finite")]
    NonFiniteParameter { name: String, value: f64 },
    #[error("RK4 sub-step dt = {0} must be finite and > 0")]
    BadDt(f64),
}

/// Plant (1) of a [`TsModel`], with preallocated RK4 stages.
#[derive(Debug, Clone)]
pub struct PlantIntegrator {
    nx: usize,
    nu: usize,
    ny: usize,
    rhs: Rhs,
    /// C (n_y x n_x), row-major.
    c: Vec<f64>,
    param_names: Vec<String>,
    x0: Vec<f64>,
    dt: f64,
    /// A step whose state reaches this norm is refused as diverging. Infinite by default: a
    /// plant (often open-loop unstable) integrates as long as its state is finite, and only a
    /// non-finite state is refused; set a finite limit to stop growth earlier.
    pub max_norm: f64,
    work: Rk4Work,
}

/// The RK4 stages k1..k4, the stage point and the running state, allocated once per plant.
#[derive(Debug, Clone)]
struct Rk4Work {
    k: [Vec<f64>; 4],
    xt: Vec<f64>,
    xw: Vec<f64>,
}

impl Rk4Work {
    fn new(nx: usize) -> Rk4Work {
        Rk4Work {
            k: std::array::from_fn(|_| vec![0.0; nx]),
            xt: vec![0.0; nx],
            xw: vec![0.0; nx],
        }
    }
}

/// The right-hand side of (1), separate from the RK4 stages so both can be borrowed at once.
#[derive(Debug, Clone)]
struct Rhs {
    /// f (n_x expressions) then xi (n_xi), one program over the variables in the model file's
    /// order (states, inputs, parameters): a subexpression shared by several formulas, such as
    /// (59)'s sin(x2), is computed once per evaluation.
    program: Program,
    /// R (n_x x n_xi), row-major.
    r: Vec<f64>,
    xiv: Vec<f64>,
}

impl Rhs {
    /// dx = f(x, u) + R xi(x, u); the program's variables already hold u and the parameters.
    fn eval(&mut self, x: &[f64], dx: &mut [f64]) {
        let nx = x.len();
        self.program.vars_mut()[..nx].copy_from_slice(x);
        self.program.run();
        for (i, d) in dx.iter_mut().enumerate() {
            *d = self.program.value(i);
        }
        for (j, v) in self.xiv.iter_mut().enumerate() {
            *v = self.program.value(nx + j);
        }
        mat_vec_add(&self.r, nx, self.xiv.len(), &self.xiv, dx);
    }
}

impl PlantIntegrator {
    /// The plant of `model` with its default parameters and [`DEFAULT_DT`].
    pub fn new(model: &TsModel) -> Result<PlantIntegrator, PlantError> {
        let p = model
            .plant
            .as_ref()
            .ok_or_else(|| PlantError::NoPlant(model.name.clone()))?;
        let (nx, nu, ny) = (model.nx(), model.nu(), model.ny());
        let shape = |what: String| PlantError::Shape {
            model: model.name.clone(),
            what,
        };
        if p.f.len() != nx {
            return Err(shape(format!(
                "plant.f has {} expressions for {nx} states",
                p.f.len()
            )));
        }
        if model.r.nrows() != nx || model.r.ncols() != p.xi.len() {
            return Err(shape(format!(
                "R is {} x {} but the plant has {nx} states and {} xi expressions",
                model.r.nrows(),
                model.r.ncols(),
                p.xi.len()
            )));
        }
        if p.x0.len() != nx {
            return Err(shape(format!(
                "plant.x0 has {} values for {nx} states",
                p.x0.len()
            )));
        }
        let nxi = p.xi.len();
        // Re-compiled against our own variable layout, so the runtime does not depend on the
        // order the model file's parser chose.
        let names: Vec<&str> = model
            .state_names
            .iter()
            .chain(&model.input_names)
            .chain(p.parameters.iter().map(|(n, _)| n))
            .map(String::as_str)
            .collect();
        let compile = |what: &str, i: usize, e: &Expr| {
            Expr::parse(e.source(), &names)
                .map_err(|err| shape(format!("plant.{what}[{i}]: {err}")))
        };
        let exprs =
            p.f.iter()
                .enumerate()
                .map(|(i, e)| compile("f", i, e))
                .chain(p.xi.iter().enumerate().map(|(i, e)| compile("xi", i, e)))
                .collect::<Result<Vec<_>, _>>()?;
        // Every expression was compiled against `names`, so they fit one program.
        let mut program =
            Program::new(&exprs).map_err(|err| shape(format!("plant expressions: {err}")))?;
        program.vars_mut()[..nx + nu].fill(0.0);
        for (v, (_, value)) in program.vars_mut()[nx + nu..].iter_mut().zip(&p.parameters) {
            *v = *value;
        }
        let r = (0..nx)
            .flat_map(|i| (0..nxi).map(move |j| (i, j)))
            .map(|ij| model.r[ij])
            .collect();
        let c = (0..ny)
            .flat_map(|i| (0..nx).map(move |j| (i, j)))
            .map(|ij| model.c[ij])
            .collect();
        Ok(PlantIntegrator {
            nx,
            nu,
            ny,
            rhs: Rhs {
                program,
                r,
                xiv: vec![0.0; nxi],
            },
            c,
            param_names: p.parameters.iter().map(|(n, _)| n.clone()).collect(),
            x0: p.x0.clone(),
            dt: DEFAULT_DT,
            max_norm: f64::INFINITY,
            work: Rk4Work::new(nx),
        })
    }

    /// n_x.
    pub fn nx(&self) -> usize {
        self.nx
    }
    /// n_u.
    pub fn nu(&self) -> usize {
        self.nu
    }
    /// n_y.
    pub fn ny(&self) -> usize {
        self.ny
    }

    /// The initial state of the model file.
    pub fn x0(&self) -> &[f64] {
        &self.x0
    }

    /// Names of the plant parameters, in the model file's order.
    pub fn parameter_names(&self) -> &[String] {
        &self.param_names
    }

    /// Current parameter values, in the order of [`PlantIntegrator::parameter_names`].
    pub fn parameters(&self) -> &[f64] {
        &self.rhs.program.vars()[self.nx + self.nu..]
    }

    /// The current value of the parameter `name`.
    pub fn parameter(&self, name: &str) -> Option<f64> {
        self.param_names
            .iter()
            .position(|n| n == name)
            .map(|i| self.parameters()[i])
    }

    /// Set a parameter by name (finite values only).
    pub fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), PlantError> {
        let i = self
            .param_names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| PlantError::UnknownParameter {
                name: name.to_string(),
                known: self.param_names.join(", "),
            })?;
        self.set_parameter_index(i, value)
    }

    /// Allocation-free on success (for an FMU's fmi2SetReal).
    pub fn set_parameter_index(&mut self, i: usize, value: f64) -> Result<(), PlantError> {
        let Some(name) = self.param_names.get(i) else {
            return Err(PlantError::UnknownParameter {
                name: format!("#{i}"),
                known: self.param_names.join(", "),
            });
        };
        if !value.is_finite() {
            return Err(PlantError::NonFiniteParameter {
                name: name.clone(),
                value,
            });
        }
        let off = self.nx + self.nu;
        self.rhs.program.vars_mut()[off + i] = value;
        Ok(())
    }

    /// The RK4 sub-step.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Set the RK4 sub-step (finite, > 0).
    pub fn set_dt(&mut self, dt: f64) -> Result<(), PlantError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(PlantError::BadDt(dt));
        }
        self.dt = dt;
        Ok(())
    }

    /// y = C x.
    pub fn output(&self, x: &[f64], y: &mut [f64]) -> Result<(), StepError> {
        check_len("x", x, self.nx)?;
        check_len("y", y, self.ny)?;
        y.fill(0.0);
        mat_vec_add(&self.c, self.ny, self.nx, x, y);
        Ok(())
    }

    /// The right-hand side of (1) at (x, u), e.g. for the FMU's derivative outputs.
    pub fn derivative(&mut self, x: &[f64], u: &[f64], dx: &mut [f64]) -> Result<(), StepError> {
        check_len("x", x, self.nx)?;
        check_len("u", u, self.nu)?;
        check_len("dx", dx, self.nx)?;
        check_finite("x", x)?;
        check_finite("u", u)?;
        self.rhs.program.vars_mut()[self.nx..self.nx + self.nu].copy_from_slice(u);
        let k1 = &mut self.work.k[0];
        self.rhs.eval(x, k1);
        check_finite("dx (plant right-hand side)", k1)?;
        dx.copy_from_slice(k1);
        Ok(())
    }

    /// Integrate (1) over `h` with `u` held, by ceil(h/dt) RK4 sub-steps of equal length.
    /// On error `x` keeps its value.
    pub fn step(&mut self, x: &mut [f64], u: &[f64], h: f64) -> Result<(), StepError> {
        check_len("x", x, self.nx)?;
        check_len("u", u, self.nu)?;
        if !(h.is_finite() && h >= 0.0) {
            return Err(StepError::BadStep(h));
        }
        check_finite("x", x)?;
        check_finite("u", u)?;
        if h == 0.0 {
            return Ok(());
        }
        let n = substep_count(h, self.dt)?;
        let nx = self.nx;
        self.rhs.program.vars_mut()[nx..nx + self.nu].copy_from_slice(u);
        let Rk4Work {
            k: [k1, k2, k3, k4],
            xt,
            xw,
        } = &mut self.work;
        xw.copy_from_slice(x);
        let dt = h / n as f64;
        for _ in 0..n {
            self.rhs.eval(xw, k1);
            for i in 0..nx {
                xt[i] = xw[i] + 0.5 * dt * k1[i];
            }
            self.rhs.eval(xt, k2);
            for i in 0..nx {
                xt[i] = xw[i] + 0.5 * dt * k2[i];
            }
            self.rhs.eval(xt, k3);
            for i in 0..nx {
                xt[i] = xw[i] + dt * k3[i];
            }
            self.rhs.eval(xt, k4);
            for i in 0..nx {
                xw[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            // Stop once non-finite: the remaining sub-steps cannot recover.
            if !xw.iter().all(|v| v.is_finite()) {
                break;
            }
        }
        check_finite("x (after the step)", xw)?;
        let nrm = norm(xw);
        if nrm > self.max_norm {
            return Err(StepError::Diverged {
                quantity: "x",
                norm: nrm,
                limit: self.max_norm,
            });
        }
        x.copy_from_slice(xw);
        Ok(())
    }
}
