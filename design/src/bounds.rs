//! The Theorem's bounds verified a posteriori: the mismatch constants of (22),
//! `||xi|| <= k1 ||y||` and `||psi + R xi|| <= k8 ||x||` (docs/certificate.md, section 2).
//!
//! Since z is measured and shared by plant and observer, `e_delta = T (A_z - A_j) T^-1 e_v` by
//! (14)/(17) (the u terms cancel). The memberships are clamped and renormalised, so `A_z - A_j`
//! is a convex combination of `A_i - A_j` and the norm of each block is at most its largest
//! value at a vertex: `k2..k5 = max_i ||block(T (A_i - A_j) T^-1)||` are proved upper bounds
//! (method `vertices`). k1, k6, k7, k8 are proved by interval arithmetic ([`crate::rigorous`]).
//! The grid of the region only gives sampled maxima: lower estimates, used to flag a stated
//! bound that is violated, never as a certificate.

use crate::error::DesignError;
use crate::linalg::norm2;
use crate::sampling::{Grid, Sampler};
use crate::transform::{DominantModel, Transform};
use nalgebra::DMatrix;
use serde::Serialize;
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
    /// The proved upper bound (None where the model lacks the data).
    pub computed: Option<f64>,
    /// How `computed` was proved.
    pub method: String,
    /// The largest value seen on the region grid: a lower estimate of the supremum.
    pub sampled: Option<f64>,
    /// `used >= computed`: the bound the design uses is proved.
    pub proved: bool,
    /// stated < sampled maximum: the stated bound does not hold on the region.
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
    /// `max ||C x||` over the region.
    pub y_max: Option<f64>,
    /// Why some constants could not be computed (no region, no plant).
    pub notes: Vec<String>,
    #[serde(skip)]
    pub used: Bounds,
}

/// The constants computed on the grid (None where the model lacks the data).
#[derive(Debug, Clone, Default)]
pub struct Computed {
    /// Proved upper bounds.
    pub k: [Option<f64>; 8],
    /// How each was proved.
    pub method: [String; 8],
    /// Sampled maxima on the grid (lower estimates).
    pub sampled: [Option<f64>; 8],
    /// `max ||C x||` over the region box (at its vertices).
    pub y_max: Option<f64>,
    /// No plant: the stated k1 is the Theorem's hypothesis on the unknown xi.
    pub hypothesis_k1: bool,
    pub samples_x: usize,
    pub samples_xu: usize,
    pub notes: Vec<String>,
}

const GRID_CAP: usize = 200_000;

/// The constants: proved ones (vertices, then [`upper_bounds`]) and the sampled maxima.
pub fn compute(
    model: &TsModel,
    tr: &Transform,
    dom: &DominantModel,
) -> Result<Computed, DesignError> {
    let mut out = Computed::default();
    vertex_bounds(model, tr, dom, &mut out);
    if model.plant.is_none() {
        no_plant_bounds(model, &mut out);
    }
    let Some(region) = &model.region else {
        out.notes.push(
            "the model has no [region]: y_max is unbounded and the plant's constants cannot be computed"
                .into(),
        );
        return Ok(out);
    };
    crate::rigorous::check_region(model, region)?;
    let nx = model.nx();
    let mut sampler = Sampler::new(model)?;
    // k2..k5 over x only. (A diagnostic only: skipped where even 2 points per axis exceed the cap.)
    if 2f64.powi(nx as i32) <= GRID_CAP as f64 {
        let grid = Grid::new(&region.x, region.points, GRID_CAP);
        let k25 = sampler.k25(tr, dom, &grid)?;
        out.samples_x = grid.total;
        for (k, v) in k25.iter().enumerate() {
            out.sampled[1 + k] = Some(*v);
        }
    }
    out.y_max = Some(y_max(&model.c, &region.x));
    let Some(plant) = &model.plant else {
        return Ok(out);
    };
    let (samples, [k1, k6, k7, k8]) = sampler.plant(tr, plant, region, GRID_CAP)?;
    out.samples_xu = samples;
    out.sampled[0] = Some(k1);
    out.sampled[5] = Some(k6);
    out.sampled[6] = Some(k7);
    out.sampled[7] = Some(k8);
    upper_bounds(model, tr, &mut out)?;
    Ok(out)
}

/// k2..k5: the memberships are a convex combination, so each block's norm is at most its
/// largest value at a vertex (a rule).
fn vertex_bounds(model: &TsModel, tr: &Transform, dom: &DominantModel, out: &mut Computed) {
    let mut kv = [0.0f64; 4];
    for r in &model.rules {
        let d = tr.blocks(&(&r.a - &dom.a));
        for (k, blk) in [&d.a11, &d.a12, &d.a21, &d.a22].iter().enumerate() {
            kv[k] = kv[k].max(norm2(blk));
        }
    }
    for (k, v) in kv.iter().enumerate() {
        out.k[1 + k] = Some(*v);
        out.method[1 + k] = format!("vertices: max over the {} rules", model.s());
    }
}

/// The TS model is the plant: psi (3) = 0; xi is unknown, so k1 is the Theorem's hypothesis
/// and ||psi + R xi|| = ||R xi|| <= ||R|| k1 ||C|| ||x|| gives k8.
fn no_plant_bounds(model: &TsModel, out: &mut Computed) {
    out.notes.push(
        "the model has no [plant]: the TS model is the plant (psi = 0, k6 = k7 = 0); k1 is the \
         stated hypothesis on xi and k8 = ||R|| ||C|| k1"
            .into(),
    );
    out.hypothesis_k1 = true;
    for k in [5, 6] {
        out.k[k] = Some(0.0);
        out.method[k] = "no [plant]: psi = 0".into();
    }
    out.k[7] = Some(norm2(&model.r) * norm2(&model.c) * model.bounds.k1);
    out.method[7] = "no [plant]: ||R|| ||C|| k1 (stated k1)".into();
}

/// `max ||C x||` over the box: a convex function's maximum is at a vertex (enumerated up to
/// n_x = 20; beyond, the triangle inequality over the columns).
pub fn y_max(c: &DMatrix<f64>, x: &[[f64; 2]]) -> f64 {
    let nx = x.len();
    if nx > 20 {
        return (0..nx)
            .map(|j| c.column(j).norm() * x[j][0].abs().max(x[j][1].abs()))
            .sum();
    }
    let mut best = 0.0f64;
    let mut v = DMatrix::zeros(nx, 1);
    for mask in 0..(1usize << nx) {
        for (j, r) in x.iter().enumerate() {
            v[j] = r[(mask >> j) & 1];
        }
        best = best.max((c * &v).norm());
    }
    best
}

/// k1, k6, k7, k8 proved by interval arithmetic over the region.
fn upper_bounds(model: &TsModel, tr: &Transform, out: &mut Computed) -> Result<(), DesignError> {
    // Exact sector-nonlinearity models first: psi = 0 symbolically, xi = M x exactly.
    let ex = crate::symbolic::analyse(model);
    // A proved upper bound of ||M||_2: the smaller of the rigorous magnitude bound and the
    // floating-point SVD with a slack far above its error.
    let up_norm = |m: &DMatrix<f64>| {
        let mag: Vec<f64> = (0..m.nrows())
            .flat_map(|r| (0..m.ncols()).map(move |c| (r, c)))
            .map(|(r, c)| m[(r, c)].abs())
            .collect();
        let rig = crate::interval::spectral_up(&mag, m.nrows(), m.ncols());
        rig.min(norm2(m) * (1.0 + 1e-12) + 1e-300)
    };
    let mut exact = [None, None, None, None];
    if ex.psi_zero {
        let why = format!("symbolic: psi = 0 ({})", ex.reason);
        exact[1] = Some((0.0, why.clone()));
        exact[2] = Some((0.0, why));
        if let Some(m) = &ex.xi_linear {
            exact[3] = Some((
                up_norm(&(&model.r * m)),
                "symbolic: psi = 0, xi = M x exactly: ||R M||".to_string(),
            ));
        }
    }
    if let Some(m) = &ex.xi_linear {
        // xi = M x = M' C x when M = M' C exactly: ||xi|| <= ||M'|| ||y||.
        let cct = &model.c * model.c.transpose();
        if let Some(cp) = cct.try_inverse().map(|i| model.c.transpose() * i) {
            let mp = m * cp;
            if (&mp * &model.c - m).amax() == 0.0 {
                exact[0] = Some((
                    up_norm(&mp),
                    "symbolic: xi = M' y exactly: ||M'||".to_string(),
                ));
            }
        }
    }
    let r = if exact.iter().all(|e| e.is_some()) {
        None
    } else {
        Some(crate::rigorous::rigorous(model, &tr.t, tr.n1)?)
    };
    for (slot, k) in [0, 5, 6, 7].into_iter().enumerate() {
        let (v, m) = match (&exact[slot], &r) {
            (Some((v, m)), _) => (*v, m.clone()),
            (None, Some(r)) => {
                let b = [&r.k1, &r.k6, &r.k7, &r.k8][slot];
                (b.value, b.method.clone())
            }
            (None, None) => unreachable!("rigorous bounds computed when a symbolic one is missing"),
        };
        out.k[k] = Some(v);
        out.method[k] = m;
    }
    Ok(())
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
            let sampled = computed.sampled[k];
            let (u, origin) = match (choice, c) {
                (BoundsChoice::Computed, Some(v)) => (v, Origin::Computed),
                _ => (s[k], Origin::Stated),
            };
            used[k] = u;
            BoundComparison {
                name: NAMES[k],
                stated: s[k],
                computed: c,
                method: if c.is_some() {
                    computed.method[k].clone()
                } else if k == 0 && computed.hypothesis_k1 {
                    "hypothesis of the Theorem (no [plant]: xi unknown)".into()
                } else {
                    "not computed".into()
                },
                sampled,
                proved: c.is_some_and(|c| u >= c && u.is_finite())
                    || (k == 0 && computed.hypothesis_k1 && u.is_finite()),
                violated: sampled.is_some_and(|c| s[k] < c - 1e-12 * c.abs().max(1.0)),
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
        y_max: computed.y_max,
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
