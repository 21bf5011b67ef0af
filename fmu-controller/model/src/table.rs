//! The controller FMU's variable table, built by the same function for the FMU (at
//! fmi2Instantiate) and for `tsfmu export` (modelDescription.xml), and its GUID.

use crate::data::DataError;
use model_description::{
    matrix_name, model_guid, tsfmu_model_info, vector_name, ModelInfo, ScalarVariable,
    ValidationErrors,
};
use ts_model::design_file::{ControllerGains, Rows};
use ts_model::runtime::observer::{DEFAULT_DT, DEFAULT_EPS};
use ts_model::runtime::Injection;
use ts_model::TsModel;

/// Name of the binary (binaries/<platform>/tsfmu_controller.so) and of `<CoSimulation>`.
pub const MODEL_IDENTIFIER: &str = "tsfmu_controller";

/// Value references. Reals are numbered in table order (vectors and row-major matrices are
/// consecutive, so the model reads them as slices); the one Integer gets the next number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    pub nx: usize,
    pub ny: usize,
    pub nu: usize,
    pub s: usize,
    pub y: u32,
    pub u: u32,
    pub x_hat: u32,
    pub e_y: u32,
    pub g1: u32,
    pub g2: u32,
    /// K_1 .. K_s, rule after rule, each n_u x n_x row-major (the runtime's layout).
    pub k: u32,
    pub alpha: u32,
    pub p21: u32,
    pub x_hat0: u32,
    pub dt: u32,
    pub eps: u32,
    /// Integer.
    pub injection: u32,
}

impl Layout {
    pub fn new(nx: usize, ny: usize, nu: usize, s: usize) -> Layout {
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
            s,
            y: take(ny),
            u: take(nu),
            x_hat: take(nx),
            e_y: take(ny),
            g1: take(nx * ny),
            g2: take(nx * ny),
            k: take(s * nu * nx),
            alpha: take(1),
            p21: take(ny * ny),
            x_hat0: take(nx),
            dt: take(1),
            eps: take(1),
            injection: take(1),
        }
    }

    pub fn of(model: &TsModel) -> Layout {
        Layout::new(model.nx(), model.ny(), model.nu(), model.s())
    }

    /// Value reference of K_l[k, i] (all 0-based).
    pub fn k_at(&self, l: usize, k: usize, i: usize) -> u32 {
        self.k + ((l * self.nu + k) * self.nx + i) as u32
    }
}

/// The modelDescription.xml text of the injection codes, from the runtime's enum.
pub fn injection_codes() -> String {
    Injection::ALL
        .iter()
        .map(|i| format!("{} = {}", i.code(), i.name()))
        .collect::<Vec<_>>()
        .join(", ")
}

fn check_rows(
    model: &TsModel,
    name: &str,
    m: &Rows,
    rows: usize,
    cols: usize,
) -> Result<(), DataError> {
    if m.len() != rows || m.iter().any(|r| r.len() != cols) {
        let shape: Vec<usize> = m.iter().map(Vec::len).collect();
        return Err(DataError::Table {
            model: model.name.clone(),
            message: format!(
                "{name} must be {rows} x {cols}, the design file has {} rows of lengths {shape:?}",
                m.len()
            ),
        });
    }
    Ok(())
}

/// `ModelInfo` (without GUID) and the variables of the controller FMU for `model` with
/// start values from `gains`. Errors if the gains' shapes do not fit the model. The steps push
/// the variables in value-reference order (the order of [`Layout`]).
pub fn variable_table(
    model: &TsModel,
    gains: &ControllerGains,
) -> Result<(ModelInfo, Vec<ScalarVariable>), DataError> {
    let l = Layout::of(model);
    check_gain_shapes(model, gains, &l)?;
    let mut v = Vec::new();
    measured_outputs(model, &l, &mut v);
    controls(model, &l, &mut v);
    estimates(model, &l, &mut v);
    tunable_gains(model, gains, &l, &mut v);
    injection_gain(model, gains, &l, &mut v);
    solver_settings(model, &l, &mut v);
    let info = model_info(model, gains, &v);
    Ok((info, v))
}

/// The former name of [`variable_table`], kept for callers outside this crate.
pub fn describe(
    model: &TsModel,
    gains: &ControllerGains,
) -> Result<(ModelInfo, Vec<ScalarVariable>), DataError> {
    variable_table(model, gains)
}

fn vy(j: usize) -> String {
    vector_name("y", j + 1)
}

fn vx0(i: usize) -> String {
    vector_name("x_hat0", i + 1)
}

fn k_name(r: usize, k: usize, i: usize) -> String {
    matrix_name(&format!("K{}", r + 1), k + 1, i + 1)
}

/// G1, G2, P21 and the K_l have the shapes of the model.
fn check_gain_shapes(
    model: &TsModel,
    gains: &ControllerGains,
    l: &Layout,
) -> Result<(), DataError> {
    let (nx, ny, nu, s) = (l.nx, l.ny, l.nu, l.s);
    check_rows(model, "G1", &gains.g1, nx, ny)?;
    check_rows(model, "G2", &gains.g2, nx, ny)?;
    check_rows(model, "P21", &gains.p21, ny, ny)?;
    if gains.k.len() != s {
        return Err(DataError::Table {
            model: model.name.clone(),
            message: format!("{s} rules but {} gain matrices K_l", gains.k.len()),
        });
    }
    for (i, k) in gains.k.iter().enumerate() {
        check_rows(model, &format!("K{}", i + 1), k, nu, nx)?;
    }
    Ok(())
}

/// Inputs y[j].
#[allow(clippy::needless_range_loop)] // indices name variables and value references alike
fn measured_outputs(model: &TsModel, l: &Layout, v: &mut Vec<ScalarVariable>) {
    let (ny, ys) = (l.ny, &model.output_names);
    for j in 0..ny {
        v.push(
            model.units.real(vy(j), l.y + j as u32, &ys[j])
                .input()
                .start(0.0)
                .describe(format!(
                    "measured output {} of the plant: input of the observer (31) and of the premise z",
                    ys[j]
                )),
        );
    }
}

/// Outputs u[k] (34), with direct feedthrough from the y that reach the premise.
#[allow(clippy::needless_range_loop)]
fn controls(model: &TsModel, l: &Layout, v: &mut Vec<ScalarVariable>) {
    let units = &model.units;
    let (nx, ny, nu, s) = (l.nx, l.ny, l.nu, l.s);
    let (ys, us) = (&model.output_names, &model.input_names);
    // y enters u only through the premise z = premise(y) (34).
    let premise_y: Vec<usize> = (0..ny)
        .filter(|&j| {
            model
                .premise
                .iter()
                .any(|e| e.variables_used().contains(&ys[j].as_str()))
        })
        .collect();
    let all_x0: Vec<String> = (0..nx).map(vx0).collect();
    for k in 0..nu {
        let mut init: Vec<String> = premise_y.iter().map(|&j| vy(j)).collect();
        init.extend(all_x0.iter().cloned());
        for r in 0..s {
            init.extend((0..nx).map(|i| k_name(r, k, i)));
        }
        v.push(
            units
                .real(vector_name("u", k + 1), l.u + k as u32, &us[k])
                .output()
                .depends_on(&premise_y.iter().map(|&j| vy(j)).collect::<Vec<_>>())
                .initially_depends_on(&init)
                .describe(format!(
                    "control input {}: u = -K_z x_hat (34), K_z = sum_l h_l(z) K_l with z from the \
                     current y (direct feedthrough)",
                    us[k]
                )),
        );
    }
}

/// Outputs x_hat[i] and e_y[j].
#[allow(clippy::needless_range_loop)]
fn estimates(model: &TsModel, l: &Layout, v: &mut Vec<ScalarVariable>) {
    let units = &model.units;
    let (nx, ny) = (l.nx, l.ny);
    let (xs, ys) = (&model.state_names, &model.output_names);
    let all_x0: Vec<String> = (0..nx).map(vx0).collect();
    for i in 0..nx {
        v.push(
            units
                .real(vector_name("x_hat", i + 1), l.x_hat + i as u32, &xs[i])
                .output()
                .depends_on::<&str>(&[])
                .initially_depends_on(&[vx0(i)])
                .describe(format!("observer (31) estimate of state {}", xs[i])),
        );
    }
    for j in 0..ny {
        let mut init = vec![vy(j)];
        init.extend(all_x0.iter().cloned());
        v.push(
            units
                .real(vector_name("e_y", j + 1), l.e_y + j as u32, &ys[j])
                .output()
                .depends_on(&[vy(j)])
                .initially_depends_on(&init)
                .describe(format!(
                    "output estimation error {0} - (C x_hat) for output {0}, the e of (19)",
                    ys[j]
                )),
        );
    }
}

/// One tunable parameter per entry of a gain matrix `m` (`rows` x `cols`), row after row (the
/// order of the value references).
#[allow(clippy::needless_range_loop)] // i, j also name the entry and its value reference
fn push_gain_matrix(
    v: &mut Vec<ScalarVariable>,
    m: &[Vec<f64>],
    (rows, cols): (usize, usize),
    name_vr: impl Fn(usize, usize) -> (String, u32),
    describe: impl Fn(usize, usize) -> String,
) {
    for i in 0..rows {
        for j in 0..cols {
            let (name, vr) = name_vr(i, j);
            v.push(
                ScalarVariable::real(name, vr)
                    .tunable_parameter()
                    .start(m[i][j])
                    .describe(describe(i, j)),
            );
        }
    }
}

/// Tunable G1, G2 of (31)-(32), then K_l of (34), in value-reference order.
fn tunable_gains(
    model: &TsModel,
    gains: &ControllerGains,
    l: &Layout,
    v: &mut Vec<ScalarVariable>,
) {
    let (nx, ny, nu) = (l.nx, l.ny, l.nu);
    let (xs, ys, us) = (&model.state_names, &model.output_names, &model.input_names);
    for (name, m, vr0, what) in [
        (
            "G1",
            &gains.g1,
            l.g1,
            "linear gain G1 of the observer (31)-(32)",
        ),
        (
            "G2",
            &gains.g2,
            l.g2,
            "injection gain G2 of the observer (31)-(32); the implicit injection needs C G2 = I",
        ),
    ] {
        push_gain_matrix(
            v,
            m,
            (nx, ny),
            |i, j| (matrix_name(name, i + 1, j + 1), vr0 + (i * ny + j) as u32),
            |i, j| format!("{what}: row {}, column {}", xs[i], ys[j]),
        );
    }
    for (r, kr) in gains.k.iter().enumerate() {
        push_gain_matrix(
            v,
            kr,
            (nu, nx),
            |k, i| (k_name(r, k, i), l.k_at(r, k, i)),
            |k, i| {
                format!(
                    "controller gain K_{} of rule {} (34): row {}, column {}",
                    r + 1,
                    r + 1,
                    us[k],
                    xs[i]
                )
            },
        );
    }
}

/// Tunable alpha and P21 of (19).
fn injection_gain(
    model: &TsModel,
    gains: &ControllerGains,
    l: &Layout,
    v: &mut Vec<ScalarVariable>,
) {
    let ny = l.ny;
    let ys = &model.output_names;
    v.push(
        ScalarVariable::real("alpha", l.alpha)
            .tunable_parameter()
            .start(gains.alpha)
            .min(0.0)
            .describe(
                "sliding gain alpha of the injection N (19), in output units per second \
                 (0: no injection, a Luenberger observer)",
            ),
    );
    push_gain_matrix(
        v,
        &gains.p21,
        (ny, ny),
        |i, j| {
            (
                matrix_name("P21", i + 1, j + 1),
                l.p21 + (i * ny + j) as u32,
            )
        },
        |i, j| {
            format!(
                "P^21 of (19)-(20), symmetric positive definite: row {}, column {}",
                ys[i], ys[j]
            )
        },
    );
}

/// x_hat0, dt, eps (fixed) and the tunable injection discretisation.
#[allow(clippy::needless_range_loop)]
fn solver_settings(model: &TsModel, l: &Layout, v: &mut Vec<ScalarVariable>) {
    let units = &model.units;
    let nx = l.nx;
    let xs = &model.state_names;
    for i in 0..nx {
        v.push(
            units
                .real(vx0(i), l.x_hat0 + i as u32, &xs[i])
                .parameter()
                .start(0.0)
                .describe(format!("initial observer estimate of state {}", xs[i])),
        );
    }
    v.push(
        ScalarVariable::real("dt", l.dt)
            .parameter()
            .start(DEFAULT_DT)
            .min(1e-12)
            .unit("s")
            .describe(
                "internal observer step: each communication step h is split into ceil(h/dt) \
                 equal sub-steps with y and u held",
            ),
    );
    v.push(
        ScalarVariable::real("eps", l.eps)
            .parameter()
            .start(DEFAULT_EPS)
            .min(1e-300)
            .describe(
                "boundary-layer width (output units) of injection 2: e/max(||e||, eps) replaces \
                 e/||e|| in (19)",
            ),
    );
    v.push(
        ScalarVariable::integer("injection", l.injection)
            .tunable_parameter()
            .start(Injection::default().code())
            .min(0)
            .max(Injection::ALL.len() as i32 - 1)
            .describe(format!(
                "discretisation of the injection -G2 N of (31): {} (explicit chatters with \
                 amplitude ~ alpha dt; implicit is the Acary-Brogliato chattering-free scheme)",
                injection_codes()
            )),
    );
}

/// The model info: name, description, generation tool, units of `v`.
fn model_info(model: &TsModel, gains: &ControllerGains, v: &[ScalarVariable]) -> ModelInfo {
    let description = format!(
        "Sliding-mode observer (31) with injection (19) and fuzzy controller u = -K_z x_hat (34) \
         for the TS model {} ({}). Gains: {} (design.json). Integer parameter injection: {}.",
        model.name,
        model.description,
        match gains.source {
            ts_model::design_file::GainSource::Designed => "designed by tsfmu",
            ts_model::design_file::GainSource::Published => "published with the model",
        },
        injection_codes()
    );
    let name = format!("{}_controller", model.name);
    tsfmu_model_info(name, MODEL_IDENTIFIER, description, v)
}

/// The GUID of a controller FMU: its modelDescription (with a placeholder GUID) plus the exact
/// bytes of model.toml and design.json, so a changed table or changed data is a different FMU.
pub fn guid(
    info: &ModelInfo,
    vars: &[ScalarVariable],
    model_toml: &str,
    design_json: &[u8],
) -> Result<String, ValidationErrors> {
    model_guid(info, vars, &[model_toml.as_bytes(), design_json])
}
