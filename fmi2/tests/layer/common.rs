//! A first-order lag behind the layer, exported with `export_fmi2!` into the test binary, and
//! `Fmu`, its instance for these tests (over the test kit's logger `Sink`), calling the C
//! functions through raw pointers like an importer would.

use fmi2_export::model_description::{model_guid, Initial, ModelInfo, ScalarVariable};
use fmi2_export::sys::*;
use fmi2_export::{Model, ModelError, StepOutcome, Values};
pub use fmi2_testkit::logger::{callbacks, Msg, Sink};
pub use fmi2_testkit::{Api, Callbacks, Inst, DISCARD, ERROR, FATAL, OK, UNWRITTEN_BITS, WARNING};
use std::ops::Deref;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, OnceLock};

pub const U: u32 = 0;
pub const Y: u32 = 1;
pub const TAU: u32 = 2;
pub const Y0: u32 = 3;
pub const X: u32 = 4;
pub const YU: u32 = 5;
pub const INV_TAU: u32 = 6;
pub const PANIC_AT: u32 = 7;
pub const DISCARD_ABOVE: u32 = 8;
/// Integer output: internal sub-steps taken since instantiate/reset (kept outside `values`).
pub const STEPS: u32 = 0;
/// Integer fixed parameter with a range.
pub const MODE: u32 = 1;
/// Boolean tunable parameter: integrate or hold.
pub const ENABLED: u32 = 0;

pub const MAX_DT: f64 = 0.01;

pub fn table() -> Vec<ScalarVariable> {
    vec![
        ScalarVariable::real("u", U).input().start(0.0),
        ScalarVariable::real("y", Y)
            .output()
            .depends_on::<&str>(&[])
            .initially_depends_on(&["y0"]),
        ScalarVariable::real("tau", TAU)
            .tunable_parameter()
            .start(0.5)
            .min(1e-6),
        ScalarVariable::real("y0", Y0).parameter().start(0.0),
        ScalarVariable::real("x", X),
        ScalarVariable::real("yu", YU).output().depends_on(&["u"]),
        ScalarVariable::real("inv_tau", INV_TAU).calculated_parameter(),
        ScalarVariable::real("panic_at", PANIC_AT)
            .tunable_parameter()
            .start(-1.0),
        ScalarVariable::real("discard_above", DISCARD_ABOVE)
            .tunable_parameter()
            .start(f64::INFINITY),
        ScalarVariable::integer("steps", STEPS)
            .output()
            .variability(fmi2_export::model_description::Variability::Discrete),
        ScalarVariable::integer("mode", MODE)
            .parameter()
            .start(1)
            .min(0)
            .max(2),
        ScalarVariable::boolean("enabled", ENABLED)
            .tunable_parameter()
            .start(true),
        ScalarVariable::real("x_guess", 9)
            .initial(Initial::Approx)
            .start(0.0),
    ]
}

pub fn info() -> ModelInfo {
    ModelInfo::new("Lag", "lag")
}

pub fn lag_guid() -> &'static str {
    static G: OnceLock<String> = OnceLock::new();
    G.get_or_init(|| model_guid(&info(), &table(), &[b"lag"]).unwrap())
}

/// dx/dt = (u - x) / tau, explicit Euler sub-steps of at most MAX_DT; y = x, yu = u + y.
pub struct Lag {
    vars: Vec<ScalarVariable>,
    guid: String,
    steps: u64,
    inv_tau: f64,
}

impl Model for Lag {
    fn instantiate(resources: Option<&Path>) -> Result<Self, ModelError> {
        if let Some(p) = resources {
            if !p.is_dir() {
                return Err(format!("resources folder {} does not exist", p.display()).into());
            }
        }
        Ok(Lag {
            vars: table(),
            guid: lag_guid().to_string(),
            steps: 0,
            inv_tau: f64::NAN,
        })
    }
    fn variables(&self) -> &[ScalarVariable] {
        &self.vars
    }
    fn guid(&self) -> &str {
        &self.guid
    }
    fn parameters_changed(&mut self, v: &mut Values) -> Result<(), ModelError> {
        self.inv_tau = 1.0 / v.real(TAU);
        Ok(())
    }
    fn initialize(&mut self, _t: f64, v: &mut Values) -> Result<(), ModelError> {
        v.set_real(X, v.real(Y0));
        Ok(())
    }
    fn calculate_values(&mut self, _t: f64, v: &mut Values) -> Result<(), ModelError> {
        v.set_real(Y, v.real(X));
        v.set_real(YU, v.real(U) + v.real(X));
        v.set_real(INV_TAU, self.inv_tau);
        v.set_integer(STEPS, self.steps as i32);
        Ok(())
    }
    fn do_step(&mut self, v: &mut Values, t: f64, h: f64) -> Result<StepOutcome, ModelError> {
        let u = v.real(U);
        if u < -1e6 {
            return Err(format!("input u = {u} below -1e6 (100% out of range)").into());
        }
        let panic_at = v.real(PANIC_AT);
        if panic_at >= 0.0 && t + h > panic_at {
            panic!("test panic at t = {t}");
        }
        let mut x = v.real(X);
        let clipped = u.min(1e3);
        if v.boolean(ENABLED) {
            // n equal sub-steps of at most MAX_DT (h = 0.1 takes 10 up to rounding).
            let n = (h / MAX_DT - 1e-9).ceil().max(1.0);
            let dt = h / n;
            for _ in 0..n as u64 {
                x += dt * (clipped - x) * self.inv_tau;
                self.steps += 1;
            }
        }
        if x.abs() > v.real(DISCARD_ABOVE) {
            return Ok(StepOutcome::Discard {
                reason: format!("|x| = {x} above the limit"),
                terminate: false,
            });
        }
        v.set_real(X, x);
        if u > 1e3 {
            return Ok(StepOutcome::Warning(format!("u = {u} clipped to 1000")));
        }
        Ok(StepOutcome::Ok)
    }
    fn save_state(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.steps.to_le_bytes());
    }
    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        let b: [u8; 8] = bytes
            .try_into()
            .map_err(|_| format!("Lag state must be 8 bytes, got {}", bytes.len()))?;
        self.steps = u64::from_le_bytes(b);
        Ok(())
    }
}

fmi2_export::export_fmi2!(Lag);

/// The same model under another GUID, reached through `fmi2_export::shim` directly (a second
/// `export_fmi2!` would clash with the first's symbols).
pub struct OtherLag(Lag);

impl Model for OtherLag {
    fn instantiate(resources: Option<&Path>) -> Result<Self, ModelError> {
        let mut l = Lag::instantiate(resources)?;
        l.guid = "{other}".into();
        Ok(OtherLag(l))
    }
    fn variables(&self) -> &[ScalarVariable] {
        self.0.variables()
    }
    fn guid(&self) -> &str {
        self.0.guid()
    }
    fn calculate_values(&mut self, t: f64, v: &mut Values) -> Result<(), ModelError> {
        self.0.calculate_values(t, v)
    }
    fn do_step(&mut self, v: &mut Values, t: f64, h: f64) -> Result<StepOutcome, ModelError> {
        self.0.do_step(v, t, h)
    }
}

/// A logger that calls fmi2GetReal(y) on the instance from inside every message (`every`) or
/// from the next message only; the statuses those calls got and how deeply the logger nested
/// (the logger stops by itself at `REENTER_CAP` instead of overflowing the stack).
#[derive(Default)]
pub struct Reentry {
    pub statuses: Mutex<Vec<fmi2Status>>,
    depth: AtomicUsize,
    pub max_depth: AtomicUsize,
    pub on: AtomicBool,
    once: bool,
}

/// The nesting at which the re-entering logger stops by itself.
pub const REENTER_CAP: usize = 50;

/// Makes `f`'s logger re-enter `f` (see [`Reentry`]).
pub fn reenter(f: &Fmu, every: bool) -> Arc<Reentry> {
    let r = Arc::new(Reentry {
        on: AtomicBool::new(true),
        once: !every,
        ..Reentry::default()
    });
    let (hook, c) = (r.clone(), f.c as usize);
    let set = f.sink.hook.set(Box::new(move |_| {
        if !hook.on.load(Ordering::SeqCst) {
            return;
        }
        if hook.once {
            hook.on.store(false, Ordering::SeqCst);
        }
        let d = hook.depth.fetch_add(1, Ordering::SeqCst) + 1;
        hook.max_depth.fetch_max(d, Ordering::SeqCst);
        if d < REENTER_CAP {
            let mut out = 0.0;
            // SAFETY: a valid value reference array and out-pointer.
            let st = unsafe { fmi2GetReal(c as fmi2Component, &Y, 1, &mut out) };
            hook.statuses.lock().unwrap().push(st);
        }
        hook.depth.fetch_sub(1, Ordering::SeqCst);
    }));
    assert!(set.is_ok(), "one hook per instance");
    r
}

/// The lag's C functions, for the test kit's instance.
pub const API: Api = fmi2_testkit::fmi_api!(self);

/// A lag instance: the test kit's [`Inst`] over [`API`] (frees the instance on drop), with the
/// calls these tests add.
pub struct Fmu(pub Inst);

impl Deref for Fmu {
    type Target = Inst;
    fn deref(&self) -> &Inst {
        &self.0
    }
}

impl Fmu {
    pub fn try_new(
        name: &str,
        guid: &str,
        resources: Option<&str>,
        logging_on: bool,
    ) -> (Option<Fmu>, Vec<Msg>) {
        let given = Callbacks {
            logging_off: !logging_on,
            ..Callbacks::default()
        };
        let kind = fmi2Type_fmi2CoSimulation;
        let (inst, msgs) = Inst::create(&API, Some(name), kind, Some(guid), resources, given);
        (inst.map(Fmu), msgs)
    }

    pub fn new(name: &str) -> Fmu {
        // Logging on: FMI 2.0 logs nothing through categories that are off.
        Self::try_new(name, lag_guid(), None, true)
            .0
            .expect("instantiate")
    }

    /// Instantiated, experiment from 0 without stop time, initialised.
    pub fn initialized(name: &str) -> Fmu {
        Self::initialize(Fmu::new(name))
    }

    /// Like `initialized`, instantiated with loggingOn = false (no category enabled).
    pub fn initialized_quiet(name: &str) -> Fmu {
        Self::initialize(
            Self::try_new(name, lag_guid(), None, false)
                .0
                .expect("instantiate"),
        )
    }

    fn initialize(f: Fmu) -> Fmu {
        assert_eq!(f.setup(0.0, None), OK);
        assert_eq!(f.enter_init(), OK);
        assert_eq!(f.exit_init(), OK);
        f
    }

    pub fn last_error(&self) -> String {
        self.texts(ERROR).pop().unwrap_or_default()
    }
    pub fn get_real(&self, vr: u32) -> f64 {
        self.reals(&[vr])[0]
    }
    pub fn set_real(&self, vr: u32, x: f64) -> fmi2Status {
        self.set_reals(&[vr], &[x])
    }
    pub fn get_boolean(&self, vr: u32) -> (fmi2Status, fmi2Boolean) {
        let mut out = -1;
        let s = unsafe { fmi2GetBoolean(self.c, &vr, 1, &mut out) };
        (s, out)
    }
    pub fn set_boolean(&self, vr: u32, x: fmi2Boolean) -> fmi2Status {
        unsafe { fmi2SetBoolean(self.c, &vr, 1, &x) }
    }
    /// All Real values that are readable (every Real of the table), as bits.
    pub fn all_bits(&self) -> Vec<u64> {
        let vrs: Vec<u32> = (0..10).collect();
        let v = self.reals(&vrs);
        let (si, steps) = self.get_integer(STEPS);
        assert_eq!(si, OK);
        v.iter()
            .map(|x| x.to_bits())
            .chain([steps as u64])
            .collect()
    }
}

/// Steps `f` from `t0` by `n` steps of `h` (t = t0 + k h), asserting OK; returns all bits after
/// each step.
pub fn run(f: &Fmu, t0: f64, h: f64, n: usize) -> Vec<Vec<u64>> {
    (0..n)
        .map(|k| {
            let t = t0 + k as f64 * h;
            assert_eq!(f.step(t, h), OK, "step at {t}: {:?}", f.messages());
            f.all_bits()
        })
        .collect()
}
