//! Random TS models with n_y >= 1 measured states, for the scaling runs (ts_design::synthetic
//! has n_y = 1 only). Same construction as ts_design::synthetic::random_model: s rules around
//! a common (A0, B0) with a Hurwitz unmeasured block and a controllable chain, one input on the
//! last state, C = [0 I_ny], R = C', A_j^s = -5 I, stated bounds. Memberships depend on z = y1,
//! h_i(z) = (1 + sin(z + 2 pi i / s)) / s (they sum to 1 for s >= 2), so the runtime evaluates
//! one sin per rule as a real model would.

use nalgebra::DMatrix;
use ts_model::expr::Expr;
use ts_model::model::{Bounds, DesignChoices, Dominant, Objective, Rule};
use ts_model::TsModel;

/// xorshift64*: deterministic test data without a dependency.
struct Rng(u64);

impl Rng {
    /// Uniform in [-1, 1).
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let v = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d);
        (v >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    fn matrix(&mut self, r: usize, c: usize, scale: f64) -> DMatrix<f64> {
        DMatrix::from_fn(r, c, |_, _| self.next() * scale)
    }
}

/// A model with `nx` states of which the last `ny` are measured, and `s` rules.
pub fn model(nx: usize, ny: usize, s: usize, seed: u64) -> TsModel {
    assert!(ny >= 1 && nx > ny && s >= 1, "need nx > ny >= 1 and s >= 1");
    let mut rng = Rng(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1);
    let n1 = nx - ny;
    let mut a0 = rng.matrix(nx, nx, 1.0);
    let m = rng.matrix(n1, n1, 0.5);
    let a11 = -(DMatrix::identity(n1, n1) * 1.5 + &m * m.transpose());
    a0.view_mut((0, 0), (n1, n1)).copy_from(&a11);
    for k in 0..nx - 1 {
        a0[(k, k + 1)] += 1.0;
    }
    let mut b0 = DMatrix::zeros(nx, 1);
    b0[nx - 1] = 1.0;
    let outputs: Vec<String> = (1..=ny).map(|j| format!("y{j}")).collect();
    let rules = (0..s)
        .map(|i| {
            let text = if s == 1 {
                "1".to_string()
            } else {
                let phase = 2.0 * std::f64::consts::PI * i as f64 / s as f64;
                format!("(1 + sin(z + {phase:?})) / {s}")
            };
            Rule {
                a: &a0 + rng.matrix(nx, nx, 0.2),
                b: &b0 + rng.matrix(nx, 1, 0.1),
                membership: Expr::parse(&text, &["z"]).expect("membership"),
            }
        })
        .collect();
    let mut c = DMatrix::zeros(ny, nx);
    for j in 0..ny {
        c[(j, n1 + j)] = 1.0;
    }
    TsModel {
        name: format!("synth-nx{nx}-ny{ny}-s{s}-seed{seed}"),
        description: "random benchmark model".into(),
        state_names: (1..=nx).map(|k| format!("x{k}")).collect(),
        input_names: vec!["u".into()],
        output_names: outputs.clone(),
        premise_names: vec!["z".into()],
        premise: vec![Expr::parse("y1", &[outputs[0].as_str()]).expect("premise")],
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
            a_s: DMatrix::identity(ny, ny) * -5.0,
            lambda: 10.0,
            alpha: 50.0,
            objective: Objective::MinGain,
        },
        published: None,
        region: None,
        units: Default::default(),
        source: format!("synth {nx} {ny} {s} {seed}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn memberships_are_a_partition_of_unity() {
        for s in [1, 2, 3, 8] {
            let m = model(4, 2, s, 7);
            for z in [-2.0, -0.3, 0.0, 1.1, 3.0] {
                let h: Vec<f64> = m.rules.iter().map(|r| r.membership.eval(&[z])).collect();
                assert!(
                    h.iter().all(|v| (0.0..=1.0).contains(v)),
                    "s {s} z {z}: {h:?}"
                );
                assert!(
                    (h.iter().sum::<f64>() - 1.0).abs() < 1e-12,
                    "s {s} z {z}: {h:?}"
                );
            }
        }
    }

    #[test]
    fn measured_states_are_the_last_ny() {
        let m = model(5, 3, 2, 1);
        assert_eq!((m.nx(), m.ny(), m.nu(), m.s()), (5, 3, 1, 2));
        for j in 0..3 {
            for i in 0..5 {
                assert_eq!(m.c[(j, i)], if i == 2 + j { 1.0 } else { 0.0 });
            }
        }
    }
}
