//! [`Injection::Exact`](super::Injection::Exact): the Filippov solution of (31) over one
//! communication step, n_y = 1. With y, A_z and B_z u held, (31) is piecewise affine in x_hat:
//!
//! - mode s = +-1 (e = y - C x_hat of sign s): x' = F x + b + G1 y + G2 m s, F = A_z - G1 C;
//! - sliding (e = 0, C G2 = 1): x' = P (A_z x + b), P = I - G2 C, while the equivalent
//!   injection sigma = -C (A_z x + b) has |sigma| <= m; at |sigma| = m the motion leaves into
//!   mode sign(sigma).
//!
//! Each mode's affine flow is its Taylor series applied to the state (x(tau) = x0 + sum tau^k/k!
//! F^(k-1) (F x0 + g), summed to rounding over pieces with ||F|| tau <= 1/2), so it is exact to
//! rounding for the linear part; the switching times (e reaching 0, |sigma| reaching m) are the
//! roots of the same series, bracketed on a grid of [`SAMPLES`] points and found by safeguarded
//! Newton. This is the scheme of the independent reference (tests/reference/closed_loop_ref.py),
//! which uses matrix exponentials and brentq; dt plays no role.

use super::super::{StepError, MAX_SUBSTEPS};
use super::kernels::{dot, Data};

/// Taylor terms at most (||F|| tau <= 1/2 needs about 16 for rounding).
const MAX_TERMS: usize = 24;
/// 1/k for k = 1..=MAX_TERMS (multiplications in the series, not divisions).
const INV: [f64; MAX_TERMS] = {
    let mut t = [0.0; MAX_TERMS];
    let mut k = 0;
    while k < MAX_TERMS {
        t[k] = 1.0 / (k + 1) as f64;
        k += 1;
    }
    t
};
/// Grid points per piece on which a switching is looked for (as the reference's 16 per step).
const SAMPLES: usize = 4;
/// Mode switches at most per communication step; past it the step ends in its last mode.
const MAX_SEGMENTS: usize = 64;

/// Buffers of the exact step: the two affine fields, the Taylor vectors, the functional's series.
#[derive(Debug, Clone)]
pub(super) struct ExactWork {
    f: Vec<f64>,
    fs: Vec<f64>,
    g: Vec<f64>,
    gs: Vec<f64>,
    /// C A_z (the row of sigma).
    ca: Vec<f64>,
    /// v_k = F^(k-1) (F x0 + g), k = 1..=terms, row after row.
    v: Vec<f64>,
    x1: Vec<f64>,
}

impl ExactWork {
    pub(super) fn new(nx: usize) -> ExactWork {
        ExactWork {
            f: vec![0.0; nx * nx],
            fs: vec![0.0; nx * nx],
            g: vec![0.0; nx],
            gs: vec![0.0; nx],
            ca: vec![0.0; nx],
            v: vec![0.0; MAX_TERMS * nx],
            x1: vec![0.0; nx],
        }
    }
}

/// Which affine field a piece follows.
#[derive(Clone, Copy, PartialEq, Debug)]
enum Mode {
    Reach(f64),
    Slide,
}

/// The Taylor series of one affine flow from x0 over [0, tau_max]: `terms` vectors v_k.
struct Series<'a> {
    v: &'a [f64],
    nx: usize,
    terms: usize,
}

impl Series<'_> {
    /// x(tau) = x0 + sum tau^k/k! v_k into `out`.
    fn state(&self, x0: &[f64], tau: f64, out: &mut [f64]) {
        out.copy_from_slice(x0);
        let mut c = 1.0;
        for (vk, inv) in self.v.chunks_exact(self.nx).zip(&INV).take(self.terms) {
            c *= tau * inv;
            for (o, v) in out.iter_mut().zip(vk) {
                *o += c * v;
            }
        }
    }

    /// The series of w . x(tau) - w . x0: its coefficients a_k = w . v_k.
    fn along(&self, w: &[f64]) -> Scalar {
        let mut a = [0.0; MAX_TERMS];
        for (k, ak) in a.iter_mut().enumerate().take(self.terms) {
            *ak = dot(w, &self.v[k * self.nx..(k + 1) * self.nx]);
        }
        Scalar {
            a,
            terms: self.terms,
        }
    }
}

/// sum_k tau^k/k! a_k (k from 1) of a functional along a flow.
struct Scalar {
    a: [f64; MAX_TERMS],
    terms: usize,
}

impl Scalar {
    /// sum_k tau^k/k! |a_k|: a bound of |value| on [0, tau].
    fn bound(&self, tau: f64) -> f64 {
        let (mut sum, mut c) = (0.0, 1.0);
        for (k, a) in self.a[..self.terms].iter().enumerate() {
            c *= tau * INV[k];
            sum += c * a.abs();
        }
        sum
    }

    /// The value and its derivative in tau.
    fn at(&self, tau: f64) -> (f64, f64) {
        let (mut val, mut der, mut c) = (0.0, 0.0, 1.0);
        for (k, a) in self.a[..self.terms].iter().enumerate() {
            der += c * a;
            c *= tau * INV[k];
            val += c * a;
        }
        (val, der)
    }
}

/// Builds the series of x' = m x + g from x0, with enough terms for tau <= tau_max.
fn series<'a>(m: &[f64], g: &[f64], x0: &[f64], tau_max: f64, v: &'a mut [f64]) -> Series<'a> {
    let nx = x0.len();
    // Rounding of x(tau) is relative to x0 and to the increment tau v_1.
    let mut scale = norm_inf(x0);
    let mut terms = 0;
    let mut c = 1.0;
    while terms < MAX_TERMS {
        let (done, rest) = v.split_at_mut(terms * nx);
        let vk = &mut rest[..nx];
        for i in 0..nx {
            let row = &m[i * nx..(i + 1) * nx];
            vk[i] = if terms == 0 {
                dot(row, x0) + g[i]
            } else {
                dot(row, &done[(terms - 1) * nx..])
            };
        }
        terms += 1;
        c *= tau_max * INV[terms - 1];
        let size = c * norm_inf(vk);
        if terms == 1 {
            scale += size;
        }
        if size <= 1e-17 * scale {
            break;
        }
    }
    Series { v, nx, terms }
}

/// The first tau in (0, t] where phi(tau) = `phi0 + along(w, tau)` reaches a level: `crossed`
/// gives the level once phi at a grid point is past it, or None. The grid brackets the root,
/// safeguarded Newton finds it.
fn first_event(
    s: &Series,
    w: &[f64],
    phi0: f64,
    t: f64,
    samples: usize,
    crossed: impl Fn(f64) -> Option<f64>,
) -> Option<f64> {
    let p = s.along(w);
    // phi stays within phi0 +- the series' bound, and the values not past a level form an
    // interval: when neither end of the bound is past one, nothing is (the usual case).
    let bound = p.bound(t);
    if crossed(phi0 - bound).is_none() && crossed(phi0 + bound).is_none() {
        return None;
    }
    let mut a = 0.0;
    for j in 1..=samples {
        let b = t * j as f64 / samples as f64;
        let Some(level) = crossed(phi0 + p.at(b).0) else {
            a = b;
            continue;
        };
        let q = |tau: f64| {
            let (v, d) = p.at(tau);
            (phi0 + v - level, d)
        };
        let (mut lo, mut hi) = (a, b);
        let lo_sign = q(lo).0 > 0.0;
        // phi is known to rounding of its size: stop there (Newton jitters below it).
        let noise = 8.0 * f64::EPSILON * (phi0.abs() + level.abs());
        // From the bracket's start: a reaching root is close to it, Newton lands in a step or two.
        let mut tau = lo;
        for _ in 0..60 {
            let (f, d) = q(tau);
            if f.abs() <= noise {
                return Some(tau);
            }
            if (f > 0.0) == lo_sign {
                lo = tau;
            } else {
                hi = tau;
            }
            let next = tau - f / d;
            let next = if next > lo && next < hi {
                next
            } else {
                0.5 * (lo + hi)
            };
            if (next - tau).abs() <= 4.0 * f64::EPSILON * hi || hi - lo <= f64::EPSILON * hi {
                return Some(next.clamp(lo, hi));
            }
            tau = next;
        }
        return Some(hi);
    }
    None
}

/// x_hat over one communication step h in place (`xw`), with y, A_z, B_z u held.
///
/// Refused (x_hat unchanged) when the pieces would be more than [`MAX_SUBSTEPS`].
pub(super) fn exact_step(
    d: &Data,
    ew: &mut ExactWork,
    xw: &mut [f64],
    y: f64,
    h: f64,
) -> Result<(), StepError> {
    let nx = xw.len();
    let m = if d.alpha > 0.0 { d.mbar[0] } else { 0.0 };
    let (c, g1, g2) = (d.c, d.g1, d.g2);
    let cb = dot(c, d.bu);
    let bound = fields(d, ew, cb);
    let piece = if bound > 0.0 { 0.5 / bound } else { h };
    let needed = (h / piece).ceil();
    if needed > MAX_SUBSTEPS {
        return Err(StepError::TooManySubsteps {
            h,
            dt: piece,
            needed,
            limit: MAX_SUBSTEPS,
        });
    }
    let sigma = |ca: &[f64], x: &[f64]| -(dot(ca, x) + cb);
    let e0 = y - dot(c, xw);
    let mut mode = if e0 != 0.0 || m == 0.0 {
        Mode::Reach(e0.signum())
    } else {
        on_surface(sigma(&ew.ca, xw), m)
    };
    let (mut t, mut switches, mut pieces) = (0.0, 0, 0);
    while h - t > 1e-15 * h.max(1.0) {
        let tau = (h - t).min(piece);
        let ExactWork {
            f,
            fs,
            g,
            gs,
            ca,
            v,
            x1,
        } = &mut *ew;
        let (field, forcing) = match mode {
            Mode::Reach(s) => {
                for i in 0..nx {
                    g[i] = d.bu[i] + g1[i] * y + g2[i] * m * s;
                }
                (&f[..], &g[..])
            }
            Mode::Slide => (&fs[..], &gs[..]),
        };
        // Reaching, the root is usually near: a short piece first (bounded in number, so that
        // an e creeping towards 0 cannot shrink the pieces forever). One crossing at most in it:
        // its end brackets the root.
        let short = match mode {
            Mode::Reach(_) if m > 0.0 && pieces < MAX_SEGMENTS => {
                short_reach(c, field, forcing, xw, y).filter(|&t2| t2 < tau)
            }
            _ => None,
        };
        let (tau, reach_samples) = short.map_or((tau, SAMPLES), |t2| (t2, 1));
        pieces += 1;
        let sr = series(field, forcing, xw, tau, v);
        // Events, as roots of w . x(tau) - level: e = y - C x leaving the sign s (w = C,
        // level y), or |sigma| = |C A_z x + C b| reaching m while sliding (w = C A_z). A piece
        // that starts on e = 0 is not checked at tau = 0 (the grid starts after it).
        let event = match mode {
            _ if switches >= MAX_SEGMENTS => None,
            Mode::Reach(_) if m == 0.0 => None,
            Mode::Reach(s) => first_event(&sr, c, dot(c, xw), tau, reach_samples, |cx| {
                ((y - cx) * s <= 0.0).then_some(y)
            }),
            Mode::Slide => first_event(&sr, ca, dot(ca, xw), tau, SAMPLES, |cax| {
                let sg = -(cax + cb);
                (sg.abs() > m).then_some(-sg.signum() * m - cb)
            }),
        };
        let dt = event.unwrap_or(tau);
        sr.state(xw, dt, x1);
        xw.copy_from_slice(x1);
        t += dt;
        if mode == Mode::Slide || event.is_some() {
            // Exactly on e = 0 again (removes the rounding drift).
            let e = y - dot(c, xw);
            for i in 0..nx {
                xw[i] += g2[i] * e;
            }
        }
        if event.is_some() {
            switches += 1;
            mode = match mode {
                Mode::Reach(_) => on_surface(sigma(ca, xw), m),
                Mode::Slide => Mode::Reach(sigma(ca, xw).signum()),
            };
        }
    }
    Ok(())
}

/// F = A_z - G1 C, the sliding field P A_z = A_z - G2 (C A_z) and forcing P B_z u, C A_z; returns
/// the larger max row sum of F and P A_z (pieces keep ||F|| tau <= 1/2).
// Index loops: row-major n_x x n_x matrices, as in kernels.rs.
#[allow(clippy::needless_range_loop)]
fn fields(d: &Data, ew: &mut ExactWork, cb: f64) -> f64 {
    let nx = d.bu.len();
    let (c, g1, g2) = (d.c, d.g1, d.g2);
    for j in 0..nx {
        ew.ca[j] = (0..nx).map(|l| c[l] * d.az[l * nx + j]).sum();
    }
    for i in 0..nx {
        ew.gs[i] = d.bu[i] - g2[i] * cb;
        for j in 0..nx {
            ew.f[i * nx + j] = d.az[i * nx + j] - g1[i] * c[j];
            ew.fs[i * nx + j] = d.az[i * nx + j] - g2[i] * ew.ca[j];
        }
    }
    row_sum_max(&ew.f, nx).max(row_sum_max(&ew.fs, nx))
}

/// Twice the linear estimate e / -e'(0) of the reaching time along x' = field x + forcing,
/// if e is moving towards 0.
fn short_reach(c: &[f64], field: &[f64], forcing: &[f64], x: &[f64], y: f64) -> Option<f64> {
    let nx = x.len();
    let de: f64 = -(0..nx)
        .map(|i| c[i] * (dot(&field[i * nx..(i + 1) * nx], x) + forcing[i]))
        .sum::<f64>();
    let est = -(y - dot(c, x)) / de;
    (est > 0.0).then_some(2.0 * est)
}

/// The mode at e = 0: sliding while |sigma| <= m, else leaving into sign(sigma).
fn on_surface(sigma: f64, m: f64) -> Mode {
    if sigma.abs() <= m {
        Mode::Slide
    } else {
        Mode::Reach(sigma.signum())
    }
}

fn row_sum_max(a: &[f64], n: usize) -> f64 {
    (0..n)
        .map(|i| a[i * n..(i + 1) * n].iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

fn norm_inf(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}
