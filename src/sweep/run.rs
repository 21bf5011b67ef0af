//! The worker threads: each unpacks the FMUs once, keeps one plant and one controller instance
//! per controller variant, and takes the next scenario from a shared counter; the main thread
//! appends the finished rows to the partial table and draws the progress bar.

use super::export::Prepared;
use super::metrics::{self, Metrics};
use super::plan::Scenario;
use super::slave::{Kind, SharedFmu, SweepSlave};
use super::spec::{Role, Spec};
use super::table::{self, Layout};
use crate::cosim::{master, SimOptions};
use anyhow::Result;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::Instant;

pub struct Outcome {
    /// Every row so far, by scenario id.
    pub rows: BTreeMap<usize, String>,
    /// Scenarios run by this invocation, and its wall time [s].
    pub ran: usize,
    pub wall: f64,
}

type Setter = (u32, Kind, f64);

/// One thread's FMUs and instances.
struct Worker<'a> {
    settings: &'a metrics::Settings,
    opts: SimOptions,
    plant_fmu: SharedFmu,
    ctrl_fmus: Vec<SharedFmu>,
    plant: Option<SweepSlave>,
    ctrls: Vec<Option<SweepSlave>>,
    plant_fixed: Vec<Setter>,
    ctrl_fixed: Vec<Vec<Setter>>,
    /// Per vary entry: its role and (value reference, type) in the plant / in each controller.
    vary: Vec<(Role, Vec<(u32, Kind)>)>,
    /// The last run's rows, reused so that a run allocates no new trajectory.
    traj: crate::cosim::Trajectory,
}

impl<'a> Worker<'a> {
    fn new(spec: &'a Spec, p: &'a Prepared) -> Result<Self> {
        let (plant_fmu, ctrl_fmus) = p.open_fmus(SharedFmu::open)?;
        let fixed = |f: &SharedFmu, set: &[(String, f64)]| -> Result<Vec<Setter>> {
            set.iter()
                .map(|(n, v)| f.lookup(n).map(|(vr, k)| (vr, k, *v)))
                .collect()
        };
        let plant_fixed = fixed(&plant_fmu, &spec.set_plant)?;
        let ctrl_fixed = ctrl_fmus
            .iter()
            .map(|c| fixed(c, &spec.set_controller))
            .collect::<Result<_>>()?;
        let vary = spec
            .vary
            .iter()
            .map(|v| {
                let refs = match v.role {
                    Role::Plant => vec![plant_fmu.lookup(&v.name)?],
                    Role::Controller => ctrl_fmus
                        .iter()
                        .map(|c| c.lookup(&v.name))
                        .collect::<Result<_>>()?,
                };
                Ok((v.role, refs))
            })
            .collect::<Result<_>>()?;
        let n = ctrl_fmus.len();
        Ok(Worker {
            settings: &p.settings,
            opts: SimOptions {
                step: spec.step,
                stop: spec.stop,
                coupling: spec.coupling,
                progress: false,
                ..SimOptions::default()
            },
            plant_fmu,
            ctrl_fmus,
            plant: None,
            ctrls: (0..n).map(|_| None).collect(),
            plant_fixed,
            ctrl_fixed,
            vary,
            traj: crate::cosim::Trajectory::default(),
        })
    }

    /// The run's metrics, or (status, message) of the first call that failed.
    fn run(&mut self, s: &Scenario) -> Result<Metrics, (String, String)> {
        let failed = |e: anyhow::Error| ("failed".to_string(), format!("{e:#}"));
        if self.plant.is_none() {
            self.plant = Some(self.plant_fmu.instantiate().map_err(failed)?);
        }
        let v = s.variant;
        if self.ctrls[v].is_none() {
            self.ctrls[v] = Some(self.ctrl_fmus[v].instantiate().map_err(failed)?);
        }
        let result = self.run_on(s);
        if result.is_err() {
            // A failed instance is not reused: the next run gets fresh ones.
            self.plant = None;
            self.ctrls[v] = None;
        }
        result
    }

    fn run_on(&mut self, s: &Scenario) -> Result<Metrics, (String, String)> {
        let v = s.variant;
        let (Some(plant), Some(ctrl)) = (self.plant.as_mut(), self.ctrls[v].as_mut()) else {
            unreachable!("instantiated by run")
        };
        let traj = &mut self.traj;
        let r = (|| -> Result<()> {
            plant.prepare()?;
            ctrl.prepare()?;
            // Plant first, then controller; fixed values, then the varied ones in spec order.
            for &(vr, k, x) in &self.plant_fixed {
                plant.set_value(vr, k, x)?;
            }
            for (i, (role, refs)) in self.vary.iter().enumerate() {
                if *role == Role::Plant {
                    plant.set_value(refs[0].0, refs[0].1, s.values[i])?;
                }
            }
            for &(vr, k, x) in &self.ctrl_fixed[v] {
                ctrl.set_value(vr, k, x)?;
            }
            for (i, (role, refs)) in self.vary.iter().enumerate() {
                if *role == Role::Controller {
                    ctrl.set_value(refs[v].0, refs[v].1, s.values[i])?;
                }
            }
            master::run_into(plant, ctrl, &self.opts, traj)
        })();
        match r {
            Ok(()) => Ok(metrics::compute(&self.traj, self.settings)),
            Err(e) => Err(
                match plant.failure.clone().or_else(|| ctrl.failure.clone()) {
                    Some(f) => (f.status.to_string(), f.message),
                    None => ("failed".to_string(), format!("{e:#}")),
                },
            ),
        }
    }
}

#[allow(clippy::too_many_arguments)]
pub fn run(
    spec: &Spec,
    prepared: &Prepared,
    layout: &Layout,
    plan: &[Scenario],
    out: &Path,
    threads: usize,
    limit: Option<usize>,
    progress: bool,
) -> Result<Outcome> {
    let mut rows = table::load_done(out, layout, plan)?;
    let mut todo: Vec<&Scenario> = plan.iter().filter(|s| !rows.contains_key(&s.id)).collect();
    if let Some(l) = limit {
        todo.truncate(l);
    }
    if todo.is_empty() {
        return Ok(Outcome {
            rows,
            ran: 0,
            wall: 0.0,
        });
    }
    let mut partial = table::Partial::open(out, layout, &rows)?;
    let started = Instant::now();
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let threads = threads.min(todo.len()).max(1);
    let bar = progress_bar(progress, todo.len());
    let (tx, rx) = mpsc::channel::<Result<(usize, String)>>();
    let ran = std::thread::scope(|scope| -> Result<usize> {
        for _ in 0..threads {
            let tx = tx.clone();
            let (todo, next, stop) = (&todo, &next, &stop);
            scope.spawn(move || {
                let mut w = match Worker::new(spec, prepared) {
                    Ok(w) => w,
                    Err(e) => {
                        let _ = tx.send(Err(e));
                        return;
                    }
                };
                while !stop.load(Ordering::Relaxed) {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(s) = todo.get(i) else { break };
                    let row = layout.row(s, &w.run(s));
                    if tx.send(Ok((s.id, row))).is_err() {
                        break;
                    }
                }
            });
        }
        drop(tx);
        let mut ran = 0;
        for msg in rx {
            let (id, row) = match msg {
                Ok(r) => r,
                Err(e) => {
                    stop.store(true, Ordering::Relaxed);
                    return Err(e);
                }
            };
            if let Err(e) = partial.append(&row) {
                stop.store(true, Ordering::Relaxed);
                return Err(e);
            }
            rows.insert(id, row);
            ran += 1;
            if let Some(b) = &bar {
                b.set_position(ran as u64);
            }
        }
        Ok(ran)
    });
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let ran = ran?;
    Ok(Outcome {
        rows,
        ran,
        wall: started.elapsed().as_secs_f64(),
    })
}

fn progress_bar(wanted: bool, n: usize) -> Option<ProgressBar> {
    if !wanted || !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = ProgressBar::with_draw_target(Some(n as u64), ProgressDrawTarget::stderr());
    let style = ProgressStyle::with_template(
        "sweep {bar:40} {pos}/{len} runs, {per_sec}, {elapsed} elapsed, eta {eta}",
    )
    .expect("valid progress template");
    bar.set_style(style);
    Some(bar)
}
