//! Random TS models for benchmarks and scaling tests: n_x states, one input, one measured state
//! (C = [0 .. 0 1], R = C'), s rules around a common (A0, B0) whose unmeasured block is
//! Hurwitz, so (47) and (55)-(58) are expected to be feasible. Deterministic in the seed.

use nalgebra::DMatrix;
use ts_model::expr::Expr;
use ts_model::model::{Bounds, DesignChoices, Dominant, Objective, Rule};
use ts_model::TsModel;

/// xorshift64*: enough randomness for test data, no dependency.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let v = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d);
        // uniform in [-1, 1)
        (v >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
    fn matrix(&mut self, r: usize, c: usize, scale: f64) -> DMatrix<f64> {
        DMatrix::from_fn(r, c, |_, _| self.next() * scale)
    }
}

/// A random model with `nx` states and `s` rules (memberships 1/s: the LMIs do not use them).
pub fn random_model(nx: usize, s: usize, seed: u64) -> TsModel {
    assert!(nx >= 2 && s >= 1);
    let mut rng = Rng(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1);
    let mut a0 = rng.matrix(nx, nx, 1.0);
    let n1 = nx - 1;
    let m = rng.matrix(n1, n1, 0.5);
    let a11 = -(DMatrix::identity(n1, n1) * 1.5 + &m * m.transpose());
    a0.view_mut((0, 0), (n1, n1)).copy_from(&a11);
    let mut b0 = DMatrix::zeros(nx, 1);
    b0[nx - 1] = 1.0;
    // Make (A0, B0) controllable through a chain: state k is driven by state k+1.
    for k in 0..n1 {
        a0[(k, k + 1)] += 1.0;
    }
    let rules = (0..s)
        .map(|_| Rule {
            a: &a0 + rng.matrix(nx, nx, 0.2),
            b: &b0 + rng.matrix(nx, 1, 0.1),
            membership: Expr::parse(&format!("{}", 1.0 / s as f64), &["z"]).expect("constant"),
        })
        .collect();
    let mut c = DMatrix::zeros(1, nx);
    c[nx - 1] = 1.0;
    let state_names: Vec<String> = (1..=nx).map(|k| format!("x{k}")).collect();
    TsModel {
        name: format!("random-nx{nx}-s{s}-seed{seed}"),
        description: "random benchmark model".into(),
        state_names,
        input_names: vec!["u".into()],
        output_names: vec!["y".into()],
        premise_names: vec!["z".into()],
        premise: vec![Expr::parse("y", &["y"]).expect("y")],
        rules,
        r: c.transpose(),
        c,
        plant: None,
        bounds: Bounds {
            k1: 0.1,
            k2: 0.1,
            k3: 0.1,
            k4: 0.1,
            k5: 0.1,
            k6: 0.1,
            k7: 0.1,
            k8: 0.2,
            ev11: 1.0,
            ev21: 1.0,
        },
        design: DesignChoices {
            dominant: Dominant::MeanOfRules,
            a_s: DMatrix::from_element(1, 1, -5.0),
            lambda: 10.0,
            alpha: 50.0,
            objective: Objective::MinGain,
        },
        published: None,
        // A box so that y is bounded (the alpha condition dominates k1 ||y||).
        region: Some(ts_model::model::Region {
            x: vec![[-1.0, 1.0]; nx],
            u: Vec::new(),
            points: 2,
        }),
        units: Default::default(),
        source: format!("random {nx} {s} {seed}"),
    }
}
