//! Splits the step cost into per-communication-step overhead and per-sub-step work:
//! cost(n) = a + b n for n = h/dt sub-steps, runtime against the C reference.
use ts_model::runtime::Injection;
use tsfmu_bench::replay::{self, Fig1};
use tsfmu_bench::timing::adaptive_secs;

fn main() {
    let fig = Fig1::record();
    let n = fig.steps() as f64;
    for inj in Injection::SUBSTEPPED {
        for sub in [1usize, 10, 100] {
            let dt = fig.h / sub as f64;
            let rc = fig.c_ref(inj, dt, 1e-3);
            let mut oc = fig.runtime(inj, dt, 1e-3);
            let c = adaptive_secs(0.05, 0.3, || replay::c_ref(&fig, &rc, |_, _, _| {})) / n * 1e9;
            let r =
                adaptive_secs(0.05, 0.3, || replay::runtime(&fig, &mut oc, |_, _, _| {})) / n * 1e9;
            println!(
                "{:>15} substeps {sub:>3}: C {c:8.1} ns  runtime {r:8.1} ns  ratio {:.2}",
                inj.name(),
                r / c
            );
        }
    }
}
