//! The sub-step loops of the observer (31) over one communication step: forward Euler (with the
//! sign term or a boundary layer) and the implicit (Acary-Brogliato) injection, each in a general
//! form and a scalar form for n_y = 1.

use super::super::linalg::norm;

/// What the sub-steps read: C, the held A_z and B_z u, the gains, M = alpha ||P21|| P21^-1
/// and its eigen-decomposition.
pub(super) struct Data<'a> {
    pub c: &'a [f64],
    pub az: &'a [f64],
    pub bu: &'a [f64],
    pub g1: &'a [f64],
    pub g2: &'a [f64],
    pub mbar: &'a [f64],
    pub vecs: &'a [f64],
    pub mu: &'a [f64],
    pub alpha: f64,
}

/// Vectors the sub-steps write: the state x (in, out), its derivative, the predictor w,
/// e = y - C x, r and the implicit solve's q, e+.
#[derive(Debug, Clone)]
pub(super) struct Work {
    pub xw: Vec<f64>,
    pub xd: Vec<f64>,
    pub w: Vec<f64>,
    pub e: Vec<f64>,
    pub r: Vec<f64>,
    pub q: Vec<f64>,
    pub en: Vec<f64>,
}

impl Work {
    pub(super) fn new(nx: usize, ny: usize) -> Work {
        Work {
            xw: vec![0.0; nx],
            xd: vec![0.0; nx],
            w: vec![0.0; nx],
            e: vec![0.0; ny],
            r: vec![0.0; ny],
            q: vec![0.0; ny],
            en: vec![0.0; ny],
        }
    }
}

/// n forward Euler sub-steps of (31) on `wk.xw`; the injection -G2 N = G2 M e/||e|| (19), or with
/// ||e|| replaced by max(||e||, eps) in the boundary layer.
pub(super) fn euler_substeps(
    d: &Data,
    wk: &mut Work,
    y: &[f64],
    dt: f64,
    n: usize,
    eps: Option<f64>,
) {
    let (nx, ny) = (wk.xw.len(), wk.e.len());
    if ny == 1 {
        euler_loop_1(d, y[0], dt, n, eps, &mut wk.xw, &mut wk.xd);
        return;
    }
    let (xw, xd, e, r) = (
        &mut wk.xw[..nx],
        &mut wk.xd[..nx],
        &mut wk.e[..ny],
        &mut wk.r[..ny],
    );
    for _ in 0..n {
        linear_part(d.c, d.az, d.bu, d.g1, xw, y, e, xd);
        let ne = norm(e);
        let denom = match eps {
            Some(eps) => ne.max(eps),
            None => ne,
        };
        if denom > 0.0 && d.alpha > 0.0 {
            // r := M e / denom, then xd += G2 r.
            for (i, ri) in r.iter_mut().enumerate() {
                *ri = dot(&d.mbar[i * ny..(i + 1) * ny], e) / denom;
            }
            for (i, x) in xd.iter_mut().enumerate() {
                *x += dot(&d.g2[i * ny..(i + 1) * ny], r);
            }
        }
        for (x, v) in xw.iter_mut().zip(xd.iter()) {
            *x += dt * v;
        }
    }
}

/// n implicit (Acary-Brogliato) sub-steps: predictor w = x + dt (linear part), then with
/// r = y - C w and M = dt alpha ||P21|| P21^-1 the next error solves e+ = r - M s,
/// s in d||e+|| (C G2 = I), and x+ = w + dt G2 alpha ||P21|| P21^-1 s = w + G2 (r - e+).
pub(super) fn implicit_substeps(d: &Data, wk: &mut Work, y: &[f64], dt: f64, n: usize) {
    let (nx, ny) = (wk.xw.len(), wk.e.len());
    let (xw, xd, w) = (&mut wk.xw[..nx], &mut wk.xd[..nx], &mut wk.w[..nx]);
    if ny == 1 {
        implicit_loop_1(d, y[0], dt, n, xw, xd, w);
        return;
    }
    let (e, r) = (&mut wk.e[..ny], &mut wk.r[..ny]);
    let (q, en) = (&mut wk.q[..ny], &mut wk.en[..ny]);
    for _ in 0..n {
        linear_part(d.c, d.az, d.bu, d.g1, xw, y, e, xd);
        for i in 0..nx {
            w[i] = xw[i] + dt * xd[i];
        }
        for j in 0..ny {
            r[j] = y[j] - dot(&d.c[j * nx..(j + 1) * nx], w);
        }
        if d.alpha > 0.0 {
            implicit_error(d.vecs, d.mu, dt, r, q, en);
        } else {
            en.copy_from_slice(r);
        }
        for i in 0..nx {
            let g = &d.g2[i * ny..(i + 1) * ny];
            let mut acc = 0.0;
            for j in 0..ny {
                acc += g[j] * (r[j] - en[j]);
            }
            xw[i] = w[i] + acc;
        }
    }
}

// n_y = 1 (one measured output, as in the paper): e, r, e+ are scalars and G1, G2 columns.
// Same operations in the same order as the general loops, but the vectors of length 1 and
// their loops are gone; with them the sub-step cost ~1.6x the C reference (BENCHMARKS.md).
// Index loops on purpose: the iterator chains compiled to slower code for these short rows.

/// [`euler_substeps`] for n_y = 1; ||e|| = |e| exactly.
#[allow(clippy::needless_range_loop)]
fn euler_loop_1(
    d: &Data,
    y: f64,
    dt: f64,
    n: usize,
    eps: Option<f64>,
    xw: &mut [f64],
    xd: &mut [f64],
) {
    let nx = xw.len();
    let m = d.mbar[0];
    for _ in 0..n {
        let e = y - dot(d.c, xw);
        for i in 0..nx {
            xd[i] = dot(&d.az[i * nx..(i + 1) * nx], xw) + d.bu[i] + d.g1[i] * e;
        }
        let denom = match eps {
            Some(eps) => e.abs().max(eps),
            None => e.abs(),
        };
        if denom > 0.0 && d.alpha > 0.0 {
            let r = m * e / denom;
            for i in 0..nx {
                xd[i] += d.g2[i] * r;
            }
        }
        for i in 0..nx {
            xw[i] += dt * xd[i];
        }
    }
}

/// [`implicit_substeps`] for n_y = 1: e+ = r - M sign(e+) in closed form.
#[allow(clippy::needless_range_loop)]
fn implicit_loop_1(
    d: &Data,
    y: f64,
    dt: f64,
    n: usize,
    xw: &mut [f64],
    xd: &mut [f64],
    w: &mut [f64],
) {
    let nx = xw.len();
    let m = dt * d.mu[0];
    for _ in 0..n {
        let e = y - dot(d.c, xw);
        for i in 0..nx {
            xd[i] = dot(&d.az[i * nx..(i + 1) * nx], xw) + d.bu[i] + d.g1[i] * e;
        }
        for i in 0..nx {
            w[i] = xw[i] + dt * xd[i];
        }
        let r = y - dot(d.c, w);
        let en = if d.alpha <= 0.0 {
            r
        } else if r.abs() <= m {
            0.0
        } else {
            r - m.copysign(r)
        };
        for i in 0..nx {
            xw[i] = w[i] + d.g2[i] * (r - en);
        }
    }
}

/// e+ from r (n_y > 1; n_y = 1 is the clamp of [`implicit_loop_1`]): in the eigenbasis of M
/// (q = V' r, d_i = dt mu_i), e+ = 0 if ||M^-1 r|| <= 1, else e+ = (I + M/rho)^-1 r with
/// rho = ||e+|| the root of g(rho) = ||(rho I + M)^-1 r|| = 1 (g decreases strictly, so the root
/// is unique and lies in [||q|| - d_max, ||q|| - d_min]). Newton on 1/g - 1, kept in the bracket.
fn implicit_error(vecs: &[f64], mu: &[f64], dt: f64, r: &[f64], q: &mut [f64], en: &mut [f64]) {
    let ny = r.len();
    for i in 0..ny {
        q[i] = (0..ny).map(|k| vecs[k * ny + i] * r[k]).sum();
    }
    let inside: f64 = q.iter().zip(mu).map(|(q, m)| (q / (dt * m)).powi(2)).sum();
    if inside <= 1.0 {
        en.fill(0.0);
        return;
    }
    let qn = norm(q);
    let dmin = dt * mu.iter().copied().fold(f64::INFINITY, f64::min);
    let dmax = dt * mu.iter().copied().fold(0.0, f64::max);
    let (mut lo, mut hi) = ((qn - dmax).max(0.0), (qn - dmin).max(0.0));
    let mut rho = if lo > 0.0 { lo } else { 0.5 * hi };
    for _ in 0..100 {
        if hi - lo <= 1e-15 * hi {
            break;
        }
        let (mut g2, mut g3) = (0.0, 0.0);
        for (q, m) in q.iter().zip(mu) {
            let t = q * q / (rho + dt * m).powi(2);
            g2 += t;
            g3 += t / (rho + dt * m);
        }
        let g = g2.sqrt();
        let psi = 1.0 / g - 1.0;
        if psi == 0.0 {
            break;
        }
        if psi < 0.0 {
            lo = rho;
        } else {
            hi = rho;
        }
        // d(1/g)/drho = g3 / g^3.
        let next = rho - psi * g * g2 / g3;
        let next = if next > lo && next < hi {
            next
        } else {
            0.5 * (lo + hi)
        };
        if (next - rho).abs() <= 1e-15 * hi {
            rho = next;
            break;
        }
        rho = next;
    }
    for i in 0..ny {
        en[i] = (0..ny)
            .map(|l| vecs[i * ny + l] * rho * q[l] / (rho + dt * mu[l]))
            .sum();
    }
}

/// a . b over the first a.len() entries, as an index loop: for the handful of entries here
/// this compiles to a tighter loop than the zip/sum iterator chain.
#[inline(always)]
pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = 0.0;
    for i in 0..a.len() {
        acc += a[i] * b[i];
    }
    acc
}

/// e = y - C x and xd = A_z x + B_z u + G1 e: the linear part of (31).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn linear_part(
    c: &[f64],
    az: &[f64],
    bu: &[f64],
    g1: &[f64],
    x: &[f64],
    y: &[f64],
    e: &mut [f64],
    xd: &mut [f64],
) {
    let (nx, ny) = (x.len(), e.len());
    for j in 0..ny {
        e[j] = y[j] - dot(&c[j * nx..(j + 1) * nx], x);
    }
    for i in 0..nx {
        xd[i] = dot(&az[i * nx..(i + 1) * nx], x) + bu[i] + dot(&g1[i * ny..(i + 1) * ny], e);
    }
}
