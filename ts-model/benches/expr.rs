//! Expr vs plain Rust closures on the paper's f (59) and memberships (61), side by side.
//!
//! One "batch" evaluates h1, h2, f1, f2 at 64 grid points (x1, x2, u), z = y = x2. After the
//! criterion groups, a direct timing prints the ratio Expr / closure.

use criterion::{BenchmarkId, Criterion};
use std::hint::black_box;
use std::time::{Duration, Instant};
use ts_model::expr::Expr;
use ts_model::TsModel;

struct Compiled {
    h: [Expr; 2],
    f: [Expr; 2],
}

fn compiled() -> Compiled {
    let m = TsModel::paper();
    let p = m.plant.expect("paper has a plant");
    Compiled {
        h: [m.rules[0].membership.clone(), m.rules[1].membership.clone()],
        f: [p.f[0].clone(), p.f[1].clone()],
    }
}

fn points() -> Vec<[f64; 3]> {
    (0..64)
        .map(|k| {
            let t = k as f64 / 63.0;
            [
                -2.0 + 4.0 * t,
                2.0 - 4.0 * t * t,
                -20.0 + 40.0 * (1.0 - t) * t,
            ]
        })
        .collect()
}

fn batch_expr(c: &Compiled, pts: &[[f64; 3]]) -> f64 {
    let mut acc = 0.0;
    for p in pts {
        let vals = [p[0], p[1], p[2], 0.5]; // x1, x2, u, c
        let z = [p[1]];
        acc += c.h[0].eval(&z) + c.h[1].eval(&z) + c.f[0].eval(&vals) + c.f[1].eval(&vals);
    }
    acc
}

fn batch_closure(pts: &[[f64; 3]]) -> f64 {
    let h1 = |z: f64| (z.sin() + 1.0) / 2.0;
    let h2 = |z: f64| 1.0 - (z.sin() + 1.0) / 2.0;
    let f1 = |x1: f64, x2: f64| -x1 + (3.0 + x2.sin()) / 2.0 * x2;
    let f2 = |x1: f64, x2: f64, u: f64| {
        (3.0 - x2.sin()) / 2.0 * x1 + 6.0 * x2 - 2.0 * x2.sin() * x2 + 2.0 * u - x2.sin() * u
    };
    let mut acc = 0.0;
    for p in pts {
        acc += h1(p[1]) + h2(p[1]) + f1(p[0], p[1]) + f2(p[0], p[1], p[2]);
    }
    acc
}

/// The closures again, but each `sin` call site evaluates its own sine (black_box blocks the
/// common-subexpression elimination LLVM applies to the plain closures): the work Expr does.
fn batch_closure_same_work(pts: &[[f64; 3]]) -> f64 {
    let s = |x: f64| black_box(x).sin();
    let h1 = |z: f64| (s(z) + 1.0) / 2.0;
    let h2 = |z: f64| 1.0 - (s(z) + 1.0) / 2.0;
    let f1 = |x1: f64, x2: f64| -x1 + (3.0 + s(x2)) / 2.0 * x2;
    let f2 = |x1: f64, x2: f64, u: f64| {
        (3.0 - s(x2)) / 2.0 * x1 + 6.0 * x2 - 2.0 * s(x2) * x2 + 2.0 * u - s(x2) * u
    };
    let mut acc = 0.0;
    for p in pts {
        acc += h1(p[1]) + h2(p[1]) + f1(p[0], p[1]) + f2(p[0], p[1], p[2]);
    }
    acc
}

fn benches(c: &mut Criterion) {
    let comp = compiled();
    let pts = points();
    // Same formulas, same values: the comparison is meaningful only if they agree.
    let (a, b) = (batch_expr(&comp, &pts), batch_closure(&pts));
    assert!(
        (a - b).abs() <= 1e-9 * b.abs().max(1.0),
        "expr {a} vs closure {b}"
    );

    let mut g = c.benchmark_group("paper_f_and_h_64_points");
    g.bench_function(BenchmarkId::new("expr", 64), |bench| {
        bench.iter(|| batch_expr(black_box(&comp), black_box(&pts)))
    });
    g.bench_function(BenchmarkId::new("closure", 64), |bench| {
        bench.iter(|| batch_closure(black_box(&pts)))
    });
    g.bench_function(BenchmarkId::new("closure_same_work", 64), |bench| {
        bench.iter(|| batch_closure_same_work(black_box(&pts)))
    });
    g.finish();

    let src = "(3 - sin(x2)) / 2 * x1 + 6 * x2 - 2 * sin(x2) * x2 + 2 * u - sin(x2) * u";
    c.bench_function("parse_f2", |bench| {
        bench.iter(|| Expr::parse(black_box(src), &["x1", "x2", "u", "c"]))
    });
}

/// Best of 7 runs of `reps` batches, in nanoseconds per batch.
fn best_ns(reps: u32, mut f: impl FnMut() -> f64) -> f64 {
    (0..7)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..reps {
                black_box(f());
            }
            t.elapsed().as_nanos() as f64 / f64::from(reps)
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() {
    let mut c = Criterion::default()
        .sample_size(20)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1))
        .configure_from_args();
    benches(&mut c);
    c.final_summary();

    let comp = compiled();
    let pts = points();
    let e = best_ns(2000, || batch_expr(black_box(&comp), black_box(&pts)));
    let r = best_ns(2000, || batch_closure(black_box(&pts)));
    let w = best_ns(2000, || batch_closure_same_work(black_box(&pts)));
    println!(
        "per batch (4 formulas at 64 points): expr {e:.0} ns, closure {r:.0} ns, \
         closure with one sine per call site {w:.0} ns; ratio expr/closure = {:.2}, \
         expr/closure_same_work = {:.2}",
        e / r,
        e / w
    );
}
