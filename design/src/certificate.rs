//! The certificate of the exported gains: every condition in the proof's order, the margins that
//! mean something (scale-free margin, guaranteed decay rate) and where it holds (start values,
//! level set inside the region). Derivations: docs/certificate.md, sections 3-5.

use crate::bounds::BoundsReport;
use crate::controller::ControllerResult;
use crate::linalg::{norm2, sym_eig_range, to_rows};
use crate::observer::{ObserverData, ObserverResult, Reading};
use crate::recheck::Check;
use crate::transform::Transform;
use nalgebra::DMatrix;
use serde::Serialize;
use serde_json::{json, Value};
use ts_model::model::Region;
use ts_model::TsModel;

/// What the certificate guarantees.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Guarantee {
    /// Every condition holds and k6 = 0: exponential convergence of (x, e).
    Asymptotic,
    /// Every condition holds, k6 > 0: e_v converges into a ball (O5).
    UltimatelyBounded,
    /// Some condition fails.
    None,
}

/// Where the certificate holds (docs/certificate.md, section 5).
#[derive(Debug, Clone, Serialize)]
pub struct Validity {
    /// `||(T (x0 - x_hat0))^11||`, `||(...)^21||`.
    pub e0_v11: f64,
    pub e0_v21: f64,
    pub start_in_e: bool,
    pub x0_in_region: bool,
    /// The largest level c of V inside the region and the E bounds (0 if none).
    pub level: f64,
    /// What limits c.
    pub level_limited_by: String,
    /// Semi-axes `sqrt(c lambda_k(H))` of the x-section `x' H^-1 x <= c`, and their directions.
    pub semi_axes: Vec<f64>,
    pub axes: Vec<Vec<f64>>,
    /// Largest communication step with a stable sampled loop at every vertex i (A_i, B_i, K_i),
    /// Gauss-Seidel coupling (the built-in master's); None: stable up to 1 s, or not computed.
    pub h_max: Option<f64>,
    /// The same with Jacobi coupling (fmpy's SSP master, OMSimulator).
    pub h_max_jacobi: Option<f64>,
    pub h_max_computed: bool,
    pub notes: Vec<String>,
}

/// The exported gains' certificate.
#[derive(Debug, Clone)]
pub struct Certificate {
    pub reading: Reading,
    pub guarantee: Guarantee,
    pub first_failure: Option<String>,
    pub conditions: Vec<Check>,
    /// `m = -max lambda_max` over the (55) instances.
    pub margin: Option<f64>,
    /// The margin (54) inherits: `m (s-1)/(2 s^2)` (s >= 2), `m` (s = 1).
    pub margin_z: Option<f64>,
    /// `m / ||H||`.
    pub scale_free_margin: Option<f64>,
    /// `V' <= -gamma V`.
    pub decay_rate: Option<f64>,
    pub ultimate_bound: Option<f64>,
    pub validity: Option<Validity>,
    json: Value,
}

impl Certificate {
    #[allow(clippy::too_many_arguments)] // the design's results, each a part of the certificate
    pub fn new(
        model: &TsModel,
        tr: &Transform,
        od: &ObserverData,
        obs: &ObserverResult,
        ctrl: &ControllerResult,
        bounds: &BoundsReport,
        failures: &[String],
        h_max: Option<(Option<f64>, Option<f64>)>,
    ) -> Certificate {
        let s = model.s();
        let mut conditions = obs.checks.clone();
        conditions.extend(ctrl.checks.iter().cloned());
        let first_failure = if !failures.is_empty() {
            obs.first_failure
                .clone()
                .or_else(|| {
                    conditions
                        .iter()
                        .find(|c| !c.passed)
                        .map(|c| c.name.clone())
                })
                .or_else(|| Some(failures[0].clone()))
        } else {
            None
        };
        let guarantee = if first_failure.is_some() {
            Guarantee::None
        } else if od.k.k6 > 0.0 && tr.n1 > 0 {
            Guarantee::UltimatelyBounded
        } else {
            Guarantee::Asymptotic
        };
        let margin = ctrl
            .checks
            .iter()
            .filter(|c| c.name.starts_with("(55)"))
            .map(|c| c.margin)
            .reduce(f64::min);
        let margin_z = margin.map(|m| {
            if s == 1 {
                m
            } else {
                m * (s as f64 - 1.0) / (2.0 * (s * s) as f64)
            }
        });
        let h = ctrl.h.as_ref();
        let scale_free_margin = margin.zip(h).map(|(m, h)| m / norm2(h));
        let pv = obs.certificate.as_ref().map(|c| blkdiag(&c.p11, &c.p21));
        let decay_rate = match (margin_z, h, &pv) {
            (Some(mz), Some(h), Some(pv)) if mz > 0.0 => {
                let (_, hmax) = sym_eig_range(h);
                // lambda(P~) = 1 / lambda(H).
                let pmin = 1.0 / hmax;
                let pe = tr.t.transpose() * pv * &tr.t;
                let (_, pemax) = sym_eig_range(&pe);
                Some(mz * pmin.min(pmin * pmin / pemax))
            }
            _ => None,
        };
        let validity = match (h, &pv) {
            (Some(h), Some(pv)) => {
                let v = LevelSet { model, tr, h, pv };
                let mut v = v.validity(od, &ctrl.k);
                if let Some((gs, jac)) = h_max {
                    v.h_max = gs;
                    v.h_max_jacobi = jac;
                    v.h_max_computed = true;
                }
                Some(v)
            }
            _ => None,
        };
        let mut c = Certificate {
            reading: od.reading,
            guarantee,
            first_failure,
            conditions,
            margin,
            margin_z,
            scale_free_margin,
            decay_rate,
            ultimate_bound: obs.ultimate_bound,
            validity,
            json: Value::Null,
        };
        c.json = c.to_json(tr, od, obs, ctrl, bounds);
        c
    }

    /// `report.certificate` of design.json.
    pub fn json(&self) -> &Value {
        &self.json
    }

    fn to_json(
        &self,
        tr: &Transform,
        od: &ObserverData,
        obs: &ObserverResult,
        ctrl: &ControllerResult,
        bounds: &BoundsReport,
    ) -> Value {
        let mut b = serde_json::Map::new();
        for r in &bounds.rows {
            b.insert(
                r.name.to_string(),
                json!({"value": r.used, "method": match r.origin {
                    crate::bounds::Origin::Computed => r.method.clone(),
                    crate::bounds::Origin::Stated => format!("stated (proved upper bound {:?}: {})", r.computed, r.method),
                }, "proved": r.proved, "sampled": r.sampled}),
            );
        }
        b.insert("k3e".into(), json!(od.k3e));
        b.insert("y_max".into(), json!(bounds.y_max));
        b.insert("xi21".into(), json!(od.xi21));
        let n1 = tr.n1;
        let g1_d12 = {
            // D12 = A_j^12 - (T G1)^11 enters k3e; reported for the checker.
            od.k3e - od.k.k3
        };
        json!({
            "reading": self.reading,
            "guarantee": self.guarantee,
            "first_failure": self.first_failure,
            "T": to_rows(&tr.t),
            "W": to_rows(&tr.w),
            "n1": n1,
            "lambda": od.lambda,
            "alpha": od.alpha,
            "E11": od.k.ev11,
            "E21": od.k.ev21,
            "delta": od.delta,
            "A_s": to_rows(&od.a_s),
            "D12_norm": g1_d12,
            "bounds": b,
            "observer": obs.certificate.as_ref().map(|c| json!({
                "P11": to_rows(&c.p11), "P21": to_rows(&c.p21),
                "Q_tilde": to_rows(&c.q_tilde), "Q21": to_rows(&c.q21),
                "p11": c.p11_bound,
            })),
            "controller": ctrl.h.as_ref().map(|h| json!({
                "H": to_rows(h), "mu": ctrl.mu, "K": ctrl.k.iter().map(to_rows).collect::<Vec<_>>(),
                "block22": ctrl.block22,
            })),
            "conditions": serde_json::to_value(&self.conditions).unwrap_or(Value::Null),
            "margin": self.margin,
            "margin_z": self.margin_z,
            "scale_free_margin": self.scale_free_margin,
            "decay_rate": self.decay_rate,
            "ultimate_bound": self.ultimate_bound,
            "validity": self.validity,
        })
    }
}

fn blkdiag(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    let (n, m) = (a.nrows(), b.nrows());
    let mut out = DMatrix::zeros(n + m, n + m);
    out.view_mut((0, 0), (n, n)).copy_from(a);
    out.view_mut((n, n), (m, m)).copy_from(b);
    out
}

/// The level sets of V = x' P~ x + e_v' Pv e_v (docs/certificate.md, section 5), P~ = H^-1.
struct LevelSet<'a> {
    model: &'a TsModel,
    tr: &'a Transform,
    h: &'a DMatrix<f64>,
    /// blkdiag(P11, P21).
    pv: &'a DMatrix<f64>,
}

impl LevelSet<'_> {
    /// docs/certificate.md, section 5 (a), (b).
    fn validity(&self, od: &ObserverData, k: &[DMatrix<f64>]) -> Validity {
        let LevelSet { model, tr, h, .. } = *self;
        let nx = model.nx();
        let mut notes = Vec::new();
        let x0 = model
            .plant
            .as_ref()
            .map(|p| DMatrix::from_column_slice(nx, 1, &p.x0))
            .unwrap_or_else(|| DMatrix::zeros(nx, 1));
        // (a) The controller starts at x_hat0 = 0 (its default).
        let ev = &tr.t * &x0;
        let e0_v11 = ev.rows(0, tr.n1).norm();
        let e0_v21 = ev.rows(tr.n1, tr.ny).norm();
        let start_in_e = e0_v11 <= od.k.ev11 && e0_v21 <= od.k.ev21;
        // (b) Each constraint on the level c of V, in order; the first smallest wins.
        let mut limits: Vec<(f64, String)> = Vec::new();
        let x0_in_region = match &model.region {
            Some(r) => {
                self.region_limits(r, &mut limits);
                if !r.u.is_empty() {
                    self.input_limits(r, k, &mut limits);
                }
                r.x.iter()
                    .zip(x0.iter())
                    .all(|([lo, hi], v)| *lo <= *v && *v <= *hi)
            }
            None => {
                notes.push("the model has no [region]: no level set is computed".into());
                limits.push((0.0, "no region".into()));
                false
            }
        };
        self.e_limits(od, &mut limits);
        let (mut level, limited) =
            limits
                .into_iter()
                .fold((f64::INFINITY, String::from("nothing")), |a, b| {
                    if b.0 < a.0 {
                        b
                    } else {
                        a
                    }
                });
        if !level.is_finite() {
            level = 0.0;
        }
        let (semi_axes, axes) = x_section(h, level, nx);
        Validity {
            e0_v11,
            e0_v21,
            start_in_e,
            x0_in_region,
            level,
            level_limited_by: limited,
            semi_axes,
            axes,
            h_max: None,
            h_max_jacobi: None,
            h_max_computed: false,
            notes,
        }
    }

    /// The half-width m_j of each state's range around 0 limits c to m_j^2 / H_jj.
    fn region_limits(&self, r: &Region, limits: &mut Vec<(f64, String)>) {
        for (j, range) in r.x.iter().enumerate() {
            let m = half_width(range);
            limits.push((
                m * m / self.h[(j, j)],
                format!("region of {}", self.model.state_names[j]),
            ));
        }
    }

    /// u = -K_z (x - T^-1 e_v): max |k'(x - T^-1 e_v)| = sqrt(c (k'Hk + k'T^-1 Pv^-1 T^-T k))
    /// must stay inside each input's range, for every K_l.
    fn input_limits(&self, r: &Region, k: &[DMatrix<f64>], limits: &mut Vec<(f64, String)>) {
        let LevelSet { model, tr, h, pv } = *self;
        let Some(pv_inv) = pv.clone().try_inverse() else {
            return;
        };
        let m = &tr.t_inv * pv_inv * tr.t_inv.transpose();
        for kl in k {
            for (j, range) in r.u.iter().enumerate() {
                let row = kl.row(j).transpose();
                let q =
                    (row.transpose() * h * &row)[(0, 0)] + (row.transpose() * &m * &row)[(0, 0)];
                let ub = half_width(range);
                if q > 0.0 {
                    limits.push((
                        ub * ub / q,
                        format!("input range of {}", model.input_names[j]),
                    ));
                }
            }
        }
    }

    /// The level set must lie inside E: c <= ev11^2 min eig(Pv^11) and ev21^2 min eig(Pv^22).
    fn e_limits(&self, od: &ObserverData, limits: &mut Vec<(f64, String)>) {
        let LevelSet { tr, pv, .. } = *self;
        let n1 = tr.n1;
        if n1 > 0 {
            let (p11min, _) = sym_eig_range(&pv.view((0, 0), (n1, n1)).into_owned());
            limits.push((od.k.ev11 * od.k.ev11 * p11min, "E11".into()));
        }
        let (p21min, _) = sym_eig_range(&pv.view((n1, n1), (tr.ny, tr.ny)).into_owned());
        limits.push((od.k.ev21 * od.k.ev21 * p21min, "E21".into()));
    }
}

/// The half-width of the largest interval around 0 inside `[lo, hi]` (0 if 0 is outside).
fn half_width([lo, hi]: &[f64; 2]) -> f64 {
    if *lo <= 0.0 && *hi >= 0.0 {
        lo.abs().min(hi.abs())
    } else {
        0.0
    }
}

/// Semi-axes sqrt(c lambda_k(H)) and directions of the x-section x' H^-1 x <= c.
fn x_section(h: &DMatrix<f64>, level: f64, nx: usize) -> (Vec<f64>, Vec<Vec<f64>>) {
    let e = ((h + h.transpose()) * 0.5).symmetric_eigen();
    let semi_axes = e
        .eigenvalues
        .iter()
        .map(|l| (level * l.max(0.0)).sqrt())
        .collect();
    let axes = (0..nx)
        .map(|c| e.eigenvectors.column(c).iter().copied().collect())
        .collect();
    (semi_axes, axes)
}
