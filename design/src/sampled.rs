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
    /// [`H_MAX`]; the first crossing is bisected to a relative width of 1e-9.
    pub fn h_max(&self, coupling: Coupling) -> Option<f64> {
        let stable = |h: f64| self.spectral_radius(h, coupling) < 1.0;
        let decades = (H_MAX / H_MIN).log10();
        let n = (decades * POINTS_PER_DECADE as f64).round() as usize;
        let at = |j: usize| H_MIN * 10f64.powf(decades * j as f64 / n as f64);
        let mut lo = 0.0;
        for j in 0..=n {
            let h = if j == n { H_MAX } else { at(j) };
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

    /// The largest spectral radius over the vertices of the one-step map at step `h` (NaN: a
    /// vertex whose eigenvalues could not be computed, which counts as not stable).
    pub fn spectral_radius(&self, h: f64, coupling: Coupling) -> f64 {
        let (model, k) = (self.model, self.k);
        assert_eq!(k.len(), model.s(), "one gain K_i per rule");
        let mut worst = 0.0f64;
        for (i, rule) in model.rules.iter().enumerate() {
            let m = self.one_step_map(&rule.a, &rule.b, &k[i], h, coupling);
            let rho = radius(&m);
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
        let c = &self.model.c;
        let (nx, nu) = (a.nrows(), b.ncols());
        let (phi, gamma) = zoh(a, b, h);
        let (ox, ou, oy) = self.observer_step(a, b, h);
        let gk = &gamma * k;
        let mut m = DMatrix::zeros(2 * nx, 2 * nx);
        m.view_mut((0, 0), (nx, nx)).copy_from(&phi);
        m.view_mut((0, nx), (nx, nx)).copy_from(&(-&gk));
        let (xk_to_xhat, xhat_to_xhat) = match coupling {
            Coupling::GaussSeidel => (&oy * c * &phi, &ox - &ou * k - &oy * c * &gk),
            Coupling::Jacobi => (&oy * c, &ox - &ou * k),
        };
        debug_assert_eq!(ou.ncols(), nu);
        m.view_mut((nx, 0), (nx, nx)).copy_from(&xk_to_xhat);
        m.view_mut((nx, nx), (nx, nx)).copy_from(&xhat_to_xhat);
        m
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
        let (c, tr, g1, dt) = (&self.model.c, self.tr, self.g1, self.dt);
        let (nx, nu, ny) = (a.nrows(), b.ncols(), c.nrows());
        // G2 = T^-1 [0; I] (32).
        let g2 = tr.t_inv.columns(nx - ny, ny).into_owned();
        let eye = DMatrix::<f64>::identity(nx, nx);
        // The augmented map on (x, u, y): [S Su Sy; 0 I 0; 0 0 I].
        let w = nx + nu + ny;
        let mut step = DMatrix::<f64>::identity(w, w);
        if dt > 0.0 {
            let n = ts_model::runtime::substeps(h, dt);
            let delta = h / n as f64;
            let p = &eye - &g2 * c;
            let s = &p * (&eye + (a - g1 * c) * delta);
            let su = &p * b * delta;
            let sy = &p * g1 * delta + &g2;
            step.view_mut((0, 0), (nx, nx)).copy_from(&s);
            step.view_mut((0, nx), (nx, nu)).copy_from(&su);
            step.view_mut((0, nx + nu), (nx, ny)).copy_from(&sy);
            step = power(&step, n);
        } else {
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
            let x_plus = &tr.t_inv * v_plus;
            step.view_mut((0, 0), (nx, w)).copy_from(&x_plus);
        }
        (
            step.view((0, 0), (nx, nx)).into_owned(),
            step.view((0, nx), (nx, nu)).into_owned(),
            step.view((0, nx + nu), (nx, ny)).into_owned(),
        )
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
    if m.iter().any(|v| !v.is_finite()) {
        return f64::NAN;
    }
    match m.clone().try_schur(1e-15, 100_000) {
        Some(s) => s
            .complex_eigenvalues()
            .iter()
            .map(|z| z.norm())
            .fold(0.0, f64::max),
        None => f64::NAN,
    }
}
