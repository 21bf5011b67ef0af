//! The symbolic proof that psi (3) = 0 for exact (sector-nonlinearity) TS models, and what it
//! must refuse to prove.

mod variant;

use ts_design::symbolic::analyse;
use ts_model::file::parse_model;
use variant::paper_with;

#[test]
fn the_examples_are_exact_and_their_xi_is_linear() {
    let paper = parse_model(ts_model::PAPER_EXAMPLE_TOML, "paper.toml").unwrap();
    let e = analyse(&paper);
    assert!(e.psi_zero, "{}", e.reason);
    let m = e.xi_linear.expect("xi = c x2");
    assert_eq!((m[(0, 0)], m[(0, 1)]), (0.0, 0.5));
    let three = parse_model(
        include_str!("../../examples/three_state.toml"),
        "three_state.toml",
    )
    .unwrap();
    let e = analyse(&three);
    assert!(e.psi_zero, "{}", e.reason);
    assert_eq!(e.xi_linear.unwrap()[(0, 2)], 0.3);
}

#[test]
fn a_model_error_is_not_proved_zero() {
    // An extra 1e-9 x1 in f1: psi != 0 by a term the grid would barely see.
    let m = paper_with("\"-x1 + (3 + sin(x2))", "\"-x1 + 1e-9 * x1 + (3 + sin(x2))");
    let e = analyse(&m);
    assert!(!e.psi_zero);
    assert!(e.reason.contains("f[1]"), "{}", e.reason);
    // sin(x2) written as sin(2 * x2 / 2) is the same atom: still exact.
    let m = paper_with("\"-x1 + (3 + sin(x2))", "\"-x1 + (3 + sin(2 * x2 / 2))");
    assert!(analyse(&m).psi_zero);
}

#[test]
fn a_nonlinear_xi_is_not_read_as_linear() {
    let m = paper_with("xi = [\"c * x2\"]", "xi = [\"c * sin(x2)\"]");
    assert!(analyse(&m).xi_linear.is_none());
    let m = paper_with("xi = [\"c * x2\"]", "xi = [\"c * x2 + 0.1\"]");
    assert!(analyse(&m).xi_linear.is_none());
}
