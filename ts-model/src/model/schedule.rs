//! The scheduling of the TS model on the measured output: y = C x, z(y), h(z), A_z, B_z.
//!
//! z is measured (premise expressions of y), so A_z = sum_i h_i(z) A_i and B_z are known to the
//! observer (31) and the controller (34); psi (3) needs the same h(z). One binding rule: the
//! premise is compiled against the output names and the memberships against the premise names,
//! independent of the order the model file's parser chose.

use super::{normalize_memberships, TsModel};
use crate::expr::Expr;

/// A value that is not finite, with the quantity and index it was found at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NonFinite {
    /// What was computed (`"z (premise of y)"`, `"h (memberships)"`).
    pub quantity: &'static str,
    /// Its 0-based index.
    pub index: usize,
    /// The value found.
    pub value: f64,
}

/// y -> z(y), h(z), A_z, B_z, allocation-free after [`Schedule::new`].
///
/// The result depends on y only, so [`Schedule::update`] with the same y (same bits) as the last
/// successful call reuses it: a co-simulation master calls control() and step() with one y.
#[derive(Debug, Clone)]
pub struct Schedule {
    nx: usize,
    ny: usize,
    nu: usize,
    /// A_i (s x n_x x n_x), B_i (s x n_x x n_u), C (n_y x n_x), row-major.
    a: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    premise: Vec<Expr>,
    memberships: Vec<Expr>,
    z: Vec<f64>,
    h: Vec<f64>,
    az: Vec<f64>,
    bz: Vec<f64>,
    /// The y (bit patterns) of the last successful update, when `valid`.
    y_bits: Vec<u64>,
    valid: bool,
}

impl Schedule {
    /// The schedule of `model`; the error names the model and the part that does not fit.
    pub fn new(model: &TsModel) -> Result<Schedule, String> {
        let (nx, ny, nu) = (model.nx(), model.ny(), model.nu());
        let nz = model.premise.len();
        if model.premise_names.len() != nz {
            return Err(format!(
                "model {}: {} premise names but {} premise expressions",
                model.name,
                model.premise_names.len(),
                nz
            ));
        }
        let (premise, memberships) = compile_premise_and_memberships(model)?;
        let (a, b) = flatten_rules(model)?;
        let c = (0..ny)
            .flat_map(|r| (0..nx).map(move |col| (r, col)))
            .map(|ij| model.c[ij])
            .collect();
        let s = model.s();
        Ok(Schedule {
            nx,
            ny,
            nu,
            a,
            b,
            c,
            premise,
            memberships,
            z: vec![0.0; nz],
            h: vec![0.0; s],
            az: vec![0.0; nx * nx],
            bz: vec![0.0; nx * nu],
            y_bits: vec![0; ny],
            valid: false,
        })
    }

    /// y = C x (1) into `y` (length n_y).
    pub fn output(&self, x: &[f64], y: &mut [f64]) {
        let nx = self.nx;
        for (i, yi) in y.iter_mut().enumerate().take(self.ny) {
            let row = &self.c[i * nx..(i + 1) * nx];
            let mut acc = 0.0;
            for (cij, xj) in row.iter().zip(x) {
                acc += cij * xj;
            }
            *yi = acc;
        }
    }

    /// z = premise(y), h_i(z) (clamped and renormalised by [`normalize_memberships`]), A_z, B_z.
    /// A non-finite z or raw h is refused; the schedule is then invalid until the next success.
    pub fn update(&mut self, y: &[f64]) -> Result<(), NonFinite> {
        if self.valid && self.y_bits.iter().zip(y).all(|(b, v)| *b == v.to_bits()) {
            return Ok(());
        }
        self.valid = false;
        for (zj, ex) in self.z.iter_mut().zip(&self.premise) {
            *zj = ex.eval(y);
        }
        if let Some(index) = self.z.iter().position(|v| !v.is_finite()) {
            return Err(NonFinite {
                quantity: "z (premise of y)",
                index,
                value: self.z[index],
            });
        }
        for (hi, ex) in self.h.iter_mut().zip(&self.memberships) {
            *hi = ex.eval(&self.z);
        }
        normalize_memberships(&mut self.h).map_err(|index| NonFinite {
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
        for (b, v) in self.y_bits.iter_mut().zip(y) {
            *b = v.to_bits();
        }
        self.valid = true;
        Ok(())
    }

    /// C (n_y x n_x), row-major.
    pub fn c(&self) -> &[f64] {
        &self.c
    }
    /// z of the last update.
    pub fn z(&self) -> &[f64] {
        &self.z
    }
    /// The weights h_i(z) of the last update.
    pub fn h(&self) -> &[f64] {
        &self.h
    }
    /// A_z = sum_i h_i A_i (n_x x n_x, row-major) of the last successful update.
    pub fn az(&self) -> &[f64] {
        &self.az
    }
    /// B_z = sum_i h_i B_i (n_x x n_u, row-major) of the last successful update.
    pub fn bz(&self) -> &[f64] {
        &self.bz
    }
    /// A_i (n_x x n_x, row-major).
    pub fn a_rule(&self, i: usize) -> &[f64] {
        let n = self.nx * self.nx;
        &self.a[i * n..(i + 1) * n]
    }
    /// B_i (n_x x n_u, row-major).
    pub fn b_rule(&self, i: usize) -> &[f64] {
        let n = self.nx * self.nu;
        &self.b[i * n..(i + 1) * n]
    }
}

/// The premise against the output names, the memberships against the premise names.
fn compile_premise_and_memberships(model: &TsModel) -> Result<(Vec<Expr>, Vec<Expr>), String> {
    let outputs: Vec<&str> = model.output_names.iter().map(String::as_str).collect();
    let premise_names: Vec<&str> = model.premise_names.iter().map(String::as_str).collect();
    let premise = model
        .premise
        .iter()
        .enumerate()
        .map(|(j, e)| {
            Expr::parse(e.source(), &outputs)
                .map_err(|err| format!("model {}: premise[{j}]: {err}", model.name))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let memberships = model
        .rules
        .iter()
        .enumerate()
        .map(|(i, r)| {
            Expr::parse(r.membership.source(), &premise_names)
                .map_err(|err| format!("model {}: rule {} membership: {err}", model.name, i + 1))
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok((premise, memberships))
}

/// A_i and B_i of every rule, row-major and rule after rule, checking their shapes.
fn flatten_rules(model: &TsModel) -> Result<(Vec<f64>, Vec<f64>), String> {
    let (nx, nu, s) = (model.nx(), model.nu(), model.s());
    let mut a = Vec::with_capacity(s * nx * nx);
    let mut b = Vec::with_capacity(s * nx * nu);
    for (i, rule) in model.rules.iter().enumerate() {
        if rule.a.shape() != (nx, nx) || rule.b.shape() != (nx, nu) {
            return Err(format!(
                "model {}: rule {}: A is {:?}, B is {:?}, expected ({nx}, {nx}) and ({nx}, {nu})",
                model.name,
                i + 1,
                rule.a.shape(),
                rule.b.shape()
            ));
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
    Ok((a, b))
}
