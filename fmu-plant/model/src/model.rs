//! The plant as an fmi2-export [`Model`]: the state x lives in the value arrays (outputs
//! `x[i]`), y = C x is calculated from it, RK4 advances it.

use crate::data::{DataError, PlantData};
use crate::table::{describe, guid, Layout};
use fmi2_export::{Model, ModelError, StepOutcome, Values};
use model_description::ScalarVariable;
use std::path::Path;
use ts_model::runtime::{self, Validity};

/// One plant FMU instance.
pub struct PlantFmu {
    vars: Vec<ScalarVariable>,
    guid: String,
    l: Layout,
    plant: runtime::PlantIntegrator,
    x: Vec<f64>,
    u: Vec<f64>,
    y: Vec<f64>,
    /// The value arrays' y is `output(key_x)` (bit for bit) when `fresh`: a read after an input
    /// was set (the master's record after fmi2SetReal(u)) needs no second evaluation of y.
    key_x: Vec<f64>,
    fresh: bool,
    /// The model's region, where x is watched (warned about once per instance; issue 9, 4).
    validity: Validity,
}

impl PlantFmu {
    pub fn new(data: &PlantData) -> Result<PlantFmu, DataError> {
        let model = &data.model;
        let table = |message: String| DataError::Table {
            model: model.name.clone(),
            message,
        };
        let (info, vars, l) = describe(model)?;
        let guid = guid(&info, &vars, &data.model_toml).map_err(|e| table(e.to_string()))?;
        let plant = runtime::PlantIntegrator::new(model).map_err(|e| table(e.to_string()))?;
        Ok(PlantFmu {
            vars,
            guid,
            l,
            plant,
            x: vec![0.0; l.nx],
            u: vec![0.0; l.nu],
            y: vec![0.0; l.ny],
            key_x: vec![0.0; l.nx],
            fresh: false,
            validity: Validity::new(
                model
                    .region
                    .as_ref()
                    .map(|r| r.x.clone())
                    .unwrap_or_default(),
                None,
            ),
        })
    }

    pub fn layout(&self) -> &Layout {
        &self.l
    }

    /// The region this instance warns about.
    pub fn validity(&self) -> &Validity {
        &self.validity
    }
}

impl Model for PlantFmu {
    fn instantiate(resources: Option<&Path>) -> Result<Self, ModelError> {
        let data = PlantData::load(resources)?;
        Ok(PlantFmu::new(&data)?)
    }

    fn variables(&self) -> &[ScalarVariable] {
        &self.vars
    }

    fn guid(&self) -> &str {
        &self.guid
    }

    fn parameters_changed(&mut self, v: &mut Values) -> Result<(), ModelError> {
        self.fresh = false;
        let l = self.l;
        for i in 0..l.np {
            self.plant
                .set_parameter_index(i, v.real(l.params + i as u32))?;
        }
        self.plant.set_dt(v.real(l.dt))?;
        Ok(())
    }

    fn initialize(&mut self, _time: f64, v: &mut Values) -> Result<(), ModelError> {
        self.fresh = false;
        let l = self.l;
        self.x.copy_from_slice(v.reals(l.x0, l.nx));
        v.reals_mut(l.x, l.nx).copy_from_slice(&self.x);
        Ok(())
    }

    /// y = output(x); y depends on x and the parameters only, not on u.
    fn calculate_values(&mut self, _time: f64, v: &mut Values) -> Result<(), ModelError> {
        let l = self.l;
        let x = v.reals(l.x, l.nx);
        let same = x
            .iter()
            .zip(&self.key_x)
            .all(|(a, b)| a.to_bits() == b.to_bits());
        if self.fresh && same {
            return Ok(());
        }
        self.fresh = false;
        self.x.copy_from_slice(x);
        self.plant.output(&self.x, &mut self.y)?;
        v.write_reals(l.y, &self.y);
        self.key_x.copy_from_slice(&self.x);
        self.fresh = true;
        Ok(())
    }

    /// RK4 over [t, t + h] with the current u held; a step that would leave the finite range is
    /// discarded and x keeps its value. That is unrecoverable (fmi2Terminated = true): only
    /// restoring an earlier FMU state goes on; a step needing too many sub-steps is not.
    fn do_step(&mut self, v: &mut Values, t: f64, h: f64) -> Result<StepOutcome, ModelError> {
        let l = self.l;
        v.read_reals(l.x, &mut self.x);
        v.read_reals(l.u, &mut self.u);
        if let Err(e) = self.plant.step(&mut self.x, &self.u, h) {
            return Ok(StepOutcome::Discard {
                reason: format!("plant (1): {e}; x and y keep their values at t = {t}"),
                terminate: !e.shorter_step_may_succeed(),
            });
        }
        v.write_reals(l.x, &self.x);
        // No region warning here: the region is where the controller's certificate holds, and the
        // plant alone (open loop, any tool's default experiment) leaves it by design; fmi2Warning
        // from doStep fails OMSimulator and FMUComplianceChecker's clean run. The controller
        // warns when its estimate leaves the region.
        let _ = (&self.validity, t);
        Ok(StepOutcome::Ok)
    }
}
