//! The fixed-step co-simulation master, generic over [`Slave`] so that the coupling can be tested
//! with in-memory slaves and run on real FMUs ([`super::slave::FmuSlave`]) with the same code.
//!
//! # Communication grid
//! `t_k = k as f64 * h` for `k = 0..N`, `N = ceil(stop / h)` (a quotient within 1e-9 of an integer
//! counts as that integer), except that the last point is `stop` itself. Each `t_k` is computed
//! from `k`, never by accumulating `h`, so there is no drift. Every doStep is
//! `doStep(t_k, t_{k+1} - t_k)`.
//!
//! # Order of calls (replicated by the Python cross-check, keep them in sync)
//! Start: `plant.init`, `controller.init` (setupExperiment(start 0, stop), enter and exit
//! initialization mode), then the *exchange*:
//! `y = plant.get(Y)`, `controller.set(Y, y)`, `u = controller.get(U)`, `plant.set(U, u)`,
//! then row 0 is recorded (all Real outputs of the plant, then of the controller).
//!
//! Step k (t_k -> t_{k+1}), Gauss-Seidel (plant first):
//! 1. `plant.doStep(t_k, h_k)` with its input u(t_k),
//! 2. `y = plant.get(Y)` (= y(t_{k+1})), `controller.set(Y, y)`,
//! 3. `controller.doStep(t_k, h_k)` with the input y(t_{k+1}),
//! 4. `u = controller.get(U)`, `plant.set(U, u)`,
//! 5. record row k+1.
//!
//! Step k, Jacobi:
//! 1. `plant.doStep(t_k, h_k)` with u(t_k), then `controller.doStep(t_k, h_k)` with y(t_k),
//! 2. the exchange as at the start (`y` first, then `u`), 3. record row k+1.
//!
//! Finally `plant.terminate`, `controller.terminate`.
//!
//! `Y` are the controller's inputs, each connected to the plant output of the same name; `U` are
//! the plant's inputs, each connected to the controller output of the same name.

use super::progress::Progress;
use super::trajectory::{Signal, Source, Trajectory};
use super::{Coupling, SimOptions};
use anyhow::{bail, Context, Result};

/// The Real inputs and outputs of a slave, as (name, value reference).
#[derive(Clone, Debug, Default)]
pub struct Variables {
    pub inputs: Vec<(String, u32)>,
    pub outputs: Vec<(String, u32)>,
}

/// A co-simulation slave. Errors need not say who or when: the master adds that.
pub trait Slave {
    /// Who this is in error messages, e.g. `plant FMU out/plant.fmu`.
    fn label(&self) -> &str;
    fn variables(&self) -> &Variables;
    /// setupExperiment, enterInitializationMode, exitInitializationMode.
    fn init(&mut self, start: f64, stop: f64) -> Result<()>;
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<()>;
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<()>;
    fn do_step(&mut self, t: f64, h: f64) -> Result<()>;
    fn terminate(&mut self) -> Result<()>;
}

/// The communication points `t_0 = 0, ..., t_N = stop` (see the module doc).
pub fn grid(step: f64, stop: f64) -> Result<Vec<f64>> {
    if !(step.is_finite() && step > 0.0) {
        bail!("communication step must be a positive number, got {step}");
    }
    if !(stop.is_finite() && stop > 0.0) {
        bail!("stop time must be a positive number, got {stop}");
    }
    let q = stop / step;
    let n = if (q - q.round()).abs() <= 1e-9 * q.max(1.0) {
        q.round()
    } else {
        q.ceil()
    };
    if n > 1e9 {
        bail!("stop time {stop} / step {step} gives {n} communication steps (more than 1e9)");
    }
    let n = (n as usize).max(1);
    Ok((0..=n)
        .map(|k| if k == n { stop } else { k as f64 * step })
        .collect())
}

/// Value references of the two connections, built by matching names.
struct Links {
    plant_y: Vec<u32>,
    ctrl_y: Vec<u32>,
    ctrl_u: Vec<u32>,
    plant_u: Vec<u32>,
}

/// Connects every input of `to` to the output of the same name of `from`:
/// (source value references in `from`, destination value references in `to`).
fn link(to: (&str, &Variables), from: (&str, &Variables)) -> Result<(Vec<u32>, Vec<u32>)> {
    let (mut src, mut dst) = (Vec::new(), Vec::new());
    for (name, vr) in &to.1.inputs {
        match from.1.outputs.iter().find(|(n, _)| n == name) {
            Some((_, out)) => {
                src.push(*out);
                dst.push(*vr);
            }
            None => {
                let outs: Vec<&str> = from.1.outputs.iter().map(|(n, _)| n.as_str()).collect();
                bail!(
                    "input `{name}` of the {} has no output of that name in the {} (its outputs: {})",
                    to.0,
                    from.0,
                    if outs.is_empty() { "none".to_string() } else { outs.join(", ") }
                );
            }
        }
    }
    Ok((src, dst))
}

/// Checks that every input of either side has a same-named output on the other side.
pub fn check_links(plant: (&str, &Variables), ctrl: (&str, &Variables)) -> Result<()> {
    link(plant, ctrl)?;
    link(ctrl, plant)?;
    Ok(())
}

struct Loop<'a, P: Slave, C: Slave> {
    plant: &'a mut P,
    ctrl: &'a mut C,
    links: Links,
    y: Vec<f64>,
    u: Vec<f64>,
}

impl<P: Slave, C: Slave> Loop<'_, P, C> {
    fn plant_to_ctrl(&mut self, t: f64) -> Result<()> {
        let l = &self.links;
        get(self.plant, &l.plant_y, &mut self.y, t)?;
        set(self.ctrl, &l.ctrl_y, &self.y, t)
    }

    fn ctrl_to_plant(&mut self, t: f64) -> Result<()> {
        let l = &self.links;
        get(self.ctrl, &l.ctrl_u, &mut self.u, t)?;
        set(self.plant, &l.plant_u, &self.u, t)
    }
}

fn get<S: Slave>(s: &mut S, vrs: &[u32], out: &mut [f64], t: f64) -> Result<()> {
    s.get_real(vrs, out)
        .with_context(|| format!("{}: fmi2GetReal failed at t = {t}", s.label()))
}

fn set<S: Slave>(s: &mut S, vrs: &[u32], vals: &[f64], t: f64) -> Result<()> {
    s.set_real(vrs, vals)
        .with_context(|| format!("{}: fmi2SetReal failed at t = {t}", s.label()))
}

fn step<S: Slave>(s: &mut S, t: f64, h: f64) -> Result<()> {
    s.do_step(t, h)
        .with_context(|| format!("{}: fmi2DoStep failed at t = {t} (h = {h})", s.label()))
}

/// Records every Real output of both slaves.
struct Recorder {
    plant_vrs: Vec<u32>,
    ctrl_vrs: Vec<u32>,
    buf: Vec<f64>,
    traj: Trajectory,
}

impl Recorder {
    fn new(plant: &dyn Slave, ctrl: &dyn Slave, rows: usize) -> Self {
        let mut signals = Vec::new();
        let mut vrs = |s: &dyn Slave, source| {
            s.variables()
                .outputs
                .iter()
                .map(|(name, vr)| {
                    signals.push(Signal {
                        source,
                        name: name.clone(),
                        values: Vec::with_capacity(rows),
                    });
                    *vr
                })
                .collect::<Vec<u32>>()
        };
        let plant_vrs = vrs(plant, Source::Plant);
        let ctrl_vrs = vrs(ctrl, Source::Controller);
        let buf = vec![0.0; plant_vrs.len().max(ctrl_vrs.len())];
        let traj = Trajectory {
            t: Vec::with_capacity(rows),
            signals,
        };
        Recorder {
            plant_vrs,
            ctrl_vrs,
            buf,
            traj,
        }
    }

    fn record<P: Slave, C: Slave>(&mut self, plant: &mut P, ctrl: &mut C, t: f64) -> Result<()> {
        let np = self.plant_vrs.len();
        let b = &mut self.buf[..np];
        get(plant, &self.plant_vrs, b, t)?;
        for (s, v) in self.traj.signals[..np].iter_mut().zip(b.iter()) {
            s.values.push(*v);
        }
        let b = &mut self.buf[..self.ctrl_vrs.len()];
        get(ctrl, &self.ctrl_vrs, b, t)?;
        for (s, v) in self.traj.signals[np..].iter_mut().zip(b.iter()) {
            s.values.push(*v);
        }
        self.traj.t.push(t);
        Ok(())
    }
}

/// Runs the closed loop from 0 to `opts.stop` (see the module doc for the exact order of calls).
pub fn run<P: Slave, C: Slave>(
    plant: &mut P,
    ctrl: &mut C,
    opts: &SimOptions,
) -> Result<Trajectory> {
    let ts = grid(opts.step, opts.stop)?;
    let (ctrl_u, plant_u) = link(
        (plant.label(), plant.variables()),
        (ctrl.label(), ctrl.variables()),
    )?;
    let (plant_y, ctrl_y) = link(
        (ctrl.label(), ctrl.variables()),
        (plant.label(), plant.variables()),
    )?;
    let mut rec = Recorder::new(plant, ctrl, ts.len());

    plant
        .init(0.0, opts.stop)
        .with_context(|| format!("{}: initialisation failed", plant.label()))?;
    ctrl.init(0.0, opts.stop)
        .with_context(|| format!("{}: initialisation failed", ctrl.label()))?;

    let mut lp = Loop {
        y: vec![0.0; plant_y.len()],
        u: vec![0.0; ctrl_u.len()],
        links: Links {
            plant_y,
            ctrl_y,
            ctrl_u,
            plant_u,
        },
        plant,
        ctrl,
    };
    lp.plant_to_ctrl(0.0)?;
    lp.ctrl_to_plant(0.0)?;
    rec.record(lp.plant, lp.ctrl, 0.0)?;

    let mut progress = Progress::new(opts.progress, ts.len() - 1);
    for k in 0..ts.len() - 1 {
        let (t, t1) = (ts[k], ts[k + 1]);
        let h = t1 - t;
        match opts.coupling {
            Coupling::GaussSeidel => {
                step(lp.plant, t, h)?;
                lp.plant_to_ctrl(t1)?;
                step(lp.ctrl, t, h)?;
                lp.ctrl_to_plant(t1)?;
            }
            Coupling::Jacobi => {
                step(lp.plant, t, h)?;
                step(lp.ctrl, t, h)?;
                lp.plant_to_ctrl(t1)?;
                lp.ctrl_to_plant(t1)?;
            }
        }
        rec.record(lp.plant, lp.ctrl, t1)?;
        progress.tick(k + 1);
    }
    drop(progress);

    let t_end = *ts.last().unwrap();
    lp.plant
        .terminate()
        .with_context(|| format!("{}: fmi2Terminate failed at t = {t_end}", lp.plant.label()))?;
    lp.ctrl
        .terminate()
        .with_context(|| format!("{}: fmi2Terminate failed at t = {t_end}", lp.ctrl.label()))?;
    Ok(rec.traj)
}
