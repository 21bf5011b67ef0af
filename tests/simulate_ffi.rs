//! `simulate()` through the real FMI 2.0 C API: two small FMUs built here with the workspace's
//! export layer (fmi2-export) — the integrator plant and the latch-and-gain controller of
//! tests/simulate_master.rs — zipped into .fmu files, loaded by the fmi crate, dlopened, driven.
//! Their closed loop is computed by hand, so the whole path (unpack, instantiate, start values,
//! set/get/doStep order, status and log handling) is checked value by value.
//!
//! The fixture is generated under target/simulate-fixture and built once by a nested cargo.

use tsfmu::cosim as simulate;

use simulate::{simulate, Coupling, SimOptions, Source, Trajectory};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

const MODELS: &str = r#"
use fmi2_export::model_description::{model_guid, ModelInfo, ScalarVariable};
use fmi2_export::{Model, ModelError, StepOutcome, Values};
use std::path::Path;
use std::sync::OnceLock;

pub fn plant_table() -> Vec<ScalarVariable> {
    vec![
        ScalarVariable::real("u[1]", 0).input().start(0.0),
        ScalarVariable::real("y[1]", 1).output().depends_on::<&str>(&[]).initially_depends_on(&["x0[1]"]),
        ScalarVariable::real("x[1]", 2).output().depends_on::<&str>(&[]).initially_depends_on(&["x0[1]"]),
        ScalarVariable::real("x0[1]", 3).parameter().start(1.0),
        ScalarVariable::real("fail_at", 4).parameter().start(-1.0),
        ScalarVariable::real("warn_at", 5).parameter().start(-1.0),
    ]
}

pub fn ctrl_table() -> Vec<ScalarVariable> {
    vec![
        ScalarVariable::real("y[1]", 0).input().start(0.0),
        ScalarVariable::real("u[1]", 1).output().depends_on(&["y[1]"]).initially_depends_on(&["y[1]", "z0", "g", "d"]),
        ScalarVariable::real("x_hat[1]", 2).output().depends_on::<&str>(&[]).initially_depends_on(&["z0"]),
        ScalarVariable::real("z0", 3).parameter().start(0.25),
        ScalarVariable::real("g", 4).parameter().start(2.0),
        ScalarVariable::real("d", 5).parameter().start(0.5),
        ScalarVariable::real("z", 6),
    ]
}

pub fn plant_info() -> ModelInfo { ModelInfo::new("plant", "fixture_plant") }
pub fn ctrl_info() -> ModelInfo { ModelInfo::new("controller", "fixture_ctrl") }

pub fn plant_guid() -> &'static str {
    static G: OnceLock<String> = OnceLock::new();
    G.get_or_init(|| model_guid(&plant_info(), &plant_table(), &[]).unwrap())
}
pub fn ctrl_guid() -> &'static str {
    static G: OnceLock<String> = OnceLock::new();
    G.get_or_init(|| model_guid(&ctrl_info(), &ctrl_table(), &[]).unwrap())
}

/// x_{k+1} = x_k + h u; y = x. Fails (fmi2Error) or warns at t >= fail_at / warn_at if >= 0.
pub struct Plant { vars: Vec<ScalarVariable>, x: f64 }

impl Model for Plant {
    fn instantiate(_: Option<&Path>) -> Result<Self, ModelError> { Ok(Plant { vars: plant_table(), x: 0.0 }) }
    fn variables(&self) -> &[ScalarVariable] { &self.vars }
    fn guid(&self) -> &str { plant_guid() }
    fn initialize(&mut self, _t: f64, v: &mut Values) -> Result<(), ModelError> { self.x = v.real(3); Ok(()) }
    fn calculate_values(&mut self, _t: f64, v: &mut Values) -> Result<(), ModelError> {
        v.set_real(1, self.x);
        v.set_real(2, self.x);
        Ok(())
    }
    fn do_step(&mut self, v: &mut Values, t: f64, h: f64) -> Result<StepOutcome, ModelError> {
        let (f, w) = (v.real(4), v.real(5));
        if f >= 0.0 && t >= f {
            return Err(format!("fixture plant refuses to step at t = {t}").into());
        }
        self.x += h * v.real(0);
        if w >= 0.0 && t >= w {
            return Ok(StepOutcome::Warning(format!("fixture plant warns at t = {t}")));
        }
        Ok(StepOutcome::Ok)
    }
    fn save_state(&self, out: &mut Vec<u8>) { out.extend_from_slice(&self.x.to_le_bytes()); }
    fn restore_state(&mut self, b: &[u8]) -> Result<(), ModelError> {
        if let Ok(b) = <[u8; 8]>::try_from(b) { self.x = f64::from_le_bytes(b); }
        Ok(())
    }
}

/// z_{k+1} = y (the input during the step); u = -g z - d y; x_hat = z.
pub struct Ctrl { vars: Vec<ScalarVariable> }

impl Model for Ctrl {
    fn instantiate(_: Option<&Path>) -> Result<Self, ModelError> { Ok(Ctrl { vars: ctrl_table() }) }
    fn variables(&self) -> &[ScalarVariable] { &self.vars }
    fn guid(&self) -> &str { ctrl_guid() }
    fn initialize(&mut self, _t: f64, v: &mut Values) -> Result<(), ModelError> { v.set_real(6, v.real(3)); Ok(()) }
    fn calculate_values(&mut self, _t: f64, v: &mut Values) -> Result<(), ModelError> {
        let (z, y) = (v.real(6), v.real(0));
        v.set_real(1, -v.real(4) * z - v.real(5) * y);
        v.set_real(2, z);
        Ok(())
    }
    fn do_step(&mut self, v: &mut Values, _t: f64, _h: f64) -> Result<StepOutcome, ModelError> {
        v.set_real(6, v.real(0));
        Ok(StepOutcome::Ok)
    }
}
"#;

const MD_BIN: &str = r#"
fn main() {
    let (mut info, table, guid) = match std::env::args().nth(1).as_deref() {
        Some("plant") => (fixture::plant_info(), fixture::plant_table(), fixture::plant_guid()),
        _ => (fixture::ctrl_info(), fixture::ctrl_table(), fixture::ctrl_guid()),
    };
    info.guid = guid.to_string();
    print!("{}", fixture::fmi2_export::model_description::render(&info, &table).unwrap());
}
"#;

fn manifest() -> String {
    format!(
        r#"[package]
name = "fixture"
version = "0.1.0"
edition = "2021"
publish = false

[dependencies]
fmi2-export = {{ path = "{ROOT}/fmi2" }}

[[example]]
name = "fixture_plant"
crate-type = ["cdylib"]

[[example]]
name = "fixture_ctrl"
crate-type = ["cdylib"]

[workspace]
"#
    )
}

/// (controller.fmu, plant.fmu), built once per test process.
fn fixture() -> &'static (PathBuf, PathBuf) {
    static FMUS: OnceLock<(PathBuf, PathBuf)> = OnceLock::new();
    FMUS.get_or_init(|| {
        let dir = Path::new(ROOT).join("target").join("simulate-fixture");
        let src = dir.join("src");
        std::fs::create_dir_all(src.join("bin")).unwrap();
        std::fs::create_dir_all(dir.join("examples")).unwrap();
        let put = |p: PathBuf, text: &str| {
            // Unchanged files keep their mtime, so the nested build stays a no-op.
            if std::fs::read_to_string(&p).ok().as_deref() != Some(text) {
                std::fs::write(&p, text).unwrap();
            }
        };
        put(dir.join("Cargo.toml"), &manifest());
        put(
            src.join("lib.rs"),
            &format!("pub use fmi2_export;\n{MODELS}"),
        );
        put(src.join("bin").join("md.rs"), MD_BIN);
        put(
            dir.join("examples").join("fixture_plant.rs"),
            "fixture::fmi2_export::export_fmi2!(fixture::Plant);\n",
        );
        put(
            dir.join("examples").join("fixture_ctrl.rs"),
            "fixture::fmi2_export::export_fmi2!(fixture::Ctrl);\n",
        );
        if !dir.join("Cargo.lock").exists() {
            // The workspace's versions, so that the nested build needs no registry.
            std::fs::copy(Path::new(ROOT).join("Cargo.lock"), dir.join("Cargo.lock")).unwrap();
        }
        let target = dir.join("target");
        let out = Command::new(env!("CARGO"))
            .current_dir(&dir)
            .args([
                "build",
                "--release",
                "--offline",
                "--examples",
                "--bins",
                "--target-dir",
            ])
            .arg(&target)
            .env_remove("CARGO_TARGET_DIR")
            .env_remove("RUSTFLAGS")
            .env_remove("CARGO_ENCODED_RUSTFLAGS")
            .output()
            .expect("running cargo for the fixture FMUs");
        assert!(
            out.status.success(),
            "building the fixture FMUs failed:\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let rel = target.join("release");
        let md = |which: &str| {
            let o = Command::new(rel.join("md")).arg(which).output().unwrap();
            assert!(o.status.success());
            String::from_utf8(o.stdout).unwrap()
        };
        let zip = |fmu: &str, id: &str, xml: String| {
            let path = dir.join(fmu);
            let mut z = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
            let o = zip::write::SimpleFileOptions::default();
            z.start_file("modelDescription.xml", o).unwrap();
            z.write_all(xml.as_bytes()).unwrap();
            z.start_file(format!("binaries/linux64/{id}.so"), o)
                .unwrap();
            z.write_all(&std::fs::read(rel.join("examples").join(format!("lib{id}.so"))).unwrap())
                .unwrap();
            z.finish().unwrap();
            path
        };
        (
            zip("controller.fmu", "fixture_ctrl", md("ctrl")),
            zip("plant.fmu", "fixture_plant", md("plant")),
        )
    })
}

fn h_k(h: f64, k: usize) -> f64 {
    (k + 1) as f64 * h - k as f64 * h
}

/// The loop of the fixture by hand, in the documented order (see src/cosim/master.rs).
fn by_hand(
    coupling: Coupling,
    h: f64,
    n: usize,
    x0: f64,
    z0: f64,
    g: f64,
    d: f64,
) -> (Vec<f64>, Vec<f64>) {
    let (mut x, mut u) = (vec![x0], vec![-g * z0 - d * x0]);
    for k in 0..n {
        x.push(x[k] + h_k(h, k) * u[k]);
        // Gauss-Seidel: the controller latched y(t_{k+1}); Jacobi: y(t_k).
        let z = if coupling == Coupling::GaussSeidel {
            x[k + 1]
        } else {
            x[k]
        };
        u.push(-g * z - d * x[k + 1]);
    }
    (x, u)
}

/// The fixture's run on the grid (step, stop), with start values for the plant and the
/// controller by name.
fn run_with(
    (step, stop): (f64, f64),
    plant: &[(&str, f64)],
    controller: &[(&str, f64)],
) -> anyhow::Result<Trajectory> {
    let named = |v: &[(&str, f64)]| v.iter().map(|(n, x)| (n.to_string(), *x)).collect();
    let opts = SimOptions {
        step,
        stop,
        overrides_plant: named(plant),
        overrides_controller: named(controller),
        ..SimOptions::default()
    };
    let (c, p) = fixture();
    simulate(c, p, &opts)
}

#[test]
fn real_fmus_give_the_hand_computed_loop_for_both_couplings() {
    let (c, p) = fixture();
    for coupling in [Coupling::GaussSeidel, Coupling::Jacobi] {
        let opts = SimOptions {
            step: 0.1,
            stop: 1.0,
            coupling,
            ..SimOptions::default()
        };
        let traj = simulate(c, p, &opts).unwrap();
        let (x, u) = by_hand(coupling, 0.1, 10, 1.0, 0.25, 2.0, 0.5);
        assert_eq!(traj.t.len(), 11);
        assert_eq!(
            traj.get(Source::Plant, "x[1]").unwrap(),
            &x[..],
            "{coupling:?}"
        );
        assert_eq!(
            traj.get(Source::Controller, "u[1]").unwrap(),
            &u[..],
            "{coupling:?}"
        );
        // Every Real output of both is recorded, the local z is not.
        let mut names: Vec<String> = traj
            .signals
            .iter()
            .map(|s| format!("{}:{}", s.source, s.name))
            .collect();
        names.sort();
        assert_eq!(
            names,
            [
                "controller:u[1]",
                "controller:x_hat[1]",
                "plant:x[1]",
                "plant:y[1]"
            ]
        );
    }
}

#[test]
fn start_values_reach_the_fmus() {
    let controller = [("g", 1.5), ("z0", 0.0), ("d", 0.0)];
    let traj = run_with((0.05, 0.5), &[("x0[1]", -2.0)], &controller).unwrap();
    let (x, u) = by_hand(Coupling::GaussSeidel, 0.05, 10, -2.0, 0.0, 1.5, 0.0);
    assert_eq!(traj.get(Source::Plant, "x[1]").unwrap(), &x[..]);
    assert_eq!(traj.get(Source::Controller, "u[1]").unwrap(), &u[..]);
    assert_eq!(traj.get(Source::Controller, "x_hat[1]").unwrap()[0], 0.0);
    let csv = simulate::csv::to_csv(&traj).unwrap();
    assert_eq!(csv.lines().next().unwrap(), "t,x1,xh1,u");
    assert_eq!(csv.lines().count(), 12);
}

#[test]
fn an_error_status_names_the_fmu_the_function_t_and_what_the_fmu_said() {
    let e = run_with((0.1, 1.0), &[("fail_at", 0.25)], &[]).unwrap_err();
    let e = format!("{e:#}");
    let t = 3.0 * 0.1;
    assert!(e.contains("plant FMU") && e.contains("plant.fmu"), "{e}");
    assert!(
        e.contains("fmi2DoStep") && e.contains(&format!("t = {t}")),
        "{e}"
    );
    assert!(e.contains("fmi2Error"), "{e}");
    assert!(
        e.contains(&format!("fixture plant refuses to step at t = {t}")),
        "the FMU's own message: {e}"
    );
}

/// fmi2Warning is not an error: the step was done. `tsfmu simulate` prints what the FMU logged
/// for it (`tsfmu: warning: <label>: <text>`, one line per line) and goes on (issue 9, 4: the
/// FMUs warn when the state leaves the region or h exceeds h_max).
#[test]
fn a_warning_status_is_printed_and_the_run_goes_on() {
    let traj = run_with((0.1, 1.0), &[("warn_at", 0.45)], &[]).unwrap();
    assert_eq!(traj.len(), 11);
    let (c, p) = fixture();
    // Through the CLI: one line per warning step (t = 0.5 .. 0.9), on stderr.
    let out = Command::new(env!("CARGO_BIN_EXE_tsfmu"))
        .arg("simulate")
        .args([c, p])
        .args([
            "--step",
            "0.1",
            "--stop",
            "1",
            "--quiet",
            "--set-plant",
            "warn_at=0.45",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    let lines = fmi2_testkit::warning_lines(&out);
    assert_eq!(lines.len(), 5, "{err}");
    assert!(
        lines[0].contains("plant FMU") && lines[0].contains("fixture plant warns at t = 0.5"),
        "{err}"
    );
    assert_eq!(
        simulate::slave::warning_lines("X", &["WARN: a\nb".into(), "ERROR: c".into()]),
        ["tsfmu: warning: X: a", "tsfmu: warning: X: b"]
    );
    assert_eq!(
        simulate::slave::warning_lines("X", &[]),
        ["tsfmu: warning: X: returned fmi2Warning (it logged no message)"]
    );
}

#[test]
fn a_non_settable_start_value_is_refused_by_name() {
    let d = SimOptions::default();
    let e = run_with((d.step, d.stop), &[], &[("z", 1.0)]).unwrap_err();
    let e = format!("{e:#}");
    assert!(
        e.contains("controller FMU") && e.contains("`z`") && e.contains("causality local"),
        "{e}"
    );
}
