//! Observer (31)/(19) and controller (34): formulas, the implicit inclusion, parameters, errors.

use crate::common::*;
use nalgebra::{DMatrix, DVector};
use ts_model::design_file::{ControllerGains, GainSource};
use ts_model::runtime::{Injection, ObserverController, ParamError, StepError};
use ts_model::TsModel;

fn paper_oc() -> ObserverController {
    let m = paper();
    ObserverController::new(&m, &published(&m)).unwrap()
}

#[test]
fn control_is_minus_k_z_x_hat() {
    let mut oc = paper_oc();
    let (y, x_hat) = (0.3f64, [0.2, -0.1]);
    let mut u = [f64::NAN];
    oc.control(&[y], &x_hat, &mut u).unwrap();
    let h1 = (y.sin() + 1.0) / 2.0;
    let k = [h1 * 3.21 + (1.0 - h1) * 1.87, h1 * 9.20 + (1.0 - h1) * 6.23];
    let expected = -(k[0] * x_hat[0] + k[1] * x_hat[1]);
    assert!((u[0] - expected).abs() < 1e-14, "{} vs {expected}", u[0]);
    assert_eq!(oc.premise_values(), &[y]);
    assert!(
        (oc.memberships()[0] - h1).abs() < 1e-15
            && (oc.memberships()[1] - (1.0 - h1)).abs() < 1e-15
    );
}

#[test]
fn injection_codes_round_trip() {
    for i in Injection::ALL {
        assert_eq!(Injection::from_code(i.code()), Some(i));
    }
    assert_eq!(Injection::from_code(4), None);
    assert_eq!(Injection::from_code(-1), None);
}

/// One implicit sub-step for n_y = 1 is a clamp: e+ = 0 if |r| <= alpha dt, else r - alpha dt sign(r).
#[test]
fn implicit_scalar_step_is_a_clamp() {
    let mut oc = paper_oc();
    let dt = 1e-3;
    oc.params.dt = dt;
    oc.prepare().unwrap();
    let (y, u) = ([0.4f64], [0.1]);
    let x = [0.3, 0.35];
    // The Euler predictor of the linear part, written out for the paper: A_z, B_z at z = y.
    let h1 = (y[0].sin() + 1.0) / 2.0;
    let az = [[-1.0, 1.0 + h1], [2.0 - h1, 8.0 - 4.0 * h1]];
    let bz = [0.0, 3.0 - 2.0 * h1];
    let e = y[0] - x[1];
    let w = [
        x[0] + dt * (az[0][0] * x[0] + az[0][1] * x[1] + 1.5 * e),
        x[1] + dt * (az[1][0] * x[0] + az[1][1] * x[1] + bz[1] * u[0] + 11.5 * e),
    ];
    let r = y[0] - w[1];
    let mut xh = x;
    oc.step(&mut xh, &y, &u, dt).unwrap();
    let m = 16.0 * dt;
    assert!(r.abs() > m, "this case must leave the surface: r = {r}");
    let e_next = r - m * r.signum();
    assert!(
        ((y[0] - xh[1]) - e_next).abs() < 1e-14,
        "e+ = {} vs {e_next}",
        y[0] - xh[1]
    );
    assert!((xh[0] - w[0]).abs() < 1e-15, "G2 = [0; 1] leaves x1 alone");

    // Close to the surface: one step lands exactly on it (no chattering).
    let mut xh = [0.3, 0.4 - 1e-3];
    oc.step(&mut xh, &y, &u, dt).unwrap();
    assert!((y[0] - xh[1]).abs() < 1e-15, "e+ = {}", y[0] - xh[1]);
}

/// For n_y = 2 (examples/three_state.toml) with a non-diagonal P21: after one implicit sub-step
/// x+ - w = G2 M s with M = dt alpha ||P21|| P21^-1 and s in the subdifferential of ||.|| at
/// e+ = y - C x+, i.e. s = e+/||e+|| or (e+ = 0 and ||s|| <= 1).
#[test]
fn implicit_step_solves_the_inclusion_for_two_outputs() {
    let model = ts_model::file::load_model(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/three_state.toml"
    )))
    .unwrap();
    assert_eq!((model.nx(), model.ny(), model.nu()), (3, 2, 2));
    let p21 = [[2.0, 0.7], [0.7, 1.0]];
    let g = ControllerGains {
        source: GainSource::Designed,
        g1: vec![vec![0.5, 0.0], vec![3.0, 0.5], vec![0.5, 4.0]],
        g2: vec![vec![0.0, 0.0], vec![1.0, 0.0], vec![0.0, 1.0]],
        k: vec![vec![vec![1.0, 2.0, 0.0], vec![0.0, 0.5, 3.0]]; 4],
        alpha: 4.0,
        p21: p21.iter().map(|r| r.to_vec()).collect(),
    };
    let mut oc = ObserverController::new(&model, &g).unwrap();
    // The exact scheme is for one measured output; the set stays the implicit one.
    oc.params.injection = Injection::Exact;
    let err = oc.prepare().unwrap_err();
    assert!(err.to_string().contains("n_y = 1"), "{err}");
    assert_eq!(oc.active().injection, Injection::Implicit);
    oc.params.injection = Injection::Implicit;
    let dt = 1e-2;
    oc.params.dt = dt;
    oc.prepare().unwrap();

    // The injection gain alpha ||P21|| P21^-1 against nalgebra.
    let p = DMatrix::from_fn(2, 2, |i, j| p21[i][j]);
    let mbar = p.clone().try_inverse().unwrap() * (4.0 * p.symmetric_eigenvalues().max());
    assert!(max_abs_diff(oc.injection_gain(), mbar.transpose().as_slice()) < 1e-12);

    let c = &model.c;
    let g1 = DMatrix::from_fn(3, 2, |i, j| g.g1[i][j]);
    let g2 = DMatrix::from_fn(3, 2, |i, j| g.g2[i][j]);
    let u = DVector::from_vec(vec![0.2, -0.3]);
    let mut seen = [0usize; 2];
    for (k, scale) in [1e-3, 1e-2, 3e-2, 0.1, 0.5, 2.0].iter().enumerate() {
        for dir in [[1.0, 0.3], [-0.2, 1.0], [0.7, -0.7]] {
            let x = DVector::from_vec(vec![0.3, -0.2 + 0.01 * k as f64, 0.1]);
            let y = DVector::from_vec(vec![x[1] + scale * dir[0], x[2] + scale * dir[1]]);
            let mut xh = x.as_slice().to_vec();
            oc.step(&mut xh, y.as_slice(), u.as_slice(), dt).unwrap();
            let h = oc.memberships().to_vec();
            assert!((h.iter().sum::<f64>() - 1.0).abs() < 1e-14);
            let az = model
                .rules
                .iter()
                .zip(&h)
                .fold(DMatrix::zeros(3, 3), |acc, (r, hi)| acc + &r.a * *hi);
            let bz = model
                .rules
                .iter()
                .zip(&h)
                .fold(DMatrix::zeros(3, 2), |acc, (r, hi)| acc + &r.b * *hi);
            let w = &x + (&az * &x + &bz * &u + &g1 * (&y - c * &x)) * dt;
            let xn = DVector::from_vec(xh);
            let jump = &xn - &w;
            // In the range of G2: (I - G2 C) jump = 0.
            assert!((&jump - &g2 * (c * &jump)).amax() < 1e-14);
            let s = (&mbar * dt).try_inverse().unwrap() * (c * &jump);
            let e_next = &y - c * &xn;
            if e_next.norm() > 1e-13 {
                seen[0] += 1;
                assert!(
                    (&s - &e_next / e_next.norm()).amax() < 1e-10,
                    "s = {s}, e+ = {e_next}"
                );
            } else {
                seen[1] += 1;
                assert!(
                    s.norm() <= 1.0 + 1e-12,
                    "sliding needs ||s|| <= 1: {}",
                    s.norm()
                );
            }
        }
    }
    assert!(
        seen[0] > 3 && seen[1] > 3,
        "both branches exercised: {seen:?}"
    );
}

/// A step of h = 10 dt is exactly 10 sub-steps (not 11 through rounding).
#[test]
fn substeps_cover_the_step_exactly() {
    for injection in Injection::ALL {
        let mut a = paper_oc();
        a.params.injection = injection;
        a.params.dt = 1e-4;
        a.prepare().unwrap();
        let mut b = a.clone();
        let (y, u) = ([0.5], [-1.0]);
        let mut xa = [0.1, 0.2];
        let mut xb = xa;
        a.step(&mut xa, &y, &u, 1e-3).unwrap();
        for _ in 0..10 {
            b.step(&mut xb, &y, &u, 1e-4).unwrap();
        }
        assert!(
            max_abs_diff(&xa, &xb) < 1e-15,
            "{injection:?}: {xa:?} vs {xb:?}"
        );
    }
}

#[test]
fn parameters_take_effect_at_prepare_and_bad_ones_are_rejected() {
    let mut oc = paper_oc();
    let (y, u) = ([0.5], [0.0]);
    let step = |oc: &mut ObserverController| {
        let mut x = [0.0, 0.0];
        oc.step(&mut x, &y, &u, 1e-2).unwrap();
        x
    };
    let before = step(&mut oc);
    oc.params.alpha = 0.0;
    assert_eq!(step(&mut oc), before, "not active before prepare()");
    oc.prepare().unwrap();
    let luenberger = step(&mut oc);
    assert!(
        (luenberger[1] - before[1]).abs() > 1e-3,
        "alpha = 0 switches the injection off"
    );

    let good = oc.active().clone();
    type Breaker = Box<dyn Fn(&mut ObserverController)>;
    let cases: Vec<(Breaker, &str)> = vec![
        (
            Box::new(|o| o.params.p21 = vec![-1.0]),
            "not positive definite",
        ),
        (
            Box::new(|o| o.params.p21 = vec![0.0]),
            "not positive definite",
        ),
        (Box::new(|o| o.params.dt = 0.0), "dt = 0"),
        (Box::new(|o| o.params.dt = f64::NAN), "dt = NaN"),
        (Box::new(|o| o.params.alpha = -1.0), "alpha = -1"),
        (Box::new(|o| o.params.g1 = vec![1.0]), "G1 must be 2 x 1"),
        (Box::new(|o| o.params.k[3] = f64::INFINITY), "K[3] = inf"),
        (
            Box::new(|o| o.params.g2 = vec![0.0, 2.0]),
            "C G2 must be the identity",
        ),
    ];
    for (break_it, message) in cases {
        oc.params = good.clone();
        break_it(&mut oc);
        let err = oc.prepare().unwrap_err();
        assert!(
            err.to_string().contains(message),
            "{err} (expected {message:?})"
        );
        assert_eq!(
            oc.active(),
            &good,
            "rejected parameters leave the active set"
        );
        assert_eq!(step(&mut oc), luenberger);
    }
    // C G2 = I is needed only by the implicit solve.
    oc.params = good.clone();
    oc.params.g2 = vec![0.0, 2.0];
    oc.params.injection = Injection::Explicit;
    oc.prepare().unwrap();
}

#[test]
fn p21_must_be_symmetric_and_nonsingular() {
    let model = ts_model::file::load_model(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/three_state.toml"
    )))
    .unwrap();
    let mut g = ControllerGains {
        source: GainSource::Designed,
        g1: vec![vec![0.0; 2]; 3],
        g2: vec![vec![0.0, 0.0], vec![1.0, 0.0], vec![0.0, 1.0]],
        k: vec![vec![vec![0.0; 3]; 2]; 4],
        alpha: 1.0,
        p21: vec![vec![1.0, 0.5], vec![0.4, 1.0]],
    };
    assert!(matches!(
        ObserverController::new(&model, &g),
        Err(ParamError::P21NotSymmetric { .. })
    ));
    g.p21 = vec![vec![1.0, 1.0], vec![1.0, 1.0]];
    let err = ObserverController::new(&model, &g).unwrap_err();
    assert!(
        matches!(
            err,
            ParamError::P21NotPositiveDefinite { .. } | ParamError::P21Singular { .. }
        ),
        "{err}"
    );
    g.p21 = vec![vec![1.0, 0.0], vec![0.0, 1e-14]];
    assert!(matches!(
        ObserverController::new(&model, &g),
        Err(ParamError::P21Singular { .. })
    ));
    g.k.pop();
    assert!(ObserverController::new(&model, &g)
        .unwrap_err()
        .to_string()
        .contains("4 rules"));
}

#[test]
fn non_finite_inputs_are_reported_and_leave_the_state() {
    let mut oc = paper_oc();
    let x0 = [0.25, -0.5];
    let mut x = x0;
    let cases: [(&[f64], &[f64], f64, &str); 5] = [
        (&[f64::NAN], &[0.0], 1e-3, "y"),
        (&[0.1], &[f64::INFINITY], 1e-3, "u"),
        (&[0.1], &[0.0], f64::NAN, "step"),
        (&[0.1], &[0.0], -1e-3, "step"),
        (&[0.1, 0.2], &[0.0], 1e-3, "y has length 2"),
    ];
    for (y, u, h, what) in cases {
        let err = oc.step(&mut x, y, u, h).unwrap_err();
        assert!(err.to_string().contains(what), "{err}");
        assert_eq!(x, x0);
    }
    let mut bad = [f64::NAN, 0.0];
    assert!(matches!(
        oc.step(&mut bad, &[0.1], &[0.0], 1e-3),
        Err(StepError::NonFinite {
            quantity: "x_hat",
            index: 0,
            ..
        })
    ));
    // Growth beyond max_norm is refused, the state kept.
    oc.params.max_norm = 1.0;
    oc.prepare().unwrap();
    let err = oc.step(&mut x, &[1e3], &[0.0], 1e-3).unwrap_err();
    assert!(matches!(err, StepError::Diverged { .. }), "{err}");
    assert_eq!(x, x0);
    // The controller: u unchanged on error.
    let mut u = [7.0];
    assert!(oc.control(&[f64::NAN], &x0, &mut u).is_err());
    assert!(oc
        .control(&[0.0], &[f64::NEG_INFINITY, 0.0], &mut u)
        .is_err());
    assert!(
        oc.control(&[0.0], &[1e308, 1e308], &mut u).is_err(),
        "overflow to inf is reported"
    );
    assert_eq!(u, [7.0]);
}

#[test]
fn memberships_outside_their_domain_are_reported() {
    // A membership that is NaN outside the model's region (ln of a negative number for z < -3;
    // the region is [-2, 2]) must not reach u or x_hat.
    let text = ts_model::PAPER_EXAMPLE_TOML.replace(
        "\"(sin(z) + 1) / 2\"",
        "\"ln(z + 3) * 0 + (sin(z) + 1) / 2\"",
    );
    let model: TsModel = ts_model::file::parse_model(&text, "nan.toml").unwrap();
    let mut oc = ObserverController::new(&model, &published(&model)).unwrap();
    let mut x = [0.1, 0.1];
    let err = oc.step(&mut x, &[-4.0], &[0.0], 1e-3).unwrap_err();
    assert!(
        matches!(
            err,
            StepError::NonFinite {
                quantity: "h (memberships)",
                ..
            }
        ),
        "{err}"
    );
    assert_eq!(x, [0.1, 0.1]);
}

fn stepped(injection: Injection, alpha: f64, dt: f64, y: f64, h: f64) -> [f64; 2] {
    let mut oc = paper_oc();
    (oc.params.injection, oc.params.alpha, oc.params.dt) = (injection, alpha, dt);
    oc.prepare().unwrap();
    let mut x = [0.2, -0.1];
    oc.step(&mut x, &[y], &[0.3], h).unwrap();
    x
}

/// Without the injection (alpha = 0) the exact step is the affine flow itself: forward Euler
/// converges to it at first order (error / 10 for dt / 10).
#[test]
fn exact_step_is_the_affine_flow_without_injection() {
    let exact = stepped(Injection::Exact, 0.0, 1.0, 0.4, 2e-2);
    let e4 = max_abs_diff(&stepped(Injection::Explicit, 0.0, 1e-4, 0.4, 2e-2), &exact);
    let e5 = max_abs_diff(&stepped(Injection::Explicit, 0.0, 1e-5, 0.4, 2e-2), &exact);
    assert!(
        e5 > 0.0 && (8.0..12.0).contains(&(e4 / e5)),
        "{e4:e} {e5:e}"
    );
}

/// With the injection it reaches e = 0 within the step and slides on it: y - C x_hat = 0 to
/// rounding, and the implicit scheme converges to the same state at first order.
#[test]
fn exact_step_reaches_and_slides() {
    let (y, h) = (0.05, 2e-2);
    let exact = stepped(Injection::Exact, 16.0, 1.0, y, h);
    assert!((y - exact[1]).abs() < 1e-15, "{exact:?}");
    let e5 = max_abs_diff(&stepped(Injection::Implicit, 16.0, 1e-5, y, h), &exact);
    let e6 = max_abs_diff(&stepped(Injection::Implicit, 16.0, 1e-6, y, h), &exact);
    assert!(
        e6 > 0.0 && (7.0..13.0).contains(&(e5 / e6)),
        "{e5:e} {e6:e}"
    );
}
