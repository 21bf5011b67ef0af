//! Sliding mode observer (31) with the injection N of (19), and the fuzzy controller (34).
//!
//! (31): x_hat' = A_z x_hat + B_z u + G1 (y - C x_hat) - G2 N, with
//! (19): N = -alpha ||P21|| P21^-1 e/||e|| for e = y - C x_hat != 0, else 0.
//! psi of (31) is unknown to the observer and dropped (NOTES.md, Observer). z is measured
//! (premise expressions of y), so A_z, B_z are known; within a communication step y, u and
//! therefore z are held (zero-order hold).
//!
//! (34): u = -K_z x_hat = -sum_i h_i(z) K_i x_hat.

use super::linalg::{mat_vec, norm, sym_eigen};
use super::{check_finite, check_len, check_substeps, substeps, StepError};
use crate::design_file::{ControllerGains, Rows};
use crate::expr::Expr;
use crate::model::normalize_memberships;
use crate::TsModel;

/// Default internal step of the observer: 10 sub-steps per 1 ms communication step.
pub const DEFAULT_DT: f64 = 1e-4;
/// Default width of the boundary layer of [`Injection::BoundaryLayer`].
pub const DEFAULT_EPS: f64 = 1e-3;
/// Default state norm beyond which a step is refused as diverging.
pub const DEFAULT_MAX_NORM: f64 = 1e10;

/// Time discretisation of the set-valued injection -G2 N of (31).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Injection {
    /// Forward Euler including the sign term: chatters with amplitude ~ alpha * dt.
    Explicit = 0,
    /// Explicit predictor for the linear part, the sign term solved implicitly in the next
    /// output error (Acary & Brogliato): chattering-free, y_hat = y exactly while sliding.
    #[default]
    Implicit = 1,
    /// Forward Euler with e/max(||e||, eps) in place of e/||e||: smooth, O(eps) offset. Inside
    /// the layer the injection is linear with gain ~ alpha/eps, so Euler is stable there only
    /// for dt < 2 eps / (alpha ||P21|| ||P21^-1||); with a larger dt it chatters like `Explicit`.
    BoundaryLayer = 2,
}

impl Injection {
    pub const ALL: [Injection; 3] = [
        Injection::Explicit,
        Injection::Implicit,
        Injection::BoundaryLayer,
    ];

    /// The integer used for the FMU parameter.
    pub fn code(self) -> i32 {
        self as i32
    }

    pub fn from_code(code: i32) -> Option<Injection> {
        Injection::ALL.into_iter().find(|i| i.code() == code)
    }

    pub fn name(self) -> &'static str {
        match self {
            Injection::Explicit => "explicit",
            Injection::Implicit => "implicit",
            Injection::BoundaryLayer => "boundary-layer",
        }
    }
}

/// The tunable parameters, flat and row-major. Writing them has no effect until
/// [`ObserverController::prepare`] accepted them.
#[derive(Debug, Clone, PartialEq)]
pub struct ObserverParams {
    /// G1 (n_x x n_y) of (31)-(32).
    pub g1: Vec<f64>,
    /// G2 (n_x x n_y) of (31)-(32).
    pub g2: Vec<f64>,
    /// K_1..K_s (each n_u x n_x) of (34), rule after rule.
    pub k: Vec<f64>,
    /// alpha > 0 of (19); 0 switches the injection off (a Luenberger observer).
    pub alpha: f64,
    /// P^21 (n_y x n_y, symmetric positive definite) of (19)-(20).
    pub p21: Vec<f64>,
    pub injection: Injection,
    /// Internal step: a communication step h is split into ceil(h/dt) equal sub-steps.
    pub dt: f64,
    /// Boundary-layer width for [`Injection::BoundaryLayer`].
    pub eps: f64,
    /// A step whose state reaches this norm is refused as diverging.
    pub max_norm: f64,
}

/// Parameters (or gains) that cannot be used, naming the matrix and the problem.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    #[error("{name} must be {rows} x {cols} ({} entries), got {got} entries", rows * cols)]
    Size {
        name: &'static str,
        rows: usize,
        cols: usize,
        got: usize,
    },
    #[error("{name}[{index}] = {value} is not finite")]
    NonFinite {
        name: &'static str,
        index: usize,
        value: f64,
    },
    #[error("P21 is not symmetric: P21[{i}][{j}] = {a} but P21[{j}][{i}] = {b}")]
    P21NotSymmetric { i: usize, j: usize, a: f64, b: f64 },
    #[error("P21 is not positive definite (smallest eigenvalue {min_eig:e}); (19)-(20) need P21 = P21' > 0")]
    P21NotPositiveDefinite { min_eig: f64 },
    #[error("P21 is numerically singular (eigenvalues {min_eig:e} .. {max_eig:e})")]
    P21Singular { min_eig: f64, max_eig: f64 },
    #[error("the eigen-decomposition of P21 did not converge")]
    P21Eigen,
    #[error(
        "C G2 must be the identity for the implicit injection (G2 = T^-1 [0; I], (32)), \
         but (C G2)[{i}][{j}] = {value}"
    )]
    CG2NotIdentity { i: usize, j: usize, value: f64 },
    #[error("{name} = {value} is out of range: {requirement}")]
    Range {
        name: &'static str,
        value: f64,
        requirement: &'static str,
    },
    #[error("{0}")]
    Model(String),
}

/// Observer (31)/(19) and controller (34) of one TS model.
#[derive(Debug, Clone)]
pub struct ObserverController {
    nx: usize,
    ny: usize,
    nu: usize,
    s: usize,
    /// A_i (s x n_x x n_x), B_i (s x n_x x n_u), C (n_y x n_x).
    a: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    premise: Vec<Expr>,
    memberships: Vec<Expr>,
    /// Pending parameters, public so the FMU can write them; see [`ObserverController::prepare`].
    pub params: ObserverParams,
    /// The parameters the steps use (the last set accepted by prepare()).
    active: ObserverParams,
    /// alpha ||P21|| P21^-1 = V diag(mu) V' (n_y x n_y), the injection gain of (19).
    mbar: Vec<f64>,
    vecs: Vec<f64>,
    mu: Vec<f64>,
    // Scratch for prepare(), so a rejected parameter set leaves the active one intact.
    scratch_a: Vec<f64>,
    scratch_v: Vec<f64>,
    scratch_w: Vec<f64>,
    scratch_m: Vec<f64>,
    // Scratch for the steps.
    z: Vec<f64>,
    h: Vec<f64>,
    az: Vec<f64>,
    bz: Vec<f64>,
    bu: Vec<f64>,
    uw: Vec<f64>,
    xw: Vec<f64>,
    xd: Vec<f64>,
    w: Vec<f64>,
    e: Vec<f64>,
    r: Vec<f64>,
    q: Vec<f64>,
    en: Vec<f64>,
    /// The y that z, h, A_z, B_z were last computed from (bit patterns), when `sched_ok`: the
    /// master calls control() and step() with the same y, so the schedule is computed once.
    sched_y: Vec<u64>,
    sched_ok: bool,
}

/// Rows -> row-major, checking the shape.
fn flatten(
    name: &'static str,
    m: &Rows,
    rows: usize,
    cols: usize,
    out: &mut Vec<f64>,
) -> Result<(), ParamError> {
    let got: usize = m.iter().map(Vec::len).sum();
    if m.len() != rows || m.iter().any(|r| r.len() != cols) {
        return Err(ParamError::Size {
            name,
            rows,
            cols,
            got,
        });
    }
    out.extend(m.iter().flatten());
    Ok(())
}

fn check_params_finite(name: &'static str, v: &[f64]) -> Result<(), ParamError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(ParamError::NonFinite {
            name,
            index,
            value: v[index],
        }),
        None => Ok(()),
    }
}

/// The [`Data`] of the sub-steps, borrowing only the fields it names (so the scratch vectors
/// can be borrowed mutably next to it).
macro_rules! data {
    ($s:ident) => {{
        let (nx, ny) = ($s.nx, $s.ny);
        Data {
            c: &$s.c[..ny * nx],
            az: &$s.az[..nx * nx],
            bu: &$s.bu[..nx],
            g1: &$s.active.g1[..nx * ny],
            g2: &$s.active.g2[..nx * ny],
            mbar: &$s.mbar[..ny * ny],
            vecs: &$s.vecs[..ny * ny],
            mu: &$s.mu[..ny],
            alpha: $s.active.alpha,
        }
    }};
}

impl ObserverController {
    /// Build from the model's rules, C, premise and memberships and a gain set of design.json.
    /// Starts with [`Injection::default`], [`DEFAULT_DT`], [`DEFAULT_EPS`], [`DEFAULT_MAX_NORM`].
    pub fn new(model: &TsModel, gains: &ControllerGains) -> Result<ObserverController, ParamError> {
        let (nx, ny, nu, s) = (model.nx(), model.ny(), model.nu(), model.s());
        let nz = model.premise.len();
        if model.premise_names.len() != nz {
            return Err(ParamError::Model(format!(
                "model {}: {} premise names but {} premise expressions",
                model.name,
                model.premise_names.len(),
                nz
            )));
        }
        // Re-compiled against our own variable lists (premise: outputs; memberships: premise
        // names), independent of the order the model file's parser chose.
        let outputs: Vec<&str> = model.output_names.iter().map(String::as_str).collect();
        let premise_names: Vec<&str> = model.premise_names.iter().map(String::as_str).collect();
        let premise = model
            .premise
            .iter()
            .enumerate()
            .map(|(j, e)| {
                Expr::parse(e.source(), &outputs).map_err(|err| {
                    ParamError::Model(format!("model {}: premise[{j}]: {err}", model.name))
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let memberships = model
            .rules
            .iter()
            .enumerate()
            .map(|(i, r)| {
                Expr::parse(r.membership.source(), &premise_names).map_err(|err| {
                    ParamError::Model(format!(
                        "model {}: rule {} membership: {err}",
                        model.name,
                        i + 1
                    ))
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let mut a = Vec::with_capacity(s * nx * nx);
        let mut b = Vec::with_capacity(s * nx * nu);
        for (i, rule) in model.rules.iter().enumerate() {
            if rule.a.shape() != (nx, nx) || rule.b.shape() != (nx, nu) {
                return Err(ParamError::Model(format!(
                    "model {}: rule {}: A is {:?}, B is {:?}, expected ({nx}, {nx}) and ({nx}, {nu})",
                    model.name,
                    i + 1,
                    rule.a.shape(),
                    rule.b.shape()
                )));
            }
            a.extend(
                (0..nx)
                    .flat_map(|r| (0..nx).map(move |c| (r, c)))
                    .map(|(r, c)| rule.a[(r, c)]),
            );
            b.extend(
                (0..nx)
                    .flat_map(|r| (0..nu).map(move |c| (r, c)))
                    .map(|(r, c)| rule.b[(r, c)]),
            );
        }
        let c: Vec<f64> = (0..ny)
            .flat_map(|r| (0..nx).map(move |col| (r, col)))
            .map(|ij| model.c[ij])
            .collect();

        let mut g1 = Vec::new();
        let mut g2 = Vec::new();
        let mut k = Vec::new();
        let mut p21 = Vec::new();
        flatten("G1", &gains.g1, nx, ny, &mut g1)?;
        flatten("G2", &gains.g2, nx, ny, &mut g2)?;
        flatten("P21", &gains.p21, ny, ny, &mut p21)?;
        if gains.k.len() != s {
            return Err(ParamError::Model(format!(
                "model {} has {s} rules but the gain set has {} matrices K_i",
                model.name,
                gains.k.len()
            )));
        }
        for ki in &gains.k {
            flatten("K_i", ki, nu, nx, &mut k)?;
        }
        let params = ObserverParams {
            g1,
            g2,
            k,
            alpha: gains.alpha,
            p21,
            injection: Injection::default(),
            dt: DEFAULT_DT,
            eps: DEFAULT_EPS,
            max_norm: DEFAULT_MAX_NORM,
        };
        let mut oc = ObserverController {
            nx,
            ny,
            nu,
            s,
            a,
            b,
            c,
            premise,
            memberships,
            active: params.clone(),
            params,
            mbar: vec![0.0; ny * ny],
            vecs: vec![0.0; ny * ny],
            mu: vec![0.0; ny],
            scratch_a: vec![0.0; ny * ny],
            scratch_v: vec![0.0; ny * ny],
            scratch_w: vec![0.0; ny],
            scratch_m: vec![0.0; ny * ny],
            z: vec![0.0; nz],
            h: vec![0.0; s],
            az: vec![0.0; nx * nx],
            bz: vec![0.0; nx * nu],
            bu: vec![0.0; nx],
            uw: vec![0.0; nu],
            xw: vec![0.0; nx],
            xd: vec![0.0; nx],
            w: vec![0.0; nx],
            e: vec![0.0; ny],
            r: vec![0.0; ny],
            q: vec![0.0; ny],
            en: vec![0.0; ny],
            sched_y: vec![0; ny],
            sched_ok: false,
        };
        oc.prepare()?;
        Ok(oc)
    }

    pub fn nx(&self) -> usize {
        self.nx
    }
    pub fn ny(&self) -> usize {
        self.ny
    }
    pub fn nu(&self) -> usize {
        self.nu
    }
    pub fn s(&self) -> usize {
        self.s
    }

    /// The parameters in use (the last set accepted by [`ObserverController::prepare`]).
    pub fn active(&self) -> &ObserverParams {
        &self.active
    }

    /// alpha ||P21|| P21^-1 (n_y x n_y, row-major) of the active parameters: the injection gain.
    pub fn injection_gain(&self) -> &[f64] {
        &self.mbar
    }

    /// z and the weights h_i(z) (clamped and renormalised by [`normalize_memberships`]) of the
    /// last [`control`](Self::control) or [`step`](Self::step).
    pub fn premise_values(&self) -> &[f64] {
        &self.z
    }
    pub fn memberships(&self) -> &[f64] {
        &self.h
    }

    /// Validate `params` and make them the active set, computing ||P21|| P21^-1 of (19) once
    /// here rather than per step. On error the previous active set stays in use.
    /// Allocation-free (it may be called while the FMU is stepping).
    pub fn prepare(&mut self) -> Result<(), ParamError> {
        let (nx, ny, nu, s) = (self.nx, self.ny, self.nu, self.s);
        let p = &self.params;
        for (name, v, rows, cols) in [
            ("G1", &p.g1, nx, ny),
            ("G2", &p.g2, nx, ny),
            ("K", &p.k, s * nu, nx),
            ("P21", &p.p21, ny, ny),
        ] {
            if v.len() != rows * cols {
                return Err(ParamError::Size {
                    name,
                    rows,
                    cols,
                    got: v.len(),
                });
            }
            check_params_finite(name, v)?;
        }
        if !(p.alpha.is_finite() && p.alpha >= 0.0) {
            return Err(ParamError::Range {
                name: "alpha",
                value: p.alpha,
                requirement: "finite and >= 0",
            });
        }
        if !(p.dt.is_finite() && p.dt > 0.0) {
            return Err(ParamError::Range {
                name: "dt",
                value: p.dt,
                requirement: "finite and > 0",
            });
        }
        if !(p.eps.is_finite() && p.eps > 0.0) {
            return Err(ParamError::Range {
                name: "eps",
                value: p.eps,
                requirement: "finite and > 0",
            });
        }
        if p.max_norm.is_nan() || p.max_norm <= 0.0 {
            return Err(ParamError::Range {
                name: "max_norm",
                value: p.max_norm,
                requirement: "> 0",
            });
        }
        if p.injection == Injection::Implicit {
            // The implicit solve uses e_{k+1} = r - C G2 M s with C G2 = I.
            for i in 0..ny {
                for j in 0..ny {
                    let cg2: f64 = (0..nx).map(|l| self.c[i * nx + l] * p.g2[l * ny + j]).sum();
                    let target = if i == j { 1.0 } else { 0.0 };
                    if (cg2 - target).abs() > 1e-9 {
                        return Err(ParamError::CG2NotIdentity { i, j, value: cg2 });
                    }
                }
            }
        }
        let scale = p.p21.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for i in 0..ny {
            for j in i + 1..ny {
                let (a, b) = (p.p21[i * ny + j], p.p21[j * ny + i]);
                if (a - b).abs() > 1e-9 * scale {
                    return Err(ParamError::P21NotSymmetric { i, j, a, b });
                }
            }
        }
        for i in 0..ny {
            for j in 0..ny {
                self.scratch_a[i * ny + j] = 0.5 * (p.p21[i * ny + j] + p.p21[j * ny + i]);
            }
        }
        if !sym_eigen(
            &mut self.scratch_a,
            ny,
            &mut self.scratch_v,
            &mut self.scratch_w,
        ) {
            return Err(ParamError::P21Eigen);
        }
        let min_eig = self.scratch_w.iter().copied().fold(f64::INFINITY, f64::min);
        let max_eig = self
            .scratch_w
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        if min_eig <= 0.0 {
            return Err(ParamError::P21NotPositiveDefinite { min_eig });
        }
        if min_eig < 1e-12 * max_eig {
            return Err(ParamError::P21Singular { min_eig, max_eig });
        }
        // ||P21|| = largest eigenvalue (spectral norm of an SPD matrix); P21^-1 shares V.
        for l in 0..ny {
            self.scratch_w[l] = p.alpha * max_eig / self.scratch_w[l];
        }
        for i in 0..ny {
            for j in 0..ny {
                self.scratch_m[i * ny + j] = (0..ny)
                    .map(|l| {
                        self.scratch_v[i * ny + l] * self.scratch_w[l] * self.scratch_v[j * ny + l]
                    })
                    .sum();
            }
        }
        // Accepted: commit field by field (derived clone_from would reallocate; Vec::clone_from
        // with equal lengths reuses the buffers).
        let (a, p) = (&mut self.active, &self.params);
        a.g1.clone_from(&p.g1);
        a.g2.clone_from(&p.g2);
        a.k.clone_from(&p.k);
        a.p21.clone_from(&p.p21);
        (a.alpha, a.injection, a.dt, a.eps, a.max_norm) =
            (p.alpha, p.injection, p.dt, p.eps, p.max_norm);
        debug_assert_eq!(
            self.active, self.params,
            "a field is missing from the commit"
        );
        self.mbar.copy_from_slice(&self.scratch_m);
        self.vecs.copy_from_slice(&self.scratch_v);
        self.mu.copy_from_slice(&self.scratch_w);
        Ok(())
    }

    /// z = premise(y), h_i(z), A_z, B_z.
    /// They depend on y only, so an unchanged y (same bits) reuses the last result.
    fn schedule(&mut self, y: &[f64]) -> Result<(), StepError> {
        if self.sched_ok && self.sched_y.iter().zip(y).all(|(b, v)| *b == v.to_bits()) {
            return Ok(());
        }
        self.sched_ok = false;
        for (zj, ex) in self.z.iter_mut().zip(&self.premise) {
            *zj = ex.eval(y);
        }
        check_finite("z (premise of y)", &self.z)?;
        for (hi, ex) in self.h.iter_mut().zip(&self.memberships) {
            *hi = ex.eval(&self.z);
        }
        // Clamped to [0, 1] and renormalised (the one run-time rule); non-finite is refused.
        normalize_memberships(&mut self.h).map_err(|index| StepError::NonFinite {
            quantity: "h (memberships)",
            index,
            value: self.h[index],
        })?;
        let (nx, nu) = (self.nx, self.nu);
        self.az.fill(0.0);
        self.bz.fill(0.0);
        for (i, hi) in self.h.iter().enumerate() {
            let ai = &self.a[i * nx * nx..(i + 1) * nx * nx];
            for (acc, aij) in self.az.iter_mut().zip(ai) {
                *acc += hi * aij;
            }
            let bi = &self.b[i * nx * nu..(i + 1) * nx * nu];
            for (acc, bij) in self.bz.iter_mut().zip(bi) {
                *acc += hi * bij;
            }
        }
        for (b, v) in self.sched_y.iter_mut().zip(y) {
            *b = v.to_bits();
        }
        self.sched_ok = true;
        Ok(())
    }

    /// The controller (34): u = -K_z x_hat with z = premise(y). On error `u` is unchanged.
    pub fn control(&mut self, y: &[f64], x_hat: &[f64], u: &mut [f64]) -> Result<(), StepError> {
        check_len("y", y, self.ny)?;
        check_len("x_hat", x_hat, self.nx)?;
        check_len("u", u, self.nu)?;
        check_finite("y", y)?;
        check_finite("x_hat", x_hat)?;
        self.schedule(y)?;
        let (nx, nu) = (self.nx, self.nu);
        // Accumulate in the scratch so a non-finite result does not reach u.
        self.uw.fill(0.0);
        for (i, hi) in self.h.iter().enumerate() {
            let ki = &self.active.k[i * nu * nx..(i + 1) * nu * nx];
            for (l, ul) in self.uw.iter_mut().enumerate() {
                let kx: f64 = ki[l * nx..(l + 1) * nx]
                    .iter()
                    .zip(x_hat)
                    .map(|(k, x)| k * x)
                    .sum();
                *ul -= hi * kx;
            }
        }
        check_finite("u (controller output)", &self.uw)?;
        u.copy_from_slice(&self.uw);
        Ok(())
    }

    /// Integrate the observer (31) over one communication step `h` with `y`, `u` (and so z)
    /// held. On error `x_hat` keeps its value.
    pub fn step(
        &mut self,
        x_hat: &mut [f64],
        y: &[f64],
        u: &[f64],
        h: f64,
    ) -> Result<(), StepError> {
        check_len("x_hat", x_hat, self.nx)?;
        check_len("y", y, self.ny)?;
        check_len("u", u, self.nu)?;
        if !(h.is_finite() && h >= 0.0) {
            return Err(StepError::BadStep(h));
        }
        check_finite("x_hat", x_hat)?;
        check_finite("y", y)?;
        check_finite("u", u)?;
        if h == 0.0 {
            return Ok(());
        }
        check_substeps(h, self.active.dt)?;
        self.schedule(y)?;
        let (nx, nu) = (self.nx, self.nu);
        mat_vec(&self.bz, nx, nu, u, &mut self.bu);
        self.xw.copy_from_slice(x_hat);
        let n = substeps(h, self.active.dt);
        let dt = h / n as f64;
        match self.active.injection {
            Injection::Explicit => self.euler_substeps(y, dt, n, None),
            Injection::BoundaryLayer => self.euler_substeps(y, dt, n, Some(self.active.eps)),
            Injection::Implicit => self.implicit_substeps(y, dt, n),
        }
        check_finite("x_hat (after the step)", &self.xw)?;
        let nrm = norm(&self.xw);
        if nrm > self.active.max_norm {
            return Err(StepError::Diverged {
                quantity: "x_hat",
                norm: nrm,
                limit: self.active.max_norm,
            });
        }
        x_hat.copy_from_slice(&self.xw);
        Ok(())
    }

    /// n forward Euler sub-steps of (31); the injection -G2 N = G2 M e/||e|| (19), or with ||e||
    /// replaced by max(||e||, eps) in the boundary layer.
    fn euler_substeps(&mut self, y: &[f64], dt: f64, n: usize, eps: Option<f64>) {
        let (nx, ny) = (self.nx, self.ny);
        let d = data!(self);
        if ny == 1 {
            euler_loop_1(&d, y[0], dt, n, eps, &mut self.xw[..nx], &mut self.xd[..nx]);
            return;
        }
        let (xw, xd, e, r) = (
            &mut self.xw[..nx],
            &mut self.xd[..nx],
            &mut self.e[..ny],
            &mut self.r[..ny],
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
    fn implicit_substeps(&mut self, y: &[f64], dt: f64, n: usize) {
        let (nx, ny) = (self.nx, self.ny);
        let d = data!(self);
        let (xw, xd, w) = (&mut self.xw[..nx], &mut self.xd[..nx], &mut self.w[..nx]);
        if ny == 1 {
            implicit_loop_1(&d, y[0], dt, n, xw, xd, w);
            return;
        }
        let (e, r) = (&mut self.e[..ny], &mut self.r[..ny]);
        let (q, en) = (&mut self.q[..ny], &mut self.en[..ny]);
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
}

/// What the sub-steps read: C, the held A_z and B_z u, the gains, M = alpha ||P21|| P21^-1
/// and its eigen-decomposition.
struct Data<'a> {
    c: &'a [f64],
    az: &'a [f64],
    bu: &'a [f64],
    g1: &'a [f64],
    g2: &'a [f64],
    mbar: &'a [f64],
    vecs: &'a [f64],
    mu: &'a [f64],
    alpha: f64,
}

// n_y = 1 (one measured output, as in the paper): e, r, e+ are scalars and G1, G2 columns.
// Same operations in the same order as the general loops, but the vectors of length 1 and
// their loops are gone; with them the sub-step cost ~1.6x the C reference (BENCHMARKS.md).
// Index loops on purpose: the iterator chains compiled to slower code for these short rows.

/// [`ObserverController::euler_substeps`] for n_y = 1; ||e|| = |e| exactly.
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

/// [`ObserverController::implicit_substeps`] for n_y = 1: e+ = r - M sign(e+) in closed form.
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
fn dot(a: &[f64], b: &[f64]) -> f64 {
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
