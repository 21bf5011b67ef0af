//! Profiling target: the paper design, repeated (perf record).
fn main() {
    let m = ts_model::TsModel::paper();
    let o = ts_design::DesignOptions::default();
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(300);
    let t0 = std::time::Instant::now();
    for _ in 0..n {
        std::hint::black_box(ts_design::design(&m, &o).unwrap());
    }
    println!(
        "{:.3} ms per design",
        t0.elapsed().as_secs_f64() * 1e3 / n as f64
    );
}
