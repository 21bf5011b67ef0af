//! One FMU instance's state: the model with its values and clock ([`InstanceState`]); the
//! registry of live instances is `registry.rs`.

use crate::clock::Clock;
use crate::fail::{model_failed, Fail};
use crate::fmustate::Snapshot;
use crate::mode::Mode;
use crate::values::Values;
use crate::Model;
use model_description::{Causality, Kind, ScalarVariable};
use std::collections::HashSet;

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
        // The FMI rule is model_description's (rules.rs); here it becomes mode bits.
        let s = model_description::settable(v);
        let settable = [
            (s.instantiated, Mode::Instantiated),
            (s.initialization_mode, Mode::InitializationMode),
            (s.step_complete, Mode::StepComplete),
        ]
        .iter()
        .filter(|(on, _)| *on)
        .fold(0, |bits, (_, m)| bits | m.bit());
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

/// Everything of one instance that calls change; behind the instance's lock.
pub(crate) struct InstanceState<M> {
    pub model: M,
    pub guid: String,
    pub mode: Mode,
    pub clock: Clock,
    pub values: Values,
    pub(crate) start_values: Values,
    /// The model's own state right after instantiate (restored by fmi2Reset).
    initial_extra: Vec<u8>,
    pub real_meta: Vec<VarMeta>,
    pub integer_meta: Vec<VarMeta>,
    pub boolean_meta: Vec<VarMeta>,
    pub real_range: Vec<Range<f64>>,
    pub integer_range: Vec<Range<i32>>,
    /// A parameter changed since `Model::parameters_changed` last ran.
    pub params_dirty: bool,
    /// Addresses of the FMU states this instance handed out and has not freed.
    pub states: HashSet<usize>,
}

impl<M: Model> InstanceState<M> {
    pub fn new(model: M) -> InstanceState<M> {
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
        InstanceState {
            guid: model.guid().to_string(),
            model,
            mode: Mode::Instantiated,
            clock: Clock::START,
            start_values: values.clone(),
            values,
            initial_extra,
            real_meta,
            integer_meta,
            boolean_meta,
            real_range,
            integer_range,
            params_dirty: true,
            states: HashSet::new(),
        }
    }

    /// Brings outputs up to date with inputs and parameters (lazy evaluation).
    pub fn refresh(&mut self) -> Result<(), Fail> {
        self.update_parameters()?;
        if self.mode == Mode::InitializationMode {
            self.model
                .initialize(self.clock.time, &mut self.values)
                .map_err(model_failed)?;
        }
        self.model
            .calculate_values(self.clock.time, &mut self.values)
            .map_err(model_failed)?;
        self.clock.dirty = false;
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
        self.clock = Clock::START;
        self.params_dirty = true;
        Ok(())
    }

    pub fn snapshot(&self) -> Snapshot {
        let mut extra = Vec::new();
        self.model.save_state(&mut extra);
        Snapshot {
            mode: self.mode,
            clock: self.clock,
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
            return Err(crate::fail::bad(format!(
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
        self.clock = s.clock;
        self.params_dirty = true;
        Ok(())
    }
}

impl<M> Drop for InstanceState<M> {
    /// The FMU states still handed out go with the instance (fmi2FreeInstance frees them all).
    fn drop(&mut self) {
        for p in self.states.drain() {
            // SAFETY: registered addresses come from Box<Snapshot>::into_raw and are removed
            // from the set when freed, so each is freed exactly once.
            drop(unsafe { Box::from_raw(p as *mut Snapshot) });
        }
    }
}

/// Every value of a state to be restored must be one the FMU could hold: what fmi2SetReal and
/// fmi2SetInteger accept (finite, within [min, max]) and finite times, else the state is refused
/// (NaN in a Real or a NaN/inf time must not get in through crafted state bytes).
impl<M> InstanceState<M> {
    pub(crate) fn check_snapshot(&self, s: &Snapshot) -> Result<(), String> {
        let c = &s.clock;
        for (what, x) in [
            ("time", Some(c.time)),
            ("start time", Some(c.start_time)),
            ("last successful time", Some(c.last_successful_time)),
            ("stop time", c.stop_time),
            ("tolerance", c.tolerance),
        ] {
            if let Some(x) = x.filter(|x| !x.is_finite()) {
                return Err(format!("its {what} is {x}, not a finite number"));
            }
        }
        if let Some(stop) = c.stop_time.filter(|&stop| stop < c.start_time) {
            return Err(format!(
                "its stop time {stop} is before its start time {}",
                c.start_time
            ));
        }
        if let Some(tol) = c.tolerance.filter(|&t| t <= 0.0) {
            return Err(format!("its tolerance {tol} is not > 0"));
        }
        let starts = self.start_values.real_values();
        for (k, &x) in s.real.iter().enumerate() {
            let (lo, hi) = self.real_range[k];
            let name = &self.real_meta[k].name;
            // A non-finite start value (e.g. a limit of +inf meaning "none") is the model's own,
            // not something fmi2SetReal could have put there: it may come back as it was.
            if !x.is_finite() && x.to_bits() == starts.get(k).map_or(0, |s| s.to_bits()) {
                continue;
            }
            if !x.is_finite() {
                return Err(format!("Real {name} is {x}, not a finite number"));
            }
            if x < lo || x > hi {
                return Err(format!(
                    "Real {name} = {x} is outside [min, max] = [{lo}, {hi}]"
                ));
            }
        }
        for (k, &x) in s.integer.iter().enumerate() {
            let (lo, hi) = self.integer_range[k];
            if x < lo || x > hi {
                let name = &self.integer_meta[k].name;
                return Err(format!(
                    "Integer {name} = {x} is outside [min, max] = [{lo}, {hi}]"
                ));
            }
        }
        Ok(())
    }
}
