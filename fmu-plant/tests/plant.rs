//! The plant FMU through its C functions, in-process (the rlib): call order, bad arguments,
//! stepping against the runtime bit for bit, RK4 order, tunable parameters, FMU states, reset,
//! numerical faults, resources.
#![cfg(in_process_host)] // Linux on x86_64, aarch64 (fmi2/build-support)

const API: Api = fmi_api!(tsfmu_plant);

use fmi2_testkit::*;
use plant_model::{describe, Layout, PlantData};
use std::ptr;
use ts_model::runtime::PlantIntegrator;
use tsfmu_plant::*;

const H: f64 = 1e-3;

fn paper() -> (PlantData, String, Layout) {
    let d = PlantData::paper_default();
    let guid = d.description().unwrap().info.guid;
    let l = describe(&d.model).unwrap().2;
    (d, guid, l)
}

fn instance() -> (Inst, PlantData, Layout) {
    let (d, guid, l) = paper();
    (Inst::new(&API, &guid, None), d, l)
}

fn u_at(t: f64) -> f64 {
    -2.0 * (5.0 * t).sin()
}

/// `n` steps from step `k0` with u(t) set before each; returns [y, x1, x2] after each.
fn run(f: &Inst, l: &Layout, k0: usize, n: usize) -> Vec<Vec<f64>> {
    f.run_steps((k0, n, H), (l.u, u_at), &[l.y, l.x, l.x + 1])
}

#[test]
fn call_order_null_pointers_and_value_references() {
    let (f, _, l) = instance();
    assert_eq!(f.step(0.0, H), ERROR);
    assert!(f.last_message().contains("Illegal call sequence"));
    f.init();
    assert_eq!(f.enter_init(), ERROR);
    assert_eq!(
        f.set_reals(&[l.x0], &[2.0]),
        ERROR,
        "x0 is fixed after initialisation"
    );
    assert_eq!(f.set_reals(&[l.y], &[2.0]), ERROR, "y is an output");
    assert_eq!(f.set_reals(&[l.dt], &[1e-3]), ERROR, "dt is fixed");
    let mut out = [0.0];
    unsafe {
        assert_eq!(
            fmi2GetReal(ptr::null_mut(), &l.y, 1, out.as_mut_ptr()),
            ERROR
        );
        assert_eq!(fmi2GetReal(f.c, ptr::null(), 1, out.as_mut_ptr()), ERROR);
        assert_eq!(fmi2GetReal(f.c, ptr::null(), 0, ptr::null_mut()), OK);
        assert_eq!(fmi2SetReal(f.c, ptr::null(), 0, ptr::null()), OK);
    }
    assert_eq!(f.get_reals(&[l.dt + 1]).0, ERROR);
    assert!(f.last_message().contains(&format!("{}", l.dt + 1)));
    assert_eq!(
        f.reals(&[l.y, l.x, l.x + 1]),
        [0.5, 1.0, 0.5],
        "(59) starts at x(0) = [1, 0.5]"
    );
    assert_eq!(f.step(0.0, H), OK);
}

#[test]
fn steps_equal_the_runtime_bit_for_bit_and_c_is_tunable() {
    let (f, d, l) = instance();
    f.init();
    let mut p = PlantIntegrator::new(&d.model).unwrap();
    let mut x = p.x0().to_vec();
    let mut y = [0.0];
    let got = run(&f, &l, 0, 200);
    for (k, row) in got.iter().enumerate() {
        p.step(&mut x, &[u_at(k as f64 * H)], H).unwrap();
        p.output(&x, &mut y).unwrap();
        assert_eq!(*row, [y[0], x[0], x[1]], "step {k}");
    }
    // xi = c x2 with c = -0.5 from now on (tunable between steps).
    let c = l.params;
    assert_eq!(f.reals(&[c]), [0.5]);
    assert_eq!(f.set_reals(&[c], &[-0.5]), OK);
    p.set_parameter("c", -0.5).unwrap();
    let got = run(&f, &l, 200, 100);
    for (k, row) in got.iter().enumerate() {
        p.step(&mut x, &[u_at((200 + k) as f64 * H)], H).unwrap();
        assert_eq!(row[1..], x[..], "step {} after c = -0.5", 200 + k);
    }
    assert_eq!(f.set_reals(&[c], &[f64::INFINITY]), ERROR);
}

/// x after 1 s under the state feedback u = -K_1 x of (64), held over 10 ms steps (the open
/// loop is unstable), with RK4 sub-step `dt`.
fn x_after_1s(dt: f64) -> Vec<f64> {
    let (f, _, l) = instance();
    assert_eq!(f.set_reals(&[l.dt], &[dt]), OK);
    f.init();
    for k in 0..100 {
        let t = k as f64 * 0.01;
        let x = f.reals(&[l.x, l.x + 1]);
        assert_eq!(f.set_reals(&[l.u], &[-(3.21 * x[0] + 9.20 * x[1])]), OK);
        assert_eq!(f.step(t, 0.01), OK);
    }
    f.reals(&[l.x, l.x + 1])
}

#[test]
fn rk4_sub_steps_converge_with_fourth_order() {
    let reference = x_after_1s(1e-5);
    let err = |dt: f64| {
        let x = x_after_1s(dt);
        ((x[0] - reference[0]).powi(2) + (x[1] - reference[1]).powi(2)).sqrt()
    };
    let (e1, e2, e3) = (err(1e-2), err(5e-3), err(2.5e-3));
    eprintln!("RK4 error after 1 s: dt = 1e-2: {e1:e}, 5e-3: {e2:e}, 2.5e-3: {e3:e}");
    for (a, b) in [(e1, e2), (e2, e3)] {
        let ratio = a / b;
        assert!(
            (13.0..19.0).contains(&ratio),
            "halving dt: {a:e} -> {b:e}, ratio {ratio}"
        );
    }
    assert!(e3 < 1e-7, "{e3:e}");
}

#[test]
fn fmu_state_restore_serialization_and_reset() {
    let (f, _, l) = instance();
    f.init();
    let fresh = run(&f, &l, 0, 100);
    // c is restored with the state.
    let (g, _, _) = instance();
    f.state_round_trip(&g, (l.params, 0.0, 0.5), |i| run(i, &l, 100, 100));

    assert_eq!(f.reset(), OK);
    assert_eq!(f.set_reals(&[l.u], &[0.0]), OK);
    f.init();
    assert_eq!(run(&f, &l, 0, 100), fresh);
}

#[test]
fn non_finite_and_huge_inputs_leave_the_state_at_its_last_good_value() {
    let (f, _, l) = instance();
    f.init();
    let before = run(&f, &l, 0, 10).pop().unwrap();
    assert_eq!(f.set_reals(&[l.u], &[f64::NAN]), ERROR);
    assert_eq!(f.set_reals(&[l.u], &[f64::INFINITY]), ERROR);
    assert_eq!(f.reals(&[l.u]), [u_at(9.0 * H)]);
    assert_eq!(f.set_reals(&[l.u], &[f64::MAX]), OK);
    assert_eq!(f.step(10.0 * H, H), DISCARD);
    let msg = f.last_message();
    assert!(msg.contains("plant (1)"), "{msg}");
    let (status, now) = f.get_reals(&[l.y, l.x, l.x + 1]);
    assert_eq!(status, OK);
    assert_eq!(now, before, "x and y kept their last good values");
}

#[test]
fn resources_select_the_model() {
    let dir = temp_dir("plant-res");
    let text = include_str!("../../examples/three_state.toml");
    std::fs::write(dir.join("model.toml"), text).unwrap();
    let d = PlantData::from_resources(&dir).unwrap();
    let (info, vars, l) = describe(&d.model).unwrap();
    assert_eq!((l.nx, l.ny, l.nu, l.np), (3, 2, 2, 1));
    assert_eq!(vars.len(), 2 + 2 + 3 + 3 + 1 + 1);
    let guid = plant_model::guid(&info, &vars, text).unwrap();
    assert_ne!(guid, paper().1);
    let f = Inst::new(&API, &guid, Some(&file_uri(&dir)));
    f.init();
    // y = (x2, x3) with x(0) = [0.5, -0.5, 0.5].
    assert_eq!(f.reals(&[l.y, l.y + 1, l.x]), [-0.5, 0.5, 0.5]);
    assert_eq!(f.step(0.0, H), OK);
    let x = f.reals(&[l.x, l.x + 1, l.x + 2]);
    assert_eq!(f.reals(&[l.y, l.y + 1]), [x[1], x[2]]);

    std::fs::remove_file(dir.join("model.toml")).unwrap();
    assert_instantiate_refused(&API, &guid, &dir, &["model.toml"]);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_parameter_named_like_a_variable_is_refused() {
    let text = ts_model::PAPER_EXAMPLE_TOML
        .replace("c * x2", "dt * x2")
        .replace("{ c = 0.5 }", "{ dt = 0.5 }");
    let d = PlantData::from_text(&text, "renamed.toml").unwrap();
    let e = describe(&d.model).unwrap_err().to_string();
    assert!(e.contains("\"dt\"") && e.contains("rename"), "{e}");
}

/// Issue #10: the plant alone (u = 0, open-loop unstable) runs its whole DefaultExperiment (0..10 s
/// at 1 ms) with finite values, far past the old norm limit 1e10; a step that overflows is
/// discarded and reports fmi2Terminated = true (no master can step on from it).
#[test]
fn alone_it_integrates_while_finite_and_an_overflow_terminates() {
    let (f, _, l) = instance();
    f.init();
    let mut t = 0.0;
    for k in 0..10_000 {
        assert_eq!(f.step(t, H), OK, "step {k}: {}", f.last_message());
        t = (k + 1) as f64 * H;
    }
    let x = f.reals(&[l.x, l.x + 1]);
    let norm = x.iter().map(|v| v * v).sum::<f64>().sqrt();
    assert!(norm.is_finite() && norm > 1e20, "||x(10)|| = {norm:e}");
    assert_eq!(f.terminated(), (OK, 0), "not terminated after fmi2OK steps");

    assert_eq!(f.set_reals(&[l.u], &[f64::MAX]), OK);
    assert_eq!(f.step(t, H), DISCARD);
    assert!(
        f.last_message().contains("not finite"),
        "{}",
        f.last_message()
    );
    assert_eq!(
        f.terminated(),
        (OK, 1),
        "an overflow cannot be stepped on from"
    );
    assert_eq!(f.reals(&[l.x, l.x + 1]), x, "x kept its last finite value");
    assert_eq!(f.terminate(), OK);
}
