//! A [`Slave`] backed by a real FMI 2.0 co-simulation FMU: the fmi crate unpacks the .fmu,
//! dlopens its binary, and every call below goes through the FMU's C API.

use super::fmu_log;
use super::master::{Slave, Variables};
use anyhow::{anyhow, bail, Context, Result};
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::fmi2::schema::{Causality, Initial, ScalarVariable, ScalarVariableElement, Variability};
use fmi::fmi2::{Fmi2Error, Fmi2Res};
use fmi::traits::FmiImport;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

/// An unpacked FMU whose modelDescription has been read; nothing is loaded or instantiated yet.
pub struct Fmu {
    label: String,
    role: String,
    vars: Variables,
    /// [`super::structure::real_outputs_independent`].
    independent: bool,
    import: Fmi2Import,
}

impl Fmu {
    /// Unpacks `path` and reads its Real inputs and outputs; `role` ("plant", "controller")
    /// names it in errors.
    pub fn open(role: &str, path: &Path) -> Result<Self> {
        let label = format!("{role} FMU {}", path.display());
        if !path.is_file() {
            bail!("{label}: no such file");
        }
        // Unpacked with size caps (the fmi crate's own from_path has none).
        let import: Fmi2Import = super::unpack::import(&label, path)?;
        let md = import.model_description();
        if md.co_simulation.is_none() {
            bail!(
                "{label}: model `{}` has no CoSimulation interface",
                md.model_name
            );
        }
        let vars = real_ports(&label, &md.model_variables.variables)?;
        let independent = super::structure::real_outputs_independent(&import);
        // The fmi crate's bindings panic on a missing function: check them all first.
        if let Some(cs) = &md.co_simulation {
            let rel = import
                .shared_lib_path(&cs.model_identifier)
                .map_err(|e| anyhow!("{label}: {e}"))?;
            let abs = import.archive_path().join(&rel);
            if abs.exists() {
                super::symbols::check_fmi2_functions(&label, &rel.display().to_string(), &abs)?;
            }
        }
        Ok(Fmu {
            label,
            role: role.to_string(),
            vars,
            independent,
            import,
        })
    }

    pub fn label(&self) -> &str {
        &self.label
    }

    pub fn variables(&self) -> &Variables {
        &self.vars
    }

    /// Checks start values against the modelDescription without loading anything.
    pub fn check_start_values(&self, values: &[(String, f64)]) -> Result<()> {
        let all = &self.import.model_description().model_variables.variables;
        resolve_start_values(&self.label, all, values).map(|_| ())
    }

    /// Loads the FMU's binary and calls fmi2Instantiate (co-simulation) with logging on.
    pub fn instantiate(self) -> Result<FmuSlave> {
        self.instantiate_logging(true)
    }

    /// [`Fmu::instantiate`] with the given loggingOn (the benchmarks measure with it off).
    pub fn instantiate_logging(self, logging_on: bool) -> Result<FmuSlave> {
        fmu_log::install();
        static COUNT: AtomicUsize = AtomicUsize::new(0);
        let instance_name = format!("{}-{}", self.role, COUNT.fetch_add(1, Ordering::Relaxed));
        let instance = self
            .import
            // loggingOn: the FMUs log only enabled categories (FMI 2.0, 2.1.5); the master reports
            // what they say with their warnings and errors.
            .instantiate_cs(&instance_name, false, logging_on)
            .map_err(|e| {
                let logged = said(&fmu_log::take(&instance_name));
                match e {
                    fmi::Error::LibLoading { .. } => {
                        anyhow!("{}: cannot load its binary: {e}", self.label)
                    }
                    fmi::Error::Instantiation => {
                        anyhow!("{}: fmi2Instantiate returned NULL{logged}", self.label)
                    }
                    e => anyhow!("{}: fmi2Instantiate failed: {e}{logged}", self.label),
                }
            })?;
        let Fmu {
            label,
            vars,
            independent,
            import,
            ..
        } = self;
        Ok(FmuSlave {
            label,
            instance_name,
            vars,
            independent,
            instance,
            import,
        })
    }
}

/// An instantiated FMU, driven by the master.
pub struct FmuSlave {
    label: String,
    /// Unique per process, so that captured log messages are not mixed up between runs.
    instance_name: String,
    vars: Variables,
    independent: bool,
    // Declared before `import`: the instance is freed before the unpacked folder is removed.
    instance: InstanceCS,
    import: Fmi2Import,
}

impl FmuSlave {
    /// The value reference of variable `name` (any causality).
    pub fn value_reference(&self, name: &str) -> Result<u32> {
        self.import
            .model_description()
            .model_variables
            .variables
            .iter()
            .find(|v| v.name == name)
            .map(|v| v.value_reference)
            .ok_or_else(|| anyhow!("{}: no variable `{name}`", self.label))
    }

    /// fmi2SetInteger.
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        let r = Common::set_integer(&mut self.instance, vrs, values);
        check(r, &self.instance_name, &self.label).context("fmi2SetInteger")
    }

    /// fmi2Reset: back to the state after fmi2Instantiate (start values may be set again).
    pub fn reset(&mut self) -> Result<()> {
        let r = Common::reset(&mut self.instance);
        check(r, &self.instance_name, &self.label).context("fmi2Reset")
    }

    /// Sets start values before initialisation; each name must be a settable Real variable.
    pub fn set_start_values(&mut self, values: &[(String, f64)]) -> Result<()> {
        let all = &self.import.model_description().model_variables.variables;
        for (name, vr, value) in resolve_start_values(&self.label, all, values)? {
            let (r, function) = match value {
                Start::Real(v) => (
                    Common::set_real(&mut self.instance, &[vr], &[v]),
                    "fmi2SetReal",
                ),
                Start::Integer(v) => (
                    Common::set_integer(&mut self.instance, &[vr], &[v]),
                    "fmi2SetInteger",
                ),
                Start::Boolean(v) => (
                    Common::set_boolean(&mut self.instance, &[vr], &[v as i32]),
                    "fmi2SetBoolean",
                ),
            };
            check(r, &self.instance_name, &self.label).with_context(|| {
                format!(
                    "{}: {function} of start value `{name}` = {value:?}",
                    self.label
                )
            })?;
        }
        Ok(())
    }
}

/// A start value converted to the variable's type.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Start {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

/// (name, value reference, value) of each start value, after checking that it can be set and
/// that the number fits the variable's type (an Integer must be a whole number, a Boolean 0 or 1).
fn resolve_start_values<'a>(
    label: &str,
    all: &[ScalarVariable],
    values: &'a [(String, f64)],
) -> Result<Vec<(&'a str, u32, Start)>> {
    let mut out = Vec::with_capacity(values.len());
    for (name, value) in values {
        let Some(sv) = all.iter().find(|v| &v.name == name) else {
            let ok: Vec<&str> = all
                .iter()
                .filter(|v| settable(v).is_ok())
                .map(|v| v.name.as_str())
                .collect();
            let ok = if ok.is_empty() {
                "none".to_string()
            } else {
                ok.join(", ")
            };
            bail!("{label}: no variable `{name}` (settable start values: {ok})");
        };
        settable(sv)
            .map_err(|why| anyhow!("{label}: cannot set start value of `{name}`: {why}"))?;
        let v = *value;
        if !v.is_finite() {
            bail!("{label}: start value of `{name}` must be finite, got {v}");
        }
        let start = match sv.elem {
            ScalarVariableElement::Integer(_) | ScalarVariableElement::Enumeration => {
                if v.fract() != 0.0 || v < i32::MIN as f64 || v > i32::MAX as f64 {
                    bail!("{label}: `{name}` is an Integer, {v} is not a whole 32-bit number");
                }
                Start::Integer(v as i32)
            }
            ScalarVariableElement::Boolean(_) if v == 0.0 || v == 1.0 => Start::Boolean(v == 1.0),
            ScalarVariableElement::Boolean(_) => {
                bail!("{label}: `{name}` is a Boolean, give 0 or 1 (not {v})")
            }
            _ => Start::Real(v),
        };
        out.push((name.as_str(), sv.value_reference, start));
    }
    Ok(out)
}

/// FMI 2.0 allows setting, before initialisation, inputs, parameters, and variables with
/// initial = exact or approx (never constants).
fn settable(sv: &ScalarVariable) -> Result<(), String> {
    if matches!(sv.elem, ScalarVariableElement::String) {
        return Err("it is a String".into());
    }
    if sv.variability == Some(Variability::Constant) {
        return Err("it is a constant".into());
    }
    match (&sv.causality, &sv.initial) {
        (Causality::Parameter | Causality::Input, _) => Ok(()),
        (_, Some(Initial::Exact | Initial::Approx)) => Ok(()),
        (c, i) => Err(format!(
            "causality {c}, initial {} (only parameters, inputs and variables with initial=exact/approx can be set)",
            i.as_ref().map_or("calculated".to_string(), |i| i.to_string())
        )),
    }
}

fn real_ports(label: &str, all: &[ScalarVariable]) -> Result<Variables> {
    let mut vars = Variables::default();
    for sv in all {
        let is_real = matches!(sv.elem, ScalarVariableElement::Real(_));
        match sv.causality {
            Causality::Input if !is_real => {
                bail!(
                    "{label}: input `{}` is not a Real; only Real signals can be coupled",
                    sv.name
                )
            }
            Causality::Input => vars.inputs.push((sv.name.clone(), sv.value_reference)),
            Causality::Output if is_real => {
                vars.outputs.push((sv.name.clone(), sv.value_reference))
            }
            _ => {}
        }
    }
    Ok(vars)
}

/// The lines `tsfmu simulate` prints for an fmi2Warning: each line of each message the FMU
/// logged with status fmi2Warning (captured as `WARN: ...`), or one line saying it logged none.
pub fn warning_lines(label: &str, logged: &[String]) -> Vec<String> {
    let lines: Vec<String> = logged
        .iter()
        .filter_map(|m| m.strip_prefix("WARN: "))
        .flat_map(str::lines)
        .map(|l| format!("tsfmu: warning: {label}: {l}"))
        .collect();
    if lines.is_empty() {
        vec![format!(
            "tsfmu: warning: {label}: returned fmi2Warning (it logged no message)"
        )]
    } else {
        lines
    }
}

fn said(logged: &[String]) -> String {
    if logged.is_empty() {
        String::new()
    } else {
        format!("; the FMU logged: {}", logged.join(" | "))
    }
}

/// fmi2OK passes. fmi2Warning passes too (the call did its work: e.g. the tsfmu FMUs' step
/// that left the model's region or exceeded h_max, issue 9), and what the FMU logged for it is
/// printed on stderr, one `tsfmu: warning: <label>: <text>` line per line of its messages
/// (see [`print_warnings`]). Every other status is an error.
fn check(r: Result<Fmi2Res, Fmi2Error>, instance: &str, label: &str) -> Result<()> {
    let status = match r {
        Ok(Fmi2Res::OK) => return Ok(()),
        Ok(Fmi2Res::Warning) => {
            for line in warning_lines(label, &fmu_log::take(instance)) {
                eprintln!("{line}");
            }
            return Ok(());
        }
        Ok(Fmi2Res::Pending) => "fmi2Pending (asynchronous doStep is not supported)",
        Err(Fmi2Error::Discard) => "fmi2Discard",
        Err(Fmi2Error::Error) => "fmi2Error",
        Err(Fmi2Error::Fatal) => "fmi2Fatal",
        Err(Fmi2Error::TypesPlatformMismatch(p)) => bail!("types platform `{p}` is not `default`"),
    };
    bail!("status {status}{}", said(&fmu_log::take(instance)))
}

impl Slave for FmuSlave {
    fn label(&self) -> &str {
        &self.label
    }

    fn variables(&self) -> &Variables {
        &self.vars
    }

    fn outputs_independent_of_inputs(&self) -> bool {
        self.independent
    }

    fn init(&mut self, start: f64, stop: f64) -> Result<()> {
        let (n, l) = (&self.instance_name, &self.label);
        check(
            Common::setup_experiment(&mut self.instance, None, start, Some(stop)),
            n,
            l,
        )
        .context("fmi2SetupExperiment")?;
        check(Common::enter_initialization_mode(&mut self.instance), n, l)
            .context("fmi2EnterInitializationMode")?;
        check(Common::exit_initialization_mode(&mut self.instance), n, l)
            .context("fmi2ExitInitializationMode")
    }

    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<()> {
        check(
            Common::set_real(&mut self.instance, vrs, values),
            &self.instance_name,
            &self.label,
        )
    }

    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<()> {
        check(
            Common::get_real(&mut self.instance, vrs, values),
            &self.instance_name,
            &self.label,
        )
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<()> {
        check(
            self.instance.do_step(t, h, true),
            &self.instance_name,
            &self.label,
        )
    }

    fn terminate(&mut self) -> Result<()> {
        check(
            Common::terminate(&mut self.instance),
            &self.instance_name,
            &self.label,
        )
    }
}
