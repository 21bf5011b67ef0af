//! The paper's closed loop (59) + (31) + (34) under a 1 ms zero-order-hold master.

use crate::common::*;
use ts_model::runtime::closed_loop::{simulate, MonolithicOptions, MonolithicRun};
use ts_model::runtime::Injection;

fn max_norm_on(tr: &MonolithicRun, a: f64, b: f64, f: impl Fn(usize) -> f64) -> f64 {
    (0..tr.len())
        .filter(|&k| tr.t[k] >= a && tr.t[k] <= b)
        .map(f)
        .fold(0.0, f64::max)
}

fn check_converges(tr: &MonolithicRun, label: &str) {
    let n = tr.len() - 1;
    assert!((tr.t[n] - 10.0).abs() < 1e-12);
    let x_end = norm(tr.x_at(n));
    let e_end = norm(&[
        tr.x_at(n)[0] - tr.x_hat_at(n)[0],
        tr.x_at(n)[1] - tr.x_hat_at(n)[1],
    ]);
    let peak = max_norm_on(tr, 0.0, 10.0, |k| norm(tr.x_at(k)));
    println!(
        "{label}: ||x(10)|| = {x_end:.3e}, ||x - x_hat||(10) = {e_end:.3e}, peak ||x|| = {peak:.3}"
    );
    // ||x(0)|| = 1.12; the slowest mode of the loop decays like e^-t (e_1' = -e_1 while sliding).
    assert!(x_end < 1e-3, "{label}: ||x(10)|| = {x_end:e}");
    assert!(e_end < 1e-3, "{label}: ||x - x_hat|| at 10 s = {e_end:e}");
    assert!(peak < 5.0, "{label}: peak ||x|| = {peak}");
    // Still decaying at the end, not settled at an offset.
    let late = max_norm_on(tr, 9.0, 10.0, |k| norm(tr.x_at(k)));
    let earlier = max_norm_on(tr, 4.0, 5.0, |k| norm(tr.x_at(k)));
    assert!(
        late < 0.05 * earlier,
        "{label}: max ||x|| on [9,10] = {late:e}, on [4,5] = {earlier:e}"
    );
}

#[test]
fn published_gains_stabilise_the_paper_loop() {
    let model = paper();
    let tr = simulate(&model, &published(&model), &MonolithicOptions::default()).unwrap();
    assert_eq!(tr.x_at(0), &[1.0, 0.5]);
    assert_eq!(tr.x_hat_at(0), &[0.0, 0.0]);
    check_converges(&tr, "published");
}

#[test]
fn published_gains_also_with_other_uncertainties() {
    // docs/readings.md R17: also with xi = -0.5 x2 and xi = 0.
    let model = paper();
    for c in [-0.5, 0.0] {
        let opts = MonolithicOptions {
            parameters: vec![("c".into(), c)],
            ..Default::default()
        };
        let tr = simulate(&model, &published(&model), &opts).unwrap();
        check_converges(&tr, &format!("published, xi = {c} x2"));
    }
}

#[test]
fn designed_gains_stabilise_the_paper_loop() {
    let model = paper();
    let g = designed(&model);
    assert_eq!(
        g.g1,
        vec![vec![1.5], vec![11.0]],
        "(32) with T = I, A_s = -5"
    );
    let abscissa = frozen_closed_loop_abscissa(&model, &g);
    assert!(
        abscissa < -0.5,
        "A_z - B_z K_z not Hurwitz on the h grid: abscissa {abscissa}"
    );
    let tr = simulate(&model, &g, &MonolithicOptions::default()).unwrap();
    check_converges(&tr, "designed");
}

#[test]
fn ts_design_gains_stabilise_the_paper_loop() {
    let model = paper();
    let g = ts_design_min_gain();
    let abscissa = frozen_closed_loop_abscissa(&model, &g);
    println!("ts-design min-gain: frozen abscissa {abscissa:.3}");
    assert!(abscissa < 0.0);
    let tr = simulate(&model, &g, &MonolithicOptions::default()).unwrap();
    check_converges(&tr, "ts-design min-gain");
    // For comparison (not asserted): the explicit injection's offset with these smaller gains.
    let opts = MonolithicOptions {
        injection: Injection::Explicit,
        ..Default::default()
    };
    let tr = simulate(&model, &g, &opts).unwrap();
    println!(
        "ts-design min-gain, explicit dt = 1e-4: ||x(10)|| = {:.3e}",
        norm(tr.x_at(tr.len() - 1))
    );
}

#[test]
fn unstabilising_gains_are_detected() {
    // The test above could fail: without feedback the plant is open-loop unstable (docs/readings.md R17).
    let model = paper();
    let mut g = published(&model);
    g.k = vec![vec![vec![0.0, 0.0]]; 2];
    assert!(frozen_closed_loop_abscissa(&model, &g) > 0.0);
    let opts = MonolithicOptions {
        t_end: 3.0,
        ..Default::default()
    };
    match simulate(&model, &g, &opts) {
        Ok(tr) => assert!(norm(tr.x_at(tr.len() - 1)) > 10.0),
        Err(e) => println!("diverged as expected: {e}"),
    }
}

/// (c), without the reference: one observer step per 1 ms communication step. The implicit
/// injection keeps converging; the explicit one chatters with amplitude ~ alpha dt / 2 and
/// leaves x at an offset it never leaves.
#[test]
fn explicit_injection_chatters_implicit_converges() {
    let model = paper();
    let g = published(&model);
    let run = |injection| {
        let opts = MonolithicOptions {
            injection,
            observer_dt: 1e-3,
            t_end: 20.0,
            ..Default::default()
        };
        simulate(&model, &g, &opts).unwrap()
    };
    let (imp, exp) = (run(Injection::Implicit), run(Injection::Explicit));
    let tail_x = |tr: &MonolithicRun| max_norm_on(tr, 19.0, 20.0, |k| norm(tr.x_at(k)));
    let tail_e2 = |tr: &MonolithicRun| {
        max_norm_on(tr, 19.0, 20.0, |k| {
            (tr.x_at(k)[1] - tr.x_hat_at(k)[1]).abs()
        })
    };
    let alpha_dt = 16.0 * 1e-3;
    println!(
        "t in [19, 20]: implicit max||x|| = {:.3e}, max|e2| = {:.3e}; explicit max||x|| = {:.3e}, max|e2| = {:.3e} (alpha dt = {alpha_dt})",
        tail_x(&imp),
        tail_e2(&imp),
        tail_x(&exp),
        tail_e2(&exp)
    );
    assert!(tail_x(&imp) < 1e-6);
    assert!(
        tail_e2(&imp) < 1e-9,
        "implicit: x_hat2 = y up to the one-sample hold"
    );
    assert!(tail_x(&exp) > 1e-5, "explicit settles at an offset");
    assert!(
        tail_e2(&exp) > 0.25 * alpha_dt && tail_e2(&exp) < alpha_dt,
        "explicit chatter ~ alpha dt / 2"
    );
    assert_eq!(Injection::default(), Injection::Implicit);
}

#[test]
fn trajectory_csv_has_header_and_rows() {
    let model = paper();
    let opts = MonolithicOptions {
        t_end: 0.01,
        ..Default::default()
    };
    let tr = simulate(&model, &published(&model), &opts).unwrap();
    let csv = tr.to_csv(&model.state_names, &model.input_names);
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("t,x1,x2,x1_hat,x2_hat,u"));
    assert_eq!(lines.count(), 11);
}
