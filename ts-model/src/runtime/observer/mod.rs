//! Sliding mode observer (31) with the injection N of (19), and the fuzzy controller (34).
//!
//! (31): x_hat' = A_z x_hat + B_z u + G1 (y - C x_hat) - G2 N, with
//! (19): N = -alpha ||P21|| P21^-1 e/||e|| for e = y - C x_hat != 0, else 0.
//! psi of (31) is unknown to the observer and dropped (docs/readings.md R2). z is measured
//! (premise expressions of y), so A_z, B_z are known ([`Schedule`]); within a communication
//! step y, u and therefore z are held (zero-order hold).
//!
//! (34): u = -K_z x_hat = -sum_i h_i(z) K_i x_hat.
//!
//! `params.rs`: the parameters and their validation; `kernels.rs`: the sub-step loops;
//! `exact.rs`: the exact (Filippov) step of n_y = 1.

mod exact;
mod kernels;
mod params;

pub use params::{
    Injection, ObserverParams, ParamError, DEFAULT_DT, DEFAULT_EPS, DEFAULT_MAX_NORM,
};

use super::linalg::{mat_vec, norm};
use super::{check_finite, check_len, substep_count, StepError};
use crate::design_file::ControllerGains;
use crate::model::NonFinite;
use crate::{Schedule, TsModel};
use kernels::{Data, Work};
use params::{InjectionGain, Sizes};

/// Observer (31)/(19) and controller (34) of one TS model.
#[derive(Debug, Clone)]
pub struct ObserverController {
    n: Sizes,
    /// y -> z, h, A_z, B_z (and C), cached on y.
    schedule: Schedule,
    /// Pending parameters, public so the FMU can write them; see [`ObserverController::prepare`].
    pub params: ObserverParams,
    /// The parameters the steps use (the last set accepted by prepare()).
    active: ObserverParams,
    /// The injection gain of the active parameters.
    gain: InjectionGain,
    /// prepare()'s result before it is accepted, so a rejected set leaves the active one intact,
    /// and its n_y x n_y scratch.
    pending_gain: InjectionGain,
    sym: Vec<f64>,
    /// B_z u of the current step, and the controller's u before it is checked.
    bu: Vec<f64>,
    uw: Vec<f64>,
    work: Work,
    exact: exact::ExactWork,
}

impl From<NonFinite> for StepError {
    fn from(e: NonFinite) -> StepError {
        StepError::NonFinite {
            quantity: e.quantity,
            index: e.index,
            value: e.value,
        }
    }
}

impl ObserverController {
    /// Build from the model's rules, C, premise and memberships and a gain set of design.json.
    /// Starts with [`Injection::default`], [`DEFAULT_DT`], [`DEFAULT_EPS`], [`DEFAULT_MAX_NORM`].
    pub fn new(model: &TsModel, gains: &ControllerGains) -> Result<ObserverController, ParamError> {
        let n = Sizes {
            nx: model.nx(),
            ny: model.ny(),
            nu: model.nu(),
            s: model.s(),
        };
        let schedule = Schedule::new(model).map_err(ParamError::Model)?;
        let params = ObserverParams::from_gains(gains, n, &model.name)?;
        let mut oc = ObserverController {
            n,
            schedule,
            active: params.clone(),
            params,
            gain: InjectionGain::zeros(n.ny),
            pending_gain: InjectionGain::zeros(n.ny),
            sym: vec![0.0; n.ny * n.ny],
            bu: vec![0.0; n.nx],
            uw: vec![0.0; n.nu],
            work: Work::new(n.nx, n.ny),
            exact: exact::ExactWork::new(n.nx),
        };
        oc.prepare()?;
        Ok(oc)
    }

    /// n_x.
    pub fn nx(&self) -> usize {
        self.n.nx
    }
    /// n_y.
    pub fn ny(&self) -> usize {
        self.n.ny
    }
    /// n_u.
    pub fn nu(&self) -> usize {
        self.n.nu
    }
    /// The number of rules s.
    pub fn s(&self) -> usize {
        self.n.s
    }

    /// The parameters in use (the last set accepted by [`ObserverController::prepare`]).
    pub fn active(&self) -> &ObserverParams {
        &self.active
    }

    /// alpha ||P21|| P21^-1 (n_y x n_y, row-major) of the active parameters: the injection gain.
    pub fn injection_gain(&self) -> &[f64] {
        &self.gain.m
    }

    /// z of the last [`control`](Self::control) or [`step`](Self::step).
    pub fn premise_values(&self) -> &[f64] {
        self.schedule.z()
    }
    /// The weights h_i(z) (clamped and renormalised by
    /// [`normalize_memberships`](crate::model::normalize_memberships)) of the last
    /// [`control`](Self::control) or [`step`](Self::step).
    pub fn memberships(&self) -> &[f64] {
        self.schedule.h()
    }

    /// Validate `params` and make them the active set, computing ||P21|| P21^-1 of (19) once
    /// here rather than per step. On error the previous active set stays in use.
    /// Allocation-free (it may be called while the FMU is stepping).
    pub fn prepare(&mut self) -> Result<(), ParamError> {
        let p = &self.params;
        p.check_shapes_and_finite(self.n)?;
        p.check_scalars()?;
        p.check_cg2_identity(self.schedule.c(), self.n)?;
        self.pending_gain
            .compute(&p.p21, p.alpha, self.n.ny, &mut self.sym)?;
        // Accepted.
        self.active.commit_from(&self.params);
        self.gain.copy_from(&self.pending_gain);
        Ok(())
    }

    /// The controller (34): u = -K_z x_hat with z = premise(y). On error `u` is unchanged.
    pub fn control(&mut self, y: &[f64], x_hat: &[f64], u: &mut [f64]) -> Result<(), StepError> {
        check_len("y", y, self.n.ny)?;
        check_len("x_hat", x_hat, self.n.nx)?;
        check_len("u", u, self.n.nu)?;
        check_finite("y", y)?;
        check_finite("x_hat", x_hat)?;
        self.schedule.update(y)?;
        let (nx, nu) = (self.n.nx, self.n.nu);
        // Accumulate in the scratch so a non-finite result does not reach u.
        self.uw.fill(0.0);
        for (i, hi) in self.schedule.h().iter().enumerate() {
            let ki = &self.active.k[i * nu * nx..(i + 1) * nu * nx];
            for (l, ul) in self.uw.iter_mut().enumerate() {
                let kx: f64 = ki[l * nx..(l + 1) * nx]
                    .iter()
                    .zip(x_hat)
                    .map(|(k, x)| k * x)
                    .sum();
                *ul -= hi * kx;
            }
        }
        check_finite("u (controller output)", &self.uw)?;
        u.copy_from_slice(&self.uw);
        Ok(())
    }

    /// Integrate the observer (31) over one communication step `h` with `y`, `u` (and so z)
    /// held. On error `x_hat` keeps its value.
    pub fn step(
        &mut self,
        x_hat: &mut [f64],
        y: &[f64],
        u: &[f64],
        h: f64,
    ) -> Result<(), StepError> {
        check_len("x_hat", x_hat, self.n.nx)?;
        check_len("y", y, self.n.ny)?;
        check_len("u", u, self.n.nu)?;
        if !(h.is_finite() && h >= 0.0) {
            return Err(StepError::BadStep(h));
        }
        check_finite("x_hat", x_hat)?;
        check_finite("y", y)?;
        check_finite("u", u)?;
        if h == 0.0 {
            return Ok(());
        }
        // The exact step does not sub-step (it bounds its own pieces).
        let n = match self.active.injection {
            Injection::Exact => 1,
            _ => substep_count(h, self.active.dt)?,
        };
        self.schedule.update(y)?;
        let (nx, nu) = (self.n.nx, self.n.nu);
        mat_vec(self.schedule.bz(), nx, nu, u, &mut self.bu);
        self.work.xw.copy_from_slice(x_hat);
        let dt = h / n as f64;
        let d = data(&self.schedule, &self.active, &self.gain, &self.bu);
        let wk = &mut self.work;
        match self.active.injection {
            Injection::Explicit => kernels::euler_substeps(&d, wk, y, dt, n, None),
            Injection::BoundaryLayer => {
                kernels::euler_substeps(&d, wk, y, dt, n, Some(self.active.eps))
            }
            Injection::Implicit => kernels::implicit_substeps(&d, wk, y, dt, n),
            Injection::Exact => exact::exact_step(&d, &mut self.exact, &mut wk.xw, y[0], h)?,
        }
        check_finite("x_hat (after the step)", &self.work.xw)?;
        let nrm = norm(&self.work.xw);
        if nrm > self.active.max_norm {
            return Err(StepError::Diverged {
                quantity: "x_hat",
                norm: nrm,
                limit: self.active.max_norm,
            });
        }
        x_hat.copy_from_slice(&self.work.xw);
        Ok(())
    }
}

/// What the sub-steps read: the held schedule, B_z u, the active gains and injection gain.
fn data<'a>(
    schedule: &'a Schedule,
    active: &'a ObserverParams,
    gain: &'a InjectionGain,
    bu: &'a [f64],
) -> Data<'a> {
    Data {
        c: schedule.c(),
        az: schedule.az(),
        bu,
        g1: &active.g1,
        g2: &active.g2,
        mbar: &gain.m,
        vecs: &gain.vecs,
        mu: &gain.mu,
        alpha: active.alpha,
    }
}
