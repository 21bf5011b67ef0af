//! RawModel -> TsModel: sizes, names and expressions, each error naming its field.
//! Matrix sizes follow from the name lists: n_x = states, n_u = inputs, n_y = outputs.

use super::convert::{
    bad, check_name, expr, finite, known_keys, matrix, sized_matrix, vector, Bad,
};
use super::raw::{RawDesign, RawModel, RawPlant, RawPublished, RawRegion};
use crate::expr::Expr;
use crate::model::{
    Bounds, DesignChoices, Dominant, PlantSpec, PublishedGains, Region, Rule, TsModel,
};
use nalgebra::DMatrix;
use toml::Value;

/// Grid points per axis accepted in `[region]`, and the largest full grid (x and u) psi samples.
pub const MAX_POINTS: i64 = 1001;
/// See [`MAX_POINTS`].
pub const MAX_GRID: f64 = 1e7;

struct Sizes {
    nx: usize,
    nu: usize,
    ny: usize,
}

impl Sizes {
    fn x(&self) -> String {
        format!("n_x = {} states", self.nx)
    }
    fn xu(&self) -> String {
        format!("n_x = {} states, n_u = {} inputs", self.nx, self.nu)
    }
    fn yx(&self) -> String {
        format!("n_y = {} outputs, n_x = {} states", self.ny, self.nx)
    }
    fn xy(&self) -> String {
        format!("n_x = {} states, n_y = {} outputs", self.nx, self.ny)
    }
    fn ux(&self) -> String {
        format!("n_u = {} inputs, n_x = {} states", self.nu, self.nx)
    }
}

/// Every name of the file (states, inputs, outputs, premise, parameters) must be distinct:
/// they become FMU variable names.
#[derive(Default)]
struct Names {
    seen: Vec<(String, String)>,
}

impl Names {
    fn add(&mut self, name: &str, field: String) -> Result<(), Bad> {
        check_name(name, &field)?;
        if let Some((_, first)) = self.seen.iter().find(|(n, _)| n == name) {
            return bad(
                field,
                format!("duplicate name \"{name}\" (already used by {first})"),
            );
        }
        self.seen.push((name.to_string(), field));
        Ok(())
    }

    fn add_all(&mut self, names: &[String], field: &str) -> Result<(), Bad> {
        for (k, n) in names.iter().enumerate() {
            self.add(n, format!("{field}[{k}]"))?;
        }
        Ok(())
    }
}

fn strs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

/// The raw file into a [`TsModel`], table by table: the order of the steps fixes which error a
/// file with several faults reports first.
pub(super) fn assemble(raw: RawModel, text: &str) -> Result<TsModel, Bad> {
    let (n, mut names) = sizes_and_names(&raw)?;
    let (c, r) = output_matrices(&raw, &n)?;
    let premise = premise(&raw)?;
    let rules = rules(&raw, &n)?;
    let s = rules.len();
    let plant = match &raw.plant {
        Some(p) => Some(plant(p, &raw, &n, r.ncols(), &mut names)?),
        None => None,
    };
    let bounds = bounds(&raw.bounds)?;
    let design = design(&raw.design, &n)?;
    let published = match &raw.published {
        Some(p) => Some(published(p, &n, s)?),
        None => None,
    };
    let region = match &raw.region {
        Some(g) => Some(region(g, &n)?),
        None => None,
    };
    let mut unit_names: Vec<&str> = strs(&raw.states);
    unit_names.extend(strs(&raw.inputs));
    unit_names.extend(strs(&raw.outputs));
    if let Some(p) = &plant {
        unit_names.extend(p.parameters.iter().map(|(n, _)| n.as_str()));
    }
    let units = super::units::units(raw.units.as_ref(), &unit_names)?;

    Ok(TsModel {
        name: raw.name.clone(),
        description: raw.description.clone(),
        state_names: raw.states.clone(),
        input_names: raw.inputs.clone(),
        output_names: raw.outputs.clone(),
        premise_names: raw.premise.names.clone(),
        premise,
        rules,
        c,
        r,
        plant,
        bounds,
        design,
        published,
        region,
        units,
        source: text.to_string(),
    })
}

/// The model name, the sizes from the name lists, and the names so far (states, inputs,
/// outputs, premise), each distinct.
fn sizes_and_names(raw: &RawModel) -> Result<(Sizes, Names), Bad> {
    check_model_name(&raw.name)?;
    for (list, field) in [
        (&raw.states, "states"),
        (&raw.inputs, "inputs"),
        (&raw.outputs, "outputs"),
    ] {
        if list.is_empty() {
            return bad(field, "must name at least one variable");
        }
    }
    let n = Sizes {
        nx: raw.states.len(),
        nu: raw.inputs.len(),
        ny: raw.outputs.len(),
    };
    let mut names = Names::default();
    names.add_all(&raw.states, "states")?;
    names.add_all(&raw.inputs, "inputs")?;
    names.add_all(&raw.outputs, "outputs")?;
    names.add_all(&raw.premise.names, "premise.names")?;
    Ok((n, names))
}

/// C (n_y x n_x) and R (n_x rows, one column per model-error input xi) of (1).
fn output_matrices(raw: &RawModel, n: &Sizes) -> Result<(DMatrix<f64>, DMatrix<f64>), Bad> {
    let c = sized_matrix(&raw.c, n.ny, n.nx, "C", &n.yx())?;
    let r = matrix(&raw.r, "R")?;
    if r.nrows() != n.nx {
        return bad(
            "R",
            format!(
                "expected {} rows ({}), found {}x{}",
                n.nx,
                n.x(),
                r.nrows(),
                r.ncols()
            ),
        );
    }
    Ok((c, r))
}

/// The premise variables z(y), expressions of the outputs only.
fn premise(raw: &RawModel) -> Result<Vec<Expr>, Bad> {
    let outputs = strs(&raw.outputs);
    if raw.premise.expressions.len() != raw.premise.names.len() {
        return bad(
            "premise.expressions",
            format!(
                "expected {} expressions (one per premise name), found {}",
                raw.premise.names.len(),
                raw.premise.expressions.len()
            ),
        );
    }
    let premise_hint = format!(
        "premise variables must be measured: use only the output names ({})",
        outputs.join(", ")
    );
    raw.premise
        .expressions
        .iter()
        .enumerate()
        .map(|(k, s)| {
            expr(
                s,
                &outputs,
                &format!("premise.expressions[{k}]"),
                &premise_hint,
            )
        })
        .collect()
}

/// The rules (2): A_i, B_i and the membership h_i(z) of the premise names.
fn rules(raw: &RawModel, n: &Sizes) -> Result<Vec<Rule>, Bad> {
    if raw.rules.is_empty() {
        return bad("rules", "at least one rule is needed");
    }
    let premise_names = strs(&raw.premise.names);
    let membership_hint = if premise_names.is_empty() {
        "memberships may use only premise names; this file has no [premise]".to_string()
    } else {
        format!(
            "memberships may use only the premise names ({})",
            premise_names.join(", ")
        )
    };
    let mut rules = Vec::with_capacity(raw.rules.len());
    for (i, rr) in raw.rules.iter().enumerate() {
        let f = |what: &str| format!("rules[{i}].{what}");
        rules.push(Rule {
            a: sized_matrix(&rr.a, n.nx, n.nx, &f("A"), &n.x())?,
            b: sized_matrix(&rr.b, n.nx, n.nu, &f("B"), &n.xu())?,
            membership: expr(
                &rr.membership,
                &premise_names,
                &f("membership"),
                &membership_hint,
            )?,
        });
    }
    Ok(rules)
}

/// The model name ends up in FMU model identifiers and file names.
fn check_model_name(name: &str) -> Result<(), Bad> {
    let mut chars = name.chars();
    let ok = chars.next().is_some_and(|c| c.is_ascii_alphabetic())
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if ok {
        Ok(())
    } else {
        bad(
            "name",
            format!(
                "\"{name}\" must start with a letter and use only letters, digits, '_' and '-'"
            ),
        )
    }
}

fn plant(
    p: &RawPlant,
    raw: &RawModel,
    n: &Sizes,
    n_xi: usize,
    names: &mut Names,
) -> Result<PlantSpec, Bad> {
    let mut parameters = Vec::with_capacity(p.parameters.len());
    for (name, value) in &p.parameters {
        let field = format!("plant.parameters.{name}");
        names.add(name, field.clone())?;
        parameters.push((name.clone(), finite(*value, &field, "the value")?));
    }
    // Variable order of f and xi: states, inputs, parameters (sorted by name).
    let vars: Vec<&str> = raw
        .states
        .iter()
        .chain(&raw.inputs)
        .map(String::as_str)
        .chain(parameters.iter().map(|(n, _)| n.as_str()))
        .collect();
    let hint = "the plant may use state, input and parameter names";
    if p.f.len() != n.nx {
        return bad(
            "plant.f",
            format!(
                "expected {} expressions ({}), found {}",
                n.nx,
                n.x(),
                p.f.len()
            ),
        );
    }
    if p.xi.len() != n_xi {
        return bad(
            "plant.xi",
            format!(
                "expected {n_xi} expressions (one per column of R), found {}",
                p.xi.len()
            ),
        );
    }
    let compile = |list: &[String], field: &str| {
        list.iter()
            .enumerate()
            .map(|(k, s)| expr(s, &vars, &format!("{field}[{k}]"), hint))
            .collect::<Result<Vec<_>, _>>()
    };
    Ok(PlantSpec {
        f: compile(&p.f, "plant.f")?,
        xi: compile(&p.xi, "plant.xi")?,
        parameters,
        x0: vector(&p.x0, n.nx, "plant.x0", &n.x())?,
    })
}

fn bounds(b: &Bounds) -> Result<Bounds, Bad> {
    let items = [
        ("k1", b.k1),
        ("k2", b.k2),
        ("k3", b.k3),
        ("k4", b.k4),
        ("k5", b.k5),
        ("k6", b.k6),
        ("k7", b.k7),
        ("k8", b.k8),
        ("ev11", b.ev11),
        ("ev21", b.ev21),
    ];
    for (name, v) in items {
        let field = format!("bounds.{name}");
        finite(v, &field, "the value")?;
        // (22): k_i are bounds of norms, >= 0; E_v (30) bound the error region, > 0.
        let positive = name.starts_with("ev");
        if v < 0.0 || (positive && v == 0.0) {
            let want = if positive { "> 0" } else { ">= 0" };
            return bad(field, format!("must be {want}, found {v}"));
        }
    }
    Ok(*b)
}

fn design(d: &RawDesign, n: &Sizes) -> Result<DesignChoices, Bad> {
    let dominant = match &d.dominant {
        Value::String(s) if s == "mean" => Dominant::MeanOfRules,
        Value::Table(t) => {
            let expected = "unknown field, expected A or B";
            known_keys(t, &["A", "B"], "design.dominant", expected)?;
            let get = |k: &str| match t.get(k) {
                Some(v) => Ok(v),
                None => bad(
                    format!("design.dominant.{k}"),
                    "missing (a given dominant model needs A and B)",
                ),
            };
            Dominant::Given {
                a: sized_matrix(get("A")?, n.nx, n.nx, "design.dominant.A", &n.x())?,
                b: sized_matrix(get("B")?, n.nx, n.nu, "design.dominant.B", &n.xu())?,
            }
        }
        other => {
            return bad(
                "design.dominant",
                format!(
                    "expected \"mean\" (62) or a table {{ A = [[..]], B = [[..]] }}, found {other}"
                ),
            )
        }
    };
    let a_s = sized_matrix(
        &d.a_s,
        n.ny,
        n.ny,
        "design.As",
        &format!("n_y x n_y, n_y = {} outputs", n.ny),
    )?;
    for (name, v) in [("lambda", d.lambda), ("alpha", d.alpha)] {
        let field = format!("design.{name}");
        finite(v, &field, "the value")?;
        if v <= 0.0 {
            return bad(field, format!("must be > 0, found {v}"));
        }
    }
    Ok(DesignChoices {
        dominant,
        a_s,
        lambda: d.lambda,
        alpha: d.alpha,
        objective: d.objective,
    })
}

fn published(p: &RawPublished, n: &Sizes, s: usize) -> Result<PublishedGains, Bad> {
    let g = |v: &Option<Value>, field: &str| {
        v.as_ref()
            .map(|v| sized_matrix(v, n.nx, n.ny, field, &n.xy()))
            .transpose()
    };
    let Value::Array(ks) = &p.k else {
        return bad(
            "published.K",
            "expected a list of matrices, one K_i per rule",
        );
    };
    if ks.len() != s {
        return bad(
            "published.K",
            format!("expected {s} gains (one per rule), found {}", ks.len()),
        );
    }
    let k = ks
        .iter()
        .enumerate()
        .map(|(i, v)| sized_matrix(v, n.nu, n.nx, &format!("published.K[{i}]"), &n.ux()))
        .collect::<Result<Vec<DMatrix<f64>>, _>>()?;
    Ok(PublishedGains {
        g1: g(&p.g1, "published.G1")?,
        g2: g(&p.g2, "published.G2")?,
        k,
    })
}

fn region(g: &RawRegion, n: &Sizes) -> Result<Region, Bad> {
    let intervals =
        |v: &Value, count: usize, field: &str, what: &str| -> Result<Vec<[f64; 2]>, Bad> {
            let m = sized_matrix(v, count, 2, field, &format!("one [lo, hi] per {what}"))?;
            (0..count)
                .map(|i| {
                    let (lo, hi) = (m[(i, 0)], m[(i, 1)]);
                    if lo > hi {
                        bad(field, format!("row {i}: lo = {lo} > hi = {hi}"))
                    } else {
                        Ok([lo, hi])
                    }
                })
                .collect()
        };
    let x = intervals(&g.x, n.nx, "region.x", "state")?;
    let u = intervals(&g.u, n.nu, "region.u", "input")?;
    if !(2..=MAX_POINTS).contains(&g.points) {
        return bad(
            "region.points",
            format!("must be in 2..={MAX_POINTS}, found {}", g.points),
        );
    }
    let grid = (g.points as f64).powi((n.nx + n.nu) as i32);
    if grid > MAX_GRID {
        return bad(
            "region.points",
            format!(
                "{}^{} = {grid:.3e} grid points over x and u, more than {MAX_GRID:.0e}",
                g.points,
                n.nx + n.nu
            ),
        );
    }
    Ok(Region {
        x,
        u,
        points: g.points as usize,
    })
}
