//! Times one design of a synthetic model: design_point NX NY S [SEED].
fn main() {
    let a: Vec<usize> = std::env::args()
        .skip(1)
        .map(|s| s.parse().unwrap())
        .collect();
    let m = tsfmu_bench::synth::model(a[0], a[1], a[2], *a.get(3).unwrap_or(&1) as u64);
    let t0 = std::time::Instant::now();
    let d = ts_design::design(&m, &ts_design::DesignOptions::default());
    println!(
        "nx {} ny {} s {}: {:.3} s, {}",
        a[0],
        a[1],
        a[2],
        t0.elapsed().as_secs_f64(),
        match &d {
            Ok(d) if d.passed() => "passed".to_string(),
            Ok(d) => format!("not certified: {:?}", d.failures.first()),
            Err(e) => format!("error: {e}"),
        }
    );
}
