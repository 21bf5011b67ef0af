//! In-process time of the design: the paper example (whole design, and the LMIs alone for the
//! comparison with scripts/cvxpy_design.py), and scaling on random stabilisable models.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use std::hint::black_box;
use std::time::Duration;
use ts_design::controller::{self, ControllerTask};
use ts_design::{design, observer, BoundsChoice, DesignOptions};
use ts_model::model::Objective;
use ts_model::synthetic::random_model;
use ts_model::TsModel;

fn paper(c: &mut Criterion) {
    let m = TsModel::paper();
    let opts = DesignOptions::default();
    assert!(design(&m, &opts).unwrap().passed());
    let mut g = c.benchmark_group("paper");
    g.sample_size(20).measurement_time(Duration::from_secs(5));
    g.bench_function("design (bounds grid + (47) + (55)-(58) + re-check)", |b| {
        b.iter(|| design(black_box(&m), &opts).unwrap())
    });
    // The LMIs alone: (47) and (55)-(58) min-gain as the design builds them, each built, solved
    // and re-checked.
    let d = design(&m, &opts).unwrap();
    let problem =
        ts_design::controller_problem(&m, &d.transform, d.lambda, d.bounds.used.k8, &opts);
    g.bench_function("lmis (47) + (55)-(58) min-gain", |b| {
        b.iter(|| {
            let o = observer::solve(&d.observer_data);
            let c = controller::solve(&problem, &ControllerTask::Synthesize(Objective::MinGain));
            assert!(o.passed && c.passed);
        })
    });
    let stated = DesignOptions {
        bounds: Some(BoundsChoice::Stated),
        ..DesignOptions::default()
    };
    g.bench_function(
        "design with stated bounds (infeasible (47) + diagnosis)",
        |b| b.iter(|| design(black_box(&m), &stated).unwrap()),
    );
    g.finish();
}

fn scaling(c: &mut Criterion) {
    let opts = DesignOptions::default();
    let mut g = c.benchmark_group("scaling");
    g.sample_size(10).measurement_time(Duration::from_secs(4));
    for s in [2usize, 4, 8, 16] {
        let m = random_model(2, s, 1);
        assert!(design(&m, &opts).unwrap().passed(), "nx 2 s {s}");
        g.bench_with_input(BenchmarkId::new("rules (nx=2)", s), &m, |b, m| {
            b.iter(|| design(m, &opts).unwrap())
        });
    }
    for nx in 2usize..=6 {
        let m = random_model(nx, 2, 1);
        assert!(design(&m, &opts).unwrap().passed(), "nx {nx} s 2");
        g.bench_with_input(BenchmarkId::new("states (s=2)", nx), &m, |b, m| {
            b.iter(|| design(m, &opts).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, paper, scaling);
criterion_main!(benches);
