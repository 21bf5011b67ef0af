//! The coupling logic of the master with two in-memory slaves whose closed loop is computed here
//! by hand: a discrete integrator plant and a latch-and-gain controller.

use tsfmu::cosim as simulate;

use anyhow::{bail, Result};
use simulate::master::{grid, run, Slave, Variables};
use simulate::{Coupling, SimOptions, Source};
use std::cell::RefCell;
use std::rc::Rc;

type Log = Rc<RefCell<Vec<String>>>;

fn vars(inputs: &[(&str, u32)], outputs: &[(&str, u32)]) -> Variables {
    let own = |v: &[(&str, u32)]| v.iter().map(|(n, r)| (n.to_string(), *r)).collect();
    Variables {
        inputs: own(inputs),
        outputs: own(outputs),
    }
}

/// The dynamics of one in-memory slave: vr 0 is its one input, the other vrs its outputs.
trait Dynamics {
    fn set_input(&mut self, v: f64);
    fn output(&self, vr: u32) -> Option<f64>;
    fn step(&mut self, t: f64, h: f64) -> Result<()>;
}

/// x_{k+1} = x_k + h u; outputs y[1] = x[1] = x. vr 0: u[1], 1: y[1], 2: x[1].
struct Integrator {
    x: f64,
    u: f64,
    steps: Vec<(f64, f64)>,
}

/// z_{k+1} = y (the input during the step); output u[1] = -g z - d y, x_hat[1] = z.
/// vr 0: y[1], 1: u[1], 2: x_hat[1].
struct Latch {
    z: f64,
    y: f64,
    g: f64,
    d: f64,
    fail_at: Option<f64>,
}

impl Dynamics for Integrator {
    fn set_input(&mut self, v: f64) {
        self.u = v;
    }
    fn output(&self, vr: u32) -> Option<f64> {
        matches!(vr, 1 | 2).then_some(self.x)
    }
    fn step(&mut self, t: f64, h: f64) -> Result<()> {
        self.steps.push((t, h));
        self.x += h * self.u;
        Ok(())
    }
}

impl Dynamics for Latch {
    fn set_input(&mut self, v: f64) {
        self.y = v;
    }
    fn output(&self, vr: u32) -> Option<f64> {
        match vr {
            1 => Some(-self.g * self.z - self.d * self.y),
            2 => Some(self.z),
            _ => None,
        }
    }
    fn step(&mut self, t: f64, _h: f64) -> Result<()> {
        if self.fail_at == Some(t) {
            bail!("status fmi2Error");
        }
        self.z = self.y;
        Ok(())
    }
}

/// A slave in memory: its dynamics, and each call logged as "<role>.<call>".
struct Mem<D> {
    role: &'static str,
    label: String,
    vars: Variables,
    log: Log,
    dy: D,
}

impl<D> Mem<D> {
    /// `role` with its input (vr 0) and its two outputs (vrs 1 and 2).
    fn new(role: &'static str, (input, outputs): (&str, [&str; 2]), log: &Log, dy: D) -> Self {
        Mem {
            role,
            label: format!("{role} FMU mem"),
            vars: vars(&[(input, 0)], &[(outputs[0], 1), (outputs[1], 2)]),
            log: log.clone(),
            dy,
        }
    }
    fn note(&self, call: &str) {
        self.log.borrow_mut().push(format!("{}.{call}", self.role));
    }
}

impl<D: Dynamics> Slave for Mem<D> {
    fn label(&self) -> &str {
        &self.label
    }
    fn variables(&self) -> &Variables {
        &self.vars
    }
    fn init(&mut self, _: f64, _: f64) -> Result<()> {
        self.note("init");
        Ok(())
    }
    fn set_real(&mut self, vrs: &[u32], v: &[f64]) -> Result<()> {
        self.note("set");
        for (r, v) in vrs.iter().zip(v) {
            match r {
                0 => self.dy.set_input(*v),
                _ => bail!("vr {r} is not an input"),
            }
        }
        Ok(())
    }
    fn get_real(&mut self, vrs: &[u32], v: &mut [f64]) -> Result<()> {
        for (r, v) in vrs.iter().zip(v.iter_mut()) {
            let Some(out) = self.dy.output(*r) else {
                bail!("vr {r} is not an output");
            };
            *v = out;
        }
        Ok(())
    }
    /// A failing step is not logged (the run stops there).
    fn do_step(&mut self, t: f64, h: f64) -> Result<()> {
        self.dy.step(t, h)?;
        self.note("do_step");
        Ok(())
    }
    fn terminate(&mut self) -> Result<()> {
        self.note("terminate");
        Ok(())
    }
}

const X0: f64 = 1.0;
const Z0: f64 = 0.25;
const G: f64 = 2.0;

fn pair(d: f64) -> (Mem<Integrator>, Mem<Latch>, Log) {
    let log: Log = Rc::default();
    let plant = Integrator {
        x: X0,
        u: f64::NAN,
        steps: Vec::new(),
    };
    let plant = Mem::new("plant", ("u[1]", ["y[1]", "x[1]"]), &log, plant);
    let ctrl = Latch {
        z: Z0,
        y: f64::NAN,
        g: G,
        d,
        fail_at: None,
    };
    let ctrl = Mem::new("controller", ("y[1]", ["u[1]", "x_hat[1]"]), &log, ctrl);
    (plant, ctrl, log)
}

fn opts(step: f64, stop: f64, coupling: Coupling) -> SimOptions {
    SimOptions {
        step,
        stop,
        coupling,
        ..SimOptions::default()
    }
}

/// The documented step size of step k: t_{k+1} - t_k with t_k = k h (not h itself).
fn h_k(h: f64, k: usize) -> f64 {
    (k + 1) as f64 * h - k as f64 * h
}

fn xs(traj: &simulate::Trajectory) -> Vec<f64> {
    traj.get(Source::Plant, "x[1]").unwrap().to_vec()
}

/// Ten steps of h with feed-through d: the master's x[1] and u[1] are the hand-computed ones
/// (returned: the trajectory and x). By hand: u_0 = -g z0 - d x0; x_{k+1} = x_k + h_k u_k;
/// u_{k+1} = -g z_{k+1} - d x_{k+1}, where the controller latched z_{k+1} = y during its step:
/// x_{k+1} with Gauss-Seidel, x_k with Jacobi (a one-step delay Gauss-Seidel does not have).
fn matches_by_hand(h: f64, d: f64, coupling: Coupling) -> (simulate::Trajectory, Vec<f64>) {
    let (mut p, mut c, _) = pair(d);
    let traj = run(&mut p, &mut c, &opts(h, 1.0, coupling)).unwrap();
    let (mut x, mut u) = (vec![X0], vec![-G * Z0 - d * X0]);
    for k in 0..10 {
        x.push(x[k] + h_k(h, k) * u[k]);
        let z = match coupling {
            Coupling::GaussSeidel => x[k + 1],
            Coupling::Jacobi => x[k],
        };
        u.push(-G * z - d * x[k + 1]);
    }
    assert_eq!(xs(&traj), x, "{coupling:?}");
    assert_eq!(
        traj.get(Source::Controller, "u[1]").unwrap(),
        &u[..],
        "{coupling:?}"
    );
    (traj, x)
}

#[test]
fn gauss_seidel_matches_the_hand_computed_loop() {
    let (traj, x) = matches_by_hand(0.1, 0.5, Coupling::GaussSeidel);
    // x_hat = z: z0, then the latched x_{k+1}.
    let z: Vec<f64> = std::iter::once(Z0).chain(x[1..].iter().copied()).collect();
    assert_eq!(traj.get(Source::Controller, "x_hat[1]").unwrap(), &z[..]);
}

#[test]
fn gauss_seidel_closed_form_without_feedthrough() {
    let h = 0.05;
    let (mut p, mut c, _) = pair(0.0);
    let traj = run(&mut p, &mut c, &opts(h, 1.0, Coupling::GaussSeidel)).unwrap();
    // x_1 = x0 - g h z0, then x_k = x_1 (1 - g h)^(k-1).
    let x = xs(&traj);
    assert_eq!(x.len(), 21);
    for (k, xk) in x.iter().enumerate().skip(1) {
        let exact = (X0 - G * h * Z0) * (1.0 - G * h).powi(k as i32 - 1);
        assert!((xk - exact).abs() < 1e-14, "k = {k}: {xk} vs {exact}");
    }
}

#[test]
fn jacobi_uses_the_values_of_t_k_and_differs_from_gauss_seidel() {
    let (h, d) = (0.1, 0.5);
    let (jac, _) = matches_by_hand(h, d, Coupling::Jacobi);

    let (mut p, mut c, _) = pair(d);
    let gs = run(&mut p, &mut c, &opts(h, 1.0, Coupling::GaussSeidel)).unwrap();
    // Same first step (both use u_0), different from the second on.
    assert_eq!(xs(&gs)[..2], xs(&jac)[..2]);
    assert!((xs(&gs)[2] - xs(&jac)[2]).abs() > 1e-3);
}

#[test]
fn order_of_calls_is_the_documented_one() {
    let seq = |coupling| {
        let (mut p, mut c, log) = pair(0.5);
        run(&mut p, &mut c, &opts(0.5, 1.0, coupling)).unwrap();
        let v = log.borrow().clone();
        v
    };
    let start = [
        "plant.init",
        "controller.init",
        "controller.set",
        "plant.set",
    ];
    let gs = seq(Coupling::GaussSeidel);
    let step_gs = [
        "plant.do_step",
        "controller.set",
        "controller.do_step",
        "plant.set",
    ];
    let end = ["plant.terminate", "controller.terminate"];
    let expect: Vec<&str> = start
        .iter()
        .chain(&step_gs)
        .chain(&step_gs)
        .chain(&end)
        .copied()
        .collect();
    assert_eq!(gs, expect);
    let jac = seq(Coupling::Jacobi);
    let step_j = [
        "plant.do_step",
        "controller.do_step",
        "controller.set",
        "plant.set",
    ];
    let expect: Vec<&str> = start
        .iter()
        .chain(&step_j)
        .chain(&step_j)
        .chain(&end)
        .copied()
        .collect();
    assert_eq!(jac, expect);
}

#[test]
fn communication_points_are_k_times_h_without_drift() {
    let h = 1e-3;
    let (mut p, mut c, _) = pair(0.0);
    let traj = run(&mut p, &mut c, &opts(h, 10.0, Coupling::GaussSeidel)).unwrap();
    assert_eq!(traj.len(), 10_001);
    for (k, t) in traj.t.iter().enumerate() {
        assert_eq!(*t, k as f64 * h, "row {k}");
    }
    // Accumulating h would be off by ~1e-12 by now; k*h is exact at the end.
    assert_eq!(*traj.t.last().unwrap(), 10.0);
    assert_eq!(p.dy.steps.len(), 10_000);
    for (k, (t, hk)) in p.dy.steps.iter().enumerate() {
        assert_eq!(*t, traj.t[k]);
        assert_eq!(*hk, traj.t[k + 1] - traj.t[k]);
    }
    // Every recorded signal has one value per row.
    assert!(traj.signals.iter().all(|s| s.values.len() == traj.len()));
    assert_eq!(traj.signals.len(), 4);
}

#[test]
fn grid_ends_exactly_at_stop() {
    assert_eq!(grid(0.1, 0.25).unwrap(), [0.0, 0.1, 0.2, 0.25]);
    // 0.3 / 0.1 = 2.9999999999999996 counts as 3 steps, not 4.
    assert_eq!(grid(0.1, 0.3).unwrap(), [0.0, 0.1, 0.2, 0.3]);
    assert_eq!(grid(1.0, 0.5).unwrap(), [0.0, 0.5]);
    for (h, stop) in [
        (0.0, 1.0),
        (-1e-3, 1.0),
        (f64::NAN, 1.0),
        (1e-3, 0.0),
        (1e-3, f64::INFINITY),
    ] {
        assert!(grid(h, stop).is_err(), "h = {h}, stop = {stop}");
    }
    let e = grid(0.0, 1.0).unwrap_err().to_string();
    assert!(e.contains("step") && e.contains('0'), "{e}");
}

#[test]
fn a_missing_coupling_variable_is_named() {
    let (mut p, mut c, _) = pair(0.0);
    c.vars = vars(&[("y[1]", 0), ("y[2]", 3)], &[("u[1]", 1), ("x_hat[1]", 2)]);
    let e = format!(
        "{:#}",
        run(&mut p, &mut c, &SimOptions::default()).unwrap_err()
    );
    assert!(
        e.contains("`y[2]`") && e.contains("controller FMU mem") && e.contains("plant FMU mem"),
        "{e}"
    );
    assert!(
        e.contains("y[1], x[1]"),
        "lists the outputs that exist: {e}"
    );

    let (mut p, mut c, _) = pair(0.0);
    p.vars = vars(&[("u[1]", 0), ("w[1]", 5)], &[("y[1]", 1), ("x[1]", 2)]);
    let e = format!(
        "{:#}",
        run(&mut p, &mut c, &SimOptions::default()).unwrap_err()
    );
    assert!(e.contains("`w[1]`") && e.contains("input"), "{e}");
}

#[test]
fn a_failing_step_names_the_fmu_the_function_and_t() {
    let h = 0.1;
    let (mut p, mut c, log) = pair(0.0);
    let t_fail = 3.0 * h;
    c.dy.fail_at = Some(t_fail);
    let e = format!(
        "{:#}",
        run(&mut p, &mut c, &opts(h, 1.0, Coupling::GaussSeidel)).unwrap_err()
    );
    assert!(e.contains("controller FMU mem"), "{e}");
    assert!(e.contains("fmi2DoStep"), "{e}");
    assert!(e.contains(&format!("t = {t_fail}")), "{e}");
    assert!(e.contains("fmi2Error"), "{e}");
    // The run stopped there: three controller steps done, no terminate.
    let l = log.borrow();
    assert_eq!(l.iter().filter(|s| *s == "controller.do_step").count(), 3);
    assert!(!l.iter().any(|s| s.ends_with("terminate")));
}
