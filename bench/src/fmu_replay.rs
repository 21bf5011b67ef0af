//! The Fig. 1 replay through the real FMI C API: the controller or plant FMU loaded by
//! tsfmu's own importer ([`tsfmu::cosim::slave`]: unpack, check the exports, dlopen), driven
//! with the recorded y_k or u_k.

use crate::replay::Fig1;
use anyhow::{Context, Result};
use std::path::Path;
use tsfmu::cosim::slave::{Fmu, FmuSlave};
use tsfmu::cosim::Slave;

/// Opens and instantiates the FMU at `path` with logging off (as the benchmarks always ran).
pub fn open(path: &Path) -> Result<FmuSlave> {
    Fmu::open("bench", path)?.instantiate_logging(false)
}

/// setupExperiment(0, stop), enter and exit initialization mode.
pub fn init(fmu: &mut FmuSlave, stop: f64) -> Result<()> {
    fmu.init(0.0, stop)
}

/// The controller FMU with the value references the replay needs.
pub struct ControllerReplay {
    pub fmu: FmuSlave,
    y: Vec<u32>,
    u: Vec<u32>,
    x_hat: Vec<u32>,
    injection: u32,
    dt: u32,
    eps: u32,
    started: bool,
}

fn vector(fmu: &FmuSlave, base: &str, n: usize) -> Result<Vec<u32>> {
    (1..=n)
        .map(|i| fmu.value_reference(&format!("{base}[{i}]")))
        .collect()
}

impl ControllerReplay {
    pub fn open(path: &Path, fig: &Fig1) -> Result<ControllerReplay> {
        let fmu = open(path)?;
        let m = &fig.model;
        Ok(ControllerReplay {
            y: vector(&fmu, "y", m.ny())?,
            u: vector(&fmu, "u", m.nu())?,
            x_hat: vector(&fmu, "x_hat", m.nx())?,
            injection: fmu.value_reference("injection")?,
            dt: fmu.value_reference("dt")?,
            eps: fmu.value_reference("eps")?,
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
        init(&mut self.fmu, 1e9)?;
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

impl ControllerReplay {
    /// The replay without fmi2DoStep (fmi2SetReal(y_k), fmi2GetReal(u_k) only): subtracted
    /// from [`ControllerReplay::replay`] it leaves the cost of fmi2DoStep alone. u is still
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
pub struct PlantReplay {
    pub fmu: FmuSlave,
    u: Vec<u32>,
    x: Vec<u32>,
    started: bool,
}

impl PlantReplay {
    pub fn open(path: &Path, fig: &Fig1) -> Result<PlantReplay> {
        let fmu = open(path)?;
        Ok(PlantReplay {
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
        init(&mut self.fmu, 1e9)?;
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
