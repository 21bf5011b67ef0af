//! Criterion view of the controller and plant steps at h = 1 ms (the side-by-side rounds with
//! ratios, the Python FMU included, are in `tsfmu-bench step`). One iteration replays the whole
//! Fig. 1 run (10 000 communication steps, see tsfmu_bench::replay); throughput is per step.
//!
//! The FMUs are used when `TSFMU_BENCH_FMUS` names a folder with controller.fmu and plant.fmu
//! (scripts/bench.sh exports them there).

use criterion::measurement::WallTime;
use criterion::{
    criterion_group, criterion_main, BenchmarkGroup, BenchmarkId, Criterion, Throughput,
};
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;
use ts_model::runtime::observer::{DEFAULT_DT, DEFAULT_EPS};
use ts_model::runtime::{Injection, PlantIntegrator};
use tsfmu_bench::fmu_replay::{ControllerReplay, PlantReplay};
use tsfmu_bench::replay::{self, Fig1};

fn fmus() -> Option<PathBuf> {
    std::env::var_os("TSFMU_BENCH_FMUS").map(PathBuf::from)
}

/// A group with throughput per communication step of one Fig. 1 replay.
fn group<'a>(c: &'a mut Criterion, name: &str, fig: &Fig1) -> BenchmarkGroup<'a, WallTime> {
    let mut g = c.benchmark_group(name);
    g.throughput(Throughput::Elements(fig.steps() as u64))
        .sample_size(20)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_millis(500));
    g
}

fn controller(c: &mut Criterion) {
    let fig = Fig1::record();
    let mut g = group(c, "controller step h=1ms dt=1e-4", &fig);
    let mut fmu = fmus().map(|d| ControllerReplay::open(&d.join("controller.fmu"), &fig).unwrap());
    for inj in Injection::SUBSTEPPED {
        let rc = fig.c_ref(inj, DEFAULT_DT, DEFAULT_EPS);
        g.bench_function(BenchmarkId::new("C -O2", inj.name()), |b| {
            b.iter(|| replay::c_ref(&fig, black_box(&rc), |_, _, _| {}))
        });
        let mut oc = fig.runtime(inj, DEFAULT_DT, DEFAULT_EPS);
        g.bench_function(BenchmarkId::new("Rust runtime", inj.name()), |b| {
            b.iter(|| replay::runtime(&fig, black_box(&mut oc), |_, _, _| {}))
        });
        if let Some(f) = fmu.as_mut() {
            g.bench_function(BenchmarkId::new("Rust FMU (fmi crate)", inj.name()), |b| {
                b.iter(|| {
                    f.start(inj.code(), DEFAULT_DT, DEFAULT_EPS).unwrap();
                    f.replay(&fig, false, |_, _, _| {}).unwrap()
                })
            });
        }
    }
    g.finish();
}

fn plant(c: &mut Criterion) {
    let fig = Fig1::record();
    let mut g = group(c, "plant step h=1ms RK4 dt=1e-4", &fig);
    let mut p = PlantIntegrator::new(&fig.model).unwrap();
    g.bench_function("Rust runtime", |b| {
        b.iter(|| replay::plant(&fig, black_box(&mut p)))
    });
    if let Some(d) = fmus() {
        let mut f = PlantReplay::open(&d.join("plant.fmu"), &fig).unwrap();
        g.bench_function("Rust FMU (fmi crate)", |b| {
            b.iter(|| {
                f.start().unwrap();
                f.replay(&fig).unwrap()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, controller, plant);
criterion_main!(benches);
