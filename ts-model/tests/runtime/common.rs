//! Shared by the runtime tests: the paper's model and gain sets.

use nalgebra::{DMatrix, Matrix2};
use ts_model::design_file::{ControllerGains, GainSource};
use ts_model::runtime::closed_loop::published_gains;
use ts_model::TsModel;

pub fn paper() -> TsModel {
    TsModel::paper()
}

/// (63)-(64) with alpha = 16, P21 = 1.
pub fn published(model: &TsModel) -> ControllerGains {
    let g = published_gains(model).expect("paper.toml publishes G1, G2, K");
    assert_eq!(g.g1, vec![vec![1.5], vec![11.5]]);
    assert_eq!(
        g.k,
        vec![vec![vec![3.21, 9.20]]; 1]
            .into_iter()
            .chain([vec![vec![1.87, 6.23]]])
            .collect::<Vec<_>>()
    );
    g
}

/// A gain set made here rather than copied from the paper: G1, G2 by (32) with T = I (C = [0 1])
/// and A_j the mean of the rules (62), giving G1 = [1.5; 11] (docs/readings.md R7); K_1, K_2 chosen by
/// hand and verified by [`frozen_closed_loop_is_hurwitz`].
pub fn designed(model: &TsModel) -> ControllerGains {
    let aj: DMatrix<f64> = (&model.rules[0].a + &model.rules[1].a) / 2.0;
    let a_s = model.design.a_s[(0, 0)];
    ControllerGains {
        source: GainSource::Designed,
        g1: vec![vec![aj[(0, 1)]], vec![aj[(1, 1)] - a_s]],
        g2: vec![vec![0.0], vec![1.0]],
        k: vec![vec![vec![2.0, 7.0]], vec![vec![1.5, 5.0]]],
        alpha: model.design.alpha,
        p21: vec![vec![2.0]],
    }
}

/// The gains `tsfmu design` (ts-design, objective min-gain, lambda = 10, computed bounds)
/// produced for examples/paper.toml at commit 028e8e4, copied from its design.json: a fixture
/// of the design crate's output (this crate cannot depend on ts-design).
pub fn ts_design_min_gain() -> ControllerGains {
    ControllerGains {
        source: GainSource::Designed,
        g1: vec![vec![1.5], vec![11.0]],
        g2: vec![vec![0.0], vec![1.0]],
        k: vec![
            vec![vec![1.458385051245191, 5.8582010082778]],
            vec![vec![1.1851226167440132, 5.817074380617154]],
        ],
        alpha: 16.0,
        p21: vec![vec![1.3180285629583184]],
    }
}

/// Largest real part of the eigenvalues of A_z - B_z K_z over a grid of h_1 in [0, 1]
/// (h_2 = 1 - h_1): the frozen-premise closed loop (35) without e, psi, xi.
pub fn frozen_closed_loop_abscissa(model: &TsModel, g: &ControllerGains) -> f64 {
    let mut worst = f64::NEG_INFINITY;
    for k in 0..=100 {
        let h1 = k as f64 / 100.0;
        let h = [h1, 1.0 - h1];
        let mut m = Matrix2::zeros();
        for i in 0..2 {
            for l in 0..2 {
                let a = Matrix2::from_fn(|r, c| model.rules[i].a[(r, c)]);
                let b = nalgebra::Vector2::new(model.rules[i].b[(0, 0)], model.rules[i].b[(1, 0)]);
                let kl = nalgebra::RowVector2::new(g.k[l][0][0], g.k[l][0][1]);
                m += h[i] * h[l] * (a - b * kl);
            }
        }
        for ev in m.complex_eigenvalues().iter() {
            worst = worst.max(ev.re);
        }
    }
    worst
}

pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

pub fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}
