//! The controller FMU through its C functions, in-process (the rlib): call order, bad
//! arguments, stepping against the runtime bit for bit, FMU states, reset, numerical faults,
//! tunable parameters, resources.
#![cfg(in_process_host)] // Linux on x86_64, aarch64 (fmi2/build-support)

const API: Api = fmi_api!(tsfmu_controller);

use controller_model::{ControllerData, Layout};
use fmi2_testkit::*;
use std::ptr;
use ts_model::runtime::{Injection, ObserverController};
use tsfmu_controller::*;

const H: f64 = 1e-3;

fn paper() -> (ControllerData, String, Layout) {
    let d = ControllerData::paper_default();
    let guid = d.description().unwrap().info.guid;
    let l = Layout::of(&d.model);
    (d, guid, l)
}

/// The paper instance without resources.
fn instance() -> (Inst, ControllerData, Layout) {
    let (d, guid, l) = paper();
    (Inst::new(&API, &guid, None), d, l)
}

fn vrs(first: u32, n: usize) -> Vec<u32> {
    (first..first + n as u32).collect()
}

/// A measured output that moves, so z, K_z and the injection all change.
fn y_at(t: f64) -> f64 {
    0.5 * (3.0 * t).cos() + 0.1 * (17.0 * t).sin()
}

#[test]
fn call_order_is_checked_and_a_refused_call_changes_nothing() {
    let (f, _, l) = instance();
    assert_eq!(f.step(0.0, H), ERROR);
    assert!(
        f.last_message().contains("Illegal call sequence"),
        "{:?}",
        f.messages()
    );
    assert_eq!(f.exit_init(), ERROR);
    f.init();
    assert_eq!(f.enter_init(), ERROR);
    assert_eq!(f.setup(0.0, None), ERROR);
    // Fixed parameters only before initialisation.
    assert_eq!(f.set_reals(&[l.x_hat0], &[1.0]), ERROR);
    assert_eq!(f.reals(&[l.x_hat0]), [0.0]);
    assert_eq!(f.step(0.0, H), OK);
    assert_eq!(
        f.step(0.5, H),
        ERROR,
        "a step from another time than the FMU's"
    );
    assert_eq!(f.step(H, H), OK);
    assert_eq!(f.terminate(), OK);
    assert_eq!(f.step(2.0 * H, H), ERROR);
}

#[test]
fn null_pointers_nvr_zero_and_unknown_value_references() {
    let (f, _, l) = instance();
    f.init();
    let mut out = [0.0];
    unsafe {
        assert_eq!(
            fmi2GetReal(ptr::null_mut(), &l.u, 1, out.as_mut_ptr()),
            ERROR
        );
        assert_eq!(fmi2GetReal(f.c, ptr::null(), 1, out.as_mut_ptr()), ERROR);
        assert_eq!(fmi2GetReal(f.c, &l.u, 1, ptr::null_mut()), ERROR);
        assert_eq!(fmi2SetReal(f.c, &l.y, 1, ptr::null()), ERROR);
        assert_eq!(fmi2GetReal(f.c, ptr::null(), 0, ptr::null_mut()), OK);
        assert_eq!(fmi2SetReal(f.c, ptr::null(), 0, ptr::null()), OK);
        assert_eq!(fmi2SetInteger(f.c, ptr::null(), 0, ptr::null()), OK);
        assert_eq!(fmi2DoStep(ptr::null_mut(), 0.0, H, 1), ERROR);
    }
    let (s, _) = f.get_reals(&[l.u, 10_000]);
    assert_eq!(s, ERROR);
    assert!(f.last_message().contains("10000"), "{}", f.last_message());
    // An output and a calculated value cannot be set; all-or-nothing on a mixed list.
    assert_eq!(f.set_reals(&[l.y, l.u], &[0.3, 1.0]), ERROR);
    assert_eq!(
        f.reals(&[l.y]),
        [0.0],
        "the valid part of a refused list had an effect"
    );
    // The Integer injection is not a Real.
    assert_eq!(f.get_reals(&[l.injection]).0, ERROR);
    assert_eq!(f.get_integer(l.injection), (OK, Injection::Implicit.code()));
    unsafe {
        let name = std::ffi::CString::new("x").unwrap();
        let guid = std::ffi::CString::new(paper().1).unwrap();
        let c = fmi2Instantiate(
            name.as_ptr(),
            fmi2_export::sys::fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            ptr::null(),
            ptr::null(),
            0,
            0,
        );
        assert!(c.is_null(), "no callbacks must give NULL");
    }
    assert_eq!(f.step(0.0, H), OK, "the instance is still usable");
}

/// Steps the FMU and the runtime side by side. `gauss_seidel`: y(t_{k+1}) is set before the
/// step without reading u in between (so the step must use the u output at t_k); otherwise
/// y(t_k) is set and u read before each step (Jacobi).
fn compare_with_runtime(gauss_seidel: bool) {
    let (f, d, l) = instance();
    let mut oc = ObserverController::new(&d.model, d.gains()).unwrap();
    let (mut x_hat, mut u) = (vec![0.0; 2], vec![0.0]);
    assert_eq!(f.set_reals(&[l.y], &[y_at(0.0)]), OK);
    f.init();
    oc.control(&[y_at(0.0)], &x_hat, &mut u).unwrap();
    assert_eq!(f.reals(&[l.u]), u);
    let out = [l.u, l.x_hat, l.x_hat + 1, l.e_y];
    for k in 0..300 {
        let t = k as f64 * H;
        let (y_k, y_next) = (y_at(t), y_at((k + 1) as f64 * H));
        let y_step = if gauss_seidel {
            assert_eq!(f.set_reals(&[l.y], &[y_next]), OK);
            y_next
        } else {
            y_k
        };
        assert_eq!(f.step(t, H), OK, "{:?}", f.messages());
        oc.step(&mut x_hat, &[y_step], &u, H).unwrap();
        if !gauss_seidel {
            assert_eq!(f.set_reals(&[l.y], &[y_next]), OK);
        }
        oc.control(&[y_next], &x_hat, &mut u).unwrap();
        let got = f.reals(&out);
        let e = y_next - x_hat[1];
        assert_eq!(got, [u[0], x_hat[0], x_hat[1], e], "step {k}");
    }
    assert!(
        x_hat.iter().any(|x| x.abs() > 1e-3),
        "the observer moved: {x_hat:?}"
    );
}

#[test]
fn gauss_seidel_steps_use_the_u_output_at_the_start_bit_for_bit() {
    compare_with_runtime(true);
}

#[test]
fn jacobi_steps_equal_the_runtime_bit_for_bit() {
    compare_with_runtime(false);
}

#[test]
fn u_depends_directly_on_y() {
    let (f, d, l) = instance();
    f.init();
    for k in 0..50 {
        assert_eq!(f.set_reals(&[l.y], &[y_at(k as f64 * H)]), OK);
        assert_eq!(f.step(k as f64 * H, H), OK);
    }
    let x_hat = f.reals(&[l.x_hat, l.x_hat + 1]);
    let mut oc = ObserverController::new(&d.model, d.gains()).unwrap();
    let mut seen = Vec::new();
    for y in [-1.0, 0.2, 1.3] {
        assert_eq!(f.set_reals(&[l.y], &[y]), OK);
        let mut u = [0.0];
        oc.control(&[y], &x_hat, &mut u).unwrap();
        assert_eq!(f.reals(&[l.u]), u, "u = -K_z(y) x_hat (34) at y = {y}");
        seen.push(u[0]);
    }
    assert!(seen[0] != seen[1] && seen[1] != seen[2], "{seen:?}");
}

fn run_with_inputs(f: &Inst, l: &Layout, k0: usize, n: usize) -> Vec<Vec<f64>> {
    f.run_steps((k0, n, H), (l.y, y_at), &[l.u, l.x_hat, l.x_hat + 1, l.e_y])
}

#[test]
fn fmu_state_restore_and_serialization_continue_bit_for_bit() {
    let (f, _, l) = instance();
    f.init();
    run_with_inputs(&f, &l, 0, 100);
    // A tunable parameter changed after the snapshot is restored with it.
    let (g, _, _) = instance();
    g.init();
    let mut bad = f.state_round_trip(&g, (l.alpha, 2.0, 16.0), |i| {
        run_with_inputs(i, &l, 100, 100)
    });
    let mid = bad.len() / 2;
    bad[mid] ^= 0x40;
    assert!(g.deserialize(&bad).is_err());
}

#[test]
fn reset_returns_to_the_start_values() {
    let (f, _, l) = instance();
    f.init();
    let fresh = run_with_inputs(&f, &l, 0, 50);
    assert_eq!(f.set_reals(&[l.alpha], &[3.0]), OK);
    assert_eq!(f.set_integer(l.injection, Injection::Explicit.code()), OK);
    run_with_inputs(&f, &l, 50, 20);
    assert_eq!(f.reset(), OK);
    assert_eq!(f.set_reals(&[l.y], &[0.0]), OK);
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.reals(&[l.alpha]), [16.0]);
    assert_eq!(f.get_integer(l.injection), (OK, Injection::Implicit.code()));
    assert_eq!(f.exit_init(), OK);
    assert_eq!(run_with_inputs(&f, &l, 0, 50), fresh);
}

#[test]
fn non_finite_inputs_are_refused_and_outputs_stay_finite() {
    let (f, _, l) = instance();
    f.init();
    let before = run_with_inputs(&f, &l, 0, 20).pop().unwrap();
    let t = 20.0 * H;
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert_eq!(f.set_reals(&[l.y], &[bad]), ERROR, "y = {bad}");
    }
    assert_eq!(
        f.reals(&[l.y]),
        [y_at(19.0 * H)],
        "a refused set has no effect"
    );
    assert_eq!(f.reals(&[l.u, l.x_hat, l.x_hat + 1, l.e_y]), before);
    let s = f.get_state();
    // Finite but absurd: the observer would diverge; the step is discarded, nothing moves.
    assert_eq!(f.set_reals(&[l.y], &[1e300]), OK);
    let (status, now) = f.get_reals(&[l.u, l.x_hat, l.x_hat + 1]);
    assert_eq!(status, OK);
    assert!(now.iter().all(|v| v.is_finite()), "{now:?}");
    assert_eq!(f.step(t, H), DISCARD);
    let msg = f.last_message();
    assert!(
        msg.contains("observer (31)") && msg.contains("x_hat"),
        "{msg}"
    );
    let after = f.reals(&[l.x_hat, l.x_hat + 1]);
    assert_eq!(after, before[1..3], "x_hat kept its last good value");
    // The master can go back to a saved state and carry on.
    assert_eq!(f.set_state(s), OK);
    assert_eq!(f.set_reals(&[l.y], &[y_at(t)]), OK);
    assert_eq!(f.step(t, H), OK, "{:?}", f.messages());
    f.free_state(s);
}

#[test]
fn tunable_parameters_act_from_the_next_step_and_bad_ones_are_refused() {
    let (f, d, l) = instance();
    f.init();
    run_with_inputs(&f, &l, 0, 30);
    let mut x_hat = f.reals(&[l.x_hat, l.x_hat + 1]);
    let u = f.reals(&[l.u]);
    // alpha = 0: the observer (31) without injection, compared with the runtime.
    assert_eq!(f.set_reals(&[l.alpha], &[0.0]), OK);
    let mut oc = ObserverController::new(&d.model, d.gains()).unwrap();
    oc.params.alpha = 0.0;
    oc.prepare().unwrap();
    let y = y_at(29.0 * H);
    oc.step(&mut x_hat, &[y], &u, H).unwrap();
    assert_eq!(f.step(30.0 * H, H), OK);
    assert_eq!(f.reals(&[l.x_hat, l.x_hat + 1]), x_hat);

    assert_eq!(
        f.set_integer(l.injection, Injection::ALL.len() as i32),
        ERROR,
        "the injection code after the last does not exist"
    );
    assert_eq!(f.get_integer(l.injection), (OK, Injection::Implicit.code()));
    assert_eq!(f.set_reals(&[l.alpha], &[-1.0]), ERROR, "alpha < 0");
    assert_eq!(
        f.set_integer(l.injection, Injection::BoundaryLayer.code()),
        OK
    );
    assert_eq!(f.step(31.0 * H, H), OK);
    // P21 must be positive definite (19): found when the parameters are prepared.
    assert_eq!(f.set_reals(&[l.p21], &[-1.0]), OK);
    assert_eq!(f.step(32.0 * H, H), ERROR);
    let msg = f.last_message();
    assert!(
        msg.contains("P21") && msg.contains("positive definite"),
        "{msg}"
    );
}

fn three_state_dir(tag: &str, digest_override: Option<&str>) -> std::path::PathBuf {
    let dir = temp_dir(tag);
    let text = include_str!("../../examples/three_state.toml");
    let digest = digest_override
        .map(str::to_string)
        .unwrap_or_else(|| ts_model::design_file::digest(text.as_bytes()));
    let k = |a: f64| vec![vec![a, 1.0, 0.0], vec![0.0, 0.5, a]];
    let design = serde_json::json!({
        "format": 1,
        "model": "three_state",
        "model_digest": digest,
        "gains": {
            "source": "designed",
            // Shortest round-trip digits that serde_json's default float parser gets 1 ulp off.
            "g1": [[0.39642182114883195, 0.0], [1.2887775250272981, 0.0], [0.0, 1.0]],
            "g2": [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
            "k": [k(1.0), k(2.0), k(3.0), k(4.0)],
            "alpha": 4.0,
            "p21": [[2.0, 0.5], [0.5, 1.0]]
        }
    });
    std::fs::write(dir.join("model.toml"), text).unwrap();
    std::fs::write(dir.join("design.json"), design.to_string()).unwrap();
    dir
}

#[test]
fn resources_select_model_and_design() {
    let dir = three_state_dir("ctrl-res", None);
    let d = ControllerData::from_resources(&dir).unwrap();
    let guid = d.description().unwrap().info.guid;
    assert_ne!(guid, paper().1);
    let l = Layout::of(&d.model);
    assert_eq!((l.nx, l.ny, l.nu, l.s), (3, 2, 2, 4));
    let f = Inst::new(&API, &guid, Some(&file_uri(&dir)));
    assert_eq!(f.set_reals(&[l.y, l.y + 1], &[0.25, -0.5]), OK);
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(
        f.reals(&[l.k_at(2, 1, 2), l.p21 + 1, l.alpha]),
        [3.0, 0.5, 4.0]
    );
    assert_eq!(
        f.reals(&[l.g1, l.g1 + 2]),
        [0.39642182114883195, 1.2887775250272981],
        "design.json values are parsed exactly"
    );
    assert_eq!(f.exit_init(), OK);
    assert_eq!(f.reals(&[l.e_y, l.e_y + 1]), [0.25, -0.5], "x_hat0 = 0");
    assert_eq!(f.step(0.0, H), OK, "{:?}", f.messages());
    let x = f.reals(&vrs(l.x_hat, 3));
    let e = f.reals(&[l.e_y, l.e_y + 1]);
    assert_eq!(
        e,
        [0.25 - x[1], -0.5 - x[2]],
        "e_y = y - C x_hat with C = [0 I]"
    );

    assert_instantiate_refused(&API, &paper().1, &dir, &["GUID"]);

    let other = three_state_dir("ctrl-res-digest", Some("0123456789abcdef"));
    assert_instantiate_refused(&API, &guid, &other, &["0123456789abcdef", "tsfmu design"]);
    std::fs::remove_file(other.join("design.json")).unwrap();
    assert_instantiate_refused(&API, &guid, &other, &["design.json"]);
    let _ = std::fs::remove_dir_all(dir);
    let _ = std::fs::remove_dir_all(other);
}
