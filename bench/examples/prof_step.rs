//! Profiling target: replays Fig. 1 through the runtime many times (perf record -g).
use ts_model::runtime::observer::{DEFAULT_DT, DEFAULT_EPS};
use ts_model::runtime::Injection;
use tsfmu_bench::replay::{self, Fig1};

fn main() {
    let inj = match std::env::args().nth(1).as_deref() {
        Some("explicit") => Injection::Explicit,
        Some("boundary-layer") => Injection::BoundaryLayer,
        Some("exact") => Injection::Exact,
        _ => Injection::Implicit,
    };
    let fig = Fig1::record();
    let dt: f64 = std::env::args()
        .nth(3)
        .and_then(|s| s.parse().ok())
        .unwrap_or(DEFAULT_DT);
    let mut oc = fig.runtime(inj, dt, DEFAULT_EPS);
    let c = std::env::args().nth(2).as_deref() == Some("c");
    // The C reference has only the sub-stepped schemes.
    let rc = fig.c_ref(if c { inj } else { Injection::Implicit }, dt, DEFAULT_EPS);
    let mut acc = 0.0;
    let t0 = std::time::Instant::now();
    for _ in 0..300 {
        acc += if c {
            replay::c_ref(&fig, &rc, |_, _, _| {})
        } else {
            replay::runtime(&fig, &mut oc, |_, _, _| {})
        };
    }
    let t = t0.elapsed().as_secs_f64() / 300.0 / fig.steps() as f64;
    println!("{acc}: {:.0} ns per step", t * 1e9);
}
