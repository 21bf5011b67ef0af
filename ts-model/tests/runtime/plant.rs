//! Plant (1) of the paper: right-hand side (59), parameters, RK4 order, errors.

use crate::common::*;
use ts_model::runtime::{PlantError, PlantIntegrator, StepError};

/// (59) with xi = c x2, written out by hand.
fn rhs59(x: [f64; 2], u: f64, c: f64) -> [f64; 2] {
    let s = x[1].sin();
    [
        -x[0] + (3.0 + s) / 2.0 * x[1],
        (3.0 - s) / 2.0 * x[0] + 6.0 * x[1] - 2.0 * s * x[1] + 2.0 * u - s * u + c * x[1],
    ]
}

#[test]
fn right_hand_side_is_59_with_the_parameter() {
    let mut p = PlantIntegrator::new(&paper()).unwrap();
    assert_eq!(p.parameter_names(), &["c".to_string()]);
    assert_eq!(p.parameter("c"), Some(0.5));
    assert_eq!(p.x0(), &[1.0, 0.5]);
    let mut dx = [0.0; 2];
    for c in [0.5, -0.5, 0.0] {
        p.set_parameter("c", c).unwrap();
        for (x, u) in [([1.0, 0.5], 0.0), ([-0.3, 1.7], 2.5), ([0.0, -2.0], -1.0)] {
            p.derivative(&x, &[u], &mut dx).unwrap();
            assert!(
                max_abs_diff(&dx, &rhs59(x, u, c)) < 1e-14,
                "c = {c}, x = {x:?}: {dx:?}"
            );
        }
    }
    let mut y = [0.0];
    p.output(&[0.3, -0.7], &mut y).unwrap();
    assert_eq!(y, [-0.7]);
}

/// Classic RK4 is 4th order: halving dt divides the error at a fixed time by ~16.
#[test]
fn rk4_is_fourth_order() {
    let model = paper();
    // Ten 0.1 s steps with u = -K1 x held (ZOH): the open-loop plant would blow up and make
    // sin(x2) oscillate faster than any of these dt resolve.
    let run = |dt: f64| {
        let mut p = PlantIntegrator::new(&model).unwrap();
        p.set_dt(dt).unwrap();
        let mut x = [1.0, 0.5];
        for _ in 0..10 {
            let u = -(3.21 * x[0] + 9.20 * x[1]);
            p.step(&mut x, &[u], 0.1).unwrap();
        }
        x
    };
    let reference = run(1e-4);
    assert!(norm(&reference) < 1.0);
    let dts = [0.025, 0.0125, 0.00625, 0.003125];
    let errs: Vec<f64> = dts
        .iter()
        .map(|&dt| max_abs_diff(&run(dt), &reference))
        .collect();
    let shown: Vec<String> = errs.iter().map(|e| format!("{e:.3e}")).collect();
    println!("RK4 errors at t = 1 for dt = {dts:?}: {shown:?}");
    // (At dt = 0.05 = h/2 the ratio is still 13: not yet asymptotic.)
    for w in errs.windows(2) {
        let ratio = w[0] / w[1];
        assert!(
            (13.0..19.0).contains(&ratio),
            "error ratio {ratio} (4th order: 16)"
        );
    }
    // What that means for the default dt = 1e-4 (the reference here): err ~ C dt^4.
    let c4 = errs[3] / dts[3].powi(4);
    println!(
        "error constant C = {c4:.3e}: at dt = 1e-4 about {:.1e}",
        c4 * 1e-16
    );
    assert!(c4 * 1e-16 < 1e-10);
}

/// A step of h = 0.5 with dt = 0.03 is 17 equal sub-steps of h/17, ending exactly at h.
#[test]
fn steps_are_split_into_equal_substeps() {
    let model = paper();
    let mut a = PlantIntegrator::new(&model).unwrap();
    a.set_dt(0.03).unwrap();
    let mut b = PlantIntegrator::new(&model).unwrap();
    b.set_dt(1.0).unwrap();
    let (mut xa, mut xb) = ([1.0, 0.5], [1.0, 0.5]);
    a.step(&mut xa, &[0.2], 0.5).unwrap();
    for _ in 0..17 {
        b.step(&mut xb, &[0.2], 0.5 / 17.0).unwrap();
    }
    assert!(max_abs_diff(&xa, &xb) < 1e-14, "{xa:?} vs {xb:?}");
}

#[test]
fn bad_parameters_are_refused() {
    let mut p = PlantIntegrator::new(&paper()).unwrap();
    let err = p.set_parameter("k", 1.0).unwrap_err();
    assert!(
        matches!(&err, PlantError::UnknownParameter { known, .. } if known == "c"),
        "{err}"
    );
    assert!(p.set_parameter("c", f64::NAN).is_err());
    assert!(p.set_parameter_index(1, 1.0).is_err());
    assert!(p.set_dt(0.0).is_err() && p.set_dt(f64::INFINITY).is_err());
    assert_eq!(p.parameter("c"), Some(0.5));
    let mut m = paper();
    m.plant = None;
    assert!(matches!(
        PlantIntegrator::new(&m),
        Err(PlantError::NoPlant(_))
    ));
}

#[test]
fn non_finite_input_or_blow_up_leave_the_state() {
    let mut p = PlantIntegrator::new(&paper()).unwrap();
    let x0 = [1.0, 0.5];
    let mut x = x0;
    let err = p.step(&mut x, &[f64::NAN], 1e-3).unwrap_err();
    assert!(
        matches!(
            err,
            StepError::NonFinite {
                quantity: "u",
                index: 0,
                ..
            }
        ),
        "{err}"
    );
    assert!(p.step(&mut x, &[0.0], f64::NAN).is_err());
    assert!(p.step(&mut x, &[0.0, 0.0], 1e-3).is_err());
    // Finite but huge input: f(x, u) overflows (2 u), so the state stops being finite.
    let err = p.step(&mut x, &[f64::MAX], 1.0).unwrap_err();
    assert!(
        matches!(
            err,
            StepError::NonFinite { .. } | StepError::Diverged { .. }
        ),
        "{err}"
    );
    // Open loop the plant is unstable: growth past max_norm is refused.
    p.max_norm = 10.0;
    let err = p.step(&mut x, &[0.0], 5.0).unwrap_err();
    assert!(
        matches!(err, StepError::Diverged { quantity: "x", .. }),
        "{err}"
    );
    assert_eq!(x, x0);
    let mut bad = [f64::INFINITY, 0.0];
    assert!(p.step(&mut bad, &[0.0], 1e-3).is_err());
    p.step(&mut x, &[0.0], 1e-3).unwrap();
    assert_ne!(x, x0);
}

/// The default RK4 sub-step against a fine reference (dt = 1e-5), where the FMU tests measure:
/// the open loop over 0.5 s sampled at 1 ms (tests/test_fmus_fmpy.py: relative error < 1e-9)
/// and the Fig. 1 closed loop over 10 s at h = 1 ms.
#[test]
fn default_dt_meets_the_fine_reference() {
    use ts_model::runtime::closed_loop::{simulate, MonolithicOptions};
    let model = paper();
    let dt = ts_model::runtime::plant::DEFAULT_DT;
    let open = |dt: f64, u: f64, c: f64| {
        let mut p = PlantIntegrator::new(&model).unwrap();
        p.set_dt(dt).unwrap();
        p.set_parameter("c", c).unwrap();
        let mut x = [1.0, 0.5];
        let mut xs = Vec::new();
        for _ in 0..500 {
            p.step(&mut x, &[u], 1e-3).unwrap();
            xs.push(x);
        }
        xs
    };
    for (u, c) in [(0.0, 0.5), (-0.5, 0.5), (0.0, -0.5), (0.3, 0.0)] {
        let (a, r) = (open(dt, u, c), open(1e-5, u, c));
        let err = a
            .iter()
            .zip(&r)
            .map(|(a, r)| max_abs_diff(a, r) / norm(r).max(1.0))
            .fold(0.0, f64::max);
        eprintln!("open loop u = {u}, c = {c}: dt = {dt}: max relative error {err:.2e}");
        assert!(err < 5e-10, "u = {u}, c = {c}: {err:e}");
    }
    let gains = published(&model);
    let run = |plant_dt: f64| {
        let opts = MonolithicOptions {
            plant_dt,
            ..MonolithicOptions::default()
        };
        simulate(&model, &gains, &opts).unwrap()
    };
    let (a, r) = (run(dt), run(1e-5));
    let ex = max_abs_diff(&a.x, &r.x);
    let exh = max_abs_diff(&a.x_hat, &r.x_hat);
    eprintln!(
        "Fig. 1 closed loop, plant dt = {dt}: max|x - ref| {ex:.2e}, max|x_hat - ref| {exh:.2e}"
    );
    assert!(ex < 1e-10 && exh < 1e-10, "{ex:e} {exh:e}");
}
