//! The Theorem's bounds verified a posteriori (issue item 8): the mismatch constants of (22),
//! `||xi|| <= k1 ||y||` and `||psi + R xi|| <= k8 ||x||`, sampled on the model's region grid.
//!
//! Since z is measured and shared by plant and observer, `e_delta = T (A_z - A_j) T^-1 e_v` by
//! (14)/(17) (the u terms cancel), so `k2 = max_z ||A_z^11 - A_j^11||`, `k3 = max_z ||A_z^12 -
//! A_j^12||`, `k4`, `k5` likewise with the 21/22 blocks. `k6`, `k7` bound the blocks of `T psi`
//! with psi from (3); `k1 = max ||xi|| / ||y||`, `k8 = max ||psi + R xi|| / ||x||`.
//! Sampling is an estimate, not a proof: the report gives the grid size.

use crate::error::DesignError;
use crate::linalg::norm2;
use crate::transform::{DominantModel, Transform};
use nalgebra::DMatrix;
use serde::Serialize;
use ts_model::expr::Expr;
use ts_model::model::Bounds;
use ts_model::TsModel;

/// Which bounds the design uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum BoundsChoice {
    /// The bounds stated in the model file.
    Stated,
    /// The bounds computed on the model's region (stated ones where they cannot be computed).
    Computed,
}

/// Where a used constant came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Origin {
    Stated,
    Computed,
}

/// Stated vs computed for one constant.
#[derive(Debug, Clone, Serialize)]
pub struct BoundComparison {
    pub name: &'static str,
    pub stated: f64,
    pub computed: Option<f64>,
    /// stated < computed: the stated bound does not hold on the region.
    pub violated: bool,
    /// stated > 2 computed + 1e-9: the stated bound is needlessly conservative.
    pub loose: bool,
    pub used: f64,
    pub origin: Origin,
}

/// The bounds a posteriori and the set the design uses.
#[derive(Debug, Clone, Serialize)]
pub struct BoundsReport {
    pub choice: BoundsChoice,
    /// x grid points used for k2..k5, (x, u) points for k1, k6..k8.
    pub samples_x: usize,
    pub samples_xu: usize,
    pub rows: Vec<BoundComparison>,
    /// Why some constants could not be computed (no region, no plant).
    pub notes: Vec<String>,
    #[serde(skip)]
    pub used: Bounds,
}

/// The constants computed on the grid (None where the model lacks the data).
#[derive(Debug, Clone, Default)]
pub struct Computed {
    pub k: [Option<f64>; 8],
    pub samples_x: usize,
    pub samples_xu: usize,
    pub notes: Vec<String>,
}

/// Values for an expression's variables, looked up by name (robust to the parser's order).
struct Binder {
    names: Vec<String>,
}

impl Binder {
    fn index(&self, e: &Expr, what: &str) -> Result<Vec<usize>, DesignError> {
        e.variables()
            .iter()
            .map(|v| {
                self.names.iter().position(|n| n == v).ok_or_else(|| {
                    DesignError::Bounds(format!(
                        "{what} \"{}\" uses variable \"{v}\" that is none of {:?}",
                        e.source(),
                        self.names
                    ))
                })
            })
            .collect()
    }
}

fn eval(e: &Expr, idx: &[usize], env: &[f64], buf: &mut Vec<f64>) -> f64 {
    buf.clear();
    buf.extend(idx.iter().map(|&k| env[k]));
    e.eval(buf)
}

/// Grid of a box: `points` per axis (>= 2 includes both ends), capped so the total stays near `cap`.
fn grid(ranges: &[[f64; 2]], points: usize, cap: usize) -> Vec<Vec<f64>> {
    let d = ranges.len();
    if d == 0 {
        return vec![vec![]];
    }
    let per = ((cap as f64).powf(1.0 / d as f64).floor() as usize).clamp(2, points.max(2));
    let axis: Vec<Vec<f64>> = ranges
        .iter()
        .map(|[lo, hi]| {
            (0..per)
                .map(|k| lo + (hi - lo) * k as f64 / (per - 1) as f64)
                .collect()
        })
        .collect();
    let total = per.pow(d as u32);
    (0..total)
        .map(|mut k| {
            (0..d)
                .map(|j| {
                    let v = axis[j][k % per];
                    k /= per;
                    v
                })
                .collect()
        })
        .collect()
}

const GRID_CAP: usize = 200_000;

/// Sample the region and compute the constants.
pub fn compute(
    model: &TsModel,
    tr: &Transform,
    dom: &DominantModel,
) -> Result<Computed, DesignError> {
    let mut out = Computed::default();
    let Some(region) = &model.region else {
        out.notes
            .push("the model has no [region]: no constant can be computed".into());
        return Ok(out);
    };
    let (nx, nu, ny) = (model.nx(), model.nu(), model.ny());
    if region.x.len() != nx || (!region.u.is_empty() && region.u.len() != nu) {
        return Err(DesignError::Bounds(format!(
            "region has {} state and {} input ranges, the model {nx} states and {nu} inputs",
            region.x.len(),
            region.u.len()
        )));
    }
    let params: Vec<(String, f64)> = model
        .plant
        .as_ref()
        .map(|p| p.parameters.clone())
        .unwrap_or_default();
    // env layout: x, u, y, z, parameters.
    let mut names: Vec<String> = Vec::new();
    names.extend(model.state_names.iter().cloned());
    names.extend(model.input_names.iter().cloned());
    names.extend(model.output_names.iter().cloned());
    names.extend(model.premise_names.iter().cloned());
    names.extend(params.iter().map(|p| p.0.clone()));
    let binder = Binder { names };
    let nz = model.premise_names.len();
    let (ox, ou, oy, oz, op) = (0, nx, nx + nu, nx + nu + ny, nx + nu + ny + nz);
    let mut env = vec![0.0; op + params.len()];
    for (k, p) in params.iter().enumerate() {
        env[op + k] = p.1;
    }
    let premise_idx: Vec<Vec<usize>> = model
        .premise
        .iter()
        .map(|e| binder.index(e, "premise"))
        .collect::<Result<_, _>>()?;
    let member_idx: Vec<Vec<usize>> = model
        .rules
        .iter()
        .map(|r| binder.index(&r.membership, "membership"))
        .collect::<Result<_, _>>()?;
    let mut buf = Vec::new();
    // Fills y, z and returns h(z) for the state currently in env.
    let memberships = |env: &mut Vec<f64>, buf: &mut Vec<f64>| -> Vec<f64> {
        for r in 0..ny {
            env[oy + r] = (0..nx).map(|c| model.c[(r, c)] * env[ox + c]).sum();
        }
        for (k, e) in model.premise.iter().enumerate() {
            env[oz + k] = eval(e, &premise_idx[k], env, buf);
        }
        model
            .rules
            .iter()
            .zip(&member_idx)
            .map(|(r, idx)| eval(&r.membership, idx, env, buf))
            .collect()
    };
    let az = |h: &[f64]| {
        h.iter()
            .zip(&model.rules)
            .fold(DMatrix::zeros(nx, nx), |acc, (hi, r)| acc + &r.a * *hi)
    };
    let bz = |h: &[f64]| {
        h.iter()
            .zip(&model.rules)
            .fold(DMatrix::zeros(nx, nu), |acc, (hi, r)| acc + &r.b * *hi)
    };

    // k2..k5 over x only: the mismatch depends on z = z(Cx).
    let xs = grid(&region.x, region.points, GRID_CAP);
    out.samples_x = xs.len();
    let mut k25 = [0.0f64; 4];
    for x in &xs {
        env[ox..ox + nx].copy_from_slice(x);
        let h = memberships(&mut env, &mut buf);
        let d = tr.blocks(&(az(&h) - &dom.a));
        for (k, blk) in [&d.a11, &d.a12, &d.a21, &d.a22].iter().enumerate() {
            let v = norm2(blk);
            if !v.is_finite() {
                return Err(DesignError::Bounds(format!(
                    "memberships are not finite at x = {x:?}: h = {h:?}"
                )));
            }
            k25[k] = k25[k].max(v);
        }
    }
    for (k, v) in k25.iter().enumerate() {
        out.k[1 + k] = Some(*v);
    }

    let Some(plant) = &model.plant else {
        out.notes.push(
            "the model has no [plant]: k1, k6, k7, k8 (psi (3), xi) cannot be computed".into(),
        );
        return Ok(out);
    };
    let f_idx: Vec<Vec<usize>> = plant
        .f
        .iter()
        .map(|e| binder.index(e, "plant f"))
        .collect::<Result<_, _>>()?;
    let xi_idx: Vec<Vec<usize>> = plant
        .xi
        .iter()
        .map(|e| binder.index(e, "plant xi"))
        .collect::<Result<_, _>>()?;
    if plant.f.len() != nx || plant.xi.len() != model.r.ncols() {
        return Err(DesignError::Bounds(format!(
            "plant has {} f and {} xi expressions; the model needs {nx} and {} (columns of R)",
            plant.f.len(),
            plant.xi.len(),
            model.r.ncols()
        )));
    }
    let mut ranges = region.x.clone();
    if region.u.is_empty() {
        ranges.extend(std::iter::repeat_n([0.0, 0.0], nu));
    } else {
        ranges.extend(region.u.iter().copied());
    }
    let xus = grid(&ranges, region.points, GRID_CAP);
    out.samples_xu = xus.len();
    let (mut k1, mut k6, mut k7, mut k8) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let tiny = 1e-9;
    for xu in &xus {
        env[ox..ox + nx].copy_from_slice(&xu[..nx]);
        env[ou..ou + nu].copy_from_slice(&xu[nx..]);
        let h = memberships(&mut env, &mut buf);
        let x = DMatrix::from_column_slice(nx, 1, &xu[..nx]);
        let u = DMatrix::from_column_slice(nu, 1, &xu[nx..]);
        let f = DMatrix::from_iterator(
            nx,
            1,
            plant
                .f
                .iter()
                .zip(&f_idx)
                .map(|(e, i)| eval(e, i, &env, &mut buf)),
        );
        let xi = DMatrix::from_iterator(
            plant.xi.len(),
            1,
            plant
                .xi
                .iter()
                .zip(&xi_idx)
                .map(|(e, i)| eval(e, i, &env, &mut buf)),
        );
        // psi of (3).
        let psi = f - az(&h) * &x - bz(&h) * &u;
        if !psi.iter().chain(xi.iter()).all(|v| v.is_finite()) {
            return Err(DesignError::Bounds(format!(
                "plant f or xi is not finite at (x, u) = {xu:?}"
            )));
        }
        let (p11, p21) = tr.split(&psi);
        k6 = k6.max(p11.norm());
        k7 = k7.max(p21.norm());
        let y = &model.c * &x;
        if y.norm() > tiny {
            k1 = k1.max(xi.norm() / y.norm());
        }
        if x.norm() > tiny {
            k8 = k8.max((&psi + &model.r * &xi).norm() / x.norm());
        }
    }
    out.k[0] = Some(k1);
    out.k[5] = Some(k6);
    out.k[6] = Some(k7);
    out.k[7] = Some(k8);
    Ok(out)
}

/// Compare stated and computed constants and pick the set the design uses.
pub fn compare(stated: &Bounds, computed: &Computed, choice: BoundsChoice) -> BoundsReport {
    let s = [
        stated.k1, stated.k2, stated.k3, stated.k4, stated.k5, stated.k6, stated.k7, stated.k8,
    ];
    const NAMES: [&str; 8] = ["k1", "k2", "k3", "k4", "k5", "k6", "k7", "k8"];
    let mut used = s;
    let rows = (0..8)
        .map(|k| {
            let c = computed.k[k];
            let (u, origin) = match (choice, c) {
                (BoundsChoice::Computed, Some(v)) => (v, Origin::Computed),
                _ => (s[k], Origin::Stated),
            };
            used[k] = u;
            BoundComparison {
                name: NAMES[k],
                stated: s[k],
                computed: c,
                violated: c.is_some_and(|c| s[k] < c - 1e-12 * c.abs().max(1.0)),
                loose: c.is_some_and(|c| s[k] > 2.0 * c + 1e-9),
                used: u,
                origin,
            }
        })
        .collect();
    BoundsReport {
        choice,
        samples_x: computed.samples_x,
        samples_xu: computed.samples_xu,
        rows,
        notes: computed.notes.clone(),
        used: Bounds {
            k1: used[0],
            k2: used[1],
            k3: used[2],
            k4: used[3],
            k5: used[4],
            k6: used[5],
            k7: used[6],
            k8: used[7],
            ev11: stated.ev11,
            ev21: stated.ev21,
        },
    }
}
