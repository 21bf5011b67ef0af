//! (a) Random sequences of FMI calls with random arguments on both FMUs (through the layer's
//! generic shims): no call panics inside the FMU (that would be fmi2Fatal), none crashes, and an
//! fmi2OK step never leaves a non-finite output.
#![no_main]

use fmi2_export::shim::*;
use fmi2_export::sys::*;
use fmi2_export::Model;
use libfuzzer_sys::arbitrary::{Result, Unstructured};
use libfuzzer_sys::fuzz_target;
use std::ffi::{c_char, CString};
use std::ptr;
use std::sync::{Mutex, OnceLock};
use tsfmu_fuzz::*;

fn real(u: &mut Unstructured) -> Result<f64> {
    Ok(match u.int_in_range(0..=9)? {
        0 => f64::NAN,
        1 => f64::INFINITY,
        2 => -f64::MAX,
        3 => 1e300,
        4 => 0.0,
        5 => 1e-3,
        6 => -1.0,
        7 => u.int_in_range(-1000i32..=1000)? as f64 * 1e-3,
        _ => f64::from_bits(u.arbitrary()?),
    })
}

fn vr(u: &mut Unstructured) -> Result<u32> {
    Ok(if u.ratio(7, 8)? {
        u.int_in_range(0..=40)?
    } else {
        u.arbitrary()?
    })
}

struct Run<M: Model> {
    guid: String,
    insts: Vec<Inst<M>>,
    /// FMU states handed out (possibly freed since: the layer must refuse those).
    states: Vec<(usize, fmi2FMUstate)>,
    foreign: [u64; 32],
}

/// The array as the value[] argument, or NULL when the case passes NULL arrays.
fn out_or_null<T>(null: bool, v: &mut [T]) -> *mut T {
    if null {
        ptr::null_mut()
    } else {
        v.as_mut_ptr()
    }
}

/// As `out_or_null`, for an input array.
fn in_or_null<T>(null: bool, v: &[T]) -> *const T {
    if null {
        ptr::null()
    } else {
        v.as_ptr()
    }
}

fn ok_or_error(s: fmi2Status, what: &str) {
    assert!(s != FATAL, "{what}: fmi2Fatal (a panic inside the FMU)");
}

impl<M: Model> Run<M> {
    fn op(&mut self, u: &mut Unstructured) -> Result<()> {
        // Not `ratio`: on exhausted data it returns true, and instantiating is the costly call.
        if self.insts.is_empty() || u.int_in_range(0..=999u32)? == 999 {
            if self.insts.len() < 3 {
                if let Some(i) = Inst::<M>::new(&self.guid) {
                    self.insts.push(i);
                }
            } else {
                let k = u.choose_index(self.insts.len())?;
                let i = self.insts.remove(k);
                self.states.retain(|(o, _)| *o != i.c as usize);
                drop(i);
            }
            return Ok(());
        }
        let k = u.choose_index(self.insts.len())?;
        let c = if u.int_in_range(0..=49u32)? == 49 {
            ptr::null_mut()
        } else {
            self.insts[k].c
        };
        let n = u.int_in_range(0..=6usize)?;
        let vrs: Vec<u32> = (0..n).map(|_| vr(u)).collect::<Result<_>>()?;
        let null_arrays = u.ratio(1, 12)?;
        let vp = in_or_null(null_arrays, &vrs);
        let nvr = if null_arrays {
            u.int_in_range(0..=3)?
        } else {
            n
        };
        let mut reals = vec![0.0f64; n.max(1)];
        let mut ints = vec![0i32; n.max(1)];
        let st_pick = |u: &mut Unstructured, r: &mut Self| -> Result<fmi2FMUstate> {
            Ok(match u.int_in_range(0..=5)? {
                0 => ptr::null_mut(),
                1 => r.foreign.as_mut_ptr().cast(),
                _ if !r.states.is_empty() => r.states[u.choose_index(r.states.len())?].1,
                _ => ptr::null_mut(),
            })
        };
        let s = unsafe {
            match u.int_in_range(0..=21)? {
                0 => setup_experiment::<M>(
                    c,
                    u.arbitrary::<bool>()? as i32,
                    real(u)?,
                    if u.ratio(3, 4)? { 0.0 } else { real(u)? },
                    u.arbitrary::<bool>()? as i32,
                    real(u)?,
                ),
                1 => enter_initialization_mode::<M>(c),
                2 => exit_initialization_mode::<M>(c),
                3 => terminate::<M>(c),
                4 => reset::<M>(c),
                5 => get_real::<M>(c, vp, nvr, out_or_null(null_arrays, &mut reals)),
                6 => {
                    for x in reals.iter_mut() {
                        *x = real(u)?;
                    }
                    set_real::<M>(c, vp, nvr, in_or_null(null_arrays, &reals))
                }
                7 => get_integer::<M>(c, vp, nvr, out_or_null(null_arrays, &mut ints)),
                8 => {
                    for x in ints.iter_mut() {
                        *x = u.int_in_range(-3..=5)?;
                    }
                    set_integer::<M>(c, vp, nvr, in_or_null(null_arrays, &ints))
                }
                9 => get_boolean::<M>(c, vp, nvr, out_or_null(null_arrays, &mut ints)),
                10 => set_boolean::<M>(c, vp, nvr, in_or_null(null_arrays, &ints)),
                11 => {
                    let mut out: Vec<fmi2String> = vec![ptr::null(); n.max(1)];
                    get_string::<M>(c, vp, nvr, out.as_mut_ptr())
                }
                12 | 13 | 14 => {
                    // Mostly at the FMU's own time, so that steps get through.
                    let mut t = 0.0;
                    let _ = get_real_status::<M>(c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut t);
                    let t = if u.ratio(7, 8)? { t } else { real(u)? };
                    // Long steps cost up to 1e6 sub-steps each: rare, so that sequences stay fast.
                    let h = if u.ratio(15, 16)? {
                        [1e-3, 2e-3, 1e-2][u.choose_index(3)?]
                    } else {
                        real(u)?
                    };
                    let s = do_step::<M>(c, t, h, 1);
                    if s == OK && !c.is_null() {
                        let all: Vec<u32> = (0..40).collect();
                        let mut v = [0.0f64; 1];
                        for r in all {
                            if get_real::<M>(c, &r, 1, v.as_mut_ptr()) == OK {
                                assert!(v[0].is_finite(), "vr {r} = {} after an OK step", v[0]);
                            }
                        }
                    }
                    s
                }
                15 => {
                    let mut st = if u.arbitrary()? {
                        ptr::null_mut()
                    } else {
                        st_pick(u, self)?
                    };
                    let s = get_fmu_state::<M>(c, &mut st);
                    if s == OK {
                        self.states.push((c as usize, st));
                    }
                    s
                }
                16 => set_fmu_state::<M>(c, st_pick(u, self)?),
                17 => {
                    let mut st = st_pick(u, self)?;
                    free_fmu_state::<M>(c, &mut st)
                }
                18 => {
                    let st = st_pick(u, self)?;
                    let mut size = 0usize;
                    let s = serialized_fmu_state_size::<M>(c, st, &mut size);
                    if s == OK {
                        let mut b = vec![0u8; size];
                        let size = if u.ratio(1, 8)? {
                            size.saturating_sub(1)
                        } else {
                            size
                        };
                        ok_or_error(
                            serialize_fmu_state::<M>(c, st, b.as_mut_ptr().cast(), size),
                            "serialize",
                        );
                        if u.arbitrary()? {
                            let k = u.choose_index(b.len().max(1))?;
                            if let Some(x) = b.get_mut(k) {
                                *x = u.arbitrary()?;
                            }
                            if u.arbitrary()? {
                                reseal(&mut b);
                            }
                        }
                        let mut back: fmi2FMUstate = ptr::null_mut();
                        let s =
                            deserialize_fmu_state::<M>(c, b.as_ptr().cast(), b.len(), &mut back);
                        if s == OK {
                            self.states.push((c as usize, back));
                        }
                        s
                    } else {
                        s
                    }
                }
                19 => {
                    let names = ["logEvents", "logAll", "logStatusError", "bogus", ""];
                    let cs: Vec<CString> = (0..u.int_in_range(0..=3)?)
                        .map(|_| Ok(CString::new(names[u.choose_index(names.len())?]).unwrap()))
                        .collect::<Result<_>>()?;
                    let ps: Vec<*const c_char> = cs.iter().map(|s| s.as_ptr()).collect();
                    let p = if ps.is_empty() && u.arbitrary()? {
                        ptr::null()
                    } else {
                        ps.as_ptr()
                    };
                    set_debug_logging::<M>(c, u.arbitrary::<bool>()? as i32, ps.len(), p)
                }
                20 => {
                    let kind = u.int_in_range(0..=5u32)?;
                    let (mut a, mut b, mut d) = (0i32, 0.0f64, ptr::null::<c_char>());
                    let mut st: fmi2Status = 0;
                    match u.int_in_range(0..=4)? {
                        0 => get_status::<M>(c, kind, &mut st),
                        1 => get_real_status::<M>(c, kind, &mut b),
                        2 => get_integer_status::<M>(c, kind, &mut a),
                        3 => get_boolean_status::<M>(c, kind, &mut a),
                        _ => get_string_status::<M>(c, kind, &mut d),
                    }
                }
                _ => {
                    let (o, k2, d) = ([1i32; 6], [1.0f64; 6], [0.0f64; 6]);
                    let mut out = [0.0f64; 6];
                    match u.int_in_range(0..=3)? {
                        0 => get_directional_derivative::<M>(
                            c,
                            vp,
                            nvr.min(6),
                            vp,
                            nvr.min(6),
                            k2.as_ptr(),
                            out.as_mut_ptr(),
                        ),
                        1 => set_real_input_derivatives::<M>(
                            c,
                            vp,
                            nvr.min(6),
                            o.as_ptr(),
                            d.as_ptr(),
                        ),
                        2 => get_real_output_derivatives::<M>(
                            c,
                            vp,
                            nvr.min(6),
                            o.as_ptr(),
                            out.as_mut_ptr(),
                        ),
                        _ => cancel_step::<M>(c),
                    }
                }
            }
        };
        ok_or_error(s, "call");
        Ok(())
    }
}

fn run<M: Model>(guid: &str, pool: &mut Vec<Inst<M>>, data: &[u8]) {
    // Instances are reused across inputs (instantiating parses and checks the model, which
    // dominates otherwise): each input starts from fmi2Reset, its FMU states are freed after.
    let mut u = Unstructured::new(data);
    for i in pool.iter() {
        unsafe { reset::<M>(i.c) };
    }
    let mut r = Run::<M> {
        guid: guid.to_string(),
        insts: std::mem::take(pool),
        states: Vec::new(),
        foreign: [0; 32],
    };
    for _ in 0..200 {
        if u.is_empty() || r.op(&mut u).is_err() {
            break;
        }
    }
    for (owner, st) in r.states.drain(..) {
        if let Some(i) = r.insts.iter().find(|i| i.c as usize == owner) {
            let mut st = st;
            unsafe { free_fmu_state::<M>(i.c, &mut st) };
        }
    }
    r.insts.truncate(2);
    *pool = r.insts;
}

struct Pools {
    gc: String,
    gp: String,
    c: Vec<Inst<Controller>>,
    p: Vec<Inst<Plant>>,
}

// Instances hold raw pointers; the fuzzer runs inputs on one thread.
unsafe impl Send for Pools {}

fuzz_target!(|data: &[u8]| {
    static POOLS: OnceLock<Mutex<Pools>> = OnceLock::new();
    let pools = POOLS.get_or_init(|| {
        let (gc, gp) = (guid::<Controller>(), guid::<Plant>());
        let c = (0..2).filter_map(|_| Inst::new(&gc)).collect();
        let p = (0..2).filter_map(|_| Inst::new(&gp)).collect();
        Mutex::new(Pools { gc, gp, c, p })
    });
    let mut g = pools.lock().unwrap_or_else(|e| e.into_inner());
    let Pools { gc, gp, c, p } = &mut *g;
    match data.first() {
        Some(b) if b & 1 == 0 => run::<Controller>(gc, c, &data[1..]),
        Some(_) => run::<Plant>(gp, p, &data[1..]),
        None => {}
    }
});
