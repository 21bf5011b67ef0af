//! Rigorous bounds (interval arithmetic and interval AD) of k1, k6, k7, k8.

use nalgebra::DMatrix;
use std::time::Instant;
use ts_design::rigorous::{rigorous, rigorous_with, Options, Rigorous};
use ts_design::Transform;
use ts_model::file::parse_model;
use ts_model::TsModel;

fn three_state() -> TsModel {
    let text = include_str!("../../examples/three_state.toml");
    parse_model(text, "examples/three_state.toml").unwrap()
}

fn run(m: &TsModel) -> (Rigorous, DMatrix<f64>, usize, f64) {
    let tr = Transform::new(&m.c, &m.r).unwrap();
    let n1 = m.nx() - m.ny();
    let t0 = Instant::now();
    let r = rigorous(m, &tr.t, n1).unwrap();
    let ms = t0.elapsed().as_secs_f64() * 1e3;
    eprintln!("{}: {r:#?} in {ms:.1} ms", m.name);
    (r, tr.t.clone(), n1, ms)
}

#[test]
fn paper_example() {
    let (r, _, _, _) = run(&TsModel::paper());
    assert!(r.k1.value >= 0.5 && r.k1.value <= 0.5 + 1e-6, "{:?}", r.k1);
    assert!(r.k8.value >= 0.5 && r.k8.value <= 0.5 + 1e-2, "{:?}", r.k8);
    assert!(r.k6.value >= 0.0 && r.k6.value <= 1e-2, "{:?}", r.k6);
    assert!(r.k7.value >= 0.0 && r.k7.value <= 1e-2, "{:?}", r.k7);
}

#[test]
fn three_state_example() {
    let (r, _, _, _) = run(&three_state());
    assert!(r.k8.value >= 0.3, "{:?}", r.k8);
}

#[test]
#[ignore]
fn budget_sweep() {
    for m in [TsModel::paper(), three_state()] {
        let tr = Transform::new(&m.c, &m.r).unwrap();
        let n1 = m.nx() - m.ny();
        for budget in [500, 2000, 8000, 32000] {
            let o = Options { budget, ..Options::default() };
            let t0 = Instant::now();
            let r = rigorous_with(&m, &tr.t, n1, &o).unwrap();
            eprintln!(
                "{} budget {budget}: k1 {:.6} k6 {:.3e} k7 {:.3e} k8 {:.6} boxes {} {:.1} ms",
                m.name, r.k1.value, r.k6.value, r.k7.value, r.k8.value, r.boxes,
                t0.elapsed().as_secs_f64() * 1e3
            );
        }
    }
}
