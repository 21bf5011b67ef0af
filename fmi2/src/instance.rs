//! One FMU instance: the host side, the model with its values, and the call wrapper that does
//! the pointer check, the state check, the locking and the panic catching for every function.

use crate::fmustate::Snapshot;
use crate::host::Host;
use crate::mode::Mode;
use crate::status::Status;
use crate::values::Values;
use crate::{sys, Model, ModelError};
use model_description::{Causality, Initial, Kind, ScalarVariable, Variability};
use std::any::TypeId;
use std::collections::HashSet;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{Mutex, TryLockError};

const MAGIC: u64 = 0x7473_666d_7532_4930; // "tsfmu2I0"

/// What a setter needs to know about one variable.
pub(crate) struct VarMeta {
    pub name: String,
    /// Mode bits in which the host may set it (FMI 2.0 spec 4.2.4, conditions on fmi2SetXXX).
    pub settable: u32,
    pub parameter: bool,
    pub describe: String,
}

impl VarMeta {
    fn new(v: &ScalarVariable) -> VarMeta {
        use Mode::*;
        let before_init = Instantiated.bit() | InitializationMode.bit();
        let settable = match (v.causality, v.variability, v.effective_initial()) {
            (_, Variability::Constant, _) | (Causality::Independent, _, _) => 0,
            (Causality::Input, _, _) => before_init | StepComplete.bit(),
            (Causality::Parameter, Variability::Tunable, _) => before_init | StepComplete.bit(),
            (_, _, Some(Initial::Exact)) => before_init,
            (_, _, Some(Initial::Approx)) => Instantiated.bit(),
            _ => 0,
        };
        let initial = v
            .effective_initial()
            .map_or(String::new(), |i| format!(", initial={i}"));
        VarMeta {
            name: v.name.clone(),
            settable,
            parameter: v.causality == Causality::Parameter,
            describe: format!(
                "causality={}, variability={}{initial}",
                v.causality, v.variability
            ),
        }
    }
}

/// Inclusive range of a Real or Integer; unbounded where the table gives no min/max.
pub(crate) type Range<T> = (T, T);

pub(crate) struct Inner<M> {
    pub model: M,
    pub guid: String,
    pub mode: Mode,
    pub values: Values,
    pub(crate) start_values: Values,
    initial_extra: Vec<u8>,
    pub real_meta: Vec<VarMeta>,
    pub integer_meta: Vec<VarMeta>,
    pub boolean_meta: Vec<VarMeta>,
    pub real_range: Vec<Range<f64>>,
    pub integer_range: Vec<Range<i32>>,
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub tolerance: Option<f64>,
    pub last_successful_time: f64,
    /// Inputs or parameters changed since outputs were last calculated.
    pub dirty: bool,
    /// A parameter changed since `Model::parameters_changed` last ran.
    pub params_dirty: bool,
    pub terminated: bool,
    /// Addresses of the FMU states this instance handed out and has not freed.
    pub states: HashSet<usize>,
}

/// A failed call: logged by the wrapper with the function's name.
pub(crate) struct Fail {
    pub status: Status,
    pub message: String,
    /// The model failed: the instance enters the Error state. Argument and sequence errors
    /// leave the state unchanged (the call had no effect).
    pub to_error_state: bool,
}

pub(crate) type CallResult = Result<Status, Fail>;

/// A call with bad arguments: fmi2Error, no effect.
pub(crate) fn bad(message: impl Into<String>) -> Fail {
    Fail {
        status: Status::Error,
        message: message.into(),
        to_error_state: false,
    }
}

/// The model reported an error: fmi2Error and the Error state.
pub(crate) fn model_failed(e: ModelError) -> Fail {
    Fail {
        status: Status::Error,
        message: e.to_string(),
        to_error_state: true,
    }
}

impl<M: Model> Inner<M> {
    pub fn new(model: M) -> Inner<M> {
        let vars = model.variables();
        let values = Values::from_table(vars);
        let of = |t: fn(&Kind) -> bool| vars.iter().filter(move |v| t(&v.kind));
        let real_meta = of(|k| matches!(k, Kind::Real(_)))
            .map(VarMeta::new)
            .collect();
        let integer_meta = of(|k| matches!(k, Kind::Integer(_)))
            .map(VarMeta::new)
            .collect();
        let boolean_meta = of(|k| matches!(k, Kind::Boolean { .. }))
            .map(VarMeta::new)
            .collect();
        let real_range = of(|k| matches!(k, Kind::Real(_)))
            .map(|v| match &v.kind {
                Kind::Real(a) => (
                    a.min.unwrap_or(f64::NEG_INFINITY),
                    a.max.unwrap_or(f64::INFINITY),
                ),
                _ => unreachable!(),
            })
            .collect();
        let integer_range = of(|k| matches!(k, Kind::Integer(_)))
            .map(|v| match &v.kind {
                Kind::Integer(a) => (a.min.unwrap_or(i32::MIN), a.max.unwrap_or(i32::MAX)),
                _ => unreachable!(),
            })
            .collect();
        let mut initial_extra = Vec::new();
        model.save_state(&mut initial_extra);
        Inner {
            guid: model.guid().to_string(),
            model,
            mode: Mode::Instantiated,
            start_values: values.clone(),
            values,
            initial_extra,
            real_meta,
            integer_meta,
            boolean_meta,
            real_range,
            integer_range,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            tolerance: None,
            last_successful_time: 0.0,
            dirty: true,
            params_dirty: true,
            terminated: false,
            states: HashSet::new(),
        }
    }

    /// Brings outputs up to date with inputs and parameters (lazy evaluation).
    pub fn refresh(&mut self) -> Result<(), Fail> {
        self.update_parameters()?;
        if self.mode == Mode::InitializationMode {
            self.model
                .initialize(self.time, &mut self.values)
                .map_err(model_failed)?;
        }
        self.model
            .calculate_values(self.time, &mut self.values)
            .map_err(model_failed)?;
        self.dirty = false;
        Ok(())
    }

    pub fn update_parameters(&mut self) -> Result<(), Fail> {
        if self.params_dirty {
            self.model
                .parameters_changed(&mut self.values)
                .map_err(model_failed)?;
            self.params_dirty = false;
        }
        Ok(())
    }

    /// fmi2Reset: start values, the model's state right after instantiate, no experiment.
    pub fn reset(&mut self) -> Result<(), Fail> {
        self.model
            .restore_state(&self.initial_extra)
            .map_err(model_failed)?;
        self.values.copy_from(&self.start_values);
        self.mode = Mode::Instantiated;
        self.time = 0.0;
        self.start_time = 0.0;
        self.stop_time = None;
        self.tolerance = None;
        self.last_successful_time = 0.0;
        self.dirty = true;
        self.params_dirty = true;
        self.terminated = false;
        Ok(())
    }

    pub fn snapshot(&self) -> Snapshot {
        let mut extra = Vec::new();
        self.model.save_state(&mut extra);
        Snapshot {
            mode: self.mode,
            time: self.time,
            start_time: self.start_time,
            stop_time: self.stop_time,
            tolerance: self.tolerance,
            last_successful_time: self.last_successful_time,
            dirty: self.dirty,
            terminated: self.terminated,
            real: self.values.real_values().to_vec(),
            integer: self.values.integer_values().to_vec(),
            boolean: self.values.boolean_values().to_vec(),
            extra,
        }
    }

    pub fn counts(&self) -> (usize, usize, usize) {
        (
            self.real_meta.len(),
            self.integer_meta.len(),
            self.boolean_meta.len(),
        )
    }

    /// fmi2SetFMUstate. Parameters are re-announced to the model so that what it derived from
    /// them matches the restored values.
    pub fn restore(&mut self, s: &Snapshot) -> Result<(), Fail> {
        if s.mode.bit() & crate::mode::allowed::FMU_STATE == 0 {
            return Err(bad(format!(
                "the FMU state is in state {:?}, which cannot be restored",
                s.mode
            )));
        }
        self.model.restore_state(&s.extra).map_err(model_failed)?;
        let (r, i, b) = self.values.arrays_mut();
        r.copy_from_slice(&s.real);
        i.copy_from_slice(&s.integer);
        b.copy_from_slice(&s.boolean);
        self.mode = s.mode;
        self.time = s.time;
        self.start_time = s.start_time;
        self.stop_time = s.stop_time;
        self.tolerance = s.tolerance;
        self.last_successful_time = s.last_successful_time;
        self.dirty = s.dirty;
        self.terminated = s.terminated;
        self.params_dirty = true;
        Ok(())
    }
}

#[repr(C)]
pub(crate) struct Instance<M> {
    magic: u64,
    type_id: TypeId,
    pub host: Host,
    pub inner: Mutex<Inner<M>>,
}

impl<M: Model> Instance<M> {
    pub fn new_raw(host: Host, inner: Inner<M>) -> sys::fmi2Component {
        let b = Box::new(Instance {
            magic: MAGIC,
            type_id: TypeId::of::<M>(),
            host,
            inner: Mutex::new(inner),
        });
        Box::into_raw(b).cast()
    }

    /// The instance behind `c`, if `c` is non-null and carries this layer's marker for `M`
    /// (catches components of another FMU in the same process, not dangling pointers).
    ///
    /// # Safety
    /// `c` must be null or point to readable memory of at least an `Instance` header.
    pub unsafe fn from_ptr<'a>(c: sys::fmi2Component) -> Option<&'a Instance<M>> {
        if c.is_null() {
            return None;
        }
        let i = &*(c as *const Instance<M>);
        (i.magic == MAGIC && i.type_id == TypeId::of::<M>()).then_some(i)
    }

    /// fmi2FreeInstance: frees the instance and every FMU state it handed out.
    ///
    /// # Safety
    /// `c` must have come from `new_raw` and must not be used afterwards.
    pub unsafe fn free(c: sys::fmi2Component) {
        if Self::from_ptr(c).is_none() {
            return;
        }
        let mut b = Box::from_raw(c as *mut Instance<M>);
        b.magic = 0;
        let inner = b.inner.get_mut().unwrap_or_else(|p| p.into_inner());
        for p in inner.states.drain() {
            drop(Box::from_raw(p as *mut Snapshot));
        }
    }
}

pub(crate) fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(no message)".into())
}

/// Runs `f` on the instance behind `c` if `c` is valid and the instance's state is in `allowed`;
/// logs failures as "<func>: <message>"; a panic makes the instance Fatal.
///
/// # Safety
/// `c` must be null or a component of this FMU; `f` may dereference pointers the host passed.
pub(crate) unsafe fn call<M: Model>(
    c: sys::fmi2Component,
    func: &'static str,
    allowed: u32,
    f: impl FnOnce(&Host, &mut Inner<M>) -> CallResult,
) -> sys::fmi2Status {
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        let Some(inst) = Instance::<M>::from_ptr(c) else {
            return Status::Error; // no instance, so no logger to tell
        };
        let host = &inst.host;
        let mut guard = match inst.inner.try_lock() {
            Ok(g) => g,
            Err(TryLockError::Poisoned(p)) => {
                let mut g = p.into_inner();
                g.mode = Mode::Fatal;
                g
            }
            Err(TryLockError::WouldBlock) => {
                host.log(
                    Status::Error,
                    &format!("{func}: called while another call on this instance is running"),
                );
                return Status::Error;
            }
        };
        let inner = &mut *guard;
        if inner.mode.bit() & allowed == 0 {
            let why = if inner.mode == Mode::Fatal {
                " (an earlier call panicked; only fmi2FreeInstance is allowed)"
            } else {
                ""
            };
            host.log(
                Status::Error,
                &format!(
                    "{func}: Illegal call sequence: not allowed in state {:?}{why}",
                    inner.mode
                ),
            );
            return Status::Error;
        }
        match catch_unwind(AssertUnwindSafe(|| f(host, &mut *inner))) {
            Ok(Ok(status)) => status,
            Ok(Err(fail)) => {
                if fail.to_error_state {
                    inner.mode = Mode::Error;
                }
                host.log(fail.status, &format!("{func}: {}", fail.message));
                fail.status
            }
            Err(p) => {
                inner.mode = Mode::Fatal;
                host.log(
                    Status::Fatal,
                    &format!(
                        "{func}: internal panic: {}; the instance is unusable",
                        panic_text(&*p)
                    ),
                );
                Status::Fatal
            }
        }
    }));
    outcome.unwrap_or(Status::Fatal).to_fmi2()
}
