//! The sweep's FMU slaves: one unpacked FMU shared by the worker threads, one instance per
//! thread, reset (fmi2Reset) between runs instead of re-instantiated. Unlike `simulate`'s slave
//! it prints nothing: an fmi2Warning passes silently (the table records whether x_hat left the
//! region), and the first failing call is kept, so that the run's row can say what failed in
//! words that do not depend on paths or instance names (the Dask path writes the same words).

use crate::cosim::fmu_log;
use crate::cosim::master::{Slave, Variables};
use anyhow::{anyhow, bail, Result};
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::fmi2::schema::{Causality, ScalarVariableElement};
use fmi::fmi2::{Fmi2Error, Fmi2Res};
use fmi::traits::FmiImport;
use std::collections::HashMap;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The type of a settable variable, for the right fmi2Set call.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
}

/// An unpacked FMU (its binary is loaded by each instance).
pub struct SharedFmu {
    role: &'static str,
    /// `cosim::structure::real_outputs_independent`.
    independent: bool,
    import: Fmi2Import,
    vars: Variables,
    by_name: HashMap<String, (u32, Kind)>,
}

impl SharedFmu {
    /// Unpacks `path`; the caller has checked it with `simulate::fmu::Fmu::open`.
    pub fn open(role: &'static str, path: &Path) -> Result<Self> {
        let import: Fmi2Import = fmi::import::from_path(path)
            .map_err(|e| anyhow!("{role} FMU {}: {e}", path.display()))?;
        let md = import.model_description();
        let mut vars = Variables::default();
        let mut by_name = HashMap::new();
        for sv in &md.model_variables.variables {
            let kind = match sv.elem {
                ScalarVariableElement::Real(_) => Kind::Real,
                ScalarVariableElement::Integer(_) | ScalarVariableElement::Enumeration => {
                    Kind::Integer
                }
                ScalarVariableElement::Boolean(_) => Kind::Boolean,
                _ => continue,
            };
            by_name.insert(sv.name.clone(), (sv.value_reference, kind));
            if kind == Kind::Real {
                match sv.causality {
                    Causality::Input => vars.inputs.push((sv.name.clone(), sv.value_reference)),
                    Causality::Output => vars.outputs.push((sv.name.clone(), sv.value_reference)),
                    _ => {}
                }
            }
        }
        let independent = crate::cosim::structure::real_outputs_independent(&import);
        Ok(SharedFmu {
            role,
            independent,
            import,
            vars,
            by_name,
        })
    }

    /// Value reference and type of `name` (checked settable by the spec validation).
    pub fn lookup(&self, name: &str) -> Result<(u32, Kind)> {
        self.by_name
            .get(name)
            .copied()
            .ok_or_else(|| anyhow!("{} FMU has no variable `{name}`", self.role))
    }

    pub fn instantiate(&self) -> Result<SweepSlave> {
        fmu_log::install();
        static COUNT: AtomicUsize = AtomicUsize::new(0);
        let name = format!(
            "sweep-{}-{}",
            self.role,
            COUNT.fetch_add(1, Ordering::Relaxed)
        );
        let instance = self
            .import
            .instantiate_cs(&name, false, true)
            .map_err(|e| {
                let logged = fmu_log::take(&name);
                anyhow!(
                    "{}: fmi2Instantiate failed: {e}{}",
                    self.role,
                    said(&logged)
                )
            })?;
        Ok(SweepSlave {
            label: self.role.to_string(),
            name,
            vars: self.vars.clone(),
            independent: self.independent,
            instance,
            failure: None,
            fresh: true,
        })
    }
}

/// The first call of a run that did not return fmi2OK or fmi2Warning.
#[derive(Clone, Debug)]
pub struct Failure {
    pub status: &'static str,
    pub message: String,
}

pub struct SweepSlave {
    label: String,
    name: String,
    vars: Variables,
    independent: bool,
    instance: InstanceCS,
    pub failure: Option<Failure>,
    /// No run since fmi2Instantiate / fmi2Reset.
    fresh: bool,
}

/// The FMU's log messages without the `LEVEL: ` prefix of the capture, on one line.
fn said(logged: &[String]) -> String {
    if logged.is_empty() {
        return String::new();
    }
    let texts: Vec<String> = logged
        .iter()
        .map(|m| {
            m.split_once(": ")
                .map_or(m.as_str(), |(_, t)| t)
                .replace(['\n', '\r'], " ")
        })
        .collect();
    format!(": {}", texts.join(" | "))
}

/// `{:?}`: the shortest text that parses back to the same f64 (the table's float format).
pub fn fmt_f64(v: f64) -> String {
    format!("{v:?}")
}

impl SweepSlave {
    fn check(
        &mut self,
        r: Result<Fmi2Res, Fmi2Error>,
        function: &str,
        t: Option<f64>,
    ) -> Result<()> {
        let status = match r {
            Ok(Fmi2Res::OK) => return Ok(()),
            Ok(Fmi2Res::Warning) => {
                let _ = fmu_log::take(&self.name);
                return Ok(());
            }
            Ok(Fmi2Res::Pending) => "pending",
            Err(Fmi2Error::Discard) => "discarded",
            Err(Fmi2Error::Error) => "error",
            Err(Fmi2Error::Fatal) => "fatal",
            Err(Fmi2Error::TypesPlatformMismatch(_)) => "error",
        };
        let at = t.map_or(String::new(), |t| format!(" at t = {}", fmt_f64(t)));
        let message = format!(
            "{}: {function} returned {status}{at}{}",
            self.label,
            said(&fmu_log::take(&self.name))
        );
        if self.failure.is_none() {
            self.failure = Some(Failure {
                status,
                message: message.clone(),
            });
        }
        bail!("{message}")
    }

    /// Ready for a new run: fmi2Reset unless nothing ran since instantiation.
    pub fn prepare(&mut self) -> Result<()> {
        self.failure = None;
        if !self.fresh {
            let r = Common::reset(&mut self.instance);
            self.check(r, "fmi2Reset", None)?;
        }
        self.fresh = false;
        // A run's messages are its own, whichever runs this instance did before (and whether it
        // was reset or is new).
        let _ = fmu_log::take(&self.name);
        Ok(())
    }

    pub fn set_value(&mut self, vr: u32, kind: Kind, v: f64) -> Result<()> {
        let (r, f) = match kind {
            Kind::Real => (
                Common::set_real(&mut self.instance, &[vr], &[v]),
                "fmi2SetReal",
            ),
            Kind::Integer => (
                Common::set_integer(&mut self.instance, &[vr], &[v as i32]),
                "fmi2SetInteger",
            ),
            Kind::Boolean => (
                Common::set_boolean(&mut self.instance, &[vr], &[(v != 0.0) as i32]),
                "fmi2SetBoolean",
            ),
        };
        self.check(r, f, None)
    }
}

impl Slave for SweepSlave {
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
        let r = Common::setup_experiment(&mut self.instance, None, start, Some(stop));
        self.check(r, "fmi2SetupExperiment", None)?;
        let r = Common::enter_initialization_mode(&mut self.instance);
        self.check(r, "fmi2EnterInitializationMode", None)?;
        let r = Common::exit_initialization_mode(&mut self.instance);
        self.check(r, "fmi2ExitInitializationMode", None)
    }

    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<()> {
        let r = Common::set_real(&mut self.instance, vrs, values);
        self.check(r, "fmi2SetReal", None)
    }

    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<()> {
        let r = Common::get_real(&mut self.instance, vrs, values);
        self.check(r, "fmi2GetReal", None)
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<()> {
        let r = self.instance.do_step(t, h, true);
        self.check(r, "fmi2DoStep", Some(t))
    }

    fn terminate(&mut self) -> Result<()> {
        let r = Common::terminate(&mut self.instance);
        self.check(r, "fmi2Terminate", None)
    }
}
