//! Models from the example files, T of (10) for general C and R, random models.

mod common;

use nalgebra::DMatrix;
use ts_design::linalg::{mat, max_real_eig};
use ts_design::{design, DesignError, DesignOptions, Transform};
use ts_model::file::parse_model;
use ts_model::synthetic::random_model;
use ts_model::TsModel;

fn three_state() -> TsModel {
    let text = include_str!("../../examples/three_state.toml");
    parse_model(text, "examples/three_state.toml").unwrap()
}

#[test]
fn paper_file_gives_the_hand_built_design() {
    let file = TsModel::paper();
    let hand = common::paper_model();
    let (df, dh) = (
        design(&file, &DesignOptions::default()).unwrap(),
        design(&hand, &DesignOptions::default()).unwrap(),
    );
    assert!(df.passed(), "{df}");
    assert_eq!(df.file.gains.g1, dh.file.gains.g1);
    assert_eq!(df.file.alternatives[0].g1, vec![vec![1.5], vec![11.5]]);
    // Both regions reach |x2| > pi/2, so k5 = 2 max|sin x2| is close to 2 in both.
    let k5 = |d: &ts_design::Design| d.bounds.used.k5;
    assert!((k5(&df) - 2.0).abs() < 1e-2 && (k5(&dh) - 2.0).abs() < 1e-2);
    let opts = DesignOptions {
        verify_gains: true,
        ..Default::default()
    };
    let v = design(&file, &opts).unwrap();
    assert!(v.verification.unwrap().passed);
    assert_eq!(
        df.file.model_digest,
        ts_model::design_file::digest(file.source.as_bytes())
    );
}

#[test]
fn three_state_model_designs_and_verifies() {
    let m = three_state();
    assert_eq!((m.nx(), m.ny(), m.nu(), m.s()), (3, 2, 2, 4));
    let d = design(&m, &DesignOptions::default()).unwrap();
    assert!(d.passed(), "{d}");
    assert_eq!(d.transform.t, DMatrix::identity(3, 3));
    // The file's comment: k2 = k3 = k4 = 0 exactly.
    for r in &d.bounds.rows[1..4] {
        assert!(r.computed.unwrap() < 1e-12, "{}: {:?}", r.name, r.computed);
    }
    assert_eq!(
        d.controller
            .checks
            .iter()
            .filter(|c| c.name.starts_with("(55)"))
            .count(),
        16
    );
    // Re-verify the designed gains as if they had been published.
    let mut m2 = m.clone();
    m2.published = Some(ts_model::model::PublishedGains {
        g1: None,
        g2: None,
        k: d.controller.k.clone(),
    });
    let opts = DesignOptions {
        use_published_gains: true,
        ..Default::default()
    };
    let v = design(&m2, &opts).unwrap();
    assert!(v.passed(), "{v}");
    assert_eq!(
        v.file.gains.g1, d.file.gains.g1,
        "published G1 absent: the designed one is used"
    );
    // At h = e_i, (55) gives F_ii < 0, so A_i - B_i K_i is Hurwitz (H^-1 a Lyapunov matrix).
    for (r, k) in m.rules.iter().zip(&d.controller.k) {
        let re = max_real_eig(&(&r.a - &r.b * k));
        assert!(re < 0.0, "closed-loop vertex max Re eig {re}");
    }
}

fn check_t(c: &DMatrix<f64>, r: &DMatrix<f64>) -> Transform {
    let tr = Transform::new(c, r).unwrap();
    let (ny, nx) = c.shape();
    let n1 = nx - ny;
    let ct = c * &tr.t_inv;
    let mut want = DMatrix::zeros(ny, nx);
    want.view_mut((0, n1), (ny, ny)).fill_with_identity();
    assert!((ct - want).amax() < 1e-10, "C T^-1 for C = {c}");
    let trr = &tr.t * r;
    assert!(trr.rows(0, n1).amax() < 1e-10, "T R top block for R = {r}");
    assert!((trr.rows(n1, ny) - c * r).amax() < 1e-10);
    assert!((&tr.t * &tr.t_inv - DMatrix::identity(nx, nx)).amax() < 1e-10);
    tr
}

#[test]
fn transform_for_permuted_and_mixed_c() {
    // Permuted: measure x3 and x1; uncertainty enters x1.
    let c = mat(&[&[0.0, 0.0, 1.0], &[1.0, 0.0, 0.0]]);
    let r = mat(&[&[1.0], &[0.0], &[0.0]]);
    let tr = check_t(&c, &r);
    assert_eq!(tr.n1, 1);
    // Mixed C and an R along a combination of measured directions.
    let c = mat(&[&[1.0, 1.0, 0.0], &[0.0, 1.0, -1.0]]);
    let r = mat(&[&[1.0], &[1.0], &[0.0]]);
    check_t(&c, &r);
    // No uncertainty (R with no columns): any complement of C works.
    check_t(&mat(&[&[2.0, 1.0]]), &DMatrix::zeros(2, 0));
    // Same row space of N from two equivalent R: T is reproducible.
    let c = mat(&[&[0.0, 1.0, 1.0]]);
    let t1 = Transform::new(&c, &mat(&[&[0.0], &[1.0], &[2.0]])).unwrap();
    let t2 = Transform::new(&c, &mat(&[&[0.0], &[-3.0], &[-6.0]])).unwrap();
    assert!((t1.t - t2.t).amax() < 1e-12);
}

#[test]
fn no_transform_when_uncertainty_enters_unmeasured_directions() {
    // xi acts on x1, only x2 is measured: N R = 0 forces N = [0 a], dependent on C.
    let e = Transform::new(&mat(&[&[0.0, 1.0]]), &mat(&[&[1.0], &[0.0]])).unwrap_err();
    assert!(matches!(e, DesignError::NoTransform(_)));
    let msg = e.to_string();
    assert!(msg.contains("rank [leftnull(R); C] = 1 < n_x = 2"), "{msg}");
    // R of full rank: leftnull(R) is empty.
    let e = Transform::new(&mat(&[&[0.0, 1.0]]), &DMatrix::identity(2, 2)).unwrap_err();
    assert!(e.to_string().contains("leftnull(R) has 0 rows"), "{e}");
    // Through design(): the paper model with R moved to x1.
    let mut m = common::paper_model();
    m.r = mat(&[&[1.0], &[0.0]]);
    assert!(matches!(
        design(&m, &DesignOptions::default()),
        Err(DesignError::NoTransform(_))
    ));
}

#[test]
fn design_with_nontrivial_t_uses_blocks_of_t_aj_t_inv() {
    // The paper example in coordinates w = S x with S = [[1, 1], [0, 1]]: C = [0 1] S^-1,
    // A_i -> S A_i S^-1. T maps w back so that the measured coordinate comes last.
    let mut m = common::paper_model();
    let s = mat(&[&[1.0, 1.0], &[0.0, 1.0]]);
    let si = s.clone().try_inverse().unwrap();
    for r in &mut m.rules {
        r.a = &s * &r.a * &si;
        r.b = &s * &r.b;
    }
    m.c = &m.c * &si;
    m.r = &s * &m.r;
    m.plant = None;
    m.region = None;
    m.published = None;
    // No region: y is unbounded, so xi (k1 > 0) cannot be dominated by alpha; with k1 = 0 the
    // constants are the vertex bounds and the design goes through.
    m.bounds.k1 = 0.0;
    // Norm-bound conditions are invariant under orthogonal changes of coordinates only: in
    // these (S is not orthogonal) lambda = 10 is too small, lambda = 100 works.
    let at = |lambda: f64| DesignOptions {
        lambda: Some(lambda),
        ..Default::default()
    };
    assert!(matches!(
        design(&m, &at(10.0)),
        Err(DesignError::ControllerInfeasible { .. })
    ));
    let d = design(&m, &at(100.0)).unwrap();
    assert!(d.passed(), "{d}");
    assert_ne!(d.transform.t, DMatrix::identity(2, 2));
    // The blocks are coordinate-free here (T S = diag(+-1, 1) up to the N normalisation).
    let b = &d.dominant.blocks;
    assert!(
        (b.a11[0] + 1.0).abs() < 1e-12 && (b.a22[0] - 6.0).abs() < 1e-12,
        "{b:?}"
    );
    // G1 of (32) maps back: S^-1 G1 equals the example's [1.5; 11] up to the sign of N.
    let g = &si * &d.gains32.g1;
    assert!(
        (g[1] - 11.0).abs() < 1e-12 && (g[0].abs() - 1.5).abs() < 1e-12,
        "{g}"
    );
}

#[test]
fn random_models_design() {
    for (nx, s) in [(2, 2), (3, 4), (4, 2)] {
        let m = random_model(nx, s, 7);
        let d = design(&m, &DesignOptions::default()).unwrap();
        assert!(d.passed(), "nx {nx} s {s}\n{d}");
    }
}

#[test]
fn all_states_measured_has_no_unmeasured_block() {
    // C = [x2; x1] (y = x2 stays the premise): T = C, v^11 is empty and (47) reduces to (20)
    // and the (2,2) block of (46).
    let mut m = common::paper_model();
    m.c = mat(&[&[0.0, 1.0], &[1.0, 0.0]]);
    m.output_names = vec!["y".into(), "y2".into()];
    m.design.a_s = DMatrix::identity(2, 2) * -5.0;
    m.published = None;
    // T = C is a permutation: -T is not Hurwitz, so the paper's (2,2) block cannot be < 0;
    // the sound block with W = (T'T)^1/2 = I does not depend on the order of the outputs.
    let d = design(&m, &DesignOptions::default()).unwrap();
    assert!(d.passed(), "{d}");
    let corrected = DesignOptions {
        block22: ts_design::Block22::Corrected,
        ..Default::default()
    };
    match design(&m, &corrected) {
        Err(DesignError::ControllerInfeasible { reason, .. }) => {
            assert!(reason.contains("needs -T Hurwitz"), "{reason}")
        }
        other => panic!("expected infeasible: {:?}", other.map(|d| d.passed())),
    }
    let gram = DesignOptions {
        block22: ts_design::Block22::Gram,
        ..Default::default()
    };
    let d = design(&m, &gram).unwrap();
    assert_eq!(d.transform.n1, 0);
    assert!(d.passed(), "{d}");
    assert_eq!(d.transform.t, m.c);
    // (32): G1 = T^-1 (T A_j T^-1 - A_s) = A_j T^-1 - T^-1 A_s, G2 = T^-1.
    let ti = &d.transform.t_inv;
    let g1 = &d.gains32.g1;
    assert!(
        (g1 - (&d.dominant.a * ti - ti * &d.a_s)).amax() < 1e-12,
        "{g1}"
    );
    assert_eq!(&d.gains32.g2, ti);
}
