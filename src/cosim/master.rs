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
//! `y = plant.get(Y)`, `controller.set(Y, y)`, `c = controller.get(C)`, `plant.set(U, u)` with
//! `u` the entries U of `c`, `p = plant.get(P)`, and row 0 is recorded: `p`, then `c`. `P` and
//! `C` are all Real outputs of the plant and of the controller, so the controller's outputs are
//! read once per step (nothing the plant is given changes them), the plant's after its input.
//! When the plant's modelDescription.xml says that none of its outputs depends on an input
//! (ModelStructure `dependencies` without inputs, as the tsfmu plant declares), `p = plant.get(P)`
//! is read first instead and `y` taken from it: `p = plant.get(P)`, `controller.set(Y, y)`, `c =
//! controller.get(C)`, `plant.set(U, u)` (the same values: p cannot change when u does).
//!
//! Step k (t_k -> t_{k+1}), Gauss-Seidel (plant first):
//! 1. `plant.doStep(t_k, h_k)` with its input u(t_k),
//! 2. `y = plant.get(Y)` (= y(t_{k+1})), `controller.set(Y, y)`,
//! 3. `controller.doStep(t_k, h_k)` with the input y(t_{k+1}),
//! 4. `c = controller.get(C)`, `plant.set(U, u)`,
//! 5. `p = plant.get(P)`, record row k+1.
//!
//! Step k, Jacobi:
//! 1. `plant.doStep(t_k, h_k)` with u(t_k), then `controller.doStep(t_k, h_k)` with y(t_k),
//! 2. the exchange as at the start, 3. record row k+1.
//!
//! Per communication step that is 7 FMI calls (2 doStep, 2 fmi2SetReal, 3 fmi2GetReal), 6 when
//! the plant's outputs are read once.
//!
//! Finally `plant.terminate`, `controller.terminate`.
//!
//! `Y` are the controller's inputs, each connected to the plant output of the same name; `U` are
//! the plant's inputs, each connected to the controller output of the same name.

use super::progress::Progress;
use super::trajectory::{Record, Source, Trajectory};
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
    /// No output depends on an input at the same instant (ModelStructure, read by
    /// [`super::structure`]): the master may then read the plant's outputs once per step, right
    /// after doStep. False unless known.
    fn outputs_independent_of_inputs(&self) -> bool {
        false
    }
    /// setupExperiment, enterInitializationMode, exitInitializationMode.
    fn init(&mut self, start: f64, stop: f64) -> Result<()>;
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<()>;
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<()>;
    fn do_step(&mut self, t: f64, h: f64) -> Result<()>;
    fn terminate(&mut self) -> Result<()>;
}

/// The communication grid `t_0 = 0, ..., t_N = stop` (see the module doc), computed point by
/// point so that a run of any length needs no memory for it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    step: f64,
    stop: f64,
    n: usize,
}

/// k as f64 is exact up to 2^53; beyond it two communication points could coincide.
const MAX_STEPS: f64 = 9_007_199_254_740_992.0;

impl Grid {
    /// Refuses only what cannot be represented: a step or stop that is not a positive number,
    /// more than 2^53 steps, or a step below the resolution of f64 at the stop time.
    pub fn new(step: f64, stop: f64) -> Result<Grid> {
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
        if n > MAX_STEPS {
            bail!(
                "stop time {stop} / step {step} gives {n:e} communication steps, more than \
                 2^53: the points k h are not representable as distinct f64"
            );
        }
        // Consecutive points t_k < t_k+1 need h above the spacing of f64 near t = stop.
        let spacing = f64::from_bits(stop.to_bits() + 1) - stop;
        if step < 2.0 * spacing {
            bail!(
                "communication step {step} is below the resolution of f64 at t = {stop} \
                 (spacing {spacing:e}): consecutive communication points would coincide"
            );
        }
        Ok(Grid {
            step,
            stop,
            n: (n as usize).max(1),
        })
    }

    /// N, the number of communication steps (the grid has N + 1 points).
    pub fn steps(&self) -> usize {
        self.n
    }

    /// t_k.
    pub fn t(&self, k: usize) -> f64 {
        if k >= self.n {
            self.stop
        } else {
            k as f64 * self.step
        }
    }
}

/// The communication points `t_0 = 0, ..., t_N = stop` (see the module doc).
pub fn grid(step: f64, stop: f64) -> Result<Vec<f64>> {
    let g = Grid::new(step, stop)?;
    Ok((0..=g.steps()).map(|k| g.t(k)).collect())
}

/// Value references of the two connections, built by matching names.
struct Links {
    plant_y: Vec<u32>,
    ctrl_y: Vec<u32>,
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

/// Checks that every input of either side has a same-named output on the other side, and that
/// the plant has the states `x[i]` the master records (the two FMUs given the other way round
/// connect by name too, so this names what is where).
pub fn check_links(plant: (&str, &Variables), ctrl: (&str, &Variables)) -> Result<()> {
    link(plant, ctrl)?;
    link(ctrl, plant)?;
    let states = |v: &Variables| {
        v.outputs
            .iter()
            .any(|(n, _)| super::trajectory::index_of(n, "x").is_some())
    };
    let names = |v: &[(String, u32)]| {
        let n: Vec<&str> = v.iter().map(|(n, _)| n.as_str()).collect();
        if n.is_empty() {
            "none".to_string()
        } else {
            n.join(", ")
        }
    };
    if !states(plant.1) {
        let swapped = if states(ctrl.1) {
            "; the two FMUs look swapped (give the controller first: tsfmu simulate CONTROLLER \
             PLANT)"
        } else {
            ""
        };
        bail!(
            "the {} has no outputs x[i], the plant states the master records (its inputs: {}; \
             its outputs: {}), while the {} has inputs {} and outputs {}{swapped}",
            plant.0,
            names(&plant.1.inputs),
            names(&plant.1.outputs),
            ctrl.0,
            names(&ctrl.1.inputs),
            names(&ctrl.1.outputs),
        );
    }
    Ok(())
}

struct Loop<'a, P: Slave, C: Slave> {
    plant: &'a mut P,
    ctrl: &'a mut C,
    links: Links,
    y: Vec<f64>,
    u: Vec<f64>,
    rec: Recorder,
    /// Where each input U of the plant is in the controller's part of the row.
    u_in_row: Vec<usize>,
    /// Where each output Y of the plant is in the plant's part of the row, when the plant's
    /// outputs are read once per step (they depend on no input).
    y_in_row: Option<Vec<usize>>,
}

impl<'a, P: Slave, C: Slave> Loop<'a, P, C> {
    /// Connects the two slaves by name.
    fn new(plant: &'a mut P, ctrl: &'a mut C) -> Result<Self> {
        let (ctrl_u, plant_u) = link(
            (plant.label(), plant.variables()),
            (ctrl.label(), ctrl.variables()),
        )?;
        let (plant_y, ctrl_y) = link(
            (ctrl.label(), ctrl.variables()),
            (plant.label(), plant.variables()),
        )?;
        let rec = Recorder::new(&*plant, &*ctrl);
        let u_in_row = ctrl_u
            .iter()
            .map(|vr| rec.ctrl_vrs.iter().position(|o| o == vr))
            .collect::<Option<Vec<usize>>>()
            .context("a linked controller output is not among its Real outputs")?;
        let y_in_row = match plant.outputs_independent_of_inputs() {
            true => plant_y
                .iter()
                .map(|vr| rec.plant_vrs.iter().position(|o| o == vr))
                .collect::<Option<Vec<usize>>>(),
            false => None,
        };
        Ok(Loop {
            y: vec![0.0; plant_y.len()],
            u: vec![0.0; ctrl_u.len()],
            rec,
            u_in_row,
            y_in_row,
            links: Links {
                plant_y,
                ctrl_y,
                plant_u,
            },
            plant,
            ctrl,
        })
    }

    fn init(&mut self, stop: f64) -> Result<()> {
        let (p, c) = (&mut *self.plant, &mut *self.ctrl);
        p.init(0.0, stop)
            .with_context(|| format!("{}: initialisation failed", p.label()))?;
        c.init(0.0, stop)
            .with_context(|| format!("{}: initialisation failed", c.label()))
    }

    /// Y to the controller: read alone, or with every plant output into the row when they do
    /// not depend on the plant's input (module doc).
    fn plant_to_ctrl(&mut self, t: f64) -> Result<()> {
        let (l, r) = (&self.links, &mut self.rec);
        match &self.y_in_row {
            Some(at) => {
                let p = &mut r.row[..r.plant_vrs.len()];
                get(self.plant, &r.plant_vrs, p, t)?;
                for (y, &i) in self.y.iter_mut().zip(at) {
                    *y = p[i];
                }
            }
            None => get(self.plant, &l.plant_y, &mut self.y, t)?,
        }
        set(self.ctrl, &l.ctrl_y, &self.y, t)
    }

    /// Reads every Real output of the controller into the row (U among them), sets U on the
    /// plant, then reads the plant's outputs into the row unless they were read with Y.
    fn ctrl_to_plant(&mut self, t: f64) -> Result<()> {
        let r = &mut self.rec;
        let (p, c) = r.row.split_at_mut(r.plant_vrs.len());
        get(self.ctrl, &r.ctrl_vrs, c, t)?;
        for (u, &i) in self.u.iter_mut().zip(&self.u_in_row) {
            *u = c[i];
        }
        set(self.plant, &self.links.plant_u, &self.u, t)?;
        match self.y_in_row {
            Some(_) => Ok(()),
            None => get(self.plant, &r.plant_vrs, p, t),
        }
    }

    /// One communication step t -> t1 in the order of `coupling` (module doc).
    fn step(&mut self, coupling: Coupling, t: f64, t1: f64) -> Result<()> {
        let h = t1 - t;
        match coupling {
            Coupling::GaussSeidel => {
                step(self.plant, t, h)?;
                self.plant_to_ctrl(t1)?;
                step(self.ctrl, t, h)?;
                self.ctrl_to_plant(t1)
            }
            Coupling::Jacobi => {
                step(self.plant, t, h)?;
                step(self.ctrl, t, h)?;
                self.plant_to_ctrl(t1)?;
                self.ctrl_to_plant(t1)
            }
        }
    }

    fn terminate(&mut self, t_end: f64) -> Result<()> {
        let (p, c) = (&mut *self.plant, &mut *self.ctrl);
        p.terminate()
            .with_context(|| format!("{}: fmi2Terminate failed at t = {t_end}", p.label()))?;
        c.terminate()
            .with_context(|| format!("{}: fmi2Terminate failed at t = {t_end}", c.label()))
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

/// The row of a [`Record`]: every Real output of the plant, then of the controller.
struct Recorder {
    plant_vrs: Vec<u32>,
    ctrl_vrs: Vec<u32>,
    row: Vec<f64>,
    signals: Vec<(Source, String)>,
}

impl Recorder {
    fn new(plant: &dyn Slave, ctrl: &dyn Slave) -> Self {
        let mut signals = Vec::new();
        let mut vrs = |s: &dyn Slave, source| {
            s.variables()
                .outputs
                .iter()
                .map(|(name, vr)| {
                    signals.push((source, name.clone()));
                    *vr
                })
                .collect::<Vec<u32>>()
        };
        let plant_vrs = vrs(plant, Source::Plant);
        let ctrl_vrs = vrs(ctrl, Source::Controller);
        let row = vec![0.0; plant_vrs.len() + ctrl_vrs.len()];
        Recorder {
            plant_vrs,
            ctrl_vrs,
            row,
            signals,
        }
    }
}

/// Runs the closed loop from 0 to `opts.stop` (see the module doc for the exact order of calls)
/// and returns every row in memory.
pub fn run<P: Slave, C: Slave>(
    plant: &mut P,
    ctrl: &mut C,
    opts: &SimOptions,
) -> Result<Trajectory> {
    let mut traj = Trajectory::default();
    run_into(plant, ctrl, opts, &mut traj)?;
    Ok(traj)
}

/// [`run`], handing each row to `out` as it is recorded (nothing is kept here). Stops with an
/// error at the next step after Ctrl-C or SIGTERM ([`crate::interrupt`]).
pub fn run_into<P: Slave, C: Slave>(
    plant: &mut P,
    ctrl: &mut C,
    opts: &SimOptions,
    out: &mut dyn Record,
) -> Result<()> {
    let grid = Grid::new(opts.step, opts.stop)?;
    let mut lp = Loop::new(plant, ctrl)?;
    out.begin(&lp.rec.signals, grid.steps() + 1)?;
    lp.init(opts.stop)?;
    lp.plant_to_ctrl(0.0)?;
    lp.ctrl_to_plant(0.0)?;
    out.row(0.0, &lp.rec.row)?;
    let mut progress = Progress::new(opts.progress, grid.steps());
    for k in 0..grid.steps() {
        let (t, t1) = (grid.t(k), grid.t(k + 1));
        // The message is formatted only when a signal came (not once per step).
        if crate::interrupt::requested() {
            crate::interrupt::check(&format!("at t = {t}"))?;
        }
        lp.step(opts.coupling, t, t1)?;
        out.row(t1, &lp.rec.row)?;
        progress.tick(k + 1);
    }
    drop(progress);
    lp.terminate(grid.t(grid.steps()))
}
