//! The validated TS model (2) with the plant (1) it approximates.
//!
//! Naming follows docs/readings.md R1: `rules[i].a` is the rule matrix A_i of (2)/(61); the
//! blocks A_j^11.. of T A_j T^-1 live in the design crate, never here.

use crate::expr::Expr;
use nalgebra::DMatrix;

/// One rule i of (2): the local model (A_i, B_i) and its membership h_i(z).
#[derive(Debug, Clone)]
pub struct Rule {
    /// A_i (n_x x n_x).
    pub a: DMatrix<f64>,
    /// B_i (n_x x n_u).
    pub b: DMatrix<f64>,
    /// h_i(z), an expression in the premise variables.
    pub membership: Expr,
}

/// The memberships the runtime uses, made from the raw values `h[i] = h_i(z)` of the model
/// file, in place: `m_i = clamp(h_i, 0, 1)`, then `h_i = m_i / sum_j m_j`, or `h_i = 1/s` when
/// every `m_i` is 0. Inside the region the file was checked on, the raw memberships already are a
/// partition of unity and this changes nothing (when they sum to 1 exactly, bit for bit); outside
/// it, memberships that extrapolate (e.g. piecewise-linear ones) still give convex weights.
///
/// The one rule for every run-time use (observer (31), controller (34), psi (3)): call this, do
/// not re-implement it. `Err(i)`: raw `h[i]` is not finite (NaN or +-inf, e.g. a membership
/// evaluated outside its domain); `h` is then unchanged and the caller must refuse the value.
pub fn normalize_memberships(h: &mut [f64]) -> Result<(), usize> {
    if let Some(i) = h.iter().position(|v| !v.is_finite()) {
        return Err(i);
    }
    if h.is_empty() {
        return Ok(());
    }
    let mut sum = 0.0;
    for v in h.iter_mut() {
        *v = v.clamp(0.0, 1.0);
        sum += *v;
    }
    if sum == 0.0 {
        h.fill(1.0 / h.len() as f64);
    } else if sum != 1.0 {
        // (Dividing by exactly 1 would change nothing.)
        for v in h.iter_mut() {
            *v /= sum;
        }
    }
    Ok(())
}

/// Bounds of the Theorem as stated by the user: (22), ||xi|| <= k1 ||y||, ||psi + R xi|| <= k8 ||x||.
/// Unknown keys are refused (in the model file and in design.json).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    /// k1 of (22): ||xi|| <= k1 ||y||.
    pub k1: f64,
    /// k2 of (22).
    pub k2: f64,
    /// k3 of (22).
    pub k3: f64,
    /// k4 of (22).
    pub k4: f64,
    /// k5 of (22).
    pub k5: f64,
    /// k6 of (22).
    pub k6: f64,
    /// k7 of (22).
    pub k7: f64,
    /// k8 of (22): ||psi + R xi|| <= k8 ||x||.
    pub k8: f64,
    /// E_v^11 of (30).
    pub ev11: f64,
    /// E_v^21 of (30).
    pub ev21: f64,
}

/// The linear dominant model (5): given in the file or the mean of the rules (62).
#[derive(Debug, Clone)]
pub enum Dominant {
    /// The mean of the rules (62).
    MeanOfRules,
    /// Given in the file.
    Given {
        /// A of (5).
        a: DMatrix<f64>,
        /// B of (5).
        b: DMatrix<f64>,
    },
}

/// The controller LMI objective (55)-(58).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Objective {
    /// Any feasible point (docs/readings.md R16).
    Feasibility,
    /// Smallest gains.
    MinGain,
    /// Largest margin.
    MaxMargin,
}

/// Design choices of the file's `[design]` table.
#[derive(Debug, Clone)]
pub struct DesignChoices {
    /// The linear dominant model (5).
    pub dominant: Dominant,
    /// A_j^s (n_y x n_y) of (18)-(20), Hurwitz.
    pub a_s: DMatrix<f64>,
    /// lambda of the controller LMI (55)-(58).
    pub lambda: f64,
    /// alpha of the injection (19).
    pub alpha: f64,
    /// The controller LMI objective.
    pub objective: Objective,
}

/// Gains published with a model (the paper's (63)-(64)), available as an explicit override.
#[derive(Debug, Clone)]
pub struct PublishedGains {
    /// G1 (n_x x n_y) of (32), if published.
    pub g1: Option<DMatrix<f64>>,
    /// G2 (n_x x n_y) of (32), if published.
    pub g2: Option<DMatrix<f64>>,
    /// K_i, one n_u x n_x matrix per rule.
    pub k: Vec<DMatrix<f64>>,
}

/// The nonlinear plant (1): x' = f(x, u) + R xi, y = C x, with named scalar parameters.
#[derive(Debug, Clone)]
pub struct PlantSpec {
    /// f(x, u), n_x expressions in the state, input and parameter names.
    pub f: Vec<Expr>,
    /// xi (rows of R), expressions in the state, input and parameter names.
    pub xi: Vec<Expr>,
    /// Parameter names and default values (the example: c = 0.5 in xi = c x2).
    pub parameters: Vec<(String, f64)>,
    /// The initial state.
    pub x0: Vec<f64>,
}

/// A box region of the state and input space, sampled for psi (3) and the bounds a posteriori.
#[derive(Debug, Clone)]
pub struct Region {
    /// [lo, hi] per state.
    pub x: Vec<[f64; 2]>,
    /// [lo, hi] per input.
    pub u: Vec<[f64; 2]>,
    /// Grid points per axis.
    pub points: usize,
}

/// A validated TS model: sizes agree, memberships are a partition of unity on the region, C has full row rank.
#[derive(Debug, Clone)]
pub struct TsModel {
    /// The model's name (FMU model names derive from it).
    pub name: String,
    /// Free text.
    pub description: String,
    /// Names of x, u, y (FMU variable names and expression variables).
    pub state_names: Vec<String>,
    /// Names of u.
    pub input_names: Vec<String>,
    /// Names of y.
    pub output_names: Vec<String>,
    /// Premise variables z: names, and expressions in the output names (z is measured).
    pub premise_names: Vec<String>,
    /// The premise expressions, one per premise name.
    pub premise: Vec<Expr>,
    /// The rules of (2).
    pub rules: Vec<Rule>,
    /// C (n_y x n_x) of (1).
    pub c: DMatrix<f64>,
    /// R (n_x x n_xi) of (1).
    pub r: DMatrix<f64>,
    /// The nonlinear plant, if given (`[plant]`).
    pub plant: Option<PlantSpec>,
    /// The bounds of the Theorem.
    pub bounds: Bounds,
    /// `[design]`.
    pub design: DesignChoices,
    /// `[published]`, if given.
    pub published: Option<PublishedGains>,
    /// `[region]`, if given.
    pub region: Option<Region>,
    /// Units of states, inputs, outputs and plant parameters (`[units]`; empty: none given).
    pub units: crate::units::Units,
    /// The file text this model was read from (shipped in the FMU resources, hashed into the GUID).
    pub source: String,
}

impl TsModel {
    /// n_x, the number of states.
    pub fn nx(&self) -> usize {
        self.c.ncols()
    }
    /// n_y, the number of measured outputs.
    pub fn ny(&self) -> usize {
        self.c.nrows()
    }
    /// n_u, the number of inputs.
    pub fn nu(&self) -> usize {
        self.rules[0].b.ncols()
    }
    /// s, the number of rules.
    pub fn s(&self) -> usize {
        self.rules.len()
    }

    /// y = C x (1).
    pub fn output_into(&self, x: &[f64], y: &mut [f64]) {
        for (i, yi) in y.iter_mut().enumerate() {
            *yi = (0..x.len()).map(|j| self.c[(i, j)] * x[j]).sum();
        }
    }

    /// Premise variables z from the measured outputs y.
    pub fn premise_into(&self, y: &[f64], z: &mut [f64]) {
        for (zk, e) in z.iter_mut().zip(&self.premise) {
            *zk = e.eval(y);
        }
    }

    /// The weights h_i(z) the runtime uses: the raw memberships made convex by
    /// [`normalize_memberships`]. A non-finite raw membership makes every weight NaN (so that
    /// whatever is computed from them is NaN and reported, not a number).
    pub fn weights_into(&self, z: &[f64], h: &mut [f64]) {
        self.memberships_into(z, h);
        if normalize_memberships(h).is_err() {
            h.fill(f64::NAN);
        }
    }

    /// Raw memberships h_i(z) of (2), as the model file defines them (what the file checks test;
    /// the runtime uses [`TsModel::weights_into`]).
    pub fn memberships_into(&self, z: &[f64], h: &mut [f64]) {
        for (hi, rule) in h.iter_mut().zip(&self.rules) {
            *hi = rule.membership.eval(z);
        }
    }

    /// Names bound to the plant's f and xi expressions, in order: states, inputs, parameters.
    pub fn plant_variables(&self) -> Vec<&str> {
        let params = self
            .plant
            .iter()
            .flat_map(|p| p.parameters.iter().map(|(n, _)| n.as_str()));
        self.state_names
            .iter()
            .chain(&self.input_names)
            .map(String::as_str)
            .chain(params)
            .collect()
    }
}

impl PlantSpec {
    /// Length of the value vector of f and xi: n_x + n_u + parameters.
    pub fn n_values(&self, nu: usize) -> usize {
        self.x0.len() + nu + self.parameters.len()
    }

    /// Fill `vals` = [x, u, parameters] (length [`PlantSpec::n_values`]) for f and xi.
    pub fn values_into(&self, x: &[f64], u: &[f64], vals: &mut [f64]) {
        let params = self.parameters.iter().map(|(_, v)| *v);
        for (slot, v) in vals
            .iter_mut()
            .zip(x.iter().chain(u).copied().chain(params))
        {
            *slot = v;
        }
    }
}

mod schedule;
pub use schedule::{NonFinite, Schedule};
