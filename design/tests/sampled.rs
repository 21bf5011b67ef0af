//! h_max (issue 9, 4(c)): the largest communication step with a stable sampled loop at every
//! vertex, checked against the runtime (the linear map is what the FMUs do near the origin) and
//! compared with simulations of the nonlinear loop.

use nalgebra::{DMatrix, DVector};
use ts_design::sampled::{self, radius, Coupling, SampledLoop};
use ts_design::{design, DesignOptions, Transform};
use ts_model::design_file::ControllerGains;
use ts_model::runtime::closed_loop::{published_gains, simulate, MonolithicOptions};
use ts_model::runtime::{ObserverController, PlantIntegrator};
use ts_model::TsModel;

const DT: f64 = ts_model::runtime::observer::DEFAULT_DT;

fn matrix(rows: &[Vec<f64>]) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

/// (G1, K_i) of a gain set as matrices.
fn gains(g: &ControllerGains) -> (DMatrix<f64>, Vec<DMatrix<f64>>) {
    (matrix(&g.g1), g.k.iter().map(|k| matrix(k)).collect())
}

/// The sampled loop of `model` with the gains G1 = `g1`, K_i = `k` and sub-step `dt`.
fn sampled_loop<'a>(
    model: &'a TsModel,
    tr: &'a Transform,
    g1: &'a DMatrix<f64>,
    k: &'a [DMatrix<f64>],
    dt: f64,
) -> SampledLoop<'a> {
    SampledLoop {
        model,
        tr,
        g1,
        k,
        dt,
    }
}

fn transform(m: &TsModel) -> Transform {
    Transform::new(&m.c, &m.r).unwrap()
}

/// The paper's loop with one gain set: model, transform (10), the gains and (G1, K_i).
struct Loop {
    m: TsModel,
    tr: Transform,
    g: ControllerGains,
    g1: DMatrix<f64>,
    k: Vec<DMatrix<f64>>,
}

impl Loop {
    fn paper(g: ControllerGains) -> Loop {
        let m = TsModel::paper();
        let tr = transform(&m);
        let (g1, k) = gains(&g);
        Loop { m, tr, g, g1, k }
    }

    fn published() -> Loop {
        Loop::paper(published_gains(&TsModel::paper()).unwrap())
    }

    /// [`SampledLoop::h_max`] of this loop at dt = DT.
    fn h_max(&self, coupling: Coupling) -> f64 {
        self.sampled(&self.k).h_max(coupling).unwrap()
    }

    /// This loop with the gains `k` at dt = DT.
    fn sampled<'a>(&'a self, k: &'a [DMatrix<f64>]) -> SampledLoop<'a> {
        sampled_loop(&self.m, &self.tr, &self.g1, k, DT)
    }

    /// A 40 s run of the loop with step h and xi = c x2.
    fn run_40s(&self, coupling: Coupling, h: f64, c: f64) -> Run {
        match coupling {
            Coupling::GaussSeidel => gauss_seidel(&self.m, &self.g, h, 40.0, c),
            Coupling::Jacobi => jacobi(&self.m, &self.g, h, 40.0, c),
        }
    }
}

/// The paper's two gain sets: published (63)-(64), designed (min-gain, lambda = 10).
fn paper_gain_sets() -> Vec<(&'static str, ControllerGains)> {
    let m = TsModel::paper();
    let designed = design(&m, &DesignOptions::default()).unwrap().file.gains;
    vec![
        ("published", published_gains(&m).unwrap()),
        ("designed", designed),
    ]
}

/// How a run ended: ||x(T)||, or the error that stopped it (divergence, non-finite values).
enum Run {
    Ended { x_end: f64, x_max: f64 },
    Failed(String),
}

/// Printed in the measurements and the failure messages.
impl std::fmt::Debug for Run {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Run::Ended { x_end, x_max } => {
                write!(f, "Ended {{ x_end: {x_end:?}, x_max: {x_max:?} }}")
            }
            Run::Failed(e) => write!(f, "Failed({e:?})"),
        }
    }
}

/// The nonlinear loop as the built-in master runs the two FMUs (Gauss-Seidel: plant first, the
/// controller steps with y(t_{k+1}) and the u it output at t_k), from the runtime's parts.
fn gauss_seidel(m: &TsModel, g: &ControllerGains, h: f64, t_end: f64, c: f64) -> Run {
    let x0 = m.plant.as_ref().unwrap().x0.clone();
    match gauss_seidel_states(m, g, h, (t_end / h).round() as usize, c, &x0, &[0.0, 0.0]) {
        Ok(states) => {
            let norm = |s: &Vec<f64>| DVector::from_column_slice(&s[..m.nx()]).norm();
            Run::Ended {
                x_end: norm(states.last().unwrap()),
                x_max: states.iter().map(norm).fold(0.0, f64::max),
            }
        }
        Err(e) => Run::Failed(e),
    }
}

/// (x, x_hat) at the communication points 0..=n of the Gauss-Seidel loop.
fn gauss_seidel_states(
    m: &TsModel,
    g: &ControllerGains,
    h: f64,
    n: usize,
    c: f64,
    x0: &[f64],
    x_hat0: &[f64],
) -> Result<Vec<Vec<f64>>, String> {
    let e = |e: &dyn std::fmt::Display| e.to_string();
    let mut plant = PlantIntegrator::new(m).map_err(|x| e(&x))?;
    plant.set_parameter("c", c).map_err(|x| e(&x))?;
    let mut oc = ObserverController::new(m, g).map_err(|x| e(&x))?;
    let (mut x, mut x_hat) = (x0.to_vec(), x_hat0.to_vec());
    let (mut y, mut u) = (vec![0.0; m.ny()], vec![0.0; m.nu()]);
    plant.output(&x, &mut y).map_err(|x| e(&x))?;
    oc.control(&y, &x_hat, &mut u).map_err(|x| e(&x))?;
    let mut states = vec![[x.clone(), x_hat.clone()].concat()];
    for _ in 0..n {
        plant.step(&mut x, &u, h).map_err(|x| e(&x))?;
        plant.output(&x, &mut y).map_err(|x| e(&x))?;
        oc.step(&mut x_hat, &y, &u, h).map_err(|x| e(&x))?;
        oc.control(&y, &x_hat, &mut u).map_err(|x| e(&x))?;
        states.push([x.clone(), x_hat.clone()].concat());
    }
    Ok(states)
}

/// The monolithic closed loop of ts-model (Jacobi: the observer steps with y(t_k)).
fn jacobi(m: &TsModel, g: &ControllerGains, h: f64, t_end: f64, c: f64) -> Run {
    let opts = MonolithicOptions {
        h,
        t_end,
        parameters: vec![("c".into(), c)],
        ..MonolithicOptions::default()
    };
    match simulate(m, g, &opts) {
        Ok(tr) => {
            let norm = |k: usize| DVector::from_column_slice(tr.x_at(k)).norm();
            Run::Ended {
                x_end: norm(tr.len() - 1),
                x_max: (0..tr.len()).map(norm).fold(0.0, f64::max),
            }
        }
        Err(e) => Run::Failed(e.to_string()),
    }
}

/// The linearisation at the origin of the paper's loop: memberships h(0) = (1/2, 1/2), so
/// A(0) = (A_1 + A_2) / 2 with xi = c x2 = c y added (R c C), B(0), K(0) the means.
fn origin_map(
    m: &TsModel,
    k: &[DMatrix<f64>],
    c: f64,
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let a = (&m.rules[0].a + &m.rules[1].a) / 2.0 + &m.r * c * &m.c;
    let b = (&m.rules[0].b + &m.rules[1].b) / 2.0;
    let kk = (&k[0] + &k[1]) / 2.0;
    (a, b, kk)
}

/// First h on a fine grid where the origin's one-step map has spectral radius >= 1.
fn origin_crossing(p: &Loop, c: f64, coupling: Coupling) -> f64 {
    let (a, b, kk) = origin_map(&p.m, &p.k, c);
    let mut h = 1e-3;
    while h < 2.0 {
        let map = p.sampled(&p.k).one_step_map(&a, &b, &kk, h, coupling);
        if radius(&map) >= 1.0 {
            return h;
        }
        h *= 1.001;
    }
    f64::INFINITY
}

fn converged(r: &Run, tol: f64) -> bool {
    matches!(r, Run::Ended { x_end, .. } if *x_end < tol)
}

/// Diverged (refused by the runtime's divergence limit) or ended far from the origin.
fn not_converged(r: &Run) -> bool {
    match r {
        Run::Failed(_) => true,
        Run::Ended { x_end, .. } => *x_end > 1e-2,
    }
}

/// The paper's h_max: published gains (63)-(64), Gauss-Seidel (the built-in master's default,
/// Fig. 1), dt = 1e-4: 0.11244 s; the limit dt -> 0 differs by 2e-5 relative; Jacobi (and the
/// monolithic loop) 0.04393 s. Both are set by vertex 2 (rule 2: A_2, B_2, K_2). The designed
/// gains give a somewhat larger bound (0.1223 s at the current design; not pinned here, the
/// design may change).
#[test]
fn paper_h_max() {
    let m = TsModel::paper();
    let tr = transform(&m);
    for (name, g) in paper_gain_sets() {
        let (g1, k) = gains(&g);
        let (at_dt, at_0) = (
            sampled_loop(&m, &tr, &g1, &k, DT),
            sampled_loop(&m, &tr, &g1, &k, 0.0),
        );
        for coupling in [Coupling::GaussSeidel, Coupling::Jacobi] {
            let h = at_dt.h_max(coupling).unwrap();
            let h0 = at_0.h_max(coupling).unwrap();
            eprintln!("{name} {coupling:?}: h_max = {h} (dt = 1e-4), {h0} (dt -> 0)");
            // The bisection brackets a crossing of the spectral radius through 1.
            let rho = |h| at_dt.spectral_radius(h, coupling);
            assert!(
                rho(h * (1.0 - 1e-6)) < 1.0 && rho(h * (1.0 + 1e-6)) >= 1.0,
                "{name}"
            );
            // Stable on the whole grid below it.
            for j in 0..=100 {
                let hj = sampled::H_MIN * (h / sampled::H_MIN).powf(j as f64 / 101.0);
                assert!(
                    rho(hj) < 1.0,
                    "{name} {coupling:?} h = {hj}: rho = {}",
                    rho(hj)
                );
            }
            assert!(((h - h0) / h).abs() < 1e-4, "dt -> 0: {h0} vs {h}");
        }
        let gs = at_dt.h_max(Coupling::GaussSeidel).unwrap();
        let ja = at_dt.h_max(Coupling::Jacobi).unwrap();
        assert!(ja < 0.5 * gs, "Jacobi {ja} vs Gauss-Seidel {gs}");
        if name == "published" {
            assert!((gs - 0.112438).abs() < 1e-5, "{gs}");
            assert!((ja - 0.043929).abs() < 1e-5, "{ja}");
        }
    }
}

/// A stable loop has no crossing on the grid (None); an unstable vertex loop has none from
/// the start (Some(0)).
#[test]
fn none_and_zero() {
    let p = Loop::published();
    // K = 0: the open loop (A_2 has an eigenvalue of about 8.2) is not stable for any h.
    let zero: Vec<DMatrix<f64>> = p.k.iter().map(|k| k * 0.0).collect();
    assert_eq!(p.sampled(&zero).h_max(Coupling::GaussSeidel), Some(0.0));
    // A model whose single rule is stable in open loop with K = 0: stable for every h.
    let text = one_rule_text("-x1", "-2 * x2 + u", "[[-1.0, 0.0], [0.0, -2.0]]");
    let m1 = ts_model::file::parse_model(&text, "stable.toml").unwrap();
    let tr1 = transform(&m1);
    let k1 = [DMatrix::zeros(1, 2)];
    let one_rule = sampled_loop(&m1, &tr1, &p.g1, &k1, DT);
    assert_eq!(one_rule.h_max(Coupling::GaussSeidel), None);
}

/// The paper's model reduced to one rule with the given plant f and A (B = [0; 1]), xi = c x2.
fn one_rule_text(f1: &str, f2: &str, a: &str) -> String {
    let t = ts_model::PAPER_EXAMPLE_TOML;
    let rules = format!("[[rules]]\nA = {a}\nB = [[0.0], [1.0]]\nmembership = \"1\"\n\n");
    let mut text = format!(
        "{}{rules}{}",
        &t[..t.find("[[rules]]").unwrap()],
        &t[t.find("[plant]").unwrap()..t.find("[published]").unwrap()]
    ) + &t[t.find("[region]").unwrap()..];
    let f_start = text.find("f = [").unwrap();
    let f_end = f_start + text[f_start..].find(']').unwrap() + 1;
    text.replace_range(f_start..f_end, &format!("f = [\"{f1}\", \"{f2}\"]"));
    text
}

/// Largest deviation of the states s_1, s_2, ... from the map's iterates of s0, relative to them.
fn worst_against_map(
    map: &DMatrix<f64>,
    s0: &DVector<f64>,
    states: impl Iterator<Item = DVector<f64>>,
) -> f64 {
    let mut s = s0.clone();
    let mut worst = 0.0f64;
    for got in states {
        s = map * s;
        worst = worst.max((&got - &s).amax() / s.amax().max(1e-300));
    }
    worst
}

/// The one-step map is what the runtime does near the origin: a linear one-rule plant (the
/// paper's rule 1, psi = xi = 0) driven by the runtime's plant (RK4) and observer (implicit
/// injection, dt = 1e-4) with Gauss-Seidel coupling, and by the monolithic loop (Jacobi), from
/// a small start: the states at the communication points are M^k s_0.
#[test]
fn the_map_is_what_the_runtime_does() {
    let text = one_rule_text(
        "-x1 + 2 * x2",
        "x1 + 4 * x2 + u",
        "[[-1.0, 2.0], [1.0, 4.0]]",
    );
    let m = ts_model::file::parse_model(&text, "one_rule.toml").unwrap();
    let tr = transform(&m);
    let g = ControllerGains {
        source: ts_model::design_file::GainSource::Designed,
        g1: vec![vec![1.5], vec![11.5]],
        g2: vec![vec![0.0], vec![1.0]],
        k: vec![vec![vec![3.21, 9.2]]],
        alpha: 16.0,
        p21: vec![vec![1.0]],
    };
    let (g1, k) = gains(&g);
    let (x0, x_hat0) = ([1e-4, 5e-5], [-2e-5, 5e-5]);
    let s0 = DVector::from_column_slice(&[x0[0], x0[1], x_hat0[0], x_hat0[1]]);
    for h in [1e-3f64, 0.02, 0.05, 0.1] {
        let n = (1.0 / h).round() as usize;
        let map = |coupling| {
            let (a, b) = (&m.rules[0].a, &m.rules[0].b);
            sampled_loop(&m, &tr, &g1, &k, DT).one_step_map(a, b, &k[0], h, coupling)
        };
        // Gauss-Seidel.
        let states = gauss_seidel_states(&m, &g, h, n, 0.0, &x0, &x_hat0).unwrap();
        let got = states[1..].iter().map(|st| DVector::from_column_slice(st));
        let worst = worst_against_map(&map(Coupling::GaussSeidel), &s0, got);
        eprintln!("h = {h}: Gauss-Seidel runtime vs map: {worst:.2e} (relative, {n} steps)");
        assert!(worst < 1e-8, "h = {h}: {worst}");
        // Jacobi: the monolithic closed loop.
        let opts = MonolithicOptions {
            h,
            t_end: n as f64 * h,
            x0: Some(x0.to_vec()),
            x_hat0: Some(x_hat0.to_vec()),
            parameters: vec![("c".into(), 0.0)],
            ..MonolithicOptions::default()
        };
        let run = simulate(&m, &g, &opts).unwrap();
        let got = (1..run.len())
            .map(|j| DVector::from_column_slice(&[run.x_at(j), run.x_hat_at(j)].concat()));
        let worst = worst_against_map(&map(Coupling::Jacobi), &s0, got);
        eprintln!("h = {h}: Jacobi runtime vs map: {worst:.2e}");
        assert!(worst < 1e-8, "h = {h}: {worst}");
    }
}

/// Published gains (63)-(64), the nonlinear loop from Fig. 1's start (x0 = [1, 0.5],
/// x_hat0 = 0), xi = c x2 with c = 0.5 and c = 0, 40 s: converges at 0.8 h_max and diverges at
/// 1.5 h_max, for both couplings (each against its own h_max). Measured: GS 0.8 h_max
/// ||x(40)|| = 7e-18, 1.0 h_max already diverges (the runtime refuses the step at norm 1e10);
/// Jacobi 0.8 h_max 6e-18, 1.5 h_max ||x(40)|| = 0.42 (c = 0.5) and 1.86 (c = 0), bounded, not
/// converging. Here the vertex bound is tight: the origin's own linearisation (h = (1/2, 1/2),
/// with xi) stays stable up to 0.134 s (GS), yet the loop started at Fig. 1's x0 already
/// diverges at h_max (0.112 s).
#[test]
fn published_gains_simulations_agree_with_h_max() {
    let p = Loop::published();
    for coupling in [Coupling::GaussSeidel, Coupling::Jacobi] {
        let hm = p.h_max(coupling);
        for c in [0.5, 0.0] {
            let run = |f: f64| p.run_40s(coupling, f * hm, c);
            let (r08, r15) = (run(0.8), run(1.5));
            eprintln!("published {coupling:?} c = {c}: 0.8 h_max: {r08:?}; 1.5 h_max: {r15:?}");
            assert!(converged(&r08, 1e-9), "{coupling:?} c = {c}: {r08:?}");
            assert!(not_converged(&r15), "{coupling:?} c = {c}: {r15:?}");
        }
    }
}

/// Designed gains (min-gain): converges at 0.8 h_max. At 1.5 h_max the vertex bound and the
/// simulation DISAGREE for Gauss-Seidel: measured (current design, h_max = 0.1223 s)
/// ||x(40)|| = 6e-8 with c = 0.5 (converging, slowly) and 0.055 with c = 0, and 1.7e-17 at
/// 1.2 h_max; it diverges at 2 h_max. With Jacobi (h_max = 0.0468 s) 1.5 h_max does not
/// converge (||x(40)|| = 0.47 and 1.32). The loop near the origin runs at h = (1/2, 1/2),
/// whose linearisation (with xi) crosses rho = 1 at 0.187 s / 0.184 s (GS, c = 0.5 / 0), i.e.
/// 1.53 / 1.50 h_max, and at 1.42 / 1.45 h_max for Jacobi: the vertex-2 bound is conservative by
/// that factor for these gains, and the origin's crossing predicts the simulation. Asserted:
/// 0.8 h_max converges; 0.9 of the origin's crossing converges; 1.1 of it does not.
#[test]
fn designed_gains_vertex_bound_is_conservative() {
    let p = Loop::paper(
        design(&TsModel::paper(), &DesignOptions::default())
            .unwrap()
            .file
            .gains,
    );
    for coupling in [Coupling::GaussSeidel, Coupling::Jacobi] {
        let hm = p.h_max(coupling);
        for c in [0.5, 0.0] {
            let run = |h: f64| p.run_40s(coupling, h, c);
            let ho = origin_crossing(&p, c, coupling);
            let (r08, r15) = (run(0.8 * hm), run(1.5 * hm));
            let (below, above) = (run(0.9 * ho), run(1.1 * ho));
            eprintln!(
                "designed {coupling:?} c = {c}: h_max = {hm:.5}, origin crossing {ho:.5} \
                 ({:.3} h_max); 0.8 h_max: {r08:?}; 1.5 h_max: {r15:?}; 0.9 crossing: {below:?}; \
                 1.1 crossing: {above:?}",
                ho / hm
            );
            assert!(converged(&r08, 1e-9), "{coupling:?} c = {c}: {r08:?}");
            assert!(ho > hm, "the origin is not a vertex: {ho} vs {hm}");
            assert!(converged(&below, 1e-3), "{coupling:?} c = {c}: {below:?}");
            assert!(not_converged(&above), "{coupling:?} c = {c}: {above:?}");
        }
    }
}

/// The scan as it was written before [`SampledLoop::h_max_both`]: per coupling, the log grid of
/// `sampled::POINTS_PER_DECADE` per decade, every vertex's map from `one_step_map` and its
/// radius, the first crossing bisected to 1e-9.
fn reference_scan(lp: &SampledLoop<'_>, coupling: Coupling) -> Option<f64> {
    let stable = |h: f64| {
        let mut worst = 0.0f64;
        for (rule, k) in lp.model.rules.iter().zip(lp.k) {
            let rho = radius(&lp.one_step_map(&rule.a, &rule.b, k, h, coupling));
            if rho.is_nan() {
                return false;
            }
            worst = worst.max(rho);
        }
        worst < 1.0
    };
    let decades = (sampled::H_MAX / sampled::H_MIN).log10();
    let n = (decades * sampled::POINTS_PER_DECADE as f64).round() as usize;
    let mut lo = 0.0;
    for j in 0..=n {
        let h = if j == n {
            sampled::H_MAX
        } else {
            sampled::H_MIN * 10f64.powf(decades * j as f64 / n as f64)
        };
        if !stable(h) {
            if j == 0 {
                return Some(0.0);
            }
            let mut hi = h;
            while hi - lo > 1e-9 * hi {
                let mid = 0.5 * (lo + hi);
                if stable(mid) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            return Some(lo);
        }
        lo = h;
    }
    None
}

/// One scan for both couplings gives, to the bit, what the per-coupling scan over every
/// vertex's map gives: the paper's two gain sets, K = 0 (Some(0)), three_state's design, and a
/// synthetic 3-rule model (stable on the whole grid: None).
#[test]
fn one_scan_for_both_couplings_is_the_per_coupling_scan() {
    let bits = |h: Option<f64>| h.map(f64::to_bits);
    let check = |lp: &SampledLoop<'_>, what: &str| {
        let (gs, ja) = lp.h_max_both();
        let want = (
            reference_scan(lp, Coupling::GaussSeidel),
            reference_scan(lp, Coupling::Jacobi),
        );
        eprintln!("{what}: h_max {gs:?}, Jacobi {ja:?}");
        assert_eq!((bits(gs), bits(ja)), (bits(want.0), bits(want.1)), "{what}");
        assert_eq!(bits(lp.h_max(Coupling::GaussSeidel)), bits(gs), "{what}");
        assert_eq!(bits(lp.h_max(Coupling::Jacobi)), bits(ja), "{what}");
        (gs, ja)
    };
    let m = TsModel::paper();
    let tr = transform(&m);
    for (name, g) in paper_gain_sets() {
        let (g1, k) = gains(&g);
        let (gs, ja) = check(&sampled_loop(&m, &tr, &g1, &k, DT), name);
        assert!(gs.unwrap() > 0.0 && ja.unwrap() > 0.0, "{name}");
        let zero: Vec<DMatrix<f64>> = k.iter().map(|k| k * 0.0).collect();
        let (gs0, _) = check(&sampled_loop(&m, &tr, &g1, &zero, DT), "K = 0");
        assert_eq!(gs0, Some(0.0));
    }
    let text = include_str!("../../examples/three_state.toml");
    let m3 = ts_model::file::parse_model(text, "examples/three_state.toml").unwrap();
    let d3 = design(&m3, &DesignOptions::default()).unwrap();
    let (g1, k) = gains(&d3.file.gains);
    check(
        &sampled_loop(&m3, &d3.transform, &g1, &k, DT),
        "three_state",
    );
    let ms = ts_model::synthetic::model(3, 1, 3, 7, ts_model::synthetic::Memberships::Sinusoidal);
    let ds = design(&ms, &DesignOptions::default()).unwrap();
    let (g1, k) = gains(&ds.file.gains);
    check(
        &sampled_loop(&ms, &ds.transform, &g1, &k, DT),
        "synthetic 3 1 3",
    );
}
