//! (c) FMU state deserialization on both FMUs: arbitrary bytes, and real serialized states with
//! fuzzed edits (checksum recomputed or not), give fmi2OK or fmi2Error, never a panic or crash;
//! an accepted state can be set, stepped and read without a panic.
#![no_main]

use fmi2_export::shim::*;
use fmi2_export::sys::*;
use fmi2_export::Model;
use libfuzzer_sys::fuzz_target;
use std::ptr;
use std::sync::OnceLock;
use tsfmu_fuzz::*;

fn run<M: Model>(i: &Inst<M>, base: fmi2FMUstate, valid: &[Vec<u8>], data: &[u8]) {
    // One running instance per FMU, put back into its baseline state before each input
    // (instantiating parses and checks the model, which would dominate the run).
    assert_eq!(unsafe { set_fmu_state::<M>(i.c, base) }, OK);
    let before = i.messages();
    let (mode, rest) = data.split_first().unwrap();
    let bytes = match mode % 4 {
        // The fuzzer's bytes as they are.
        0 => rest.to_vec(),
        // A real state with (position, value) edits, resealed when mode & 4.
        _ => {
            let mut b = valid[(*mode as usize / 8) % valid.len()].clone();
            for e in rest.chunks(3) {
                if e.len() == 3 {
                    let at = u16::from_le_bytes([e[0], e[1]]) as usize % b.len();
                    b[at] = e[2];
                }
            }
            if mode % 4 == 2 {
                let cut = rest.len() % b.len();
                b.truncate(b.len() - cut);
            }
            if mode & 4 != 0 {
                reseal(&mut b);
            }
            b
        }
    };
    let mut st: fmi2FMUstate = ptr::null_mut();
    let s = unsafe { deserialize_fmu_state::<M>(i.c, bytes.as_ptr().cast(), bytes.len(), &mut st) };
    assert!(
        s == OK || s == ERROR,
        "fmi2DeSerializeFMUstate returned {s}"
    );
    if s != OK {
        assert!(st.is_null());
        assert!(i.messages() > before, "rejected without a message");
        return;
    }
    unsafe {
        let s = set_fmu_state::<M>(i.c, st);
        assert!(s == OK || s == ERROR, "fmi2SetFMUstate returned {s}");
        let mut t = 0.0;
        let _ = get_real_status::<M>(i.c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut t);
        let s = do_step::<M>(i.c, t, 1e-3, 1);
        assert!(
            s != fmi2Status_fmi2Fatal,
            "fmi2DoStep after a restored state panicked"
        );
        let mut v = [0.0f64; 1];
        for r in 0..40u32 {
            let _ = get_real::<M>(i.c, &r, 1, v.as_mut_ptr());
        }
        assert_eq!(free_fmu_state::<M>(i.c, &mut st), OK);
    }
}

/// Serialized states of `M` in several modes (instantiated, running, after a reset).
fn samples<M: Model>(guid: &str) -> Vec<Vec<u8>> {
    let mut out = Vec::new();
    let a = Inst::<M>::new(guid).unwrap();
    let st = a.get_state();
    out.push(a.serialize(st));
    let b = Inst::<M>::running(guid, 3);
    let st = b.get_state();
    out.push(b.serialize(st));
    unsafe { terminate::<M>(b.c) };
    let st = b.get_state();
    out.push(b.serialize(st));
    out
}

struct Fixture {
    c: Inst<Controller>,
    c_base: fmi2FMUstate,
    c_valid: Vec<Vec<u8>>,
    p: Inst<Plant>,
    p_base: fmi2FMUstate,
    p_valid: Vec<Vec<u8>>,
}

// Raw pointers inside; the fuzzer runs inputs on one thread.
unsafe impl Send for Fixture {}
unsafe impl Sync for Fixture {}

fuzz_target!(|data: &[u8]| {
    static FIXTURE: OnceLock<Fixture> = OnceLock::new();
    let f = FIXTURE.get_or_init(|| {
        let (gc, gp) = (guid::<Controller>(), guid::<Plant>());
        let (c, p) = (Inst::running(&gc, 1), Inst::running(&gp, 1));
        let (c_base, p_base) = (c.get_state(), p.get_state());
        let (c_valid, p_valid) = (samples::<Controller>(&gc), samples::<Plant>(&gp));
        Fixture {
            c,
            c_base,
            c_valid,
            p,
            p_base,
            p_valid,
        }
    });
    if data.len() < 2 {
        return;
    }
    let (which, rest) = data.split_first().unwrap();
    if which & 1 == 0 {
        run::<Controller>(&f.c, f.c_base, &f.c_valid, rest);
    } else {
        run::<Plant>(&f.p, f.p_base, &f.p_valid, rest);
    }
});
