//! The exported FMUs loaded by the `fmi` importer (unpacked, dlopened, called through the C
//! API): the paper loop with Jacobi coupling equals the monolithic runtime loop
//! (`ts_model::runtime::closed_loop::simulate`) and converges, also with Gauss-Seidel coupling;
//! the three_state FMUs instantiate, initialise and step. Prints the cost of a controller doStep.

use crate::common::*;
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::fmi2::Fmi2Res;
use fmi::traits::FmiImport;
use std::path::Path;
use std::time::{Duration, Instant};
use ts_model::runtime::closed_loop::{simulate, MonolithicOptions};

const H: f64 = 1e-3;

fn ok(r: Result<Fmi2Res, fmi::fmi2::Fmi2Error>, what: &str) {
    assert!(matches!(r, Ok(Fmi2Res::OK)), "{what}: {r:?}");
}

struct Slave {
    import: Fmi2Import,
    inst: Option<InstanceCS>,
}

impl Slave {
    fn load(fmu: &Path, name: &str) -> Slave {
        let import: Fmi2Import = fmi::import::from_path(fmu).unwrap();
        let inst = import.instantiate_cs(name, false, false).unwrap();
        Slave {
            import,
            inst: Some(inst),
        }
    }
    fn i(&mut self) -> &mut InstanceCS {
        self.inst.as_mut().unwrap()
    }
    /// Value references of `base[1..=n]`.
    fn vrs(&self, base: &str, n: usize) -> Vec<u32> {
        let vars = &self.import.model_description().model_variables.variables;
        (1..=n)
            .map(|k| {
                let name = format!("{base}[{k}]");
                vars.iter()
                    .find(|v| v.name == name)
                    .unwrap_or_else(|| panic!("no variable {name}"))
                    .value_reference
            })
            .collect()
    }
    fn init(&mut self, stop: f64) {
        let i = self.i();
        ok(
            Common::setup_experiment(i, None, 0.0, Some(stop)),
            "fmi2SetupExperiment",
        );
        ok(
            Common::enter_initialization_mode(i),
            "fmi2EnterInitializationMode",
        );
        ok(
            Common::exit_initialization_mode(i),
            "fmi2ExitInitializationMode",
        );
    }
    fn get(&mut self, vrs: &[u32]) -> Vec<f64> {
        let mut v = vec![0.0; vrs.len()];
        ok(Common::get_real(self.i(), vrs, &mut v), "fmi2GetReal");
        v
    }
    fn set(&mut self, vrs: &[u32], v: &[f64]) {
        ok(Common::set_real(self.i(), vrs, v), "fmi2SetReal");
    }
    fn step(&mut self, t: f64, h: f64) {
        ok(self.i().do_step(t, h, true), &format!("doStep at {t}"));
    }
}

impl Drop for Slave {
    // The instance goes before the unpacked folder of `import`.
    fn drop(&mut self) {
        self.inst.take();
    }
}

struct Run {
    /// Rows at t_k = k h: x, x_hat, u.
    x: Vec<Vec<f64>>,
    x_hat: Vec<Vec<f64>>,
    u: Vec<Vec<f64>>,
    ctrl_step_time: Duration,
}

/// The loop as the built-in master runs it (src/cosim/master.rs): exchange, record, then
/// Jacobi (both step with the values of t_k) or Gauss-Seidel (plant, exchange y, controller).
fn co_simulate(dir: &Path, nx: usize, ny: usize, nu: usize, t_end: f64, jacobi: bool) -> Run {
    let mut plant = Slave::load(&dir.join("plant.fmu"), "plant");
    let mut ctrl = Slave::load(&dir.join("controller.fmu"), "controller");
    let (py, pu, px) = (plant.vrs("y", ny), plant.vrs("u", nu), plant.vrs("x", nx));
    let (cy, cu, cx) = (ctrl.vrs("y", ny), ctrl.vrs("u", nu), ctrl.vrs("x_hat", nx));
    plant.init(t_end);
    ctrl.init(t_end);
    let n = (t_end / H).round() as usize;
    let mut run = Run {
        x: Vec::new(),
        x_hat: Vec::new(),
        u: Vec::new(),
        ctrl_step_time: Duration::ZERO,
    };
    let exchange = |plant: &mut Slave, ctrl: &mut Slave| {
        let y = plant.get(&py);
        ctrl.set(&cy, &y);
        let u = ctrl.get(&cu);
        plant.set(&pu, &u);
        u
    };
    let mut u = exchange(&mut plant, &mut ctrl);
    for k in 0..=n {
        run.x.push(plant.get(&px));
        run.x_hat.push(ctrl.get(&cx));
        run.u.push(u.clone());
        if k == n {
            break;
        }
        let t = k as f64 * H;
        let h = ((k + 1) as f64 * H).min(t_end) - t;
        plant.step(t, h);
        if !jacobi {
            let y = plant.get(&py);
            ctrl.set(&cy, &y);
        }
        let t0 = Instant::now();
        ctrl.step(t, h);
        run.ctrl_step_time += t0.elapsed();
        u = exchange(&mut plant, &mut ctrl);
    }
    run
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

#[test]
fn paper_loop_through_the_real_binaries_equals_the_runtime_loop_and_converges() {
    let (dir, _) = export("loop", &[]);
    let jac = co_simulate(&dir, 2, 1, 1, 10.0, true);
    let model = ts_model::TsModel::paper();
    let gains = ts_model::runtime::closed_loop::published_gains(&model).unwrap();
    let reference = simulate(&model, &gains, &MonolithicOptions::default()).unwrap();
    assert_eq!(jac.x.len(), reference.len());
    for k in 0..reference.len() {
        assert_eq!(jac.x[k], reference.x_at(k), "x at step {k}");
        assert_eq!(jac.x_hat[k], reference.x_hat_at(k), "x_hat at step {k}");
        assert_eq!(jac.u[k], reference.u_at(k), "u at step {k}");
    }
    let last = jac.x.len() - 1;
    let e: Vec<f64> = jac.x[last]
        .iter()
        .zip(&jac.x_hat[last])
        .map(|(a, b)| a - b)
        .collect();
    assert!(
        norm(&jac.x[last]) < 1e-3 && norm(&e) < 1e-3,
        "x(10) = {:?}, e = {e:?}",
        jac.x[last]
    );
    let per_step = jac.ctrl_step_time / (jac.x.len() as u32 - 1);
    eprintln!("controller fmi2DoStep at h = 1 ms (10 observer sub-steps): {per_step:?} per step");

    let gs = co_simulate(&dir, 2, 1, 1, 10.0, false);
    let last = gs.x.len() - 1;
    let peak = gs.x.iter().map(|x| norm(x)).fold(0.0, f64::max);
    assert!(
        norm(&gs.x[last]) < 1e-3,
        "Gauss-Seidel: x(10) = {:?}",
        gs.x[last]
    );
    assert!(peak < 5.0, "Gauss-Seidel: peak ||x|| = {peak}");
    assert_ne!(
        gs.x[100], jac.x[100],
        "the two couplings are different loops"
    );
}

#[test]
fn three_state_fmus_instantiate_initialise_and_step() {
    let dir = temp("three-loop-design");
    let design = dir.join("design.json").display().to_string();
    let model_path = example("three_state.toml");
    assert!(tsfmu(&["design", &model_path, "--out", &design])
        .status
        .success());
    let (out, _) = export("three-loop", &[&model_path, "--design", &design]);
    let run = co_simulate(&out, 3, 2, 2, 2.0, true);
    let model = ts_model::file::load_model(Path::new(&model_path)).unwrap();
    let file: ts_model::design_file::DesignFile =
        serde_json::from_slice(&std::fs::read(&design).unwrap()).unwrap();
    let opts = MonolithicOptions {
        t_end: 2.0,
        ..MonolithicOptions::default()
    };
    let reference = simulate(&model, &file.gains, &opts).unwrap();
    let last = reference.len() - 1;
    assert_eq!(run.x.len(), reference.len());
    assert_eq!(run.x[last], reference.x_at(last));
    assert_eq!(run.x_hat[last], reference.x_hat_at(last));
    assert!(
        run.u[1..].iter().any(|u| u.iter().all(|v| *v != 0.0)),
        "both inputs act"
    );
    assert!(
        norm(&run.x[last]) < norm(&run.x[0]),
        "{:?} -> {:?}",
        run.x[0],
        run.x[last]
    );
}
