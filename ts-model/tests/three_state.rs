//! examples/three_state.toml: valid, exact (psi = 0), open-loop unstable, rules controllable,
//! uncertainty through the measured coordinates.

use nalgebra::DMatrix;
use ts_model::file::parse_model;
use ts_model::psi::max_psi;
use ts_model::{Schedule, TsModel};

const TEXT: &str = include_str!("../../examples/three_state.toml");

fn model() -> TsModel {
    parse_model(TEXT, "examples/three_state.toml").unwrap_or_else(|e| panic!("{e}"))
}

fn rank(m: &DMatrix<f64>) -> usize {
    m.clone().svd(false, false).rank(1e-9)
}

#[test]
fn sizes() {
    let m = model();
    assert_eq!((m.nx(), m.nu(), m.ny(), m.s()), (3, 2, 2, 4));
    assert_eq!(m.premise_names, ["z1", "z2"]);
    assert!(m.published.is_none());
}

#[test]
fn psi_is_zero() {
    let m = model();
    let rep = max_psi(&m).unwrap();
    assert_eq!(rep.samples, 11usize.pow(5));
    assert!(rep.max_norm < 1e-12, "{rep:?}");
}

#[test]
fn open_loop_unstable() {
    // z = y here, so the schedule at y = 0 gives A(0) = sum_i h_i(0) A_i.
    let mut sched = Schedule::new(&model()).unwrap();
    sched.update(&[0.0, 0.0]).unwrap();
    let a0 = DMatrix::from_row_slice(3, 3, sched.az());
    let max_re = a0
        .complex_eigenvalues()
        .iter()
        .map(|l| l.re)
        .fold(f64::MIN, f64::max);
    assert!(max_re > 0.5, "A(0) should be unstable, max Re = {max_re}");
}

#[test]
fn every_rule_is_controllable() {
    let m = model();
    for (i, r) in m.rules.iter().enumerate() {
        let mut blocks = r.b.clone();
        let mut ak_b = r.b.clone();
        for _ in 1..m.nx() {
            ak_b = &r.a * ak_b;
            blocks = DMatrix::from_fn(m.nx(), blocks.ncols() + m.nu(), |p, q| {
                if q < blocks.ncols() {
                    blocks[(p, q)]
                } else {
                    ak_b[(p, q - blocks.ncols())]
                }
            });
        }
        assert_eq!(rank(&blocks), m.nx(), "rule {i} is not controllable");
    }
}

#[test]
fn uncertainty_enters_measured_coordinates() {
    // T of (10) with T R xi = [0; xi21] exists iff R's columns are seen by C: rank(C R) = rank(R).
    let m = model();
    assert_eq!(rank(&(&m.c * &m.r)), rank(&m.r));
    // The unmeasured block of A_i (C = [0 I], T = I) is Hurwitz and the same for all rules:
    // (25) is solvable and k2 = 0 as stated.
    for r in &m.rules {
        assert_eq!(r.a[(0, 0)], m.rules[0].a[(0, 0)]);
        assert!(r.a[(0, 0)] < 0.0);
    }
    assert_eq!(m.bounds.k2, 0.0);
}
