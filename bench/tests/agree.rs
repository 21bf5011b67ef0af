//! The peers must compute the same thing, or their timings compare nothing: the C reference
//! and the Rust runtime replay Fig. 1 to the same x_hat and u.

use ts_model::runtime::observer::{DEFAULT_DT, DEFAULT_EPS};
use ts_model::runtime::Injection;
use tsfmu_bench::replay::{self, Fig1};

fn trajectory(f: impl FnOnce(&mut dyn FnMut(usize, &[f64], &[f64]))) -> Vec<f64> {
    let mut out = Vec::new();
    f(&mut |_, x_hat, u| {
        out.extend_from_slice(x_hat);
        out.extend_from_slice(u);
    });
    out
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn c_reference_matches_the_runtime_for_every_injection() {
    let fig = Fig1::record();
    assert_eq!(fig.steps(), 10_000);
    for inj in Injection::SUBSTEPPED {
        let mut oc = fig.runtime(inj, DEFAULT_DT, DEFAULT_EPS);
        let rc = fig.c_ref(inj, DEFAULT_DT, DEFAULT_EPS);
        let r = trajectory(|seen| {
            replay::runtime(&fig, &mut oc, seen);
        });
        let c = trajectory(|seen| {
            replay::c_ref(&fig, &rc, seen);
        });
        let d = max_diff(&r, &c);
        println!("{}: max |runtime - C| = {d:e}", inj.name());
        // The estimate moves by O(1) over the run; rounding-level differences only.
        assert!(
            d < 1e-9,
            "{}: runtime and C reference differ by {d:e}",
            inj.name()
        );
        // And the replay is not trivial: x_hat leaves 0 and u changes sign.
        assert!(r.iter().any(|v| v.abs() > 0.5));
    }
}
