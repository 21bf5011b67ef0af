//! The Rust closed loop against tests/reference/closed_loop_ref.py: scipy (LSODA, rtol 1e-12)
//! for the plant (59) written out in numpy, and the exact Filippov solution of the observer
//! (31) (matrix exponentials between switching times located by brentq), with the same 1 ms
//! zero-order hold. Its own error is ~1e-11, so the differences measured here are ours.
//!
//! Tolerances: the plant's RK4 at dt = 1e-4 contributes ~1e-13 (runtime/plant.rs); the
//! observer's schemes are first order in their sub-step dt (explicit predictor for the linear
//! part), err ~ c dt. Measured c: 1.2 for x_hat, 0.32 for x (published gains). Asserted: at
//! dt = 1e-5, max |x_hat - ref| < 3 dt and max |x - ref| < 1 dt, and the error ratio between
//! dt = 1e-4 and 1e-5 in [7, 13] (first order: 10).

use crate::common::*;
use std::path::PathBuf;
use std::process::Command;
use std::sync::OnceLock;
use ts_model::design_file::ControllerGains;
use ts_model::runtime::closed_loop::{simulate, MonolithicOptions, MonolithicRun};
use ts_model::runtime::Injection;

/// Sampled reference: rows t, x1, x2, x1_hat, x2_hat, u.
type Rows = Vec<[f64; 6]>;

fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn python() -> PathBuf {
    let p = std::env::var_os("TSFMU_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join(".venv/bin/python"));
    assert!(
        p.exists(),
        "Python interpreter {} not found: set TSFMU_PYTHON or create the venv (scripts/setup.sh); \
         this test needs numpy and scipy",
        p.display()
    );
    p
}

fn csv_list(m: &[Vec<f64>]) -> String {
    m.iter()
        .flatten()
        .map(|v| format!("{v:?}"))
        .collect::<Vec<_>>()
        .join(",")
}

fn run_reference(label: &str, g: &ControllerGains) -> Rows {
    let dir = std::env::temp_dir().join(format!("tsfmu-closed-loop-ref-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join(format!("{label}.csv"));
    let script = workspace_root().join("tests/reference/closed_loop_ref.py");
    let t0 = std::time::Instant::now();
    // Threaded BLAS only spins on these 3 x 3 matrices (and starves parallel tests).
    let res = Command::new(python())
        .env("OPENBLAS_NUM_THREADS", "1")
        .env("OMP_NUM_THREADS", "1")
        .env("MKL_NUM_THREADS", "1")
        .arg(&script)
        .args(["--h", "1e-3", "--t-end", "10"])
        .args(["--g1", &csv_list(&g.g1), "--g2", &csv_list(&g.g2)])
        .args(["--k1", &csv_list(&g.k[0]), "--k2", &csv_list(&g.k[1])])
        .args([
            "--alpha",
            &format!("{:?}", g.alpha),
            "--p21",
            &format!("{:?}", g.p21[0][0]),
        ])
        .args(["--x0", "1,0.5", "--xhat0", "0,0", "--c", "0.5"])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {}: {e}", python().display()));
    assert!(
        res.status.success(),
        "{} failed: {}\n{}",
        script.display(),
        res.status,
        String::from_utf8_lossy(&res.stderr)
    );
    println!(
        "reference {label}: {:.1?}, {}",
        t0.elapsed(),
        String::from_utf8_lossy(&res.stderr).trim()
    );
    let text = std::fs::read_to_string(&out).unwrap();
    std::fs::remove_file(&out).ok();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,x1,x2,x1_hat,x2_hat,u"));
    lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|s| s.parse().unwrap()).collect();
            v.try_into().expect("6 columns")
        })
        .collect()
}

fn published_ref() -> &'static Rows {
    static R: OnceLock<Rows> = OnceLock::new();
    R.get_or_init(|| run_reference("published", &published(&paper())))
}

fn designed_ref() -> &'static Rows {
    static R: OnceLock<Rows> = OnceLock::new();
    R.get_or_init(|| run_reference("designed", &designed(&paper())))
}

/// Max deviation of x and of x_hat from the reference over all samples.
fn errors(tr: &MonolithicRun, r: &Rows) -> (f64, f64) {
    assert_eq!(tr.len(), r.len(), "same sample grid");
    let (mut ex, mut exh) = (0.0f64, 0.0f64);
    for (k, row) in r.iter().enumerate() {
        assert!((tr.t[k] - row[0]).abs() < 1e-12);
        ex = ex.max(max_abs_diff(tr.x_at(k), &row[1..3]));
        exh = exh.max(max_abs_diff(tr.x_hat_at(k), &row[3..5]));
    }
    (ex, exh)
}

fn run(g: &ControllerGains, injection: Injection, dt: f64) -> MonolithicRun {
    let opts = MonolithicOptions {
        injection,
        observer_dt: dt,
        ..Default::default()
    };
    simulate(&paper(), g, &opts).unwrap()
}

fn check_against(label: &str, g: &ControllerGains, r: &Rows) {
    let (ex4, exh4) = errors(&run(g, Injection::Implicit, 1e-4), r);
    let (ex5, exh5) = errors(&run(g, Injection::Implicit, 1e-5), r);
    println!("{label}, implicit: dt 1e-4: max|x - ref| {ex4:.3e}, max|x_hat - ref| {exh4:.3e}");
    println!("{label}, implicit: dt 1e-5: max|x - ref| {ex5:.3e}, max|x_hat - ref| {exh5:.3e}");
    assert!(
        exh5 < 3e-5 && ex5 < 1e-5,
        "{label}: dt = 1e-5: {ex5:e}, {exh5:e}"
    );
    let ratio = exh4 / exh5;
    assert!(
        (7.0..13.0).contains(&ratio),
        "{label}: first-order convergence expected, error ratio {ratio}"
    );
    // The reference itself converges: x(10) small.
    let last = r.last().unwrap();
    assert!(last[1].hypot(last[2]) < 1e-3);
}

#[test]
fn published_gains_match_the_scipy_reference() {
    check_against("published", &published(&paper()), published_ref());
}

#[test]
fn designed_gains_match_the_scipy_reference() {
    check_against("designed", &designed(&paper()), designed_ref());
}

/// (c): one observer sub-step per 1 ms communication step, both injections against the
/// reference; and a fine explicit run (dt = 1e-6) that shares no code with the implicit solve,
/// as a cross-check of the reference.
#[test]
fn implicit_injection_is_the_accurate_default() {
    let g = published(&paper());
    let r = published_ref();
    let (ex_i, exh_i) = errors(&run(&g, Injection::Implicit, 1e-3), r);
    let (ex_e, exh_e) = errors(&run(&g, Injection::Explicit, 1e-3), r);
    let (ex_f, exh_f) = errors(&run(&g, Injection::Explicit, 1e-6), r);
    let (ex_b, exh_b) = errors(&run(&g, Injection::BoundaryLayer, 1e-3), r);
    println!("h = dt = 1 ms: implicit max|x - ref| {ex_i:.3e}, max|x_hat - ref| {exh_i:.3e}");
    println!("h = dt = 1 ms: explicit max|x - ref| {ex_e:.3e}, max|x_hat - ref| {exh_e:.3e}");
    println!("h = dt = 1 ms: boundary layer (eps 1e-3) max|x - ref| {ex_b:.3e}, max|x_hat - ref| {exh_b:.3e}");
    println!("explicit dt = 1e-6: max|x - ref| {ex_f:.3e}, max|x_hat - ref| {exh_f:.3e}");
    assert!(exh_i < 3e-3 && ex_i < 1e-3, "implicit at 1 ms");
    assert!(
        exh_e > 5.0 * exh_i && ex_e > 5.0 * ex_i,
        "explicit at 1 ms is much worse"
    );
    assert!(
        exh_f < 1e-4 && ex_f < 3e-5,
        "fine explicit run agrees with the reference"
    );
    assert_eq!(
        Injection::default(),
        Injection::Implicit,
        "the better scheme is the default"
    );
}

/// The exact (Filippov) step is the reference's own scheme: what is left is the plant's RK4
/// against LSODA and rounding, far below the implicit default's error (3.2e-5, 1.2e-4).
#[test]
fn exact_injection_matches_the_reference() {
    for (label, g, r) in [
        ("published", published(&paper()), published_ref()),
        ("designed", designed(&paper()), designed_ref()),
    ] {
        let (ex, exh) = errors(&run(&g, Injection::Exact, 1e-3), r);
        let (ex4, exh4) = errors(&run(&g, Injection::Implicit, 1e-4), r);
        println!("{label}, exact: max|x - ref| {ex:.3e}, max|x_hat - ref| {exh:.3e}");
        assert!(
            ex < 1e-3 * ex4 && exh < 1e-3 * exh4,
            "{label}: {ex:e}, {exh:e}"
        );
    }
}
