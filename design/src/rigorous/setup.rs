//! The model bound by name for the rigorous evaluator: the checks of the region, T and the
//! plant against the model, and each expression's variables as indices into one environment.

use crate::error::DesignError;
use nalgebra::DMatrix;
use ts_model::expr::Expr;
use ts_model::model::{PlantSpec, Region};
use ts_model::TsModel;

/// An expression and the environment indices of its variables.
pub(super) struct Bound<'a> {
    pub(super) expr: &'a Expr,
    pub(super) idx: Vec<usize>,
}

pub(super) struct Setup<'a> {
    pub(super) nx: usize,
    pub(super) nu: usize,
    pub(super) ny: usize,
    pub(super) n1: usize,
    pub(super) nxi: usize,
    pub(super) s: usize,
    pub(super) premise: Vec<Bound<'a>>,
    pub(super) member: Vec<Bound<'a>>,
    pub(super) f: Vec<Bound<'a>>,
    pub(super) xi: Vec<Bound<'a>>,
    pub(super) c: DMatrix<f64>,
    pub(super) r: DMatrix<f64>,
    pub(super) t: DMatrix<f64>,
    pub(super) a: Vec<DMatrix<f64>>,
    pub(super) b: Vec<DMatrix<f64>>,
    pub(super) params: Vec<f64>,
    /// env layout: x, u, y, z, parameters.
    pub(super) oy: usize,
    pub(super) oz: usize,
    pub(super) op: usize,
    pub(super) xbox: Vec<[f64; 2]>,
    pub(super) ubox: Vec<[f64; 2]>,
}

impl<'a> Setup<'a> {
    pub(super) fn new(
        model: &'a TsModel,
        t: &DMatrix<f64>,
        n1: usize,
    ) -> Result<Setup<'a>, DesignError> {
        let region = model.region.as_ref().ok_or_else(|| {
            DesignError::Bounds("rigorous bounds need the model's [region]".into())
        })?;
        let plant = model.plant.as_ref().ok_or_else(|| {
            DesignError::Bounds("rigorous bounds need the model's [plant] (f, xi)".into())
        })?;
        check_sizes(model, region, plant, t, n1)?;
        let (nx, nu, ny) = (model.nx(), model.nu(), model.ny());
        let names = env_names(model, plant);
        let premise = bind_all(&names, &model.premise, "premise")?;
        let member = bind_all(
            &names,
            model.rules.iter().map(|r| &r.membership),
            "membership",
        )?;
        let f = bind_all(&names, &plant.f, "plant f")?;
        let xi = bind_all(&names, &plant.xi, "plant xi")?;
        let nz = model.premise.len();
        Ok(Setup {
            nx,
            nu,
            ny,
            n1,
            nxi: plant.xi.len(),
            s: model.rules.len(),
            premise,
            member,
            f,
            xi,
            c: model.c.clone(),
            r: model.r.clone(),
            t: t.clone(),
            a: model.rules.iter().map(|r| r.a.clone()).collect(),
            b: model.rules.iter().map(|r| r.b.clone()).collect(),
            params: plant.parameters.iter().map(|p| p.1).collect(),
            oy: nx + nu,
            oz: nx + nu + ny,
            op: nx + nu + ny + nz,
            xbox: region.x.clone(),
            ubox: if region.u.is_empty() {
                vec![[0.0, 0.0]; nu]
            } else {
                region.u.clone()
            },
        })
    }
}

/// The region has one range per state of the model and none or one per input.
pub(crate) fn check_region(model: &TsModel, region: &Region) -> Result<(), DesignError> {
    let (nx, nu) = (model.nx(), model.nu());
    if region.x.len() != nx || (!region.u.is_empty() && region.u.len() != nu) {
        return Err(DesignError::Bounds(format!(
            "region has {} state and {} input ranges, the model {nx} states and {nu} inputs",
            region.x.len(),
            region.u.len()
        )));
    }
    Ok(())
}

/// The region, T and the plant have the model's sizes; every range is a finite [lo, hi].
fn check_sizes(
    model: &TsModel,
    region: &Region,
    plant: &PlantSpec,
    t: &DMatrix<f64>,
    n1: usize,
) -> Result<(), DesignError> {
    check_region(model, region)?;
    let nx = model.nx();
    if t.shape() != (nx, nx) || n1 > nx {
        return Err(DesignError::Bounds(format!(
            "T is {}x{} and n1 = {n1}, the model has {nx} states",
            t.nrows(),
            t.ncols()
        )));
    }
    if plant.f.len() != nx || plant.xi.len() != model.r.ncols() {
        return Err(DesignError::Bounds(format!(
            "plant has {} f and {} xi expressions; the model needs {nx} and {}",
            plant.f.len(),
            plant.xi.len(),
            model.r.ncols()
        )));
    }
    for (k, iv) in region.x.iter().chain(&region.u).enumerate() {
        if !(iv[0].is_finite() && iv[1].is_finite() && iv[0] <= iv[1]) {
            return Err(DesignError::Bounds(format!(
                "region range {k} = {iv:?} is not a finite [lo, hi]"
            )));
        }
    }
    Ok(())
}

/// The environment's names in its layout: x, u, y, z, parameters.
fn env_names<'a>(model: &'a TsModel, plant: &'a PlantSpec) -> Vec<&'a str> {
    let mut names: Vec<&str> = Vec::new();
    names.extend(model.state_names.iter().map(String::as_str));
    names.extend(model.input_names.iter().map(String::as_str));
    names.extend(model.output_names.iter().map(String::as_str));
    names.extend(model.premise_names.iter().map(String::as_str));
    names.extend(plant.parameters.iter().map(|p| p.0.as_str()));
    names
}

/// Each of `es` bound ([`bind`]), the first failure returned.
fn bind_all<'a>(
    names: &[&str],
    es: impl IntoIterator<Item = &'a Expr>,
    what: &str,
) -> Result<Vec<Bound<'a>>, DesignError> {
    es.into_iter().map(|e| bind(names, e, what)).collect()
}

/// `e` with its variables as indices into the environment `names`.
fn bind<'a>(names: &[&str], e: &'a Expr, what: &str) -> Result<Bound<'a>, DesignError> {
    let idx = e
        .variables()
        .iter()
        .map(|v| {
            names.iter().position(|n| n == v).ok_or_else(|| {
                DesignError::Bounds(format!(
                    "{what} \"{}\" uses variable \"{v}\" that is none of {names:?}",
                    e.source()
                ))
            })
        })
        .collect::<Result<_, _>>()?;
    Ok(Bound { expr: e, idx })
}
