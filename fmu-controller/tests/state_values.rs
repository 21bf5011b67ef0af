//! Defect 2 and the time-overflow item of issue 12. fmi2DeSerializeFMUstate checked the
//! structure, GUID and checksum of state bytes but not the values: a crafted state (checksum
//! recomputed) with NaN in y[1] restored with fmi2OK and fmi2GetReal returned NaN; a restored
//! time of NaN disabled the communication-point check. Now every restored value is checked as
//! fmi2SetReal / fmi2SetInteger would check it (finite, within [min, max]) and every time must be
//! finite: fmi2Error with a message, no state created, no effect. fmi2DoStep refuses a step whose
//! end time is not finite (start 1.79e308, h = 1e307 gave fmi2OK and t = inf).
#![cfg(in_process_host)] // Linux on x86_64, aarch64 (fmi2/build-support)

const API: Api = fmi_api!(tsfmu_controller);

use controller_model::ControllerData;
use fmi2_testkit::*;
use model_description::Kind;
use tsfmu_controller::*;

fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}

struct Fixture {
    inst: Inst,
    guid: String,
    /// Real slots (table order of the Reals) by name, and the Integers'.
    reals: Vec<(String, u32)>,
    integers: Vec<(String, u32)>,
}

fn fixture() -> Fixture {
    let d = ControllerData::paper_default().description().unwrap();
    let names = |real: bool| {
        d.variables
            .iter()
            .filter(|v| {
                matches!(v.kind, Kind::Real(_)) == real && !matches!(v.kind, Kind::Boolean { .. })
            })
            .map(|v| (v.name.clone(), v.value_reference))
            .collect::<Vec<_>>()
    };
    let inst = Inst::new(&API, &d.info.guid, None);
    inst.init();
    assert_eq!(inst.set_reals(&[vr(&names(true), "y[1]")], &[0.25]), OK);
    assert_eq!(inst.step(0.0, 1e-3), OK);
    Fixture {
        inst,
        guid: d.info.guid,
        reals: names(true),
        integers: names(false),
    }
}

fn vr(list: &[(String, u32)], name: &str) -> u32 {
    list.iter()
        .find(|(n, _)| n == name)
        .unwrap_or_else(|| panic!("no {name}"))
        .1
}

fn slot(list: &[(String, u32)], name: &str) -> usize {
    list.iter().position(|(n, _)| n == name).unwrap()
}

impl Fixture {
    fn bytes(&self) -> Vec<u8> {
        let s = self.inst.get_state();
        let b = self.inst.serialize(s);
        self.inst.free_state(s);
        b
    }
    /// Offset of the five times (time, start, stop, tolerance, last successful time).
    fn times_at(&self) -> usize {
        8 + 4 + 4 + self.guid.len() + 2
    }
    fn real_at(&self, slot: usize) -> usize {
        self.times_at() + 5 * 8 + 4 + 8 * slot
    }
    fn integer_at(&self, slot: usize) -> usize {
        self.real_at(self.reals.len()) + 4 + 4 * slot
    }
    /// `b` with the f64 at `at` replaced and the checksum recomputed.
    fn with_f64(&self, b: &[u8], at: usize, x: f64) -> Vec<u8> {
        let mut c = b.to_vec();
        c[at..at + 8].copy_from_slice(&x.to_bits().to_le_bytes());
        seal(c)
    }
    fn all_reals(&self) -> Vec<u64> {
        let vrs: Vec<u32> = self.reals.iter().map(|r| r.1).collect();
        self.inst.reals(&vrs).iter().map(|x| x.to_bits()).collect()
    }
    /// The bytes are refused with a message containing `words`, and nothing changed.
    fn refused(&self, bytes: &[u8], words: &[&str]) {
        let before = self.all_reals();
        let msg = match self.inst.deserialize(bytes) {
            Ok(_) => panic!("accepted a state that should contain {words:?}"),
            Err(m) => m,
        };
        for w in words {
            assert!(msg.contains(w), "{msg:?} lacks {w:?}");
        }
        assert_eq!(self.all_reals(), before, "a refused state had an effect");
    }
}

fn seal(mut c: Vec<u8>) -> Vec<u8> {
    let n = c.len() - 8;
    let sum = fnv1a64(&c[..n]);
    c[n..].copy_from_slice(&sum.to_le_bytes());
    c
}

#[test]
fn crafted_values_in_state_bytes_are_refused() {
    let f = fixture();
    let b = f.bytes();
    let y = slot(&f.reals, "y[1]");
    // The unedited bytes and an in-range edit are accepted: the checks below are not vacuous.
    let s = f.inst.deserialize(&b).expect("the FMU's own state");
    f.inst.free_state(s);
    let ok = f.with_f64(&b, f.real_at(y), 0.5);
    let s = f
        .inst
        .deserialize(&ok)
        .expect("y = 0.5 is a value fmi2SetReal accepts");
    assert_eq!(f.inst.set_state(s), OK);
    assert_eq!(f.inst.reals(&[vr(&f.reals, "y[1]")]), [0.5]);
    f.inst.free_state(s);

    for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        f.refused(
            &f.with_f64(&b, f.real_at(y), x),
            &["rejected", "Real y[1]", "not a finite number"],
        );
    }
    // A parameter below its min (dt has min 1e-12), and every other Real as NaN.
    let dt = slot(&f.reals, "dt");
    f.refused(
        &f.with_f64(&b, f.real_at(dt), 0.0),
        &["Real dt = 0", "outside [min, max]"],
    );
    for (k, (name, _)) in f.reals.iter().enumerate() {
        f.refused(
            &f.with_f64(&b, f.real_at(k), f64::NAN),
            &[&format!("Real {name} is NaN")],
        );
    }
    // An Integer outside its range (injection is 0..=3).
    let inj = slot(&f.integers, "injection");
    let mut c = b.clone();
    let at = f.integer_at(inj);
    c[at..at + 4].copy_from_slice(&7i32.to_le_bytes());
    f.refused(
        &seal(c),
        &["Integer injection = 7", "outside [min, max] = [0, 3]"],
    );
    // Times: NaN/inf time, last successful time, start time.
    for (k, what) in [
        (0, "its time"),
        (1, "its start time"),
        (4, "its last successful time"),
    ] {
        for x in [f64::NAN, f64::INFINITY, -f64::INFINITY] {
            f.refused(
                &f.with_f64(&b, f.times_at() + 8 * k, x),
                &[what, "not a finite number"],
            );
        }
    }
}

#[test]
fn nan_time_cannot_disable_the_communication_point_check() {
    // The exploit of the issue: restore a state whose time is NaN, then step from any time.
    let f = fixture();
    let b = f.bytes();
    let nan_time = f.with_f64(&b, f.times_at(), f64::NAN);
    match f.inst.deserialize(&nan_time) {
        Err(msg) => assert!(msg.contains("its time is NaN"), "{msg}"),
        Ok(s) => {
            assert_eq!(f.inst.set_state(s), OK);
            assert_ne!(
                f.inst.step(12345.0, 1e-3),
                OK,
                "a NaN time let fmi2DoStep(12345) through"
            );
        }
    }
    assert_eq!(f.inst.step(12345.0, 1e-3), ERROR);
}

#[test]
fn step_ending_beyond_f64_is_refused() {
    let d = ControllerData::paper_default().description().unwrap();
    let i = Inst::new(&API, &d.info.guid, None);
    let t0 = 1.79e308;
    assert_eq!(unsafe { fmi2SetupExperiment(i.c, 0, 0.0, t0, 0, 0.0) }, OK);
    assert_eq!(i.enter_init(), OK);
    assert_eq!(i.exit_init(), OK);
    assert_eq!(i.step(t0, 1e307), ERROR, "t + h = inf must be refused");
    let msg = i.last_message();
    assert!(
        msg.contains("not a finite time") && msg.contains("inf"),
        "{msg}"
    );
    // No effect: the instance still steps from t0 (h small enough to end at a finite time).
    assert_ne!(i.step(t0, 1e300), ERROR, "{:?}", i.messages());
}
