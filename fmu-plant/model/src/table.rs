//! The plant FMU's variable table (the same function for the FMU and for `tsfmu export`) and
//! its GUID.

use crate::data::DataError;
use model_description::{
    model_guid, tsfmu_model_info, vector_name, ModelInfo, ScalarVariable, ValidationErrors,
};
use ts_model::model::PlantSpec;
use ts_model::runtime::plant::DEFAULT_DT;
use ts_model::TsModel;

/// Name of the binary (binaries/<platform>/tsfmu_plant.so) and of `<CoSimulation>`.
pub const MODEL_IDENTIFIER: &str = "tsfmu_plant";

/// Names of the table's own variables, which a plant parameter must not take.
pub const RESERVED: [&str; 5] = ["u", "y", "x", "x0", "dt"];

/// Value references (Reals in table order; vectors consecutive).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    pub nx: usize,
    pub ny: usize,
    pub nu: usize,
    /// Number of named plant parameters.
    pub np: usize,
    pub u: u32,
    pub y: u32,
    pub x: u32,
    pub x0: u32,
    /// First named parameter, in the model file's order.
    pub params: u32,
    pub dt: u32,
}

impl Layout {
    pub fn new(nx: usize, ny: usize, nu: usize, np: usize) -> Layout {
        let mut next = 0u32;
        let mut take = |n: usize| {
            let first = next;
            next += n as u32;
            first
        };
        Layout {
            nx,
            ny,
            nu,
            np,
            u: take(nu),
            y: take(ny),
            x: take(nx),
            x0: take(nx),
            params: take(np),
            dt: take(1),
        }
    }
}

fn table_error(model: &TsModel, message: String) -> DataError {
    DataError::Table {
        model: model.name.clone(),
        message,
    }
}

/// `ModelInfo` (without GUID), the variables and their layout for the plant (1) of `model`.
/// Errors if the model has no `[plant]` or a parameter is named like one of [`RESERVED`]. The
/// steps push the variables in value-reference order (the order of [`Layout`]).
pub fn variable_table(
    model: &TsModel,
) -> Result<(ModelInfo, Vec<ScalarVariable>, Layout), DataError> {
    let p = check_plant(model)?;
    let l = Layout::new(model.nx(), model.ny(), model.nu(), p.parameters.len());
    let mut v = Vec::new();
    ports(model, &l, &mut v);
    states(model, p, &l, &mut v);
    parameters(model, p, &l, &mut v);
    v.push(
        ScalarVariable::real("dt", l.dt)
            .parameter()
            .start(DEFAULT_DT)
            .min(1e-12)
            .unit("s")
            .describe(
                "RK4 sub-step: each communication step h is split into ceil(h/dt) equal classic \
                 Runge-Kutta 4 steps with u held; 4th order, the global error scales as dt^4",
            ),
    );

    let info = model_info(model, &v);
    Ok((info, v, l))
}

/// The former name of [`variable_table`], kept for callers outside this crate.
pub fn describe(model: &TsModel) -> Result<(ModelInfo, Vec<ScalarVariable>, Layout), DataError> {
    variable_table(model)
}

fn x0_name(i: usize) -> String {
    vector_name("x0", i + 1)
}

/// The model has a plant with one x0 per state and no parameter named like a table variable.
fn check_plant(model: &TsModel) -> Result<&PlantSpec, DataError> {
    let p = model.plant.as_ref().ok_or_else(|| {
        table_error(
            model,
            "has no [plant] section, so there is no plant to export".into(),
        )
    })?;
    if p.x0.len() != model.nx() {
        return Err(table_error(
            model,
            format!(
                "plant.x0 has {} values for {} states",
                p.x0.len(),
                model.nx()
            ),
        ));
    }
    for (name, _) in &p.parameters {
        if RESERVED.contains(&name.as_str()) {
            return Err(table_error(
                model,
                format!(
                    "plant parameter {name:?} has the name of an FMU variable ({}); rename it",
                    RESERVED.join(", ")
                ),
            ));
        }
    }
    Ok(p)
}

/// Input u[k] and outputs y[j] (no direct feedthrough).
#[allow(clippy::needless_range_loop)] // indices name variables and value references alike
fn ports(model: &TsModel, l: &Layout, v: &mut Vec<ScalarVariable>) {
    let units = &model.units;
    let (ys, us) = (&model.output_names, &model.input_names);
    for k in 0..l.nu {
        v.push(
            units
                .real(vector_name("u", k + 1), l.u + k as u32, &us[k])
                .input()
                .start(0.0)
                .describe(format!("plant input {} (held over each step)", us[k])),
        );
    }
    let x0_names: Vec<String> = (0..l.nx).map(x0_name).collect();
    for j in 0..l.ny {
        let row: Vec<String> = (0..l.nx)
            .filter(|&i| model.c[(j, i)] != 0.0)
            .map(|i| x0_names[i].clone())
            .collect();
        v.push(
            units
                .real(vector_name("y", j + 1), l.y + j as u32, &ys[j])
                .output()
                .depends_on::<&str>(&[])
                .initially_depends_on(&row)
                .describe(format!("measured output {} = (C x) of (1)", ys[j])),
        );
    }
}

/// Outputs x[i] and their fixed start values x0[i].
#[allow(clippy::needless_range_loop)]
fn states(model: &TsModel, p: &PlantSpec, l: &Layout, v: &mut Vec<ScalarVariable>) {
    let units = &model.units;
    let xs = &model.state_names;
    let x0_names: Vec<String> = (0..l.nx).map(x0_name).collect();
    for i in 0..l.nx {
        v.push(
            units
                .real(vector_name("x", i + 1), l.x + i as u32, &xs[i])
                .output()
                .depends_on::<&str>(&[])
                .initially_depends_on(&[x0_names[i].clone()])
                .describe(format!("plant state {}", xs[i])),
        );
    }
    for i in 0..l.nx {
        v.push(
            units
                .real(x0_names[i].clone(), l.x0 + i as u32, &xs[i])
                .parameter()
                .start(p.x0[i])
                .describe(format!("initial value of state {}", xs[i])),
        );
    }
}

/// The plant's named parameters (tunable), each with the expressions that use it.
fn parameters(model: &TsModel, p: &PlantSpec, l: &Layout, v: &mut Vec<ScalarVariable>) {
    let units = &model.units;
    for (n, (name, value)) in p.parameters.iter().enumerate() {
        let used: Vec<String> =
            p.f.iter()
                .enumerate()
                .map(|(i, e)| (format!("f[{}]", i + 1), e))
                .chain(
                    p.xi.iter()
                        .enumerate()
                        .map(|(i, e)| (format!("xi[{}]", i + 1), e)),
                )
                .filter(|(_, e)| e.variables_used().contains(&name.as_str()))
                .map(|(w, e)| format!("{w} = {}", e.source()))
                .collect();
        let used = if used.is_empty() {
            "unused by the expressions".to_string()
        } else {
            format!("used in {}", used.join("; "))
        };
        v.push(
            units
                .real(name.clone(), l.params + n as u32, name)
                .tunable_parameter()
                .start(*value)
                .describe(format!(
                    "plant parameter {name} of x' = f(x, u) + R xi (1), default {value}; {used}"
                )),
        );
    }
}

/// The model info: name, description, generation tool, units of `v`.
fn model_info(model: &TsModel, v: &[ScalarVariable]) -> ModelInfo {
    let description = format!(
        "Nonlinear plant x' = f(x, u) + R xi, y = C x (1) of the model {} ({}), integrated by \
         classic RK4 with sub-step dt and u held over each communication step. Alone \
         (without a stabilising controller) the plant may be unstable, as the paper's is: its \
         state then grows without bound, and a step is discarded only when x would stop being \
         finite.",
        model.name, model.description
    );
    let name = format!("{}_plant", model.name);
    tsfmu_model_info(name, MODEL_IDENTIFIER, description, v)
}

/// The GUID of a plant FMU: its modelDescription (placeholder GUID) plus the model file bytes.
pub fn guid(
    info: &ModelInfo,
    vars: &[ScalarVariable],
    model_toml: &str,
) -> Result<String, ValidationErrors> {
    model_guid(info, vars, &[model_toml.as_bytes()])
}
