//! The registry of live instances as the instance's lock: fmi2FreeInstance while a call runs
//! (from inside the logger, or from another thread) unregisters at once and never deadlocks;
//! a call while another call on the instance runs on another thread is refused and logged.

use crate::common::*;
use fmi2_export::sys::*;
use std::sync::mpsc;

/// fmi2DoStep with u above 1000 logs a warning (the lag clips u): a message from inside a call.
fn warning_step(f: &Fmu) -> fmi2Status {
    assert_eq!(f.set_real(U, 2e3), OK);
    f.step(0.0, 0.1)
}

#[test]
fn a_logger_that_frees_its_own_instance_ends_the_call_and_then_nothing_reaches_it() {
    let f = Fmu::initialized("frees-itself");
    let c = f.c as usize;
    let set = f.sink.hook.set(Box::new(move |m: &Msg| {
        if m.status == WARNING {
            // SAFETY: FMI forbids this call from a callback; the layer must survive it.
            unsafe { fmi2FreeInstance(c as fmi2Component) };
        }
    }));
    assert!(set.is_ok());
    assert_eq!(warning_step(&f), WARNING, "the running call finishes");
    let before = f.messages().len();
    assert_eq!(f.step(0.1, 0.1), ERROR, "freed: refused");
    assert_eq!(f.get_reals(&[Y]).0, ERROR);
    assert_eq!(f.messages().len(), before, "a freed instance has no logger");
    let g = Fmu::initialized("after");
    assert_ne!(g.c, f.c);
    assert_eq!(g.step(0.0, 0.1), OK);
}

#[test]
fn a_call_from_another_thread_is_refused_and_a_free_during_a_call_waits_for_it() {
    let f = Fmu::initialized("two-threads");
    let c = f.c as usize;
    let (inside_tx, inside) = mpsc::sync_channel::<()>(0);
    let (go, go_rx) = mpsc::sync_channel::<()>(0);
    let go_rx = std::sync::Mutex::new(go_rx);
    let set = f.sink.hook.set(Box::new(move |m: &Msg| {
        if m.status == WARNING {
            inside_tx.send(()).unwrap();
            go_rx.lock().unwrap().recv().unwrap();
        }
    }));
    assert!(set.is_ok());
    assert_eq!(f.set_real(U, 2e3), OK);
    let stepping = std::thread::spawn(move || {
        // SAFETY: a live component; the step's arguments are valid.
        unsafe { fmi2DoStep(c as fmi2Component, 0.0, 0.1, 1) }
    });
    inside.recv().unwrap(); // the step is logging its warning now
    assert_eq!(f.get_reals(&[Y]).0, ERROR, "the instance is busy");
    assert!(
        f.last_error()
            .contains("called while another call on this instance is running"),
        "{:?}",
        f.messages()
    );
    // SAFETY: a live component.
    unsafe { fmi2FreeInstance(c as fmi2Component) };
    assert_eq!(f.get_reals(&[Y]).0, ERROR, "unregistered at once");
    go.send(()).unwrap();
    assert_eq!(stepping.join().unwrap(), WARNING, "the step ran to its end");
    assert_eq!(f.step(0.1, 0.1), ERROR, "and the instance is gone");
}

/// Threads hammering one instance (each call owns it or is refused with fmi2Error, never waits)
/// while another thread makes and frees instances, whose slots are then reused: a stale handle
/// never reaches a new instance, and the shared instance works afterwards.
#[test]
fn shared_instance_and_reused_slots_under_threads() {
    let f = Fmu::initialized_quiet("shared");
    let c = f.c as usize;
    let stale: Vec<usize> = (0..8)
        .map(|_| Fmu::initialized_quiet("stale").c as usize) // freed at once
        .collect();
    let (ok, refused) = std::thread::scope(|s| {
        let callers: Vec<_> = (0..4)
            .map(|k| {
                s.spawn(move || {
                    let (mut ok, mut refused) = (0u32, 0u32);
                    for i in 0..2000 {
                        let x = (k * 10_000 + i) as f64 * 1e-5; // below 1000: no warning
                                                                // SAFETY: a live component, one value reference and value.
                        let st = unsafe { fmi2SetReal(c as fmi2Component, &U, 1, &x) };
                        match st {
                            OK => ok += 1,
                            ERROR => refused += 1,
                            other => panic!("status {other}"),
                        }
                    }
                    (ok, refused)
                })
            })
            .collect();
        let churn = s.spawn(|| {
            for _ in 0..200 {
                let g = Fmu::initialized_quiet("churn");
                assert_eq!(g.set_real(U, 1.0), OK);
                for &h in &stale {
                    let mut y = 0.0;
                    // SAFETY: a freed handle; the layer must refuse it without reading through.
                    assert_eq!(
                        unsafe { fmi2GetReal(h as fmi2Component, &Y, 1, &mut y) },
                        ERROR
                    );
                }
            }
        });
        churn.join().unwrap();
        callers
            .into_iter()
            .map(|h| h.join().unwrap())
            .fold((0, 0), |(a, b), (x, y)| (a + x, b + y))
    });
    assert_eq!(ok + refused, 8000);
    assert!(ok > 0, "some calls own the instance");
    assert_eq!(f.step(0.0, 0.1), OK, "and it is unharmed");
}
