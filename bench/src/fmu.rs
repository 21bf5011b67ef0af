//! An FMU driven through the fmi crate: it unpacks the .fmu, dlopens the packaged binary, and
//! every call below is a call into the FMU's fmi2* C functions.

use crate::replay::Fig1;
use anyhow::{anyhow, bail, Context, Result};
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::fmi2::schema::{Causality, ScalarVariableElement};
use fmi::traits::FmiImport;
use std::collections::HashMap;
use std::path::Path;

/// One co-simulation instance of an FMU.
pub struct Fmu {
    label: String,
    // Declared before `import`: the instance is freed before the unpacked folder is removed.
    inst: InstanceCS,
    _import: Fmi2Import,
    vrs: HashMap<String, u32>,
    /// Every Real output, in modelDescription order (what the built-in master records).
    pub outputs: Vec<u32>,
}

impl Fmu {
    pub fn open(path: &Path) -> Result<Fmu> {
        let label = path.display().to_string();
        let import: Fmi2Import =
            fmi::import::from_path(path).map_err(|e| anyhow!("{label}: cannot import: {e}"))?;
        let all = &import.model_description().model_variables.variables;
        let vrs = all
            .iter()
            .map(|v| (v.name.clone(), v.value_reference))
            .collect();
        let outputs = all
            .iter()
            .filter(|v| {
                v.causality == Causality::Output && matches!(v.elem, ScalarVariableElement::Real(_))
            })
            .map(|v| v.value_reference)
            .collect();
        let inst = import
            .instantiate_cs("bench", false, false)
            .map_err(|e| anyhow!("{label}: fmi2Instantiate: {e}"))?;
        Ok(Fmu {
            label,
            inst,
            _import: import,
            vrs,
            outputs,
        })
    }

    pub fn vr(&self, name: &str) -> Result<u32> {
        self.vrs
            .get(name)
            .copied()
            .ok_or_else(|| anyhow!("{}: no variable `{name}`", self.label))
    }

    fn check<T, E: std::fmt::Debug>(&self, what: &str, r: Result<T, E>) -> Result<T> {
        r.map_err(|e| anyhow!("{}: {what}: {e:?}", self.label))
    }

    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<()> {
        let r = Common::set_real(&mut self.inst, vrs, values);
        self.check("fmi2SetReal", r).map(drop)
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        let r = Common::set_integer(&mut self.inst, vrs, values);
        self.check("fmi2SetInteger", r).map(drop)
    }

    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<()> {
        let r = Common::get_real(&mut self.inst, vrs, values);
        self.check("fmi2GetReal", r).map(drop)
    }

    /// fmi2Reset (if `reset`), then nothing: parameters may be set before [`Fmu::init`].
    pub fn reset(&mut self) -> Result<()> {
        let r = Common::reset(&mut self.inst);
        self.check("fmi2Reset", r).map(drop)
    }

    /// setupExperiment(0, stop), enter and exit initialization mode.
    pub fn init(&mut self, stop: f64) -> Result<()> {
        let r = Common::setup_experiment(&mut self.inst, None, 0.0, Some(stop));
        self.check("fmi2SetupExperiment", r)?;
        let r = Common::enter_initialization_mode(&mut self.inst);
        self.check("fmi2EnterInitializationMode", r)?;
        let r = Common::exit_initialization_mode(&mut self.inst);
        self.check("fmi2ExitInitializationMode", r).map(drop)
    }

    #[inline]
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<()> {
        match self.inst.do_step(t, h, true) {
            Ok(_) => Ok(()),
            Err(e) => bail!("{}: fmi2DoStep(t = {t}, h = {h}): {e:?}", self.label),
        }
    }
}

/// The controller FMU with the value references the replay needs.
pub struct ControllerFmu {
    pub fmu: Fmu,
    y: Vec<u32>,
    u: Vec<u32>,
    x_hat: Vec<u32>,
    injection: u32,
    dt: u32,
    eps: u32,
    started: bool,
}

fn vector(fmu: &Fmu, base: &str, n: usize) -> Result<Vec<u32>> {
    (1..=n).map(|i| fmu.vr(&format!("{base}[{i}]"))).collect()
}

impl ControllerFmu {
    pub fn open(path: &Path, fig: &Fig1) -> Result<ControllerFmu> {
        let fmu = Fmu::open(path)?;
        let m = &fig.model;
        Ok(ControllerFmu {
            y: vector(&fmu, "y", m.ny())?,
            u: vector(&fmu, "u", m.nu())?,
            x_hat: vector(&fmu, "x_hat", m.nx())?,
            injection: fmu.vr("injection")?,
            dt: fmu.vr("dt")?,
            eps: fmu.vr("eps")?,
            fmu,
            started: false,
        })
    }

    /// (Reset and) initialise with the given discretisation; x_hat starts at its default 0.
    pub fn start(&mut self, injection: i32, dt: f64, eps: f64) -> Result<()> {
        if self.started {
            self.fmu.reset()?;
        }
        self.fmu.set_integer(&[self.injection], &[injection])?;
        self.fmu.set_real(&[self.dt, self.eps], &[dt, eps])?;
        self.fmu.init(1e9)?;
        self.started = true;
        Ok(())
    }

    /// Replays Fig. 1 as a master does per step: fmi2SetReal(y_k), fmi2GetReal(u_k),
    /// fmi2DoStep(t_k, h). `seen(k, x_hat_{k+1}, u_k)` is called when `record` (it costs one
    /// extra fmi2GetReal per step). Returns sum of u_k.
    pub fn replay(
        &mut self,
        fig: &Fig1,
        record: bool,
        mut seen: impl FnMut(usize, &[f64], &[f64]),
    ) -> Result<f64> {
        let mut u = vec![0.0; self.u.len()];
        let mut x_hat = vec![0.0; self.x_hat.len()];
        let mut acc = 0.0;
        for k in 0..fig.steps() {
            let t = k as f64 * fig.h;
            self.fmu.set_real(&self.y, fig.y(k)).context("y")?;
            self.fmu.get_real(&self.u, &mut u).context("u")?;
            self.fmu.do_step(t, fig.h)?;
            acc += u[0];
            if record {
                self.fmu.get_real(&self.x_hat, &mut x_hat)?;
                seen(k, &x_hat, &u);
            }
        }
        Ok(acc)
    }
}

impl ControllerFmu {
    /// The replay without fmi2DoStep (fmi2SetReal(y_k), fmi2GetReal(u_k) only): subtracted
    /// from [`ControllerFmu::replay`] it leaves the cost of fmi2DoStep alone. u is still
    /// recomputed from the new y at every fmi2GetReal (x_hat stays at its start value).
    pub fn replay_io(&mut self, fig: &Fig1) -> Result<f64> {
        let mut u = vec![0.0; self.u.len()];
        let mut acc = 0.0;
        for k in 0..fig.steps() {
            self.fmu.set_real(&self.y, fig.y(k))?;
            self.fmu.get_real(&self.u, &mut u)?;
            acc += u[0];
        }
        Ok(acc)
    }
}

/// The plant FMU: input u, replayed with the recorded u_k.
pub struct PlantFmu {
    pub fmu: Fmu,
    u: Vec<u32>,
    x: Vec<u32>,
    started: bool,
}

impl PlantFmu {
    pub fn open(path: &Path, fig: &Fig1) -> Result<PlantFmu> {
        let fmu = Fmu::open(path)?;
        Ok(PlantFmu {
            u: vector(&fmu, "u", fig.model.nu())?,
            x: vector(&fmu, "x", fig.model.nx())?,
            fmu,
            started: false,
        })
    }

    pub fn start(&mut self) -> Result<()> {
        if self.started {
            self.fmu.reset()?;
        }
        self.fmu.init(1e9)?;
        self.started = true;
        Ok(())
    }

    /// fmi2SetReal(u_k), fmi2DoStep(t_k, h_k) per step; returns the final x1 + x2.
    pub fn replay(&mut self, fig: &Fig1) -> Result<f64> {
        for k in 0..fig.steps() {
            self.fmu.set_real(&self.u, fig.u(k))?;
            self.fmu.do_step(fig.ts[k], fig.hs[k])?;
        }
        let mut x = vec![0.0; self.x.len()];
        self.fmu.get_real(&self.x, &mut x)?;
        Ok(x.iter().sum())
    }
}
