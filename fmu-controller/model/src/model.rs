//! The controller as an fmi2-export [`Model`]: observer (31)/(19) state `x_hat` in the value
//! arrays, outputs (34) and e_y from the current y, parameters re-prepared only when set.

use crate::data::{ControllerData, DataError};
use crate::table::{describe, guid, Layout};
use fmi2_export::{Model, ModelError, StepOutcome, Values};
use model_description::ScalarVariable;
use std::path::Path;
use ts_model::runtime::{self, Injection, StepError, Validity};

/// One controller FMU instance.
pub struct ControllerFmu {
    vars: Vec<ScalarVariable>,
    guid: String,
    l: Layout,
    oc: runtime::ObserverController,
    /// C (n_y x n_x), row-major, for e_y.
    c: Vec<f64>,
    // Buffers: inputs and state copied out of the value arrays, candidate outputs.
    y: Vec<f64>,
    u: Vec<f64>,
    x_hat: Vec<f64>,
    u_new: Vec<f64>,
    e_new: Vec<f64>,
    /// `u_new`, `e_new` are the outputs at exactly these y and x_hat (bit for bit) when `fresh`:
    /// calculate_values right after do_step then needs no second evaluation of (34).
    key_y: Vec<f64>,
    key_x_hat: Vec<f64>,
    fresh: bool,
    /// The region x_hat is watched in and the design's h_max, each warned about once per
    /// instance (issue 9, 4).
    validity: Validity,
}

impl ControllerFmu {
    /// An instance for validated model data (what instantiate does after reading resources).
    pub fn new(data: &ControllerData) -> Result<ControllerFmu, DataError> {
        let model = &data.model;
        let (info, vars) = describe(model, data.gains())?;
        let guid = guid(&info, &vars, &data.model_toml, &data.design_json).map_err(|e| {
            DataError::Table {
                model: model.name.clone(),
                message: e.to_string(),
            }
        })?;
        let oc = runtime::ObserverController::new(model, data.gains()).map_err(|source| {
            DataError::Gains {
                origin: "design.json".into(),
                model: model.name.clone(),
                source,
            }
        })?;
        let l = Layout::of(model);
        let c = (0..l.ny)
            .flat_map(|j| (0..l.nx).map(move |i| model.c[(j, i)]))
            .collect();
        Ok(ControllerFmu {
            vars,
            guid,
            l,
            oc,
            c,
            y: vec![0.0; l.ny],
            u: vec![0.0; l.nu],
            x_hat: vec![0.0; l.nx],
            u_new: vec![0.0; l.nu],
            e_new: vec![0.0; l.ny],
            key_y: vec![0.0; l.ny],
            key_x_hat: vec![0.0; l.nx],
            fresh: false,
            validity: Validity::new(
                model
                    .region
                    .as_ref()
                    .map(|r| r.x.clone())
                    .unwrap_or_default(),
                data.design.h_max(),
            ),
        })
    }

    pub fn layout(&self) -> &Layout {
        &self.l
    }

    /// The region and h_max this instance warns about.
    pub fn validity(&self) -> &Validity {
        &self.validity
    }

    /// u_new = -K_z(y) x_hat (34) and e_new = y - C x_hat from the buffers; nothing is written
    /// to the value arrays, so a failure leaves the outputs at their last good values. Skipped
    /// when they are already the outputs at these y, x_hat (and the same parameters).
    fn outputs(&mut self) -> Result<(), StepError> {
        let same = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(a, b)| a.to_bits() == b.to_bits());
        if self.fresh && same(&self.key_y, &self.y) && same(&self.key_x_hat, &self.x_hat) {
            return Ok(());
        }
        self.fresh = false;
        self.compute_outputs()?;
        self.key_y.copy_from_slice(&self.y);
        self.key_x_hat.copy_from_slice(&self.x_hat);
        self.fresh = true;
        Ok(())
    }

    fn compute_outputs(&mut self) -> Result<(), StepError> {
        self.oc.control(&self.y, &self.x_hat, &mut self.u_new)?;
        let nx = self.l.nx;
        for (j, e) in self.e_new.iter_mut().enumerate() {
            let cx: f64 = self.c[j * nx..(j + 1) * nx]
                .iter()
                .zip(&self.x_hat)
                .map(|(c, x)| c * x)
                .sum();
            *e = self.y[j] - cx;
        }
        match self.e_new.iter().position(|e| !e.is_finite()) {
            Some(index) => Err(StepError::NonFinite {
                quantity: "e_y",
                index,
                value: self.e_new[index],
            }),
            None => Ok(()),
        }
    }

    fn read_state(&mut self, v: &Values) {
        let l = self.l;
        v.read_reals(l.y, &mut self.y);
        v.read_reals(l.x_hat, &mut self.x_hat);
    }
}

impl Model for ControllerFmu {
    fn instantiate(resources: Option<&Path>) -> Result<Self, ModelError> {
        let data = ControllerData::load(resources)?;
        Ok(ControllerFmu::new(&data)?)
    }

    fn variables(&self) -> &[ScalarVariable] {
        &self.vars
    }

    fn guid(&self) -> &str {
        &self.guid
    }

    /// Copies the tunable parameters into the runtime and lets it validate them and derive
    /// alpha ||P21|| P21^-1 once (allocation-free), so that do_step never does.
    fn parameters_changed(&mut self, v: &mut Values) -> Result<(), ModelError> {
        self.fresh = false;
        let l = self.l;
        let code = v.integer(l.injection);
        let p = &mut self.oc.params;
        p.g1.copy_from_slice(v.reals(l.g1, l.nx * l.ny));
        p.g2.copy_from_slice(v.reals(l.g2, l.nx * l.ny));
        p.k.copy_from_slice(v.reals(l.k, l.s * l.nu * l.nx));
        p.p21.copy_from_slice(v.reals(l.p21, l.ny * l.ny));
        p.alpha = v.real(l.alpha);
        p.dt = v.real(l.dt);
        p.eps = v.real(l.eps);
        p.injection = Injection::from_code(code).ok_or_else(|| {
            format!(
                "injection = {code} is not one of {}",
                crate::injection_codes()
            )
        })?;
        self.oc
            .prepare()
            .map_err(|e| format!("controller parameters rejected: {e}").into())
    }

    fn initialize(&mut self, _time: f64, v: &mut Values) -> Result<(), ModelError> {
        self.fresh = false;
        let l = self.l;
        self.x_hat.copy_from_slice(v.reals(l.x_hat0, l.nx));
        v.reals_mut(l.x_hat, l.nx).copy_from_slice(&self.x_hat);
        Ok(())
    }

    fn calculate_values(&mut self, time: f64, v: &mut Values) -> Result<(), ModelError> {
        self.read_state(v);
        self.outputs()
            .map_err(|e| format!("outputs at t = {time}: {e}; they keep their last values"))?;
        let l = self.l;
        v.write_reals(l.u, &self.u_new);
        v.write_reals(l.e_y, &self.e_new);
        Ok(())
    }

    /// The observer integrates over [t, t + h] with the current y held and with the u this FMU
    /// output at t (the value in the output array: what the plant received), then the new
    /// outputs are checked before x_hat is committed.
    fn do_step(&mut self, v: &mut Values, t: f64, h: f64) -> Result<StepOutcome, ModelError> {
        self.read_state(v);
        let l = self.l;
        v.read_reals(l.u, &mut self.u);
        let discard = |what: &str, e: StepError| StepOutcome::Discard {
            reason: format!("{what}: {e}; x_hat and the outputs keep their values at t = {t}"),
            terminate: !e.shorter_step_may_succeed(),
        };
        if let Err(e) = self.oc.step(&mut self.x_hat, &self.y, &self.u, h) {
            return Ok(discard("observer (31)", e));
        }
        if let Err(e) = self.outputs() {
            return Ok(discard("outputs after the step", e));
        }
        v.write_reals(l.x_hat, &self.x_hat);
        Ok(match self.validity.check("x_hat", &self.x_hat, t + h, h) {
            Some(w) => StepOutcome::Warning(w),
            None => StepOutcome::Ok,
        })
    }
}
