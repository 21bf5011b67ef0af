//! Exact TS models: proves psi (3) = 0 identically when the plant's f is the convex sum of the
//! rules (a sector-nonlinearity model), and reads a linear xi exactly.
//!
//! Every expression is expanded into a polynomial whose unknowns are the states, the inputs and
//! the non-polynomial subexpressions (`sin(x2)`, `tanh(y1)`, ...: atoms, keyed by their expanded
//! argument). Coefficients are intervals with outward rounding that stay points while the
//! arithmetic is exact ([`crate::interval`]), so "every coefficient of `f - sum_i m_i (A_i x +
//! B_i u)` is the point 0" is a proof that psi = 0, given that the memberships m_i sum to 1
//! identically and lie in [0, 1] on the region (then the clamped, renormalised h_i equal m_i).
//! Anything that does not expand (division by a non-constant, a non-integer power) is an atom;
//! the worst case is "not proved", never a wrong "proved".

use crate::interval::Interval;
use nalgebra::DMatrix;
use std::cell::RefCell;
use std::collections::{BTreeMap, HashMap};
use ts_model::expr::{Expr, ExprScalar};
use ts_model::TsModel;

/// A monomial: (atom, power) sorted by atom.
type Mono = Vec<(u32, u32)>;

/// A polynomial in the atoms with interval coefficients.
#[derive(Clone, Debug, Default)]
struct Poly(BTreeMap<Mono, Interval>);

/// The exact form of an atom: function name and its expanded arguments (coefficient bits).
type AtomKey = (String, Vec<Vec<(Mono, (u64, u64))>>);

thread_local! {
    // Offline design only (never in an FMU): atoms of the current analysis.
    static ATOMS: RefCell<HashMap<AtomKey, u32>> = RefCell::new(HashMap::new());
}

fn atom(name: &str, args: &[&Poly]) -> Poly {
    let key: AtomKey = (
        name.to_string(),
        args.iter()
            .map(|p| {
                p.0.iter()
                    .map(|(m, c)| (m.clone(), (c.lo.to_bits(), c.hi.to_bits())))
                    .collect()
            })
            .collect(),
    );
    let id = ATOMS.with(|a| {
        let mut a = a.borrow_mut();
        let n = a.len() as u32;
        *a.entry(key).or_insert(n + 1_000_000)
    });
    Poly::var(id)
}

impl Poly {
    fn constant(c: Interval) -> Poly {
        let mut m = BTreeMap::new();
        if !c.is_zero() {
            m.insert(Vec::new(), c);
        }
        Poly(m)
    }
    fn var(id: u32) -> Poly {
        let mut m = BTreeMap::new();
        m.insert(vec![(id, 1)], Interval::point(1.0));
        Poly(m)
    }
    fn as_constant(&self) -> Option<Interval> {
        match self.0.len() {
            0 => Some(Interval::point(0.0)),
            1 => self.0.get(&Vec::new()).copied(),
            _ => None,
        }
    }
    fn add(&self, o: &Poly) -> Poly {
        let mut out = self.0.clone();
        for (m, c) in &o.0 {
            let v = match out.get(m) {
                Some(a) => a.add(c),
                None => *c,
            };
            if v.is_zero() {
                out.remove(m);
            } else {
                out.insert(m.clone(), v);
            }
        }
        Poly(out)
    }
    fn scale(&self, c: &Interval) -> Poly {
        if c.is_zero() {
            return Poly::default();
        }
        Poly(self.0.iter().map(|(m, a)| (m.clone(), a.mul(c))).collect())
    }
    fn mul(&self, o: &Poly) -> Poly {
        let mut out = Poly::default();
        for (ma, ca) in &self.0 {
            for (mb, cb) in &o.0 {
                let mut m: BTreeMap<u32, u32> = ma.iter().copied().collect();
                for (k, p) in mb {
                    *m.entry(*k).or_insert(0) += p;
                }
                let mut t = BTreeMap::new();
                t.insert(m.into_iter().collect::<Mono>(), ca.mul(cb));
                out = out.add(&Poly(t));
            }
        }
        out
    }
    fn is_zero(&self) -> bool {
        self.0.is_empty()
    }
}

/// A symbolic value for [`Expr::eval_with`].
#[derive(Clone, Debug)]
struct Sym(Poly);

/// A function of an expanded argument is an atom (also for a constant argument: its value is
/// not needed for the identity).
fn func(name: &str, a: &Sym) -> Sym {
    Sym(atom(name, &[&a.0]))
}

impl ExprScalar for Sym {
    fn constant(c: f64) -> Self {
        Sym(Poly::constant(Interval::point(c)))
    }
    fn neg(&self) -> Self {
        Sym(self.0.scale(&Interval::point(-1.0)))
    }
    fn add(&self, b: &Self) -> Self {
        Sym(self.0.add(&b.0))
    }
    fn sub(&self, b: &Self) -> Self {
        Sym(self.0.add(&b.neg().0))
    }
    fn mul(&self, b: &Self) -> Self {
        Sym(self.0.mul(&b.0))
    }
    fn div(&self, b: &Self) -> Self {
        match b.0.as_constant() {
            Some(c) if !c.contains(0.0) => Sym(self.0.scale(&Interval::point(1.0).div(&c))),
            _ => Sym(atom("/", &[&self.0, &b.0])),
        }
    }
    fn pow(&self, b: &Self) -> Self {
        match b.0.as_constant() {
            Some(c) if c.is_point() && c.lo >= 0.0 && c.lo <= 16.0 && c.lo.fract() == 0.0 => {
                let mut out = Sym::constant(1.0);
                for _ in 0..c.lo as u32 {
                    out = out.mul(self);
                }
                out
            }
            _ => Sym(atom("^", &[&self.0, &b.0])),
        }
    }
    fn atan2(&self, b: &Self) -> Self {
        Sym(atom("atan2", &[&self.0, &b.0]))
    }
    fn min(&self, b: &Self) -> Self {
        Sym(atom("min", &[&self.0, &b.0]))
    }
    fn max(&self, b: &Self) -> Self {
        Sym(atom("max", &[&self.0, &b.0]))
    }
    fn sin(&self) -> Self {
        func("sin", self)
    }
    fn cos(&self) -> Self {
        func("cos", self)
    }
    fn tan(&self) -> Self {
        func("tan", self)
    }
    fn asin(&self) -> Self {
        func("asin", self)
    }
    fn acos(&self) -> Self {
        func("acos", self)
    }
    fn atan(&self) -> Self {
        func("atan", self)
    }
    fn sinh(&self) -> Self {
        func("sinh", self)
    }
    fn cosh(&self) -> Self {
        func("cosh", self)
    }
    fn tanh(&self) -> Self {
        func("tanh", self)
    }
    fn exp(&self) -> Self {
        func("exp", self)
    }
    fn ln(&self) -> Self {
        func("ln", self)
    }
    fn log10(&self) -> Self {
        func("log10", self)
    }
    fn sqrt(&self) -> Self {
        func("sqrt", self)
    }
    fn abs(&self) -> Self {
        func("abs", self)
    }
    fn sign(&self) -> Self {
        func("sign", self)
    }
    fn floor(&self) -> Self {
        func("floor", self)
    }
    fn ceil(&self) -> Self {
        func("ceil", self)
    }
}

/// What the symbolic analysis proved.
#[derive(Debug, Clone)]
pub struct Exactness {
    /// psi (3) = 0 identically on the region.
    pub psi_zero: bool,
    /// Why not (or how).
    pub reason: String,
    /// `xi = M x` exactly (M: n_xi x n_x), when xi is linear in the states alone.
    pub xi_linear: Option<DMatrix<f64>>,
}

/// Values by name for one expression.
fn bind(e: &Expr, env: &HashMap<String, Sym>) -> Option<Vec<Sym>> {
    e.variables().iter().map(|n| env.get(n).cloned()).collect()
}

fn eval(e: &Expr, env: &HashMap<String, Sym>) -> Option<Sym> {
    let vars = bind(e, env)?;
    let mut stack = Vec::new();
    Some(e.eval_with(&vars, &mut stack))
}

/// Memberships within [0, 1] on the region's x box, by interval evaluation (premises of y = C x).
fn memberships_in_unit(model: &TsModel) -> Result<(), String> {
    let Some(region) = &model.region else {
        return Err("no [region]".into());
    };
    let mut env: HashMap<String, Interval> = HashMap::new();
    for (j, n) in model.state_names.iter().enumerate() {
        env.insert(n.clone(), Interval::new(region.x[j][0], region.x[j][1]));
    }
    for (k, n) in model.input_names.iter().enumerate() {
        let r = region.u.get(k).copied().unwrap_or([0.0, 0.0]);
        env.insert(n.clone(), Interval::new(r[0], r[1]));
    }
    for (r, n) in model.output_names.iter().enumerate() {
        let mut y = Interval::point(0.0);
        for (j, sn) in model.state_names.iter().enumerate() {
            y = y.add(&env[sn].scale(model.c[(r, j)]));
        }
        env.insert(n.clone(), y);
    }
    if let Some(p) = &model.plant {
        for (n, v) in &p.parameters {
            env.insert(n.clone(), Interval::point(*v));
        }
    }
    let ev = |e: &Expr, env: &HashMap<String, Interval>| -> Option<Interval> {
        let vars: Option<Vec<Interval>> =
            e.variables().iter().map(|n| env.get(n).copied()).collect();
        let mut st = Vec::new();
        Some(e.eval_with(&vars?, &mut st))
    };
    for (k, (n, e)) in model.premise_names.iter().zip(&model.premise).enumerate() {
        let z = ev(e, &env).ok_or_else(|| format!("premise {} uses an unknown name", k + 1))?;
        env.insert(n.clone(), z);
    }
    for (i, r) in model.rules.iter().enumerate() {
        let m = ev(&r.membership, &env)
            .ok_or_else(|| format!("membership {} uses an unknown name", i + 1))?;
        if !(m.lo >= 0.0 && m.hi <= 1.0) {
            return Err(format!(
                "membership {} is not provably in [0, 1] on the region ({:?})",
                i + 1,
                (m.lo, m.hi)
            ));
        }
    }
    Ok(())
}

/// Prove psi = 0 and read xi = M x where the expressions allow it.
pub fn analyse(model: &TsModel) -> Exactness {
    ATOMS.with(|a| a.borrow_mut().clear());
    let (nx, nu) = (model.nx(), model.nu());
    let no = |reason: String| Exactness {
        psi_zero: false,
        reason,
        xi_linear: None,
    };
    let Some(plant) = &model.plant else {
        return no("no [plant]".into());
    };
    let mut env: HashMap<String, Sym> = HashMap::new();
    for (j, n) in model.state_names.iter().enumerate() {
        env.insert(n.clone(), Sym(Poly::var(j as u32)));
    }
    for (k, n) in model.input_names.iter().enumerate() {
        env.insert(n.clone(), Sym(Poly::var((nx + k) as u32)));
    }
    for (r, n) in model.output_names.iter().enumerate() {
        let mut y = Poly::default();
        for j in 0..nx {
            y = y.add(&Poly::var(j as u32).scale(&Interval::point(model.c[(r, j)])));
        }
        env.insert(n.clone(), Sym(y));
    }
    for (n, v) in &plant.parameters {
        env.insert(n.clone(), Sym::constant(*v));
    }
    let xi_linear = xi_matrix(model, &env);
    for (n, e) in model.premise_names.iter().zip(&model.premise) {
        let Some(z) = eval(e, &env) else {
            return no(format!("premise {n} uses an unknown name"));
        };
        env.insert(n.clone(), z);
    }
    let mut m = Vec::new();
    for (i, r) in model.rules.iter().enumerate() {
        let Some(v) = eval(&r.membership, &env) else {
            return no(format!("membership {} uses an unknown name", i + 1));
        };
        m.push(v.0);
    }
    let sum = m
        .iter()
        .fold(Poly::constant(Interval::point(-1.0)), |a, b| a.add(b));
    if !sum.is_zero() {
        return Exactness {
            xi_linear,
            ..no("the memberships do not sum to 1 identically".into())
        };
    }
    if let Err(e) = memberships_in_unit(model) {
        return Exactness { xi_linear, ..no(e) };
    }
    for k in 0..nx {
        let Some(f) = eval(&plant.f[k], &env) else {
            return no(format!("f[{}] uses an unknown name", k + 1));
        };
        let mut psi = f.0;
        for (i, r) in model.rules.iter().enumerate() {
            let mut row = Poly::default();
            for j in 0..nx {
                row = row.add(&Poly::var(j as u32).scale(&Interval::point(r.a[(k, j)])));
            }
            for j in 0..nu {
                row = row.add(&Poly::var((nx + j) as u32).scale(&Interval::point(r.b[(k, j)])));
            }
            psi = psi.add(&m[i].mul(&row).scale(&Interval::point(-1.0)));
        }
        if !psi.is_zero() {
            return Exactness {
                xi_linear,
                ..no(format!(
                    "f[{}] - sum_i h_i (A_i x + B_i u) does not cancel exactly ({} terms remain)",
                    k + 1,
                    psi.0.len()
                ))
            };
        }
    }
    Exactness {
        psi_zero: true,
        reason:
            "f = sum_i h_i (A_i x + B_i u) identically (memberships sum to 1 and lie in [0, 1] \
                 on the region)"
                .into(),
        xi_linear,
    }
}

/// `xi = M x` with exact point coefficients, when every xi is linear in the states alone.
fn xi_matrix(model: &TsModel, env: &HashMap<String, Sym>) -> Option<DMatrix<f64>> {
    let plant = model.plant.as_ref()?;
    let nx = model.nx();
    let mut m = DMatrix::zeros(plant.xi.len(), nx);
    for (r, e) in plant.xi.iter().enumerate() {
        let p = eval(e, env)?.0;
        for (mono, c) in &p.0 {
            match mono.as_slice() {
                [(j, 1)] if (*j as usize) < nx && c.is_point() => m[(r, *j as usize)] = c.lo,
                _ => return None,
            }
        }
    }
    Some(m)
}
