//! Interval arithmetic with outward rounding, and forward-mode AD over intervals, for the
//! rigorous bounds of the Theorem ([`crate::rigorous`]).
//!
//! Rounding: +, -, *, / and sqrt are computed round-to-nearest and then corrected with the
//! exact error (TwoSum; Dekker's TwoProduct without fma; the exact division / sqrt residual): an
//! endpoint moves by one ulp only when the operation was inexact, so exact results (0 * x,
//! 0.5 + 1.5, 1 / 2) stay exact. That is what lets `g(0, u) == 0` be proved. Outside the range
//! where the error-free transforms are exact every result is widened by one ulp. libm's
//! transcendental functions are not correctly rounded: their results are widened by
//! [`LIBM_ULPS`](round::LIBM_ULPS).
//!
//! Semantics: an interval is a set of reals; +-inf endpoints mean unbounded, `0 * [-inf, inf] =
//! 0`. An operation undefined somewhere on its argument (sqrt of [-1, 1], asin of [0, 2], x / 0)
//! gives NaN (the model is not defined there), which the bounds turn into infinity; a division by
//! an interval that contains 0 but is not [0, 0] gives [-inf, inf].
//!
//! [`Dual`]: value and gradient enclosures over a box. For a kink (abs, min, max, clamp) the
//! gradient is the hull of the one-sided gradients, which keeps the mean-value inclusion
//! `f(x) - f(c) in G(B) (x - c)` valid for Lipschitz functions (the directional derivative along
//! the segment lies in G(B) d). For a jump (sign, floor, ceil, atan2's cut) the gradient is
//! [-inf, inf] in every component the argument depends on.
//!
//! Files: `round` (directed rounding of f64 operations, sums and norms), `number` (the type and
//! its arithmetic), `elementary` (its elementary functions), `scalar` ([`IScalar`]), `dual`
//! ([`Dual`], first order), `jet2` ([`Jet2`], second order).

mod dual;
mod elementary;
mod jet2;
mod number;
mod round;
mod scalar;

pub use dual::Dual;
pub use jet2::Jet2;
pub use number::Interval;
pub use round::{add_bounds, mul_bounds, norm_down, norm_up, spectral_up, sum_up};
pub use scalar::IScalar;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_operations_stay_exact() {
        let i = Interval::point;
        assert_eq!(i(0.5).add(&i(1.5)), i(2.0));
        assert_eq!(i(1.0).div(&i(2.0)), i(0.5));
        assert_eq!(i(0.0).mul(&Interval::ENTIRE), i(0.0));
        assert_eq!(i(3.0).mul(&i(0.25)), i(0.75));
        assert_eq!(i(0.25).sqrt(), i(0.5));
        let third = i(1.0).div(&i(3.0));
        assert!(third.lo < third.hi && third.hi == third.lo.next_up());
        assert!(third.lo <= 1.0 / 3.0 && 1.0 / 3.0 <= third.hi);
        // 0.1 + 0.2 is inexact: the true sum of the two doubles is inside and the width is one ulp.
        let s = i(0.1).add(&i(0.2));
        assert!(s.hi == s.lo.next_up());
    }

    #[test]
    fn sin_cos_find_their_extrema() {
        let s = Interval::new(1.0, 2.0).sin();
        assert_eq!(s.hi, 1.0);
        assert!(s.lo <= 1.0f64.sin());
        let c = Interval::new(3.0, 3.5).cos();
        assert_eq!(c.lo, -1.0);
        let c = Interval::new(-0.1, 0.2).cos();
        assert_eq!(c.hi, 1.0);
        assert!(c.lo <= 0.2f64.cos() && c.lo > 0.97);
    }

    #[test]
    fn spectral_bound_of_a_point_matrix() {
        // [[3, 0], [0, 4]]: ||.||_2 = 4 = sqrt(||.||_1 ||.||_inf) < Frobenius 5.
        assert_eq!(spectral_up(&[3.0, 0.0, 0.0, 4.0], 2, 2), 4.0);
        assert_eq!(spectral_up(&[0.5], 1, 1), 0.5);
    }
}

#[cfg(test)]
mod enclosure_tests {
    use super::*;
    use ts_model::expr::Expr;

    /// Every operation, with arguments kept inside its domain by the expression itself.
    const EXPRS: &[&str] = &[
        "x + u",
        "x - u",
        "x * u",
        "x / (u^2 + 1)",
        "-x",
        "x^2",
        "x^3",
        "u^-2 + x",
        "pow(x^2 + 1, u)",
        "abs(x)^1.5",
        "sin(x * 1.7 + u)",
        "cos(x - u)",
        "tan(x / 2)",
        "asin(x / 4)",
        "acos(u / 4)",
        "atan(x * u)",
        "sinh(x)",
        "cosh(u)",
        "tanh(x + u)",
        "exp(x - u)",
        "ln(x^2 + 0.5)",
        "log10(u^2 + 0.1)",
        "sqrt(abs(x) + 0.1)",
        "abs(x - u)",
        "sign(x - u)",
        "floor(x)",
        "ceil(u)",
        "atan2(x, u)",
        "min(x, u)",
        "max(x, -u, 0.5)",
        "(sin(x) + 1) / 2 * (1 - tanh(u)) / 2",
        "x * sin(x) - u * cos(x) + exp(-x^2)",
    ];

    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    fn within(x: f64, i: &Interval, tol: f64) -> bool {
        i.lo - tol * (1.0 + i.lo.abs()) <= x && x <= i.hi + tol * (1.0 + i.hi.abs())
    }

    #[test]
    fn enclosures_contain_point_values_gradients_and_hessians() {
        let mut rng = Lcg(12345);
        let mut stack_i = Vec::new();
        let mut stack_d = Vec::new();
        let mut stack_j = Vec::new();
        let mut checked = 0usize;
        for src in EXPRS {
            let e = Expr::parse(src, &["x", "u"]).unwrap();
            let f = |p: [f64; 2]| e.eval(&p);
            for _ in 0..300 {
                let c = [rng.next() * 6.0 - 3.0, rng.next() * 6.0 - 3.0];
                let w = [rng.next().powi(3) * 2.0, rng.next().powi(3) * 2.0];
                let bx = [
                    Interval::new(c[0] - w[0], c[0] + w[0]),
                    Interval::new(c[1] - w[1], c[1] + w[1]),
                ];
                let vi = e.eval_with(&bx, &mut stack_i);
                let vd = e.eval_with(
                    &[Dual::<2>::var(bx[0], 0), Dual::<2>::var(bx[1], 1)],
                    &mut stack_d,
                );
                let vj = e.eval_with(
                    &[Jet2::<2>::var(bx[0], 0), Jet2::<2>::var(bx[1], 1)],
                    &mut stack_j,
                );
                for _ in 0..5 {
                    let p = [
                        (bx[0].lo + rng.next() * (bx[0].hi - bx[0].lo)).clamp(bx[0].lo, bx[0].hi),
                        (bx[1].lo + rng.next() * (bx[1].hi - bx[1].lo)).clamp(bx[1].lo, bx[1].hi),
                    ];
                    let v = f(p);
                    if !v.is_finite() {
                        continue;
                    }
                    for enc in [vi, vd.v, vj.v] {
                        assert!(
                            enc.is_nan() || enc.contains(v),
                            "{src} at {p:?} in {bx:?}: {v} not in {enc:?}"
                        );
                    }
                    // Gradient and Hessian by central differences (kept away from the box edge
                    // and only where the function is smooth enough for them to be accurate).
                    let h = 1e-5;
                    let inside =
                        (0..2).all(|k| p[k] - 2.0 * h >= bx[k].lo && p[k] + 2.0 * h <= bx[k].hi);
                    if !inside {
                        continue;
                    }
                    let at = |dx: f64, du: f64| f([p[0] + dx, p[1] + du]);
                    let g = [
                        (at(h, 0.0) - at(-h, 0.0)) / (2.0 * h),
                        (at(0.0, h) - at(0.0, -h)) / (2.0 * h),
                    ];
                    if !(g[0].is_finite() && g[1].is_finite())
                        || g[0].abs() > 1e4
                        || g[1].abs() > 1e4
                    {
                        continue;
                    }
                    for k in 0..2 {
                        for (ad, enc) in [("dual", vd.g[k]), ("jet", vj.g[k])] {
                            assert!(
                                enc.is_nan() || within(g[k], &enc, 1e-4),
                                "{src}: {ad} d/d{k} = {} not in {enc:?} at {p:?} in {bx:?}",
                                g[k]
                            );
                        }
                    }
                    let hh = 1e-3;
                    let inside2 =
                        (0..2).all(|k| p[k] - 2.0 * hh >= bx[k].lo && p[k] + 2.0 * hh <= bx[k].hi);
                    if inside2 {
                        let a = |dx: f64, du: f64| f([p[0] + dx, p[1] + du]);
                        let hxx = (a(hh, 0.0) - 2.0 * a(0.0, 0.0) + a(-hh, 0.0)) / (hh * hh);
                        let huu = (a(0.0, hh) - 2.0 * a(0.0, 0.0) + a(0.0, -hh)) / (hh * hh);
                        let hxu =
                            (a(hh, hh) - a(hh, -hh) - a(-hh, hh) + a(-hh, -hh)) / (4.0 * hh * hh);
                        for (val, (i, j)) in [(hxx, (0, 0)), (huu, (1, 1)), (hxu, (0, 1))] {
                            let enc = vj.hess(i, j);
                            if val.is_finite() && val.abs() < 1e3 && !enc.is_nan() {
                                assert!(
                                    within(val, &enc, 1e-2),
                                    "{src}: H{i}{j} = {val} not in {enc:?} at {p:?} in {bx:?}"
                                );
                            }
                        }
                    }
                    checked += 1;
                }
            }
        }
        assert!(checked > 10_000, "{checked}");
    }

    #[test]
    fn point_evaluations_contain_the_f64_result() {
        let mut rng = Lcg(777);
        let mut stack = Vec::new();
        for src in EXPRS {
            let e = Expr::parse(src, &["x", "u"]).unwrap();
            for _ in 0..500 {
                let p = [rng.next() * 6.0 - 3.0, rng.next() * 6.0 - 3.0];
                let v = e.eval(&p);
                let enc = e.eval_with(&[Interval::point(p[0]), Interval::point(p[1])], &mut stack);
                if v.is_finite() && !enc.is_nan() {
                    assert!(enc.contains(v), "{src} at {p:?}: {v} not in {enc:?}");
                    assert!(
                        enc.hi - enc.lo <= 1e-12 * (1.0 + v.abs()),
                        "{src} at {p:?}: {enc:?} too wide"
                    );
                }
            }
        }
    }
}
