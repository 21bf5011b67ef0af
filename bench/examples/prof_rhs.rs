//! The plant's right-hand side (59) at the Fig. 1 states, side by side in one process: each
//! formula by its own `Expr::eval` (the evaluator before issue 13) against one `Program` with
//! the common subexpressions shared; the results must be bit-identical.
//! `cargo run --release -p tsfmu-bench --example prof_rhs`
use std::hint::black_box;
use std::time::Instant;
use ts_model::expr::{Expr, Program};
use tsfmu_bench::replay::Fig1;

fn main() {
    let fig = Fig1::record();
    let plant = fig.model.plant.clone().expect("the paper has a plant");
    let exprs: Vec<Expr> = plant
        .f
        .iter()
        .chain(&plant.xi)
        .map(|e| Expr::parse(e.source(), &["x1", "x2", "u", "c"]).expect("compiles"))
        .collect();
    let mut program = Program::new(&exprs).expect("one variable list");
    let states: Vec<[f64; 4]> = (0..fig.steps())
        .map(|k| [fig.xs[2 * k], fig.xs[2 * k + 1], fig.us[k], 0.5])
        .collect();
    let mut out = vec![0.0; exprs.len()];
    for s in &states {
        program.eval(s, &mut out);
        for (e, o) in exprs.iter().zip(&out) {
            assert_eq!(e.eval(s).to_bits(), o.to_bits(), "{}", e.source());
        }
    }
    let time = |f: &mut dyn FnMut() -> f64| {
        (0..15)
            .map(|_| {
                let t0 = Instant::now();
                black_box(f());
                t0.elapsed().as_secs_f64()
            })
            .fold(f64::INFINITY, f64::min)
            / states.len() as f64
            * 1e9
    };
    let per_expr = time(&mut || {
        let mut acc = 0.0;
        for s in &states {
            for e in &exprs {
                acc += e.eval(black_box(s));
            }
        }
        acc
    });
    let shared = time(&mut || {
        let mut acc = 0.0;
        for s in &states {
            program.eval(black_box(s), &mut out);
            acc += out.iter().sum::<f64>();
        }
        acc
    });
    println!(
        "plant right-hand side (f1, f2, xi), {} points: Expr::eval each {per_expr:.1} ns, \
         Program {shared:.1} ns, ratio {:.2}; {} instructions",
        states.len(),
        per_expr / shared,
        program.program_len()
    );
}
