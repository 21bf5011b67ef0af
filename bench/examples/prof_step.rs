//! Profiling target: replays Fig. 1 through the runtime many times (perf record -g).
use ts_model::runtime::observer::{DEFAULT_DT, DEFAULT_EPS};
use ts_model::runtime::Injection;
use tsfmu_bench::replay::{self, Fig1};

fn main() {
    let inj = match std::env::args().nth(1).as_deref() {
        Some("explicit") => Injection::Explicit,
        Some("boundary-layer") => Injection::BoundaryLayer,
        _ => Injection::Implicit,
    };
    let fig = Fig1::record();
    let dt: f64 = std::env::args()
        .nth(3)
        .and_then(|s| s.parse().ok())
        .unwrap_or(DEFAULT_DT);
    let mut oc = fig.runtime(inj, dt, DEFAULT_EPS);
    let rc = fig.c_ref(inj, dt, DEFAULT_EPS);
    let c = std::env::args().nth(2).as_deref() == Some("c");
    let mut acc = 0.0;
    for _ in 0..300 {
        acc += if c {
            replay::c_ref(&fig, &rc, |_, _, _| {})
        } else {
            replay::runtime(&fig, &mut oc, |_, _, _| {})
        };
    }
    println!("{acc}");
}
