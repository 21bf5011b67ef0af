//! Profiling target: the paper design, repeated (perf record); prints the mean time per design
//! and per step of `ts_design::design` (Design::profile).
fn main() {
    let m = ts_model::TsModel::paper();
    let o = ts_design::DesignOptions::default();
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(300);
    let t0 = std::time::Instant::now();
    let mut steps: Vec<(&str, f64)> = Vec::new();
    for _ in 0..n {
        let d = std::hint::black_box(ts_design::design(&m, &o).unwrap());
        if steps.is_empty() {
            steps = d.profile.iter().map(|s| (s.name, 0.0)).collect();
        }
        for (acc, s) in steps.iter_mut().zip(&d.profile) {
            acc.1 += s.seconds;
        }
    }
    println!(
        "{:.3} ms per design",
        t0.elapsed().as_secs_f64() * 1e3 / n as f64
    );
    for (name, t) in steps {
        println!("  {:8.3} ms  {name}", t * 1e3 / n as f64);
    }
}
