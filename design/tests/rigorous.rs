//! Rigorous bounds (interval arithmetic and interval AD) of k1, k6, k7, k8.

mod variant;

use nalgebra::DMatrix;
use std::time::Instant;
use ts_design::rigorous::{rigorous, rigorous_with, Options, Rigorous, RigorousBound};
use ts_design::Transform;
use ts_model::file::parse_model;
use ts_model::TsModel;
use variant::paper_with;

fn three_state() -> TsModel {
    let text = include_str!("../../examples/three_state.toml");
    parse_model(text, "examples/three_state.toml").unwrap()
}

fn run(m: &TsModel) -> (Rigorous, DMatrix<f64>, usize, f64) {
    let tr = Transform::new(&m.c, &m.r).unwrap();
    let n1 = m.nx() - m.ny();
    let t0 = Instant::now();
    let c0 = cpu_ms();
    let r = rigorous(m, &tr.t, n1).unwrap();
    let ms = t0.elapsed().as_secs_f64() * 1e3;
    eprintln!(
        "{}: {r:#?} in {ms:.1} ms wall, {:.0} ms cpu",
        m.name,
        cpu_ms() - c0
    );
    (r, tr.t.clone(), n1, ms)
}

/// The bound was not proved, for the reason its method names.
fn unproved(b: &RigorousBound, why: &str) {
    assert!(b.value.is_infinite() && b.method.contains(why), "{b:?}");
}

/// [`run`] on the paper with `from` replaced by `to`.
fn run_variant(from: &str, to: &str) -> Rigorous {
    run(&paper_with(from, to)).0
}

#[test]
fn paper_example() {
    let (r, _, _, ms) = run(&TsModel::paper());
    // xi = c x2 with c = 0.5, y = x2: k1 = 0.5 exactly; psi = 0 symbolically: k8 = 0.5.
    assert!(r.k1.value >= 0.5 && r.k1.value <= 0.5 + 1e-6, "{:?}", r.k1);
    assert!(r.k8.value >= 0.5 && r.k8.value <= 0.65, "{:?}", r.k8);
    assert!(r.k6.value >= 0.0 && r.k6.value <= 2e-2, "{:?}", r.k6);
    assert!(r.k7.value >= 0.0 && r.k7.value <= 5e-2, "{:?}", r.k7);
    assert_eq!(r.y_max, 2.0);
    assert!(r.k8.method.contains("g(0,u) = 0") || r.k8.method.contains("psi(0,u)"));
    assert!(ms < 5000.0);
}

#[test]
fn paper_example_with_a_larger_budget_is_tighter() {
    let m = TsModel::paper();
    let tr = Transform::new(&m.c, &m.r).unwrap();
    let o = Options {
        budget: 12_000,
        ..Options::default()
    };
    let r = rigorous_with(&m, &tr.t, 1, &o).unwrap();
    eprintln!("{r:#?}");
    assert!(r.k8.value >= 0.5 && r.k8.value <= 0.5 + 1e-2, "{:?}", r.k8);
    assert!(
        r.k6.value <= 2e-3 && r.k7.value <= 1e-2,
        "{:?} {:?}",
        r.k6,
        r.k7
    );
    assert!(r.k1.value <= 0.5 + 1e-6);
}

#[test]
fn three_state_example() {
    let (r, _, _, _) = run(&three_state());
    // xi = c x3, c = 0.3, y = (x2, x3), psi = 0: the true k1 and k8 are 0.3.
    assert!(r.k1.value >= 0.3 && r.k1.value <= 0.3 + 1e-6, "{:?}", r.k1);
    assert!(r.k8.value >= 0.3 && r.k8.value.is_finite(), "{:?}", r.k8);
    assert!(r.k6.value.is_finite() && r.k7.value.is_finite());
}

#[test]
fn psi_nonzero_is_bounded_from_above() {
    // psi_1 = 0.1 sin(x1) with x1 in [-2, 2]: sup ||(T psi)^11|| = 0.1 (T = I, n1 = 1).
    let m = paper_with(
        "\"-x1 + (3 + sin(x2)) / 2 * x2\"",
        "\"-x1 + (3 + sin(x2)) / 2 * x2 + 0.1 * sin(x1)\"",
    );
    let (r, t, n1, _) = run(&m);
    assert_eq!((t.clone(), n1), (DMatrix::identity(2, 2), 1));
    let sampled = ts_model::psi::max_psi(&m).unwrap();
    assert!(sampled.max_abs[0] > 0.099, "{sampled:?}");
    assert!(
        r.k6.value >= sampled.max_abs[0],
        "{:?} vs sampled {}",
        r.k6,
        sampled.max_abs[0]
    );
    assert!(r.k6.value >= 0.1 && r.k6.value <= 0.2, "{:?}", r.k6);
    // psi(0, u) = 0 still (sin 0 = 0): k8 >= 0.5 and finite.
    assert!(r.k8.value >= 0.5 && r.k8.value.is_finite(), "{:?}", r.k8);
}

#[test]
fn region_without_the_origin_gives_no_k8() {
    let region = (
        "x = [[-2.0, 2.0], [-2.0, 2.0]]",
        "x = [[0.5, 2.0], [-2.0, 2.0]]",
    );
    let r = run_variant(region.0, region.1);
    unproved(&r.k8, "does not contain x = 0");
    assert!(r.k6.value.is_finite());
}

#[test]
fn xi_not_vanishing_gives_no_k8_and_no_k1() {
    let r = run_variant("xi = [\"c * x2\"]", "xi = [\"c * x2 + 0.01\"]");
    unproved(&r.k8, "not proved zero");
    unproved(&r.k1, "not proved zero");
}

#[test]
fn xi_on_an_unmeasured_state_gives_no_k1() {
    let r = run_variant("xi = [\"c * x2\"]", "xi = [\"c * x1\"]");
    unproved(&r.k1, "does not read");
    // k8 still holds: ||R xi|| = 0.5 |x1| <= 0.5 ||x||.
    assert!(r.k8.value >= 0.5 && r.k8.value.is_finite(), "{:?}", r.k8);
}

#[test]
fn a_model_without_plant_is_an_error() {
    let mut m = TsModel::paper();
    m.plant = None;
    let tr = Transform::new(&m.c, &m.r).unwrap();
    assert!(rigorous(&m, &tr.t, 1).is_err());
    let mut m = TsModel::paper();
    m.region = None;
    assert!(rigorous(&m, &tr.t, 1).is_err());
}

#[test]
#[ignore]
fn paper_timing() {
    let m = TsModel::paper();
    let tr = Transform::new(&m.c, &m.r).unwrap();
    let c0 = cpu_ms();
    let t0 = Instant::now();
    let mut r = None;
    for _ in 0..20 {
        r = Some(rigorous(&m, &tr.t, 1).unwrap());
    }
    let r = r.unwrap();
    eprintln!(
        "paper: k1 {} k6 {:.3e} k7 {:.3e} k8 {:.6} y_max {} boxes {}: {:.1} ms cpu, {:.1} ms wall per run",
        r.k1.value, r.k6.value, r.k7.value, r.k8.value, r.y_max, r.boxes,
        (cpu_ms() - c0) / 20.0,
        t0.elapsed().as_secs_f64() * 1e3 / 20.0
    );
}

#[test]
#[ignore]
fn budget_sweep() {
    for m in [TsModel::paper(), three_state()] {
        let tr = Transform::new(&m.c, &m.r).unwrap();
        let n1 = m.nx() - m.ny();
        for budget in [300, 1000, 4000] {
            let o = Options {
                budget,
                ..Options::default()
            };
            let t0 = Instant::now();
            let c0 = cpu_ms();
            let r = rigorous_with(&m, &tr.t, n1, &o).unwrap();
            let cpu = cpu_ms() - c0;
            eprintln!(
                "{} budget {budget}: k1 {:.6} k6 {:.3e} k7 {:.3e} k8 {:.6} boxes {} {:.1} ms wall, {cpu:.0} ms cpu",
                m.name, r.k1.value, r.k6.value, r.k7.value, r.k8.value, r.boxes,
                t0.elapsed().as_secs_f64() * 1e3
            );
        }
    }
}

/// CPU time of this thread (ms, 10 ms resolution): wall time is meaningless on a loaded machine.
fn cpu_ms() -> f64 {
    let stat = std::fs::read_to_string("/proc/thread-self/stat").unwrap_or_default();
    let rest = stat.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11).and_then(|v| v.parse().ok()).unwrap_or(0.0)
        + f.get(12).and_then(|v| v.parse().ok()).unwrap_or(0.0);
    ticks * 10.0
}

/// n_x states, one input, y = x_n, two rules in sin(y): psi = 0 symbolically, xi = 0.5 x_n.
fn chain_model(n: usize) -> TsModel {
    let states: Vec<String> = (1..=n).map(|k| format!("x{k}")).collect();
    let a = |i: usize, r: usize, c: usize| -> f64 {
        if r == c {
            -1.0 - 0.1 * r as f64
        } else if c == r + 1 {
            1.0 + i as f64 * 0.5
        } else {
            0.0
        }
    };
    let mat = |i: usize| {
        let rows: Vec<String> = (0..n)
            .map(|r| {
                format!(
                    "[{}]",
                    (0..n)
                        .map(|c| format!("{:.1}", a(i, r, c)))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })
            .collect();
        format!("[{}]", rows.join(", "))
    };
    let b = |i: usize| {
        let rows: Vec<String> = (0..n)
            .map(|r| {
                if r == n - 1 {
                    format!("[{:.1}]", 1.0 + i as f64)
                } else {
                    "[0.0]".into()
                }
            })
            .collect();
        format!("[{}]", rows.join(", "))
    };
    let row = |i: usize, r: usize| {
        let mut t: Vec<String> = (0..n)
            .filter(|&c| a(i, r, c) != 0.0)
            .map(|c| format!("{:.1} * x{}", a(i, r, c), c + 1))
            .collect();
        if r == n - 1 {
            t.push(format!("{:.1} * u", 1.0 + i as f64));
        }
        format!("({})", t.join(" + "))
    };
    let f: Vec<String> = (0..n)
        .map(|r| {
            format!(
                "\"(1 + sin(x{n})) / 2 * {} + (1 - (1 + sin(x{n})) / 2) * {}\"",
                row(0, r),
                row(1, r)
            )
        })
        .collect();
    let c: Vec<String> = (0..n)
        .map(|k| {
            if k == n - 1 {
                "1.0".into()
            } else {
                "0.0".into()
            }
        })
        .collect();
    let text = format!(
        r#"name = "chain{n}"
states = [{st}]
inputs = ["u"]
outputs = ["y"]
C = [[{c}]]
R = [{r}]
[premise]
names = ["z"]
expressions = ["y"]
[[rules]]
A = {a0}
B = {b0}
membership = "(1 + sin(z)) / 2"
[[rules]]
A = {a1}
B = {b1}
membership = "1 - (1 + sin(z)) / 2"
[plant]
f = [{f}]
xi = ["c * x{n}"]
parameters = {{ c = 0.5 }}
x0 = [{x0}]
[bounds]
k1 = 0.5
k2 = 1.0
k3 = 1.0
k4 = 1.0
k5 = 1.0
k6 = 0.0
k7 = 0.0
k8 = 1.0
ev11 = 1.0
ev21 = 1.0
[design]
dominant = "mean"
As = [[-5.0]]
lambda = 10.0
alpha = 16.0
[region]
x = [{xr}]
u = [[-5.0, 5.0]]
points = 3
"#,
        st = states
            .iter()
            .map(|s| format!("\"{s}\""))
            .collect::<Vec<_>>()
            .join(", "),
        c = c.join(", "),
        r = c
            .iter()
            .map(|v| format!("[{v}]"))
            .collect::<Vec<_>>()
            .join(", "),
        a0 = mat(0),
        a1 = mat(1),
        b0 = b(0),
        b1 = b(1),
        f = f.join(", "),
        x0 = vec!["0.1"; n].join(", "),
        xr = vec!["[-1.0, 1.0]"; n].join(", "),
    );
    parse_model(&text, "chain.toml").unwrap()
}

#[test]
fn eight_states_finish_in_about_a_second() {
    let m = chain_model(8);
    let tr = Transform::new(&m.c, &m.r).unwrap();
    let c0 = cpu_ms();
    let r = rigorous(&m, &tr.t, 7).unwrap();
    let cpu = cpu_ms() - c0;
    eprintln!("chain8: {r:#?}, {cpu} ms cpu");
    assert!(r.k1.value >= 0.5 && r.k1.value <= 0.5 + 1e-6, "{:?}", r.k1);
    assert!(r.k8.value >= 0.5 && r.k8.value.is_finite(), "{:?}", r.k8);
    assert!(cpu < 3000.0, "{cpu} ms");
}
