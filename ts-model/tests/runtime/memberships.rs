//! Memberships at run time (issue 9, item 5): every run-time use (observer (31), controller (34),
//! psi (3), the closed loop) takes m_i = clamp(h_i(z), 0, 1), h_i = m_i / sum_j m_j (1/s if the
//! sum is 0), through the one function `ts_model::model::normalize_memberships`.

use crate::common::*;
use ts_model::design_file::{ControllerGains, GainSource};
use ts_model::model::normalize_memberships;
use ts_model::runtime::closed_loop::{published_gains, simulate, MonolithicOptions};
use ts_model::runtime::{ObserverController, StepError};
use ts_model::TsModel;

/// The paper's example with piecewise-linear memberships in z = x2 on the region x2 in [-1, 1]
/// (where they are a partition of unity in [0, 1], so the file is valid), given as `m1`, `m2`.
fn linear_model(m1: &str, m2: &str) -> TsModel {
    let text = ts_model::PAPER_EXAMPLE_TOML
        .replacen("\"(sin(z) + 1) / 2\"", &format!("\"{m1}\""), 1)
        .replacen("\"1 - (sin(z) + 1) / 2\"", &format!("\"{m2}\""), 1)
        .replace(
            "x = [[-2.0, 2.0], [-2.0, 2.0]]",
            "x = [[-2.0, 2.0], [-1.0, 1.0]]",
        );
    assert_ne!(text, ts_model::PAPER_EXAMPLE_TOML);
    ts_model::file::parse_model(&text, "linear.toml").unwrap()
}

/// Extrapolates outside [-1, 1]: at z = 3 the raw values are (2, -1).
fn extrapolating() -> TsModel {
    linear_model("(z + 1) / 2", "(1 - z) / 2")
}

/// The same memberships clamped in the file itself.
fn clamped_in_file() -> TsModel {
    linear_model("min(max((z + 1) / 2, 0), 1)", "min(max((1 - z) / 2, 0), 1)")
}

fn in_simplex(h: &[f64]) -> bool {
    h.iter().all(|v| (0.0..=1.0).contains(v)) && (h.iter().sum::<f64>() - 1.0).abs() <= 1e-15
}

#[test]
fn the_rule() {
    // Already a partition of unity: unchanged, bit for bit.
    let mut h = [0.3, 0.7];
    normalize_memberships(&mut h).unwrap();
    assert_eq!(h, [0.3, 0.7]);
    // Clamped, then renormalised.
    let mut h = [2.0, -1.0];
    normalize_memberships(&mut h).unwrap();
    assert_eq!(h, [1.0, 0.0]);
    let mut h = [2.25, -3.5, 2.25];
    normalize_memberships(&mut h).unwrap();
    assert_eq!(h, [0.5, 0.0, 0.5]);
    let mut h = [0.2, 0.2, 0.1];
    normalize_memberships(&mut h).unwrap();
    assert!(
        (h[0] - 0.4).abs() < 1e-16 && (h[2] - 0.2).abs() < 1e-16,
        "{h:?}"
    );
    // All clamped to 0: uniform.
    let mut h = [-1.0, -0.0, -3.0, 0.0];
    normalize_memberships(&mut h).unwrap();
    assert_eq!(h, [0.25; 4]);
    // Not finite: refused, unchanged.
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut h = [0.5, bad, 0.5];
        assert_eq!(normalize_memberships(&mut h), Err(1));
        assert_eq!(h[0], 0.5);
        assert!(h[1].is_nan() || h[1] == bad);
    }
    // Any finite input lands in the simplex.
    let mut state = 0x2545_f491_4f6c_dd1du64;
    for _ in 0..10_000 {
        let s = 1 + (state % 5) as usize;
        let mut h: Vec<f64> = (0..s)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state % 10_000) as f64 / 1000.0 - 5.0
            })
            .collect();
        normalize_memberships(&mut h).unwrap();
        assert!(in_simplex(&h), "{h:?}");
    }
}

/// Observer and controller with memberships that extrapolate outside [0, 1] give exactly what
/// the clamped memberships give, for premises inside and far outside [-1, 1].
#[test]
fn extrapolating_memberships_act_as_clamped_ones() {
    let (ma, mb) = (extrapolating(), clamped_in_file());
    let mut a = ObserverController::new(&ma, &published_gains(&ma).unwrap()).unwrap();
    let mut b = ObserverController::new(&mb, &published_gains(&mb).unwrap()).unwrap();
    let mut outside = 0;
    for k in -40..=40 {
        let y = [k as f64 * 0.125]; // -5 .. 5
        let x_hat = [0.3 - 0.01 * k as f64, 0.2 + 0.02 * k as f64];
        let (mut ua, mut ub) = ([0.0], [0.0]);
        a.control(&y, &x_hat, &mut ua).unwrap();
        b.control(&y, &x_hat, &mut ub).unwrap();
        assert_eq!(ua[0].to_bits(), ub[0].to_bits(), "u at y = {y:?}");
        assert_eq!(a.memberships(), b.memberships(), "h at y = {y:?}");
        assert!(in_simplex(a.memberships()), "{:?}", a.memberships());
        // The raw memberships really leave [0, 1] there.
        let raw = (y[0] + 1.0) / 2.0;
        if !(0.0..=1.0).contains(&raw) {
            outside += 1;
            let expected = if y[0] > 1.0 { [1.0, 0.0] } else { [0.0, 1.0] };
            assert_eq!(a.memberships(), expected);
        }
        let (mut xa, mut xb) = (x_hat, x_hat);
        a.step(&mut xa, &y, &ua, 1e-3).unwrap();
        b.step(&mut xb, &y, &ub, 1e-3).unwrap();
        assert_eq!(
            xa.map(f64::to_bits),
            xb.map(f64::to_bits),
            "x_hat at y = {y:?}"
        );
    }
    assert_eq!(outside, 64, "premises outside [-1, 1] tested");
}

/// psi (3) from the weights the runtime uses.
#[test]
fn psi_uses_the_clamped_weights() {
    let (ma, mb) = (extrapolating(), clamped_in_file());
    for z in [-4.0, -1.5, -1.0, 0.0, 0.7, 1.2, 3.0] {
        let (mut ha, mut hb) = ([0.0; 2], [0.0; 2]);
        ma.weights_into(&[z], &mut ha);
        mb.weights_into(&[z], &mut hb);
        assert_eq!(ha, hb, "z = {z}");
        assert!(in_simplex(&ha));
        let mut raw = [0.0; 2];
        ma.memberships_into(&[z], &mut raw);
        assert_eq!(
            raw,
            [(z + 1.0) / 2.0, (1.0 - z) / 2.0],
            "raw values stay available"
        );
    }
    // A non-finite raw membership makes the weights NaN (so psi is NaN and reported).
    let text = ts_model::PAPER_EXAMPLE_TOML.replace(
        "\"(sin(z) + 1) / 2\"",
        "\"ln(z + 3) * 0 + (sin(z) + 1) / 2\"",
    );
    let m = ts_model::file::parse_model(&text, "nan.toml").unwrap();
    let mut h = [0.0; 2];
    m.weights_into(&[-4.0], &mut h);
    assert!(h.iter().all(|v| v.is_nan()), "{h:?}");
}

/// The monolithic closed loop from a start whose x2 leaves [-1, 1] (x2(0) = 1.8): the same
/// trajectory bit for bit as with the memberships clamped in the file.
#[test]
fn closed_loop_outside_the_region_equals_the_clamped_one() {
    let (ma, mb) = (extrapolating(), clamped_in_file());
    let opts = MonolithicOptions {
        t_end: 10.0,
        x0: Some(vec![0.5, 1.8]),
        ..MonolithicOptions::default()
    };
    let ta = simulate(&ma, &published_gains(&ma).unwrap(), &opts).unwrap();
    let tb = simulate(&mb, &published_gains(&mb).unwrap(), &opts).unwrap();
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&ta.x), bits(&tb.x));
    assert_eq!(bits(&ta.x_hat), bits(&tb.x_hat));
    assert_eq!(bits(&ta.u), bits(&tb.u));
    // It did leave [-1, 1] in x2 (and x_hat2 follows y), and it converged.
    let max_x2 = (0..ta.len())
        .map(|k| ta.x_at(k)[1].abs())
        .fold(0.0, f64::max);
    assert!(max_x2 > 1.5, "{max_x2}");
    let last = ta.x_at(ta.len() - 1);
    assert!(last.iter().all(|v| v.abs() < 1e-3), "{last:?}");
}

/// Three rules whose clamped values do not sum to 1 outside the region: renormalised.
#[test]
fn three_rules_are_renormalised() {
    // On z in [-0.25, 0.25]: (z + 1/4) + (1/2 - 2 z) + (z + 1/4) = 1, each in [0, 1].
    let rule =
        |a: &str, b: &str, m: &str| format!("[[rules]]\nA = {a}\nB = {b}\nmembership = \"{m}\"\n");
    let text = ts_model::PAPER_EXAMPLE_TOML;
    let start = text.find("[[rules]]").unwrap();
    let end = text.find("[plant]").unwrap();
    let rules = [
        rule("[[-1.0, 2.0], [1.0, 4.0]]", "[[0.0], [1.0]]", "z + 0.25"),
        rule("[[-1.0, 1.0], [2.0, 8.0]]", "[[0.0], [3.0]]", "0.5 - 2 * z"),
        rule("[[-1.0, 1.5], [1.5, 6.0]]", "[[0.0], [2.0]]", "z + 0.25"),
    ]
    .join("\n");
    let text = format!("{}{rules}\n{}", &text[..start], &text[end..]).replace(
        "x = [[-2.0, 2.0], [-2.0, 2.0]]",
        "x = [[-2.0, 2.0], [-0.25, 0.25]]",
    );
    // No [published] K for three rules: drop it, give the gains here.
    let text = text[..text.find("[published]").unwrap()].to_string()
        + &text[text.find("[region]").unwrap()..];
    let m = ts_model::file::parse_model(&text, "three_rules.toml").unwrap();
    assert_eq!(m.s(), 3);
    let k = [[3.0, 9.0], [2.0, 6.0], [1.0, 5.0]];
    let gains = ControllerGains {
        source: GainSource::Designed,
        g1: vec![vec![1.5], vec![11.0]],
        g2: vec![vec![0.0], vec![1.0]],
        k: k.iter().map(|r| vec![r.to_vec()]).collect(),
        alpha: 16.0,
        p21: vec![vec![1.0]],
    };
    let mut oc = ObserverController::new(&m, &gains).unwrap();
    let x_hat = [0.4, -0.3];
    for (z, h) in [
        (2.0, [0.5, 0.0, 0.5]),  // raw (2.25, -3.5, 2.25)
        (-2.0, [0.0, 1.0, 0.0]), // raw (-1.75, 4.5, -1.75)
        (0.0, [0.25, 0.5, 0.25]),
    ] {
        let mut u = [0.0];
        oc.control(&[z], &x_hat, &mut u).unwrap();
        assert_eq!(oc.memberships(), h, "z = {z}");
        let expected: f64 = -(0..3)
            .map(|i| h[i] * (k[i][0] * x_hat[0] + k[i][1] * x_hat[1]))
            .sum::<f64>();
        assert!(
            (u[0] - expected).abs() < 1e-14,
            "z = {z}: {} vs {expected}",
            u[0]
        );
    }
}

/// The paper's memberships are in [0, 1] and sum to exactly 1 in floating point, so the rule
/// changes nothing there: u and the memberships are those of (61) evaluated directly.
#[test]
fn paper_memberships_unchanged() {
    let m = paper();
    let mut oc = ObserverController::new(&m, &published(&m)).unwrap();
    for k in -400..=400 {
        let y = k as f64 * 0.01;
        let h1 = (f64::sin(y) + 1.0) / 2.0;
        let mut u = [0.0];
        oc.control(&[y], &[0.1, 0.2], &mut u).unwrap();
        assert_eq!(oc.memberships(), [h1, 1.0 - h1], "y = {y}");
    }
    // A NaN membership still fails the step (no NaN output with a success status).
    let text = ts_model::PAPER_EXAMPLE_TOML.replace(
        "\"(sin(z) + 1) / 2\"",
        "\"ln(z + 3) * 0 + (sin(z) + 1) / 2\"",
    );
    let bad = ts_model::file::parse_model(&text, "nan.toml").unwrap();
    let mut oc = ObserverController::new(&bad, &published(&bad)).unwrap();
    let mut u = [7.0];
    let err = oc.control(&[-4.0], &[0.1, 0.1], &mut u).unwrap_err();
    assert!(
        matches!(
            err,
            StepError::NonFinite {
                quantity: "h (memberships)",
                index: 0,
                ..
            }
        ),
        "{err}"
    );
    assert_eq!(u, [7.0]);
}
