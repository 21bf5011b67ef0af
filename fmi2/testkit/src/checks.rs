//! Reliability checks run on both FMUs: numerical faults, parallel instances, FMU state round
//! trips and damaged state bytes. Each returns figures for the report and panics on a failure.

use crate::api::{status_name, DISCARD, ERROR, OK, WARNING};
use crate::inst::Inst;
use crate::state_bytes::reseal;
use crate::target::Target;
use fmi2_export::sys::*;

pub const H: f64 = 1e-3;

/// The step was done: fmi2OK, or fmi2Warning (the FMUs warn once when the state leaves the
/// model's region or h exceeds h_max, see the validity_warnings tests; the values are as with
/// fmi2OK).
pub fn stepped(s: fmi2Status) -> bool {
    s == OK || s == WARNING
}

/// Small deterministic generator (xorshift64*), so failures reproduce.
pub struct Rng(pub u64);
impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// +-10^e with e uniform in [lo, hi].
    pub fn magnitude(&mut self, lo: f64, hi: f64) -> f64 {
        let s = if self.next_u64() & 1 == 0 { 1.0 } else { -1.0 };
        s * 10f64.powf(lo + (hi - lo) * self.unit())
    }
}

/// Marsaglia's xorshift64 (13, 7, 17): the generator of ts-model's random tests, whose seeds
/// (and so whose cases) were chosen with it.
pub struct Xorshift(pub u64);
impl Xorshift {
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.0 = x;
        x
    }
    /// next_u64() mod n (n = 0 counts as 1).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }
}

/// Runs `step(k)` for k in 0..steps (each returns the values to watch after step k), prints
/// the largest |value_i| as `what`, and asserts that it stays below `bound` and that `f`
/// logged no warning (the validity-warning tests' Fig. 1 run).
pub fn no_warning_within(
    f: &Inst,
    steps: usize,
    (what, bound): (&str, f64),
    mut step: impl FnMut(usize) -> Vec<f64>,
) {
    let mut max_abs: Vec<f64> = Vec::new();
    for k in 0..steps {
        let v = step(k);
        max_abs.resize(v.len(), 0.0);
        for (m, x) in max_abs.iter_mut().zip(&v) {
            *m = m.max(x.abs());
        }
    }
    eprintln!("Fig. 1: max {what} = {max_abs:?}");
    assert!(max_abs.iter().all(|v| *v < bound), "{what}: {max_abs:?}");
    assert!(f.texts(WARNING).is_empty(), "{:?}", f.messages());
}

fn finite_outputs(t: &Target, i: &Inst) -> Result<Vec<f64>, String> {
    let (s, v) = i.get_reals(&t.real_outputs());
    if s != OK {
        return Err(format!(
            "fmi2GetReal of the outputs returned {}",
            status_name(s)
        ));
    }
    match v.iter().position(|x| !x.is_finite()) {
        Some(k) => Err(format!("output vr {} = {}", t.real_outputs()[k], v[k])),
        None => Ok(v),
    }
}

/// Tally of step outcomes under faults.
#[derive(Debug, Default)]
pub struct FaultTally {
    pub ok: usize,
    pub discard: usize,
    pub error: usize,
}

/// After fmi2Discard: a Discard message, LastSuccessfulTime = the failed step's start, outputs
/// unchanged and finite, terminated unless a shorter step may succeed, and the master can
/// restore `saved` and go on.
fn check_discard(t: &Target, i: &Inst, before: &[f64], saved: fmi2FMUstate, what: &str) {
    let discards = i.texts(DISCARD);
    assert!(
        !discards.is_empty(),
        "{what}: fmi2Discard without a message"
    );
    let (s, last) = i.last_successful_time();
    assert_eq!(s, OK, "{what}");
    assert_eq!(
        last,
        i.time.get(),
        "{what}: fmi2LastSuccessfulTime must be where the step started"
    );
    let now = finite_outputs(t, i).unwrap_or_else(|e| panic!("{what}: after Discard: {e}"));
    assert_eq!(now, before, "{what}: outputs changed by a discarded step");
    let mut term = -1;
    // SAFETY: a live instance and a valid out-pointer.
    let s = unsafe {
        (i.api.get_boolean_status.unwrap())(i.c, fmi2StatusKind_fmi2Terminated, &mut term)
    };
    // A non-finite state cannot go on with the inputs held: terminated; a step with too many
    // sub-steps may be retried shorter: not terminated. Restoring a state works either way.
    let retry_shorter = discards.iter().any(|m| m.contains("sub-steps"));
    assert_eq!(
        (s, term),
        (OK, if retry_shorter { 0 } else { 1 }),
        "{what}: fmi2Terminated after {discards:?}"
    );
    assert_eq!(
        i.set_state(saved),
        OK,
        "{what}: restore after Discard: {:?}",
        i.messages()
    );
    let ins = t.real_inputs();
    assert_eq!(i.set_reals(&ins, &vec![0.0; ins.len()]), OK);
    assert_eq!(
        i.advance(H),
        OK,
        "{what}: step after restoring: {:?}",
        i.messages()
    );
    finite_outputs(t, i).unwrap_or_else(|e| panic!("{what}: after recovery: {e}"));
}

/// Inputs of every magnitude up to f64::MAX, held for a step and for a run of steps: each step
/// is fmi2OK with finite outputs or fmi2Discard (checked by `check_discard`); never NaN as OK.
pub fn huge_inputs(t: &Target) -> FaultTally {
    let mut tally = FaultTally::default();
    let mut values: Vec<f64> = (0..=30).map(|e| 10f64.powi(e * 10)).collect();
    values.extend([f64::MAX, 1e-300, 5e-324, 123.456]);
    let neg: Vec<f64> = values.iter().map(|v| -v).collect();
    values.extend(neg);
    for &vr in &t.real_inputs() {
        for &x in &values {
            let i = t.instance("fault");
            i.initialize(None);
            assert_eq!(i.advance(H), OK);
            for k in 0..50 {
                let what = format!("{}: input vr {vr} = {x:e}, step {k}", t.identifier);
                let before = finite_outputs(t, &i).unwrap_or_else(|e| panic!("{what}: {e}"));
                let saved = i.get_state();
                assert_eq!(i.set_reals(&[vr], &[x]), OK, "{what}");
                // Inputs with direct feedthrough change the outputs right away: re-read.
                let before = finite_outputs(t, &i).unwrap_or(before);
                i.clear();
                match i.advance(H) {
                    s if stepped(s) => {
                        tally.ok += 1;
                        finite_outputs(t, &i).unwrap_or_else(|e| panic!("{what}: OK but {e}"));
                    }
                    s if s == DISCARD => {
                        tally.discard += 1;
                        check_discard(t, &i, &before, saved, &what);
                        i.free_state(saved);
                        break;
                    }
                    s => panic!(
                        "{what}: fmi2DoStep returned {} ({:?})",
                        status_name(s),
                        i.messages()
                    ),
                }
                i.free_state(saved);
            }
        }
    }
    tally
}

/// Every tunable Real parameter set to extreme values during the run: OK with finite outputs,
/// Discard, or Error with a message (and outputs still finite); never NaN as OK, never a crash.
pub fn extreme_parameters(t: &Target) -> FaultTally {
    let mut tally = FaultTally::default();
    let tunables = t.tunable_reals();
    for &vr in &tunables {
        for x in [f64::MAX, -f64::MAX, 1e300, -1e300, 1e-300, 0.0, -1.0, 1e12] {
            let what = format!("{}: tunable vr {vr} = {x:e}", t.identifier);
            let i = t.instance("param");
            i.initialize(None);
            assert_eq!(i.advance(H), OK);
            let ins = t.real_inputs();
            assert_eq!(i.set_reals(&ins, &vec![0.5; ins.len()]), OK);
            let s = i.set_reals(&[vr], &[x]);
            if s != OK {
                // Refused by the table's [min, max]: that is the documented outcome.
                assert_eq!(s, ERROR, "{what}");
                assert!(
                    !i.texts(ERROR).is_empty(),
                    "{what}: refused without a message"
                );
                tally.error += 1;
                continue;
            }
            for k in 0..20 {
                match i.advance(H) {
                    s if stepped(s) => {
                        tally.ok += 1;
                        finite_outputs(t, &i)
                            .unwrap_or_else(|e| panic!("{what}, step {k}: OK but {e}"));
                    }
                    s if s == DISCARD => {
                        tally.discard += 1;
                        assert!(
                            !i.texts(DISCARD).is_empty(),
                            "{what}: Discard without a message"
                        );
                        break;
                    }
                    s if s == ERROR => {
                        tally.error += 1;
                        assert!(
                            !i.texts(ERROR).is_empty(),
                            "{what}: Error without a message"
                        );
                        let (_, v) = i.get_reals(&t.real_outputs());
                        assert!(v.iter().all(|x| x.is_finite()), "{what}: Error left {v:?}");
                        break;
                    }
                    s => panic!("{what}: fmi2DoStep returned {}", status_name(s)),
                }
            }
        }
    }
    tally
}

/// Random input sequences with magnitudes 10^-3 .. 10^300: per step, OK has finite outputs and
/// Discard restores the saved state and goes on. Returns (steps, discards).
pub fn random_inputs(t: &Target, seed: u64, steps: usize) -> (usize, usize) {
    let mut rng = Rng(seed);
    let i = t.instance("random");
    i.initialize(None);
    let ins = t.real_inputs();
    let mut discards = 0;
    for k in 0..steps {
        let saved = i.get_state();
        // Up to ~1.6e308: large enough that f(x, u) overflows (the plant integrates any finite
        // state, so only an overflow fails its step).
        let hi = if rng.below(4) == 0 { 308.2 } else { 2.0 };
        let u: Vec<f64> = ins.iter().map(|_| rng.magnitude(-3.0, hi)).collect();
        assert_eq!(i.set_reals(&ins, &u), OK);
        match i.advance(H) {
            s if stepped(s) => {
                finite_outputs(t, &i).unwrap_or_else(|e| panic!("step {k}, u = {u:?}: {e}"));
            }
            s if s == DISCARD => {
                discards += 1;
                assert_eq!(i.set_state(saved), OK);
            }
            s => panic!("step {k}, u = {u:?}: {} {:?}", status_name(s), i.messages()),
        }
        i.free_state(saved);
    }
    (steps, discards)
}

/// Inputs of instance `k` at step `n`: distinct per instance, smooth in time.
fn schedule(k: usize, n: usize, m: usize) -> Vec<f64> {
    (0..m)
        .map(|j| 0.3 * ((k + 1) as f64 * 0.37 + n as f64 * 0.01 + j as f64).sin())
        .collect()
}

/// Steps one instance `steps` times with `schedule(k, ..)`; the bits of every Real after each step.
fn trajectory(t: &Target, i: &Inst, k: usize, steps: usize) -> Vec<Vec<u64>> {
    let ins = t.real_inputs();
    let all = t.all_reals();
    (0..steps)
        .map(|n| {
            assert_eq!(i.set_reals(&ins, &schedule(k, n, ins.len())), OK);
            let s = i.advance(H);
            assert!(stepped(s), "instance {k} step {n}: {s} {:?}", i.messages());
            i.real_bits(&all).unwrap()
        })
        .collect()
}

/// `n` instances stepped in parallel threads give the same bits as stepped one after the other,
/// and as stepped round-robin in one thread. Returns the number of values compared.
pub fn parallel_equals_sequential(t: &Target, n: usize, steps: usize) -> usize {
    let fresh = |k: usize| {
        let i = t.instance(&format!("inst{k}"));
        i.initialize(None);
        i
    };
    let sequential: Vec<Vec<Vec<u64>>> =
        (0..n).map(|k| trajectory(t, &fresh(k), k, steps)).collect();
    let parallel: Vec<Vec<Vec<u64>>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..n)
            .map(|k| {
                let i = fresh(k);
                s.spawn(move || trajectory(t, &i, k, steps))
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let mut insts: Vec<Inst> = (0..n).map(fresh).collect();
    let ins = t.real_inputs();
    let mut interleaved = vec![Vec::new(); n];
    for step in 0..steps {
        for (k, i) in insts.iter_mut().enumerate() {
            assert_eq!(i.set_reals(&ins, &schedule(k, step, ins.len())), OK);
            assert!(stepped(i.advance(H)));
            interleaved[k].push(i.real_bits(&t.all_reals()).unwrap());
        }
    }
    for k in 0..n {
        assert!(
            parallel[k] == sequential[k],
            "instance {k}: parallel differs from sequential"
        );
        assert!(
            interleaved[k] == sequential[k],
            "instance {k}: round-robin differs from sequential"
        );
    }
    // Distinct inputs must give distinct trajectories, or the comparison proves little.
    assert_ne!(
        sequential[0], sequential[1],
        "instances 0 and 1 computed the same trajectory"
    );
    n * steps * t.all_reals().len()
}

/// FMU state round trips continue bit for bit: restore in the same instance, and deserialize
/// into a fresh instance, at several points of a run (one after a tunable parameter changed).
/// Returns the number of round trips checked.
pub fn state_round_trips(t: &Target) -> usize {
    let ins = t.real_inputs();
    let tunable = t.tunable_reals();
    let mut checked = 0;
    for at in [0usize, 1, 17, 250] {
        let a = t.instance("a");
        a.initialize(None);
        let _ = trajectory(t, &a, 3, at);
        if at == 17 {
            if let Some(&p) = tunable.first() {
                let (_, v) = a.get_reals(&[p]);
                assert_eq!(a.set_reals(&[p], &[v[0] * 1.01 + 0.01]), OK);
            }
        }
        let st = a.get_state();
        let bytes = a.serialize(st);
        let t0 = a.time.get();
        let go_on = |i: &Inst| {
            (0..40)
                .map(|n| {
                    assert_eq!(i.set_reals(&ins, &schedule(3, at + n, ins.len())), OK);
                    let s = i.advance(H);
                    assert!(stepped(s), "{s} {:?}", i.messages());
                    i.real_bits(&t.all_reals()).unwrap()
                })
                .collect::<Vec<_>>()
        };
        let reference = go_on(&a);
        assert_eq!(a.set_state(st), OK);
        a.time.set(t0);
        assert_eq!(go_on(&a), reference, "restore in place at step {at}");
        let b = t.instance("b");
        let (s, sb) = b.deserialize_status(&bytes);
        assert_eq!(s, OK, "{:?}", b.messages());
        assert_eq!(b.set_state(sb), OK, "{:?}", b.messages());
        b.time.set(t0);
        assert_eq!(
            go_on(&b),
            reference,
            "deserialized into a fresh instance at step {at}"
        );
        assert_eq!(b.serialize(sb), bytes, "re-serialization changed the bytes");
        assert_eq!(b.free_state(sb), OK);
        assert_eq!(a.free_state(st), OK);
        checked += 2;
    }
    checked
}

/// Damaged state bytes: every truncation and every single-bit flip is fmi2Error with a message
/// and no effect; random edits with the checksum recomputed are OK or Error, and a state that is
/// accepted can be set and stepped without a crash. Returns (rejected, accepted) counts.
pub fn damaged_state_bytes(t: &Target, random_edits: usize) -> (usize, usize) {
    let a = t.instance("damage");
    a.initialize(None);
    let _ = trajectory(t, &a, 1, 5);
    let st = a.get_state();
    let bytes = a.serialize(st);
    let before = a.real_bits(&t.all_reals());
    let (mut rejected, mut accepted) = (0, 0);
    let mut expect_error = |a: &Inst, b: &[u8], what: &str| {
        a.clear();
        let (s, p) = a.deserialize_status(b);
        assert_eq!(s, ERROR, "{what}: accepted");
        assert!(p.is_null(), "{what}: a state was handed out");
        assert!(!a.texts(ERROR).is_empty(), "{what}: no message");
        rejected += 1;
    };
    for n in 0..bytes.len() {
        expect_error(&a, &bytes[..n], &format!("truncated to {n} bytes"));
    }
    for k in 0..bytes.len() * 8 {
        let mut b = bytes.clone();
        b[k / 8] ^= 1 << (k % 8);
        expect_error(&a, &b, &format!("bit {k} flipped"));
    }
    assert_eq!(
        a.real_bits(&t.all_reals()),
        before,
        "rejected bytes changed the instance"
    );
    let mut rng = Rng(0x5eed_0000 ^ bytes.len() as u64);
    for _ in 0..random_edits {
        let mut b = bytes.clone();
        for _ in 0..1 + rng.below(4) {
            let k = rng.below(b.len() - 8);
            b[k] = rng.next_u64() as u8;
        }
        if rng.below(3) == 0 {
            let cut = rng.below(b.len() - 8);
            b.drain(cut..cut + rng.below(8).min(b.len() - 8 - cut));
        }
        reseal(&mut b);
        let i = t.instance("edit");
        i.initialize(None);
        let (s, p) = i.deserialize_status(&b);
        if s == OK {
            accepted += 1;
            // A consistent edit (say, another time or input value): the layer may take it.
            let s = i.set_state(p);
            assert!(
                s == OK || s == ERROR,
                "fmi2SetFMUstate of edited bytes: {}",
                status_name(s)
            );
            let mut last = 0.0;
            // SAFETY: a live instance and valid out-pointers.
            let _ = unsafe {
                (i.api.get_real_status.unwrap())(
                    i.c,
                    fmi2StatusKind_fmi2LastSuccessfulTime,
                    &mut last,
                )
            };
            let _ = i.step(last, H);
            let _ = i.get_reals(&t.all_reals());
            i.free_state(p);
        } else {
            assert_eq!(s, ERROR);
            rejected += 1;
        }
    }
    a.free_state(st);
    (rejected, accepted)
}
