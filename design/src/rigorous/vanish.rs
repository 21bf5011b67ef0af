//! The proofs at x = 0 (for k8) and y = 0 (for k1) that the mean-value arguments need:
//! g(0, u) = 0, or psi(0, u) = R xi(0, u) = 0; xi independent of the states C does not read
//! and xi(0_y, u) = 0.

use super::assess::Assess;
use super::enclose::BoxScalar;
use super::work::Work;
use crate::interval::Interval;

/// Which vector must vanish at x = 0 (or at y = 0 for xi).
#[derive(Clone, Copy)]
enum Which {
    Psi,
    Rxi,
    G,
    Xi,
}

fn pick<S: Copy>(w: &Work<S>, which: Which) -> &[S] {
    match which {
        Which::Psi => &w.psi,
        Which::Rxi => &w.rxi,
        Which::G => &w.g,
        Which::Xi => &w.xi,
    }
}

/// Proves q(x0, u) = 0 for all u in U, x0 in the box [x_lo, x_hi] given that q does not depend
/// on the coordinates where x_lo < x_hi: q(x*, u*) == [0, 0] at one point and J_u q == [0, 0]
/// on the box (mean value in u), or, when q is affine in u, q == [0, 0] at U's vertices.
fn vanishes<const N: usize, B: BoxScalar>(
    a: &mut Assess<N, B>,
    which: Which,
    x_lo: &[f64],
    x_hi: &[f64],
    vertices: Option<&[Vec<f64>]>,
) -> bool {
    let st = a.st;
    let (nx, nu) = (st.nx, st.nu);
    let mut lo: Vec<f64> = x_lo.to_vec();
    let mut hi: Vec<f64> = x_hi.to_vec();
    lo.extend(st.ubox.iter().map(|u| u[0]));
    hi.extend(st.ubox.iter().map(|u| u[1]));
    let mid: Vec<f64> = lo
        .iter()
        .zip(&hi)
        .map(|(l, h)| (l + 0.5 * (h - l)).clamp(*l, *h))
        .collect();
    a.point(&mid);
    let at_point = pick(&a.pw, which).iter().all(|v| v.v.is_zero());
    a.dual(&lo, &hi);
    let ju_zero = pick(&a.dw, which)
        .iter()
        .all(|q| (nx..nx + nu).all(|k| q.grad(k).is_zero()));
    if at_point && ju_zero {
        return true;
    }
    if let Some(vs) = vertices {
        return vs.iter().all(|uv| {
            let mut p = mid[..nx].to_vec();
            p.extend(uv);
            a.point(&p);
            pick(&a.pw, which).iter().all(|v| v.v.is_zero())
        });
    }
    false
}

/// What the mean-value arguments may use, or why a bound cannot be proved.
pub(super) struct AtZero {
    /// g(0, u) = 0 proved.
    pub(super) g0: bool,
    /// psi(0, u) = 0 proved.
    pub(super) psi0: bool,
    /// R xi(0, u) = 0 proved.
    pub(super) rxi0: bool,
    /// Why k8 is not provable (None: it is).
    pub(super) k8_why: Option<String>,
    /// Why k1 is not provable (None: it is).
    pub(super) k1_why: Option<String>,
    /// Box evaluations spent on these proofs.
    pub(super) boxes: usize,
}

/// The preconditions of k8 (x = 0 in the region, g or psi and R xi vanish there), then of k1
/// (C_S^-1 enclosed, xi independent of ker C's states, y = 0 in the region, xi vanishes there).
pub(super) fn at_zero<const N: usize, B: BoxScalar>(
    a: &mut Assess<N, B>,
    cinv: &Result<(Vec<usize>, Vec<Interval>), String>,
    vertices: Option<&[Vec<f64>]>,
) -> AtZero {
    let st = a.st;
    let nx = st.nx;
    let mut z = AtZero {
        g0: false,
        psi0: false,
        rxi0: false,
        k8_why: None,
        k1_why: None,
        boxes: 0,
    };
    let zero_in_x = st.xbox.iter().all(|b| b[0] <= 0.0 && 0.0 <= b[1]);
    let zeros = vec![0.0; nx];
    if !zero_in_x {
        z.k8_why = Some(format!(
            "not provable: the region's x box {:?} does not contain x = 0",
            st.xbox
        ));
    } else {
        z.g0 = vanishes(a, Which::G, &zeros, &zeros, vertices);
        z.psi0 = vanishes(a, Which::Psi, &zeros, &zeros, vertices);
        z.rxi0 = vanishes(a, Which::Rxi, &zeros, &zeros, vertices);
        z.boxes += 3;
        if !(z.g0 || (z.psi0 && z.rxi0)) {
            z.k8_why =
                Some("not provable: g(0, u) = psi + R xi at x = 0 is not proved zero".into());
        }
    }
    z.k1_why = match cinv {
        Err(e) => Some(format!("not provable: {e}")),
        Ok((sel, _)) => {
            z.boxes += 3;
            k1_at_zero(a, sel, vertices).err()
        }
    };
    z
}

/// k1's preconditions given the states `sel` that C reads, or why they fail.
fn k1_at_zero<const N: usize, B: BoxScalar>(
    a: &mut Assess<N, B>,
    sel: &[usize],
    vertices: Option<&[Vec<f64>]>,
) -> Result<(), String> {
    let st = a.st;
    let nx = st.nx;
    let (mut xl, mut xh) = (vec![0.0; nx], vec![0.0; nx]);
    for k in 0..nx {
        if !sel.contains(&k) {
            xl[k] = st.xbox[k][0];
            xh[k] = st.xbox[k][1];
        }
    }
    // xi must not depend on the unread states anywhere in the region.
    let mut lo: Vec<f64> = st.xbox.iter().map(|b| b[0]).collect();
    let mut hi: Vec<f64> = st.xbox.iter().map(|b| b[1]).collect();
    lo.extend(st.ubox.iter().map(|u| u[0]));
    hi.extend(st.ubox.iter().map(|u| u[1]));
    a.dual(&lo, &hi);
    let unread = (0..nx).filter(|k| !sel.contains(k)).collect::<Vec<_>>();
    if !a
        .dw
        .xi
        .iter()
        .all(|q| unread.iter().all(|&k| q.grad(k).is_zero()))
    {
        Err("not provable: xi depends on states C does not read".into())
    } else if !sel
        .iter()
        .all(|&k| st.xbox[k][0] <= 0.0 && 0.0 <= st.xbox[k][1])
    {
        Err("not provable: the region does not contain y = 0".into())
    } else if !vanishes(a, Which::Xi, &xl, &xh, vertices) {
        Err("not provable: xi is not proved zero at y = 0".into())
    } else {
        Ok(())
    }
}
