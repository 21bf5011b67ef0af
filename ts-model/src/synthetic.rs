//! Random TS models for tests, benchmarks and scaling runs (feature `synthetic`).
//!
//! One construction, deterministic in the seed: `s` rules around a common (A0, B0) whose
//! unmeasured block is Hurwitz (`-(1.5 I + M M')`) and whose states form a controllable chain
//! (state k driven by state k+1), one input on the last state, the last `n_y` states measured
//! (`C = [0 I]`, `R = C'`), `A_j^s = -5 I`, stated bounds, the box `[-1, 1]^n_x` as region (so
//! `||y||` is bounded and the alpha condition of (47) can hold). Since the rules are random
//! perturbations of (A0, B0), (47) and (55)-(58) are expected, not guaranteed, to be feasible.

use crate::expr::Expr;
use crate::model::{Bounds, DesignChoices, Dominant, Objective, Region, Rule};
use crate::TsModel;
use nalgebra::DMatrix;

/// How the memberships depend on the premise `z = y1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Memberships {
    /// `h_i = 1/s`: the LMIs do not use the memberships, so this is the cheapest model.
    Constant,
    /// `h_i(z) = (1 + sin(z + 2 pi i / s)) / s` (a partition of unity for s >= 2), so the
    /// runtime evaluates one sin per rule as a real model would.
    Sinusoidal,
}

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

/// The model with `nx` states of which the last `ny` are measured, and `s` rules.
///
/// Panics unless `nx > ny >= 1` and `s >= 1` (test data: a wrong call is a bug).
pub fn model(nx: usize, ny: usize, s: usize, seed: u64, kind: Memberships) -> TsModel {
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
    let outputs: Vec<String> = if ny == 1 {
        vec!["y".into()]
    } else {
        (1..=ny).map(|j| format!("y{j}")).collect()
    };
    let rules = (0..s)
        .map(|i| {
            let text = match kind {
                Memberships::Constant => format!("{}", 1.0 / s as f64),
                Memberships::Sinusoidal if s == 1 => "1".to_string(),
                Memberships::Sinusoidal => {
                    let phase = 2.0 * std::f64::consts::PI * i as f64 / s as f64;
                    format!("(1 + sin(z + {phase:?})) / {s}")
                }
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
    let tag = match kind {
        Memberships::Constant => "const",
        Memberships::Sinusoidal => "sin",
    };
    TsModel {
        name: format!("synth-nx{nx}-ny{ny}-s{s}-seed{seed}-{tag}"),
        description: "random benchmark model".into(),
        state_names: (1..=nx).map(|k| format!("x{k}")).collect(),
        input_names: vec!["u".into()],
        output_names: outputs.clone(),
        premise_names: vec!["z".into()],
        premise: vec![Expr::parse(&outputs[0], &[outputs[0].as_str()]).expect("premise")],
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
        region: Some(Region {
            x: vec![[-1.0, 1.0]; nx],
            u: Vec::new(),
            points: 2,
        }),
        units: Default::default(),
        source: format!("synth {nx} {ny} {s} {seed} {tag}"),
    }
}

/// `n_y = 1`, constant memberships: the model of the design crate's tests and criterion bench.
pub fn random_model(nx: usize, s: usize, seed: u64) -> TsModel {
    model(nx, 1, s, seed, Memberships::Constant)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn memberships_are_a_partition_of_unity() {
        for kind in [Memberships::Constant, Memberships::Sinusoidal] {
            for s in [1, 2, 3, 8] {
                let m = model(4, 2, s, 7, kind);
                for z in [-2.0, -0.3, 0.0, 1.1, 3.0] {
                    let h: Vec<f64> = m.rules.iter().map(|r| r.membership.eval(&[z])).collect();
                    assert!(
                        h.iter().all(|v| (0.0..=1.0).contains(v)),
                        "{kind:?} s {s} z {z}: {h:?}"
                    );
                    assert!(
                        (h.iter().sum::<f64>() - 1.0).abs() < 1e-12,
                        "{kind:?} s {s} z {z}: {h:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn measured_states_are_the_last_ny() {
        let m = model(5, 3, 2, 1, Memberships::Sinusoidal);
        assert_eq!((m.nx(), m.ny(), m.nu(), m.s()), (5, 3, 1, 2));
        for j in 0..3 {
            for i in 0..5 {
                assert_eq!(m.c[(j, i)], if i == 2 + j { 1.0 } else { 0.0 });
            }
        }
    }

    #[test]
    fn deterministic_in_the_seed_and_kind_does_not_change_the_matrices() {
        let a = model(6, 1, 3, 5, Memberships::Constant);
        let b = model(6, 1, 3, 5, Memberships::Sinusoidal);
        let c = model(6, 1, 3, 6, Memberships::Constant);
        for (ra, rb) in a.rules.iter().zip(&b.rules) {
            assert_eq!(ra.a, rb.a);
            assert_eq!(ra.b, rb.b);
        }
        assert_ne!(a.rules[0].a, c.rules[0].a);
    }
}
