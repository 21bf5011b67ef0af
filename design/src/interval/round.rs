//! Directed rounding of f64 operations: each result is bracketed by the error-free
//! transforms (or widened by one ulp outside their exact range), and sums and norms of
//! nonnegative terms rounded up or down.

/// ulps added on each side of a libm result (glibc documents at most 1-2 ulps for these).
pub const LIBM_ULPS: u32 = 4;

/// Range where Dekker's TwoProduct and the division/sqrt residuals are exact (no over/underflow):
/// e_a + e_b >= e_min + p - 1 holds for |a|, |b| >= 2^-480.
const SAFE_LO: f64 = 3.186_183_822_264_904e-145; // 2^-480
const SAFE_HI: f64 = 3.121_748_550_315_992_3e144; // 2^480

/// Enclosures of pi and pi/2 (the f64 constants lie below the true values).
pub(super) const PI_LO: f64 = std::f64::consts::PI;
pub(super) const PI_HI: f64 = 3.141_592_653_589_793_6; // next_up(PI)
pub(super) const PI2_LO: f64 = std::f64::consts::FRAC_PI_2;
pub(super) const PI2_HI: f64 = 1.570_796_326_794_896_8; // next_up(FRAC_PI_2)

#[inline]
pub(super) fn down(v: f64, k: u32) -> f64 {
    let mut v = v;
    for _ in 0..k {
        v = v.next_down();
    }
    v
}

#[inline]
pub(super) fn up(v: f64, k: u32) -> f64 {
    let mut v = v;
    for _ in 0..k {
        v = v.next_up();
    }
    v
}

/// Bounds of a rounded result `r` whose exact error has the sign of `e` (true = r + e).
#[inline]
fn by_err(r: f64, e: f64) -> (f64, f64) {
    if e > 0.0 {
        (r, r.next_up())
    } else if e < 0.0 {
        (r.next_down(), r)
    } else {
        (r, r)
    }
}

/// A rounded result that is not finite: exact (an infinite operand) or an overflow.
#[inline]
fn overflowed(r: f64, exact: bool) -> (f64, f64) {
    if r.is_nan() || exact {
        (r, r)
    } else if r > 0.0 {
        (f64::MAX, f64::INFINITY)
    } else {
        (f64::NEG_INFINITY, -f64::MAX)
    }
}

/// Lower and upper bounds of a + b.
#[inline]
pub fn add_bounds(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    if !s.is_finite() {
        return overflowed(s, a.is_infinite() || b.is_infinite());
    }
    let bb = s - a;
    let e = (a - (s - bb)) + (b - bb);
    by_err(s, e)
}

#[inline]
fn split(a: f64) -> (f64, f64) {
    let c = 134_217_729.0 * a; // 2^27 + 1
    let h = c - (c - a);
    (h, a - h)
}

/// The exact error a * b - p of p = fl(a * b) (Dekker), valid in the safe range.
#[inline]
fn two_prod_err(a: f64, b: f64, p: f64) -> f64 {
    let (ah, al) = split(a);
    let (bh, bl) = split(b);
    ((ah * bh - p) + ah * bl + al * bh) + al * bl
}

#[inline]
fn safe(a: f64) -> bool {
    let a = a.abs();
    (SAFE_LO..=SAFE_HI).contains(&a)
}

/// Lower and upper bounds of a * b (0 * anything = 0).
#[inline]
pub fn mul_bounds(a: f64, b: f64) -> (f64, f64) {
    if a == 0.0 || b == 0.0 {
        return (0.0, 0.0);
    }
    let p = a * b;
    if !p.is_finite() {
        return overflowed(p, a.is_infinite() || b.is_infinite());
    }
    if safe(a) && safe(b) {
        by_err(p, two_prod_err(a, b, p))
    } else {
        (p.next_down(), p.next_up())
    }
}

/// Lower and upper bounds of a / b for b != 0.
#[inline]
pub(super) fn div_bounds(a: f64, b: f64) -> (f64, f64) {
    if a == 0.0 {
        return (0.0, 0.0);
    }
    let q = a / b;
    if !q.is_finite() {
        return overflowed(q, a.is_infinite());
    }
    if b.is_infinite() {
        return (q, q); // the limit 0 of a / b
    }
    if safe(a) && safe(b) && safe(q) {
        // a - q b is exactly representable; a - p is exact by Sterbenz.
        let p = q * b;
        let r = (a - p) - two_prod_err(q, b, p);
        by_err(q, if b > 0.0 { r } else { -r })
    } else {
        (q.next_down(), q.next_up())
    }
}

#[inline]
pub(super) fn sqrt_bounds(a: f64) -> (f64, f64) {
    let r = a.sqrt();
    if a == 0.0 || a.is_infinite() {
        return (r, r);
    }
    if safe(a) && safe(r) {
        let p = r * r;
        let e = (a - p) - two_prod_err(r, r, p);
        by_err(r, e)
    } else {
        (r.next_down(), r.next_up())
    }
}

/// Upper bound of a sum of nonnegative terms, rounded up.
pub fn sum_up(terms: impl IntoIterator<Item = f64>) -> f64 {
    terms.into_iter().fold(0.0, |acc, t| add_bounds(acc, t).1)
}

/// Upper bound of sqrt(sum t_k^2).
pub fn norm_up(terms: impl IntoIterator<Item = f64>) -> f64 {
    let s = sum_up(terms.into_iter().map(|t| mul_bounds(t, t).1));
    sqrt_bounds(s).1
}

/// Lower bound of sqrt(sum t_k^2).
pub fn norm_down(terms: impl IntoIterator<Item = f64>) -> f64 {
    let s = terms
        .into_iter()
        .fold(0.0, |acc, t| add_bounds(acc, mul_bounds(t, t).0).0);
    sqrt_bounds(s).0
}

/// Upper bound of the spectral norm of every matrix in an interval matrix given by the
/// magnitudes |M_ij| (rows x cols, row-major): ||M||_2 <= || |M| ||_2 <= min(||.||_F,
/// sqrt(||.||_1 ||.||_inf)).
pub fn spectral_up(mag: &[f64], rows: usize, cols: usize) -> f64 {
    if rows == 0 || cols == 0 {
        return 0.0;
    }
    let frob = norm_up(mag.iter().copied());
    let inf = (0..rows)
        .map(|r| sum_up(mag[r * cols..(r + 1) * cols].iter().copied()))
        .fold(0.0, f64::max);
    let one = (0..cols)
        .map(|c| sum_up((0..rows).map(|r| mag[r * cols + c])))
        .fold(0.0, f64::max);
    let prod = sqrt_bounds(mul_bounds(inf, one).1).1;
    if frob.is_nan() || prod.is_nan() {
        return f64::INFINITY;
    }
    frob.min(prod)
}
