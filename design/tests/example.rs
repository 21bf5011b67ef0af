//! The paper's example (59)-(64): gains (32), observer (47), bounds a posteriori, controller
//! (55)-(58), verification of the published gains (64), the printed-sign reading.

mod common;

use common::{paper_model, POINTS, X2_RANGE};
use nalgebra::DMatrix;
use ts_design::controller::{self, Block22, ControllerProblem, ControllerTask};
use ts_design::linalg::{mat, max_real_eig};
use ts_design::observer::ObserverData;
use ts_design::{design, observer, BoundsChoice, DesignError, DesignOptions, Transform};
use ts_model::design_file::{DesignFile, GainSource};
use ts_model::model::Objective;

/// Largest |sin x2| on the region's x2 grid (what the sampled bounds can see).
pub fn max_abs_sin_on_grid() -> f64 {
    (0..POINTS)
        .map(|k| {
            let x2 = X2_RANGE[0] + (X2_RANGE[1] - X2_RANGE[0]) * k as f64 / (POINTS - 1) as f64;
            x2.sin().abs()
        })
        .fold(0.0, f64::max)
}

fn opts() -> DesignOptions {
    DesignOptions::default()
}

/// The observer data of `d` with other bounds, lambda and alpha.
fn odata(
    d: &ts_design::Design,
    k: ts_model::model::Bounds,
    lambda: f64,
    alpha: f64,
) -> ObserverData {
    ObserverData {
        k3e: k.k3,
        xi21: k.k1 * d.bounds.y_max.unwrap(),
        k,
        lambda,
        alpha,
        ..d.observer_data.clone()
    }
}

#[test]
fn gains_32_and_published_override() {
    let m = paper_model();
    let d = design(&m, &opts()).unwrap();
    assert_eq!(d.transform.t, DMatrix::identity(2, 2));
    let g1 = &d.gains32.g1;
    assert!((g1 - mat(&[&[1.5], &[11.0]])).amax() < 1e-12, "G1 = {g1}");
    assert!((&d.gains32.g2 - mat(&[&[0.0], &[1.0]])).amax() < 1e-12);
    assert_eq!(d.file.gains.source, GainSource::Designed);
    assert_eq!(d.file.gains.g1, vec![vec![1.5], vec![11.0]]);
    let publ = &d.file.alternatives[0];
    assert_eq!(publ.source, GainSource::Published);
    assert_eq!(publ.g1, vec![vec![1.5], vec![11.5]]);
    assert_eq!(publ.k, vec![vec![vec![3.21, 9.20]], vec![vec![1.87, 6.23]]]);

    let dp = design(
        &m,
        &DesignOptions {
            use_published_gains: true,
            ..opts()
        },
    )
    .unwrap();
    assert_eq!(dp.file.gains.source, GainSource::Published);
    assert_eq!(dp.file.gains.g1, vec![vec![1.5], vec![11.5]]);
    assert_eq!(dp.file.alternatives[0].source, GainSource::Designed);
    assert!(dp.passed(), "{dp}");
}

#[test]
fn observer_47_with_stated_bounds_is_infeasible_for_every_lambda() {
    let m = paper_model();
    let d = design(
        &m,
        &DesignOptions {
            bounds: Some(BoundsChoice::Stated),
            ..opts()
        },
    )
    .unwrap();
    assert!(!d.observer.passed);
    assert!(d.observer.certificate.is_none());
    assert!(d.observer.status.is_infeasible(), "{:?}", d.observer.status);
    let why = d.observer.necessary.join(" ");
    assert!(why.contains("A_j^11 + k2 I Hurwitz"), "{why}");
    assert!(!d.passed());
    // Stated k5 = 1 is below the proved bound 2, and the observer fails at (46) first.
    assert!(d.failures[0].starts_with("bound k5"), "{:?}", d.failures);
    assert_eq!(d.observer.first_failure.as_deref(), Some("(46)"));
    assert!(
        d.failures
            .iter()
            .any(|f| f.contains("observer condition (46)")),
        "{:?}",
        d.failures
    );
    assert!(matches!(
        d.clone().require_passed(),
        Err(DesignError::NotCertified(_))
    ));
    // The report names the first condition, in the proof's order, that cannot hold.
    let text = d.to_string();
    assert!(
        text.contains("(46) is the first condition in the proof's order"),
        "{text}"
    );
    for lambda in [1e-3, 1.0, 10.0, 1e3] {
        let o = observer::solve(&odata(&d, m.bounds, lambda, 16.0));
        assert!(o.status.is_infeasible(), "lambda {lambda}: {:?}", o.status);
        assert!(!o.necessary.is_empty());
    }
    // Just below k2 = -max Re eig(A_j^11) = 1 the analytic obstacle disappears.
    let mut k = m.bounds;
    k.k2 = 0.9;
    let o = observer::solve(&odata(&d, k, 10.0, 16.0));
    assert!(o.necessary.iter().all(|n| !n.contains("Hurwitz")));
}

#[test]
fn bounds_a_posteriori_match_the_example() {
    let m = paper_model();
    let d = design(&m, &opts()).unwrap();
    let b = &d.bounds;
    assert_eq!(b.choice, BoundsChoice::Computed);
    let s = max_abs_sin_on_grid();
    let get = |name: &str| b.rows.iter().find(|r| r.name == name).unwrap();
    let c = |name: &str| get(name).computed.unwrap();
    let sampled = |name: &str| get(name).sampled.unwrap();
    // Proved bounds at the vertices are the suprema; the grid only sees max |sin| on it.
    assert!(c("k2").abs() < 1e-12);
    assert!((c("k3") - 0.5).abs() < 1e-12, "k3 = {}", c("k3"));
    assert!((c("k4") - 0.5).abs() < 1e-12);
    assert!((c("k5") - 2.0).abs() < 1e-12, "k5 = {}", c("k5"));
    assert!((sampled("k3") - 0.5 * s).abs() < 1e-9);
    assert!((sampled("k5") - 2.0 * s).abs() < 1e-9);
    assert!(b.rows.iter().all(|r| r.proved), "{:?}", b.rows);
    // psi = 0 for a sector model: the grid sees 0, interval arithmetic proves a small bound.
    assert!(sampled("k6") < 1e-9 && sampled("k7") < 1e-9);
    assert!(c("k6") >= 0.0 && c("k6") < 0.05, "k6 = {}", c("k6"));
    assert!(c("k7") >= 0.0 && c("k7") < 0.1, "k7 = {}", c("k7"));
    assert!(c("k1") >= 0.5 && c("k1") < 0.5 + 1e-3, "k1 = {}", c("k1"));
    // ||R xi|| / ||x|| = 0.5 |x2| / ||x|| reaches 0.5 on x1 = 0.
    assert!(c("k8") >= 0.5 && c("k8") < 0.6, "k8 = {}", c("k8"));
    // The stated k5 = 1 does not hold; k2 = 1 is far too loose.
    assert!(get("k5").violated && !get("k5").loose);
    assert!(get("k2").loose && !get("k2").violated);
    assert!(!get("k1").violated && !get("k1").loose);
    assert_eq!(get("k5").used, c("k5"));
    assert_eq!(d.observer.k2, c("k2"));
}

#[test]
fn observer_47_with_computed_bounds_is_certified() {
    let m = paper_model();
    let d = design(&m, &opts()).unwrap();
    let o = &d.observer;
    assert!(o.passed, "{d}");
    let c = o.certificate.as_ref().unwrap();
    // Scalar re-check of (25), (20), (46) by hand (n1 = n_y = 1, A11 = -1, A21 = 1.5, A_s = -5).
    let (p11, p21, qt, q21) = (c.p11[0], c.p21[0], c.q_tilde[0], c.q21[0]);
    let (lam, k2) = (10.0, d.observer.k2);
    assert!(p11 > 0.0 && p21 > 0.0 && qt > 0.0 && q21 > 0.0);
    assert!(-2.0 * p11 + qt < 0.0, "(25)");
    assert!(-10.0 * p21 + q21 < 0.0, "(20)");
    let (a, dd, off) = (qt - 2.0 * k2 * p11 - lam, q21 - lam, -1.5 * p21);
    assert!(a > 0.0 && a * dd - off * off > 0.0, "(46)");
    let r = p11 / p21;
    let k = &d.bounds.used;
    assert!(16.0 > k.k3 * k.ev11 * r + k.k4 * k.ev11 + k.k5 * k.ev21 + k.k6 + k.k7);
    assert!(16.0 > k.k2 * k.ev11 * r + k.k3 * k.ev11 + k.k4 * k.ev21 + k.k6 + k.k7);
    assert_eq!(d.file.gains.p21, vec![vec![p21]]);
}

#[test]
fn alpha_too_small_is_reported() {
    let m = paper_model();
    let d = design(&m, &opts()).unwrap();
    let k = d.bounds.used;
    // The (22) reading needs alpha > k4 E11 + k5 E21 + k6 + k7 whatever P is.
    let floor = k.k4 * k.ev11 + k.k5 * k.ev21 + k.k6 + k.k7;
    let o = observer::solve(&odata(&d, k, 10.0, floor * 0.99));
    assert!(!o.passed);
    assert!(
        o.necessary.iter().any(|n| n.starts_with("alpha")),
        "{:?}",
        o.necessary
    );
}

#[test]
fn controller_at_lambda_10_is_certified_and_stabilises_every_convex_combination() {
    let m = paper_model();
    for objective in [
        Objective::MinGain,
        Objective::Feasibility,
        Objective::MaxMargin,
    ] {
        let d = design(
            &m,
            &DesignOptions {
                objective: Some(objective),
                ..opts()
            },
        )
        .unwrap();
        let c = &d.controller;
        assert_eq!(c.objective, Some(objective));
        assert!(c.passed && d.passed(), "{objective:?}\n{d}");
        // (55) implies the (1,1) block of (54) < 0 for every h: (A_z - B_z K_z) is Hurwitz
        // with Lyapunov matrix H^-1. Checked here without the LMI code.
        for k in 0..=20 {
            let h1 = k as f64 / 20.0;
            let h = [h1, 1.0 - h1];
            let az = &m.rules[0].a * h[0] + &m.rules[1].a * h[1];
            let bz = &m.rules[0].b * h[0] + &m.rules[1].b * h[1];
            let kz = &c.k[0] * h[0] + &c.k[1] * h[1];
            let acl = az - bz * kz;
            assert!(max_real_eig(&acl) < 0.0, "{objective:?} h1 = {h1}: {acl}");
        }
    }
}

#[test]
fn min_gain_gains_are_smaller_than_feasibility_gains() {
    let m = paper_model();
    let run = |o| {
        let d = design(
            &m,
            &DesignOptions {
                objective: Some(o),
                ..opts()
            },
        )
        .unwrap();
        d.controller.gain_norms.iter().cloned().fold(0.0, f64::max)
    };
    let (mg, feas) = (run(Objective::MinGain), run(Objective::Feasibility));
    assert!(
        mg <= feas * (1.0 + 1e-6),
        "min-gain {mg} vs feasibility {feas}"
    );
}

#[test]
fn published_gains_verify_at_lambda_10_not_at_small_lambda() {
    let m = paper_model();
    for bounds in [BoundsChoice::Stated, BoundsChoice::Computed] {
        let d = design(
            &m,
            &DesignOptions {
                verify_gains: true,
                bounds: Some(bounds),
                ..opts()
            },
        )
        .unwrap();
        let v = d.verification.as_ref().unwrap();
        assert!(v.passed, "{bounds:?}\n{d}");
        assert_eq!(v.k[0], mat(&[&[3.21, 9.20]]));
    }
    let problem = |lambda: f64| ControllerProblem {
        rules: m.rules.iter().map(|r| (r.a.clone(), r.b.clone())).collect(),
        t: DMatrix::identity(2, 2),
        w: DMatrix::identity(2, 2),
        lambda,
        k8: 1.0,
        delta: 1e-4,
        block22: Block22::Corrected,
    };
    let k = m.published.as_ref().unwrap().k.clone();
    let small = controller::solve(&problem(0.1), &ControllerTask::Verify(k.clone()));
    assert!(
        !small.passed,
        "lambda = 0.1 should not certify the published K"
    );
    assert!(!small.status.has_solution());
    assert!(controller::solve(&problem(10.0), &ControllerTask::Verify(k)).passed);
}

#[test]
fn printed_sign_of_block_22_is_infeasible() {
    let m = paper_model();
    let p = ControllerProblem {
        rules: m.rules.iter().map(|r| (r.a.clone(), r.b.clone())).collect(),
        t: DMatrix::identity(2, 2),
        w: DMatrix::identity(2, 2),
        lambda: 10.0,
        k8: 0.5,
        delta: 1e-4,
        block22: Block22::Printed,
    };
    for mode in [
        ControllerTask::Synthesize(Objective::Feasibility),
        ControllerTask::Verify(m.published.as_ref().unwrap().k.clone()),
    ] {
        let r = controller::solve(&p, &mode);
        assert!(r.status.is_infeasible(), "{:?}", r.status);
        assert!(
            r.notes.iter().any(|n| n.contains("symmetric part")),
            "{:?}",
            r.notes
        );
    }
    // Through design(): a clear error (the CLI exits non-zero).
    let e = design(
        &m,
        &DesignOptions {
            block22: Block22::Printed,
            ..opts()
        },
    )
    .unwrap_err();
    assert!(matches!(e, DesignError::ControllerInfeasible { .. }));
    assert!(e.to_string().contains("lambda = 10"), "{e}");
}

#[test]
fn single_rule_model_designs() {
    let mut m = paper_model();
    let (a, b) = (
        (&m.rules[0].a + &m.rules[1].a) * 0.5,
        (&m.rules[0].b + &m.rules[1].b) * 0.5,
    );
    m.rules.truncate(1);
    m.rules[0].a = a;
    m.rules[0].b = b;
    m.rules[0].membership = common::expr("1", &["z"]);
    m.published = None;
    // With the nonlinear plant kept, psi (3) of the one linear rule is large: the computed k8
    // makes (55)-(58) infeasible, reported as an error.
    match design(&m, &opts()) {
        Err(DesignError::ControllerInfeasible { reason, .. }) => assert!(reason.contains("k8")),
        other => panic!(
            "expected infeasible, got {:?}",
            other.map(|d| d.bounds.used.k8)
        ),
    }
    m.plant = None;
    let d = design(&m, &opts()).unwrap();
    assert!(d.passed(), "{d}");
    assert!(d.bounds.notes.iter().any(|n| n.contains("no [plant]")));
    let names: Vec<&str> = d
        .controller
        .checks
        .iter()
        .map(|c| c.name.as_str())
        .collect();
    assert!(names.contains(&"(55) F_11"), "{names:?}");
    assert_eq!(d.controller.k.len(), 1);
    // The linear model with psi = 0 has no mismatch: k2 = k3 = k4 = k5 = 0.
    for r in &d.bounds.rows[1..5] {
        assert!(r.computed.unwrap() < 1e-12, "{}", r.name);
    }
    // Asking for published gains the model lacks is an options error.
    let e = design(
        &m,
        &DesignOptions {
            verify_gains: true,
            ..opts()
        },
    )
    .unwrap_err();
    assert!(matches!(e, DesignError::Options(_)), "{e}");
}

#[test]
fn design_file_round_trips_and_report_is_complete() {
    let m = paper_model();
    let d = design(&m, &opts()).unwrap();
    let text = serde_json::to_string_pretty(&d.file).unwrap();
    let back: DesignFile = serde_json::from_str(&text).unwrap();
    assert_eq!(back.gains, d.file.gains);
    assert_eq!(back.model, "paper");
    let r = &back.report;
    assert_eq!(r["passed"], true);
    assert_eq!(r["observer"]["passed"], true);
    assert!(r["controller"]["checks"].as_array().unwrap().len() >= 4);
    assert!(r["readings"].as_array().unwrap().iter().any(|s| s
        .as_str()
        .unwrap()
        .contains("-lambda (H W + W H) + lambda I")));
    let shown = d.to_string();
    assert!(shown.contains("CERTIFIED") && shown.contains("(55) i=2 l=1"));
}

#[test]
fn transform_of_example_and_blocks_are_named_apart_from_rules() {
    let m = paper_model();
    let tr = Transform::new(&m.c, &m.r).unwrap();
    let d = design(&m, &opts()).unwrap();
    let b = &d.dominant.blocks;
    assert_eq!(
        (b.a11[0], b.a12[0], b.a21[0], b.a22[0]),
        (-1.0, 1.5, 1.5, 6.0)
    );
    assert_eq!(tr.t, d.transform.t);
}

#[test]
fn gram_reading_equals_corrected_for_t_identity() {
    let m = paper_model();
    let a = design(&m, &opts()).unwrap();
    let b = design(
        &m,
        &DesignOptions {
            block22: Block22::Gram,
            ..opts()
        },
    )
    .unwrap();
    assert!(b.passed());
    for (ka, kb) in a.controller.k.iter().zip(&b.controller.k) {
        assert!((ka - kb).amax() < 1e-4 * ka.amax(), "{ka} vs {kb}");
    }
}

#[test]
fn recheck_rejects_perturbed_solutions() {
    let m = paper_model();
    let d = design(&m, &opts()).unwrap();
    let c = &d.controller;
    let p = ControllerProblem {
        rules: m.rules.iter().map(|r| (r.a.clone(), r.b.clone())).collect(),
        t: d.transform.t.clone(),
        w: d.transform.w.clone(),
        lambda: 10.0,
        k8: d.bounds.used.k8,
        delta: 1e-4,
        block22: Block22::Corrected,
    };
    let (h, mu) = (c.h.clone().unwrap(), c.mu.unwrap());
    assert!(controller::recheck_gains(&p, &h, mu, &c.k)
        .iter()
        .all(|x| x.passed));
    // Min-gain solutions sit on the margin: a 5 % smaller gain already fails some (55).
    let smaller: Vec<DMatrix<f64>> = c.k.iter().map(|k| k * 0.95).collect();
    let checks = controller::recheck_gains(&p, &h, mu, &smaller);
    assert!(checks
        .iter()
        .any(|x| !x.passed && x.name.starts_with("(55)")));
    // Observer: a certificate with P21 halved violates (46).
    let mut cert = d.observer.certificate.clone().unwrap();
    cert.p21 *= 0.5;
    let oc = observer::recheck_certificate(&d.observer_data, &cert);
    assert!(oc.iter().any(|x| !x.passed), "{oc:?}");
}
