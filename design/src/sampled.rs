//! The largest communication step h for which the sampled closed loop is stable at every vertex
//! (issue 9, item 4(c); docs/certificate.md section 5 (c)).
//!
//! # What is modelled: one communication step of the two FMUs
//! At the vertex i (memberships h = e_i: plant A_i, B_i, gains K_i), linearised at the origin.
//! State at the communication point t_k: the plant's x_k and the controller's x_hat_k; the
//! controller's output u_k = -K_i x_hat_k.
//!
//! - Plant FMU: u_k held over [t_k, t_k + h] (zero-order hold), exact discretisation:
//!   `x_{k+1} = Phi x_k + Gamma u_k`, `[Phi Gamma; 0 I] = exp([A_i B_i; 0 0] h)`.
//! - Controller FMU: the observer (31) integrates over the step with y held and with the u it
//!   output at the step start (u_k, what the plant received), in `n = ceil(h/dt)` sub-steps of
//!   `delta = h/n` (`ts_model::runtime::substeps`), then outputs `u_{k+1} = -K_i x_hat_{k+1}`.
//!   The y it holds is `C x_{k+1}` with Gauss-Seidel coupling (plant first: the built-in master's
//!   default, Fig. 1) and `C x_k` with Jacobi coupling (also the monolithic loop of
//!   `ts_model::runtime::closed_loop`).
//! - The implicit injection (`ts-model/src/runtime/observer.rs`, Acary-Brogliato): each sub-step
//!   is the Euler predictor `w = x + delta (A_i x + B_i u + G1 (y - C x))`, `r = y - C w`, the
//!   clamp `e+ = 0` if `|r| <= delta alpha ||P21|| / p21` (n_y = 1; the inclusion in general),
//!   and `x+ = w + G2 (r - e+)`. Near the origin r is as small as the signals, so the clamp is
//!   always active: `x+ = (I - G2 C) w + G2 y`, which slides exactly on `C x+ = y` (C G2 = I).
//!   The linearisation of the sampled loop at the origin is therefore this linear sub-step map,
//!   composed n times; alpha and P21 do not enter (they set how far from the origin the
//!   linearisation holds: while `|y_{k+1} - C x_hat_k|` stays below about alpha dt).
//!   With `dt = 0` the limit of small sub-steps is used instead: `C x_hat = y` at once, and in
//!   `v = T x_hat` the unmeasured part integrates `v1' = Ab11 v1 + Ab12 y + (T B_i)_1 u` exactly
//!   (`Ab = T A_i T^-1`); G1 does not enter then (its action is cancelled by the sliding).
//!
//! The one-step map of `(x, x_hat)` (Gauss-Seidel; Jacobi has `O_y C` in place of `O_y C Phi`
//! and no `O_y C Gamma K` term), with `x_hat+ = O_x x_hat + O_u u + O_y y` the observer's step:
//!
//! ```text
//! [x_{k+1}    ]   [ Phi          -Gamma K                      ] [x_k    ]
//! [x_hat_{k+1}] = [ O_y C Phi     O_x - O_u K - O_y C Gamma K  ] [x_hat_k]
//! ```
//!
//! Stable at h iff its spectral radius is < 1 at every vertex. Not modelled: psi and xi (the
//! plant is taken as A_i, B_i), the memberships' variation, the loop away from the origin.

use crate::transform::Transform;
use nalgebra::DMatrix;
use ts_model::TsModel;

/// How the master orders the two FMUs within a communication step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Coupling {
    /// Plant first; the controller steps with y(t_{k+1}) (the built-in master's default).
    #[default]
    GaussSeidel,
    /// Both step with the values of t_k (also the monolithic closed loop of ts-model).
    Jacobi,
}

/// First communication step of the scan (s).
pub const H_MIN: f64 = 1e-5;
/// Last communication step of the scan (s).
pub const H_MAX: f64 = 1.0;
/// Grid points per decade of the scan.
pub const POINTS_PER_DECADE: usize = 200;
/// The sampled closed loop at the vertices: the model's rules (plant A_i, B_i), the transform
/// (10), the exported gains G1, K_i and the observer's sub-step `dt` (`dt <= 0`: the limit of
/// small sub-steps; design.json uses the controller FMU's default sub-step
/// `ts_model::runtime::observer::DEFAULT_DT`).
#[derive(Debug, Clone, Copy)]
pub struct SampledLoop<'a> {
    /// The plant: one vertex per rule (A_i, B_i) and C.
    pub model: &'a TsModel,
    /// T of (10), for G2 (32).
    pub tr: &'a Transform,
    /// The observer's G1.
    pub g1: &'a DMatrix<f64>,
    /// One gain K_i per rule.
    pub k: &'a [DMatrix<f64>],
    /// The observer's sub-step (s).
    pub dt: f64,
}

impl SampledLoop<'_> {
    /// The largest communication step h for which the loop (what the two FMUs do per step with
    /// `coupling`; see the module docs) has spectral radius < 1 at every vertex i. `None` if it
    /// is stable on the whole grid 1e-5 .. 1 s; `Some(0.0)` if it is not stable even at
    /// h = 1e-5 (the vertex loop itself is not stable). For design.json
    /// (`report.certificate.validity.h_max`, `h_max_jacobi`).
    ///
    /// The scan is a log grid of [`POINTS_PER_DECADE`] points per decade from [`H_MIN`] to
    /// [`H_MAX`]; the first crossing is bisected to a relative width of 1e-9. Each test
    /// "radius < 1" is that of [`Self::spectral_radius`] (the Schur decomposition).
    pub fn h_max(&self, coupling: Coupling) -> Option<f64> {
        Prepared::new(self).scan(&[coupling])[0]
    }

    /// [`Self::h_max`] for Gauss-Seidel and for Jacobi from one scan: at each grid point the
    /// plant's zero-order hold and the observer's step of a vertex are computed once for both
    /// couplings, and the vertices after one where every coupling still scanned is unstable
    /// are not examined. The same values as the two [`Self::h_max`] calls, to the bit.
    pub fn h_max_both(&self) -> (Option<f64>, Option<f64>) {
        let r = Prepared::new(self).scan(&[Coupling::GaussSeidel, Coupling::Jacobi]);
        (r[0], r[1])
    }

    /// The largest spectral radius over the vertices of the one-step map at step `h` (NaN: a
    /// vertex whose eigenvalues could not be computed, which counts as not stable).
    pub fn spectral_radius(&self, h: f64, coupling: Coupling) -> f64 {
        let pre = Prepared::new(self);
        let mut worst = 0.0f64;
        for i in 0..pre.terms.len() {
            let rho = radius_of(pre.at(i, h).map(coupling));
            if rho.is_nan() {
                return f64::NAN;
            }
            worst = worst.max(rho);
        }
        worst
    }

    /// The one-step map of `(x, x_hat)` (2 n_x square) for the plant `a`, `b` and the gain `k`
    /// with this loop's C, T, G1 and dt (see the module docs). Public so that other linearisations (e.g. at the origin of a model
    /// whose memberships there are not a vertex) can be checked the same way.
    pub fn one_step_map(
        &self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        k: &DMatrix<f64>,
        h: f64,
        coupling: Coupling,
    ) -> DMatrix<f64> {
        let fixed = Fixed::new(self);
        let terms = fixed.terms(self, a, b);
        StepAt::new(self, &fixed, &terms, (a, b, k), h).map(coupling)
    }

    /// The observer over one communication step near the origin (sliding on `C x_hat = y`):
    /// `x_hat+ = O_x x_hat + O_u u + O_y y` with u and y held; `dt > 0`: the implicit sub-steps,
    /// `dt = 0`: their limit.
    pub fn observer_step(
        &self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        h: f64,
    ) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let fixed = Fixed::new(self);
        let terms = fixed.terms(self, a, b);
        fixed.observer_step(self, &terms, (a, b), h)
    }

    /// The limit dt -> 0 of the observer's step (module docs): `[O_x O_u O_y]`.
    fn sliding_limit(&self, a: &DMatrix<f64>, b: &DMatrix<f64>, h: f64) -> DMatrix<f64> {
        let tr = self.tr;
        let (nx, nu, ny) = (a.nrows(), b.ncols(), self.model.c.nrows());
        // v = T x: v2 = y at once, v1 integrates exactly with v2 = y and u held.
        let n1 = nx - ny;
        let ab = &tr.t * a * &tr.t_inv;
        let tb = &tr.t * b;
        // Continuous part on (v1, u, y): v1' = Ab11 v1 + Tb1 u + Ab12 y.
        let mut aug = DMatrix::zeros(n1 + nu + ny, n1 + nu + ny);
        aug.view_mut((0, 0), (n1, n1))
            .copy_from(&(ab.view((0, 0), (n1, n1)) * h));
        aug.view_mut((0, n1), (n1, nu))
            .copy_from(&(tb.view((0, 0), (n1, nu)) * h));
        aug.view_mut((0, n1 + nu), (n1, ny))
            .copy_from(&(ab.view((0, n1), (n1, ny)) * h));
        let e = aug.exp();
        // v_hat+ (on v1_hat, u, y) then x_hat+ = T^-1 v_hat+; v1_hat = (T x_hat)_1.
        let mut v_plus = DMatrix::zeros(nx, nx + nu + ny);
        // v1+ = E11 v1 + E12 u + E13 y with v1 = T_1 x_hat.
        let t1 = tr.t.rows(0, n1).into_owned();
        v_plus
            .view_mut((0, 0), (n1, nx))
            .copy_from(&(e.view((0, 0), (n1, n1)) * &t1));
        v_plus
            .view_mut((0, nx), (n1, nu + ny))
            .copy_from(&e.view((0, n1), (n1, nu + ny)));
        // v2+ = y.
        v_plus
            .view_mut((n1, nx + nu), (ny, ny))
            .copy_from(&DMatrix::identity(ny, ny));
        &tr.t_inv * v_plus
    }
}

/// What the observer's sub-step needs that does not depend on h or the vertex: G2 = T^-1 [0; I]
/// (32), the sliding's projection `P = I - G2 C`, and I.
struct Fixed {
    g2: DMatrix<f64>,
    p: DMatrix<f64>,
    eye: DMatrix<f64>,
}

/// One vertex's terms of the sub-step that do not depend on h: `A - G1 C`, `P B`, `P G1`.
struct Terms {
    a_g1c: DMatrix<f64>,
    pb: DMatrix<f64>,
    pg1: DMatrix<f64>,
}

impl Fixed {
    fn new(lp: &SampledLoop<'_>) -> Fixed {
        let c = &lp.model.c;
        let (nx, ny) = (c.ncols(), c.nrows());
        let g2 = lp.tr.t_inv.columns(nx - ny, ny).into_owned();
        let eye = DMatrix::<f64>::identity(nx, nx);
        let p = &eye - &g2 * c;
        Fixed { g2, p, eye }
    }

    fn terms(&self, lp: &SampledLoop<'_>, a: &DMatrix<f64>, b: &DMatrix<f64>) -> Terms {
        Terms {
            a_g1c: a - lp.g1 * &lp.model.c,
            pb: &self.p * b,
            pg1: &self.p * lp.g1,
        }
    }

    /// `(O_x, O_u, O_y)` at step h (see [`SampledLoop::observer_step`]).
    fn observer_step(
        &self,
        lp: &SampledLoop<'_>,
        terms: &Terms,
        (a, b): (&DMatrix<f64>, &DMatrix<f64>),
        h: f64,
    ) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let (nx, nu, ny) = (a.nrows(), b.ncols(), lp.model.c.nrows());
        // The augmented map on (x, u, y): [S Su Sy; 0 I 0; 0 0 I].
        let w = nx + nu + ny;
        let mut step = DMatrix::<f64>::identity(w, w);
        if lp.dt > 0.0 {
            let n = ts_model::runtime::substeps(h, lp.dt);
            let delta = h / n as f64;
            let s = &self.p * (&self.eye + &terms.a_g1c * delta);
            let su = &terms.pb * delta;
            let sy = &terms.pg1 * delta + &self.g2;
            step.view_mut((0, 0), (nx, nx)).copy_from(&s);
            step.view_mut((0, nx), (nx, nu)).copy_from(&su);
            step.view_mut((0, nx + nu), (nx, ny)).copy_from(&sy);
            step = power(&step, n);
        } else {
            step.view_mut((0, 0), (nx, w))
                .copy_from(&lp.sliding_limit(a, b, h));
        }
        (
            step.view((0, 0), (nx, nx)).into_owned(),
            step.view((0, nx), (nx, nu)).into_owned(),
            step.view((0, nx + nu), (nx, ny)).into_owned(),
        )
    }
}

/// The loop's h-independent parts, once per scan: [`Fixed`] and every vertex's [`Terms`].
struct Prepared<'a, 'm> {
    lp: &'a SampledLoop<'m>,
    fixed: Fixed,
    terms: Vec<Terms>,
}

impl<'a, 'm> Prepared<'a, 'm> {
    fn new(lp: &'a SampledLoop<'m>) -> Self {
        assert_eq!(lp.k.len(), lp.model.s(), "one gain K_i per rule");
        let fixed = Fixed::new(lp);
        let terms = lp
            .model
            .rules
            .iter()
            .map(|r| fixed.terms(lp, &r.a, &r.b))
            .collect();
        Prepared { lp, fixed, terms }
    }

    /// Vertex i's plant and observer over one step h.
    fn at(&self, i: usize, h: f64) -> StepAt<'_> {
        let rule = &self.lp.model.rules[i];
        let abk = (&rule.a, &rule.b, &self.lp.k[i]);
        StepAt::new(self.lp, &self.fixed, &self.terms[i], abk, h)
    }

    /// `stable[c]`: whether the loop of `couplings[c]` has spectral radius < 1 at every vertex
    /// at step h, for the couplings with `active[c]` (the others are left false).
    fn stable(&self, h: f64, couplings: &[Coupling], active: &[bool], stable: &mut [bool]) {
        stable.copy_from_slice(active);
        for i in 0..self.terms.len() {
            if !stable.iter().any(|&s| s) {
                return;
            }
            let step = self.at(i, h);
            for (c, st) in couplings.iter().zip(stable.iter_mut()) {
                *st = *st && step.stable(*c);
            }
        }
    }

    /// The log-grid scan of [`SampledLoop::h_max`] for every coupling of `couplings` at once;
    /// each coupling's first crossing bisected on its own.
    fn scan(&self, couplings: &[Coupling]) -> Vec<Option<f64>> {
        let decades = (H_MAX / H_MIN).log10();
        let n = (decades * POINTS_PER_DECADE as f64).round() as usize;
        let at = |j: usize| H_MIN * 10f64.powf(decades * j as f64 / n as f64);
        let mut lo = vec![0.0; couplings.len()];
        let mut found: Vec<Option<Option<f64>>> = vec![None; couplings.len()];
        let mut stable = vec![false; couplings.len()];
        for j in 0..=n {
            let active: Vec<bool> = found.iter().map(Option::is_none).collect();
            if !active.contains(&true) {
                break;
            }
            let h = if j == n { H_MAX } else { at(j) };
            self.stable(h, couplings, &active, &mut stable);
            for (c, coupling) in couplings.iter().enumerate() {
                if !active[c] {
                    continue;
                }
                if stable[c] {
                    lo[c] = h;
                } else if j == 0 {
                    found[c] = Some(Some(0.0));
                } else {
                    found[c] = Some(Some(self.bisect(lo[c], h, *coupling)));
                }
            }
        }
        found.into_iter().map(Option::flatten).collect()
    }

    /// The crossing between the stable `lo` and the unstable `hi`, to a relative width of 1e-9.
    fn bisect(&self, mut lo: f64, mut hi: f64, coupling: Coupling) -> f64 {
        let mut stable = [false];
        while hi - lo > 1e-9 * hi {
            let mid = 0.5 * (lo + hi);
            self.stable(mid, &[coupling], &[true], &mut stable);
            if stable[0] {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    }
}

/// One vertex's plant (zero-order hold) and observer over one step h, shared by both couplings.
struct StepAt<'a> {
    c: &'a DMatrix<f64>,
    k: &'a DMatrix<f64>,
    phi: DMatrix<f64>,
    gk: DMatrix<f64>,
    ox: DMatrix<f64>,
    ou: DMatrix<f64>,
    oy: DMatrix<f64>,
}

impl<'a> StepAt<'a> {
    fn new(
        lp: &SampledLoop<'a>,
        fixed: &Fixed,
        terms: &Terms,
        (a, b, k): (&DMatrix<f64>, &DMatrix<f64>, &'a DMatrix<f64>),
        h: f64,
    ) -> Self {
        let (phi, gamma) = zoh(a, b, h);
        let (ox, ou, oy) = fixed.observer_step(lp, terms, (a, b), h);
        let gk = &gamma * k;
        StepAt {
            c: &lp.model.c,
            k,
            phi,
            gk,
            ox,
            ou,
            oy,
        }
    }

    /// Whether the map of `coupling` has spectral radius < 1 ([`radius`]; NaN, not computed:
    /// not stable).
    fn stable(&self, coupling: Coupling) -> bool {
        radius_of(self.map(coupling)) < 1.0
    }

    /// The one-step map of `(x, x_hat)` (module docs) for `coupling`.
    fn map(&self, coupling: Coupling) -> DMatrix<f64> {
        let (c, k, phi, gk) = (self.c, self.k, &self.phi, &self.gk);
        let (ox, ou, oy) = (&self.ox, &self.ou, &self.oy);
        let nx = phi.nrows();
        let mut m = DMatrix::zeros(2 * nx, 2 * nx);
        m.view_mut((0, 0), (nx, nx)).copy_from(phi);
        m.view_mut((0, nx), (nx, nx)).copy_from(&(-gk));
        let (xk_to_xhat, xhat_to_xhat) = match coupling {
            Coupling::GaussSeidel => (oy * c * phi, ox - ou * k - oy * c * gk),
            Coupling::Jacobi => (oy * c, ox - ou * k),
        };
        m.view_mut((nx, 0), (nx, nx)).copy_from(&xk_to_xhat);
        m.view_mut((nx, nx), (nx, nx)).copy_from(&xhat_to_xhat);
        m
    }
}

/// `Phi = e^{A h}`, `Gamma = int_0^h e^{A s} ds B`, from the exponential of `[A B; 0 0] h`.
pub fn zoh(a: &DMatrix<f64>, b: &DMatrix<f64>, h: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let (nx, nu) = (a.nrows(), b.ncols());
    let mut aug = DMatrix::zeros(nx + nu, nx + nu);
    aug.view_mut((0, 0), (nx, nx)).copy_from(&(a * h));
    aug.view_mut((0, nx), (nx, nu)).copy_from(&(b * h));
    let e = aug.exp();
    (
        e.view((0, 0), (nx, nx)).into_owned(),
        e.view((0, nx), (nx, nu)).into_owned(),
    )
}

/// m^n by repeated squaring.
fn power(m: &DMatrix<f64>, mut n: usize) -> DMatrix<f64> {
    let mut base = m.clone();
    let mut acc = DMatrix::identity(m.nrows(), m.ncols());
    while n > 0 {
        if n & 1 == 1 {
            acc = &acc * &base;
        }
        n >>= 1;
        if n > 0 {
            base = &base * &base;
        }
    }
    acc
}

/// Spectral radius (NaN if the Schur decomposition does not converge or the map is not finite).
pub fn radius(m: &DMatrix<f64>) -> f64 {
    radius_of(m.clone())
}

/// [`radius`] of a map that is not needed afterwards (the Schur decomposition consumes it).
fn radius_of(m: DMatrix<f64>) -> f64 {
    if m.iter().any(|v| !v.is_finite()) {
        return f64::NAN;
    }
    match m.try_schur(1e-15, 100_000) {
        Some(s) => s
            .complex_eigenvalues()
            .iter()
            .map(|z| z.norm())
            .fold(0.0, f64::max),
        None => f64::NAN,
    }
}
