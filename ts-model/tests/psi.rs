//! psi (3) on the region grid: zero for the exact sector-nonlinearity models, positive otherwise.

use ts_model::file::parse_model;
use ts_model::psi::max_psi;
use ts_model::region::for_each_point;
use ts_model::{TsModel, PAPER_EXAMPLE_TOML};

#[test]
fn paper_psi_is_round_off() {
    let m = TsModel::paper();
    let rep = max_psi(&m).expect("the paper example has a plant and a region");
    assert_eq!(rep.samples, 21usize.pow(3));
    // |f| reaches ~100 on the region (6 x2 + 3 u): 1e-12 is round-off, not a model error.
    assert!(rep.max_norm < 1e-12, "psi = {rep:?}");
    assert!(rep.max_abs.iter().all(|v| *v < 1e-12));
}

#[test]
fn wrong_rule_gives_positive_psi_at_the_right_place() {
    // Rule 2's A[1][1] = 8 -> 9: psi_2 = h2(x2) x2, largest where h2 = (1 - sin x2)/2 and |x2|
    // are large together: x2 = -2 (h2 = 0.9546), so max |psi_2| = 2 h2(-2) = 1.9093.
    let text = PAPER_EXAMPLE_TOML.replacen(
        "A = [[-1.0, 1.0], [2.0, 8.0]]",
        "A = [[-1.0, 1.0], [2.0, 9.0]]",
        1,
    );
    let m = parse_model(&text, "wrong.toml").unwrap();
    let rep = max_psi(&m).unwrap();
    let want = 2.0 * (1.0 - (-2.0f64).sin()) / 2.0;
    assert!(
        rep.max_abs[0] < 1e-12,
        "row 1 is still exact: {}",
        rep.max_abs[0]
    );
    assert!(
        (rep.max_abs[1] - want).abs() < 1e-12,
        "{} vs {want}",
        rep.max_abs[1]
    );
    assert_eq!(rep.argmax[1].x[1], -2.0);
    assert!((rep.max_norm - want).abs() < 1e-12);
}

#[test]
fn psi_needs_plant_and_region() {
    let s = PAPER_EXAMPLE_TOML;
    let no_region = &s[..s.find("[region]").unwrap()];
    assert!(max_psi(&parse_model(no_region, "m.toml").unwrap()).is_none());
}

#[test]
fn grid_visits_every_point_once_with_endpoints() {
    let mut seen = Vec::new();
    for_each_point(&[[0.0, 1.0], [-2.0, 2.0], [5.0, 5.0]], 3, |p| {
        seen.push(p.to_vec())
    });
    // 3 x 3 x 1 (degenerate axis)
    assert_eq!(seen.len(), 9);
    assert!(seen.contains(&vec![0.5, 2.0, 5.0]));
    assert!(seen.contains(&vec![1.0, -2.0, 5.0]));
    seen.sort_by(|a, b| a.partial_cmp(b).unwrap());
    seen.dedup();
    assert_eq!(seen.len(), 9);
}
