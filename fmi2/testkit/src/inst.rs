//! One FMU instance made through an [`Api`], with its logger [`Sink`]; freed on drop.

use crate::api::{Api, OK, WARNING};
use crate::logger::{callbacks, Msg, Sink};
use fmi2_export::sys::*;
use std::cell::Cell;
use std::ffi::CString;
use std::ptr;

/// What fmi2Instantiate is given besides the strings; the default gives everything, with
/// loggingOn = true (FMI 2.0 logs nothing through categories that are off).
#[derive(Clone, Copy, Debug, Default)]
pub struct Callbacks {
    /// NULL instead of the `fmi2CallbackFunctions` struct.
    pub no_functions: bool,
    /// NULL instead of its logger (the test kit's shim).
    pub no_logger: bool,
    /// loggingOn = false.
    pub logging_off: bool,
}

/// Bits of the value [`Inst::get_reals`] fills its output with: a NaN with a payload no model
/// computes, so a value the call did not write shows.
pub const UNWRITTEN_BITS: u64 = 0x7ff8_dead_beef_0000;

/// An instance with its logger; freed on drop. Every method is one FMI call (or a few, named).
pub struct Inst {
    pub api: Api,
    pub c: fmi2Component,
    pub sink: Box<Sink>,
    _callbacks: Box<fmi2CallbackFunctions>,
    /// The FMU's communication time as [`Inst::advance`] tracks it.
    pub time: Cell<f64>,
}

// Instances are moved to other threads by the thread tests; the layer serialises calls.
unsafe impl Send for Inst {}

impl Inst {
    /// fmi2Instantiate with each argument controllable; the instance, if any, and what was
    /// logged meanwhile.
    pub fn create(
        api: &Api,
        name: Option<&str>,
        kind: fmi2Type,
        guid: Option<&str>,
        resources: Option<&str>,
        given: Callbacks,
    ) -> (Option<Inst>, Vec<Msg>) {
        let sink = Box::<Sink>::default();
        let mut cb = callbacks(&sink);
        if given.no_logger {
            cb.logger = None;
        }
        let callbacks = Box::new(cb);
        let cs = |s: Option<&str>| s.map(|s| CString::new(s).unwrap());
        let (name, guid, res) = (cs(name), cs(guid), cs(resources));
        let p = |s: &Option<CString>| s.as_ref().map_or(ptr::null(), |s| s.as_ptr());
        let functions: *const fmi2CallbackFunctions = if !given.no_functions {
            &*callbacks
        } else {
            ptr::null()
        };
        // SAFETY: every string is NUL-terminated or NULL; the callbacks and the sink are boxed
        // and live as long as the instance.
        let c = unsafe {
            let logging_on = !given.logging_off as fmi2Boolean;
            (api.instantiate.unwrap())(p(&name), kind, p(&guid), p(&res), functions, 0, logging_on)
        };
        let msgs = sink.messages.lock().unwrap().clone();
        if c.is_null() {
            return (None, msgs);
        }
        let inst = Inst {
            api: *api,
            c,
            sink,
            _callbacks: callbacks,
            time: Cell::new(0.0),
        };
        (Some(inst), msgs)
    }

    /// A co-simulation instance named "test"; on NULL the texts logged.
    pub fn try_new(api: &Api, guid: &str, resources: Option<&str>) -> Result<Inst, Vec<String>> {
        match Self::create(
            api,
            Some("test"),
            fmi2Type_fmi2CoSimulation,
            Some(guid),
            resources,
            Callbacks::default(),
        ) {
            (Some(i), _) => Ok(i),
            (None, msgs) => Err(msgs.into_iter().map(|m| m.text).collect()),
        }
    }

    pub fn new(api: &Api, guid: &str, resources: Option<&str>) -> Inst {
        Self::try_new(api, guid, resources).unwrap_or_else(|m| panic!("instantiate failed: {m:?}"))
    }

    /// The callback struct the instance was given (boxed: its address does not change).
    pub fn callbacks(&self) -> &fmi2CallbackFunctions {
        &self._callbacks
    }
    pub fn messages(&self) -> Vec<Msg> {
        self.sink.messages.lock().unwrap().clone()
    }
    pub fn clear(&self) {
        self.sink.messages.lock().unwrap().clear();
    }
    /// Texts of the messages logged with `status`.
    pub fn texts(&self, status: fmi2Status) -> Vec<String> {
        self.messages()
            .into_iter()
            .filter(|m| m.status == status)
            .map(|m| m.text)
            .collect()
    }
    pub fn last_message(&self) -> String {
        self.messages().pop().map(|m| m.text).unwrap_or_default()
    }

    /// fmi2SetupExperiment(no tolerance, start, stop); the tracked time starts at `start`.
    pub fn setup(&self, start: f64, stop: Option<f64>) -> fmi2Status {
        self.time.set(start);
        // SAFETY: a live instance; scalar arguments only.
        unsafe {
            (self.api.setup_experiment.unwrap())(
                self.c,
                0,
                0.0,
                start,
                stop.is_some() as fmi2Boolean,
                stop.unwrap_or(0.0),
            )
        }
    }
    pub fn enter_init(&self) -> fmi2Status {
        // SAFETY: a live instance.
        unsafe { (self.api.enter_initialization_mode.unwrap())(self.c) }
    }
    pub fn exit_init(&self) -> fmi2Status {
        // SAFETY: a live instance.
        unsafe { (self.api.exit_initialization_mode.unwrap())(self.c) }
    }
    /// Setup from 0 (optional stop), enter and exit initialization: StepComplete at t = 0.
    pub fn initialize(&self, stop: Option<f64>) {
        assert_eq!(self.setup(0.0, stop), OK, "{:?}", self.messages());
        assert_eq!(self.enter_init(), OK, "{:?}", self.messages());
        assert_eq!(self.exit_init(), OK, "{:?}", self.messages());
    }
    /// `initialize(None)`.
    pub fn init(&self) {
        self.initialize(None)
    }
    /// fmi2DoStep(t, h) (the tracked time is not changed).
    pub fn step(&self, t: f64, h: f64) -> fmi2Status {
        // SAFETY: a live instance; scalar arguments only.
        unsafe { (self.api.do_step.unwrap())(self.c, t, h, 1) }
    }
    /// fmi2DoStep(time, h); the tracked time advances on OK or Warning.
    pub fn advance(&self, h: f64) -> fmi2Status {
        let s = self.step(self.time.get(), h);
        if s == OK || s == WARNING {
            self.time.set(self.time.get() + h);
        }
        s
    }
    /// Steps k = k0..k0 + n of size h at t_k = k h, each with the input `vr` set to `input(t_k)`
    /// first (all asserting fmi2OK); returns the Reals `watch` after each step.
    pub fn run_steps(
        &self,
        (k0, n, h): (usize, usize, f64),
        (vr, input): (u32, fn(f64) -> f64),
        watch: &[u32],
    ) -> Vec<Vec<f64>> {
        (k0..k0 + n)
            .map(|k| {
                let t = k as f64 * h;
                assert_eq!(self.set_reals(&[vr], &[input(t)]), OK);
                assert_eq!(self.step(t, h), OK, "{:?}", self.messages());
                self.reals(watch)
            })
            .collect()
    }
    pub fn terminate(&self) -> fmi2Status {
        // SAFETY: a live instance.
        unsafe { (self.api.terminate.unwrap())(self.c) }
    }
    pub fn reset(&self) -> fmi2Status {
        self.time.set(0.0);
        // SAFETY: a live instance.
        unsafe { (self.api.reset.unwrap())(self.c) }
    }

    pub fn get_reals(&self, vrs: &[u32]) -> (fmi2Status, Vec<f64>) {
        let mut out = vec![f64::from_bits(UNWRITTEN_BITS); vrs.len()];
        // SAFETY: both arrays hold vrs.len() elements.
        let s = unsafe {
            (self.api.get_real.unwrap())(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
        };
        (s, out)
    }
    /// The values, asserting fmi2OK.
    pub fn reals(&self, vrs: &[u32]) -> Vec<f64> {
        let (s, v) = self.get_reals(vrs);
        assert_eq!(s, OK, "fmi2GetReal {vrs:?}: {:?}", self.messages());
        v
    }
    /// Bits of the Reals `vrs`, or None if they cannot be read in this state.
    pub fn real_bits(&self, vrs: &[u32]) -> Option<Vec<u64>> {
        let (s, v) = self.get_reals(vrs);
        (s == OK).then(|| v.iter().map(|x| x.to_bits()).collect())
    }
    pub fn set_reals(&self, vrs: &[u32], values: &[f64]) -> fmi2Status {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: both arrays hold vrs.len() elements.
        unsafe { (self.api.set_real.unwrap())(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }
    pub fn get_integer(&self, vr: u32) -> (fmi2Status, i32) {
        let mut out = -1;
        // SAFETY: one value reference, one value.
        let s = unsafe { (self.api.get_integer.unwrap())(self.c, &vr, 1, &mut out) };
        (s, out)
    }
    pub fn set_integer(&self, vr: u32, x: i32) -> fmi2Status {
        self.set_integers(&[vr], &[x])
    }
    pub fn set_integers(&self, vrs: &[u32], values: &[i32]) -> fmi2Status {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: both arrays hold vrs.len() elements.
        unsafe { (self.api.set_integer.unwrap())(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }
    pub fn last_successful_time(&self) -> (fmi2Status, f64) {
        let mut t = f64::NAN;
        // SAFETY: a valid out-pointer.
        let s = unsafe {
            (self.api.get_real_status.unwrap())(
                self.c,
                fmi2StatusKind_fmi2LastSuccessfulTime,
                &mut t,
            )
        };
        (s, t)
    }

    /// fmi2GetBooleanStatus(fmi2Terminated): the status and the value.
    pub fn terminated(&self) -> (fmi2Status, fmi2Boolean) {
        let mut b = -1;
        // SAFETY: a valid out-pointer.
        let s = unsafe {
            (self.api.get_boolean_status.unwrap())(self.c, fmi2StatusKind_fmi2Terminated, &mut b)
        };
        (s, b)
    }

    pub fn get_state(&self) -> fmi2FMUstate {
        let mut st: fmi2FMUstate = ptr::null_mut();
        // SAFETY: a valid out-pointer holding NULL (a new state).
        let s = unsafe { (self.api.get_fmu_state.unwrap())(self.c, &mut st) };
        assert_eq!(s, OK, "fmi2GetFMUstate: {:?}", self.messages());
        st
    }
    pub fn set_state(&self, st: fmi2FMUstate) -> fmi2Status {
        // SAFETY: the layer checks `st` against its own states.
        unsafe { (self.api.set_fmu_state.unwrap())(self.c, st) }
    }
    pub fn free_state(&self, mut st: fmi2FMUstate) -> fmi2Status {
        // SAFETY: as for set_state; the pointer to it is valid.
        unsafe { (self.api.free_fmu_state.unwrap())(self.c, &mut st) }
    }
    pub fn serialize(&self, st: fmi2FMUstate) -> Vec<u8> {
        let mut n = 0usize;
        // SAFETY: a valid out-pointer.
        let s = unsafe { (self.api.serialized_fmu_state_size.unwrap())(self.c, st, &mut n) };
        assert_eq!(s, OK, "{:?}", self.messages());
        let mut b = vec![0u8; n];
        // SAFETY: the buffer holds n bytes.
        let s = unsafe {
            (self.api.serialize_fmu_state.unwrap())(self.c, st, b.as_mut_ptr().cast(), n)
        };
        assert_eq!(s, OK, "{:?}", self.messages());
        b
    }
    /// fmi2DeSerializeFMUstate: the status and the new state (NULL unless OK).
    pub fn deserialize_status(&self, bytes: &[u8]) -> (fmi2Status, fmi2FMUstate) {
        let mut st: fmi2FMUstate = ptr::null_mut();
        // SAFETY: the buffer holds bytes.len() bytes; a valid out-pointer.
        let s = unsafe {
            (self.api.deserialize_fmu_state.unwrap())(
                self.c,
                bytes.as_ptr().cast(),
                bytes.len(),
                &mut st,
            )
        };
        (s, st)
    }
    /// fmi2DeSerializeFMUstate: the new state, or the last message logged.
    pub fn deserialize(&self, bytes: &[u8]) -> Result<fmi2FMUstate, String> {
        match self.deserialize_status(bytes) {
            (s, st) if s == OK => Ok(st),
            _ => Err(self.last_message()),
        }
    }

    /// The FMU state taken now continues bit for bit: `cont` (the next steps) gives the same
    /// values after fmi2SetFMUstate, even though the tunable parameter `vr` was set to `changed`
    /// in between (it is restored to its value `was`), and in `other` after serialize and
    /// deserialize. Frees both states; returns the serialized bytes.
    pub fn state_round_trip(
        &self,
        other: &Inst,
        (vr, changed, was): (u32, f64, f64),
        cont: impl Fn(&Inst) -> Vec<Vec<f64>>,
    ) -> Vec<u8> {
        let s = self.get_state();
        let a = cont(self);
        assert_eq!(self.set_reals(&[vr], &[changed]), OK);
        assert_eq!(self.set_state(s), OK);
        assert_eq!(self.reals(&[vr]), [was], "restored with the state");
        assert_eq!(cont(self), a, "after fmi2SetFMUstate");
        let bytes = self.serialize(s);
        let s2 = other.deserialize(&bytes).unwrap();
        assert_eq!(other.set_state(s2), OK);
        assert_eq!(cont(other), a, "after fmi2DeSerializeFMUstate");
        other.free_state(s2);
        self.free_state(s);
        bytes
    }
}

impl Drop for Inst {
    fn drop(&mut self) {
        // SAFETY: the instance was made by this Api and is freed once.
        unsafe { (self.api.free_instance.unwrap())(self.c) }
    }
}
