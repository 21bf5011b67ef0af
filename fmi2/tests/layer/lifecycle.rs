//! Instantiation, call order, arguments and stepping, called as a host would.
use crate::common::*;
use fmi2_export::sys::*;
use std::ffi::CString;
use std::ptr;

#[test]
fn version_and_platform() {
    let v = unsafe { std::ffi::CStr::from_ptr(fmi2GetVersion()) };
    let p = unsafe { std::ffi::CStr::from_ptr(fmi2GetTypesPlatform()) };
    assert_eq!(
        (v.to_str().unwrap(), p.to_str().unwrap()),
        ("2.0", "default")
    );
}

#[test]
fn instantiate_rejects_with_a_logged_reason() {
    let (f, msgs) = Fmu::try_new("a", "{wrong}", None, false);
    assert!(f.is_none());
    assert_eq!(msgs.len(), 1, "{msgs:?}");
    assert_eq!(msgs[0].status, ERROR);
    assert!(
        msgs[0].text.contains("wrong GUID {wrong}") && msgs[0].text.contains(lag_guid()),
        "{}",
        msgs[0].text
    );
    assert_eq!(msgs[0].instance, "a");

    let (f, msgs) = Fmu::try_new("", lag_guid(), None, false);
    assert!(f.is_none());
    assert!(
        msgs[0].text.contains("instanceName is NULL or empty"),
        "{msgs:?}"
    );
    assert_eq!(msgs[0].instance, "?");

    let (f, msgs) = Fmu::try_new("a", lag_guid(), Some("http://example.org/r"), false);
    assert!(f.is_none());
    assert!(msgs[0].text.contains("is not a file: URI"), "{msgs:?}");

    let (f, msgs) = Fmu::try_new(
        "a",
        lag_guid(),
        Some("file:///nonexistent/tsfmu-res"),
        false,
    );
    assert!(f.is_none());
    assert!(
        msgs[0]
            .text
            .contains("/nonexistent/tsfmu-res does not exist"),
        "{msgs:?}"
    );

    let sink = Sink::default();
    let cb = callbacks(&sink);
    let name = CString::new("me").unwrap();
    let guid = CString::new(lag_guid()).unwrap();
    let instantiate = |kind, guid: fmi2String, functions: *const fmi2CallbackFunctions| unsafe {
        fmi2Instantiate(name.as_ptr(), kind, guid, ptr::null(), functions, 0, 0)
    };
    let me = instantiate(fmi2Type_fmi2ModelExchange, guid.as_ptr(), &cb);
    assert!(me.is_null());
    assert!(sink.messages.lock().unwrap()[0]
        .text
        .contains("co-simulation only"));
    let co_simulation = fmi2Type_fmi2CoSimulation;
    assert!(
        instantiate(co_simulation, ptr::null(), &cb).is_null(),
        "NULL GUID"
    );
    // Without callbacks or logger there is no one to tell, but no crash either.
    let none = instantiate(co_simulation, guid.as_ptr(), ptr::null());
    assert!(none.is_null());
    let no_logger = fmi2CallbackFunctions { logger: None, ..cb };
    let none = instantiate(co_simulation, guid.as_ptr(), &no_logger);
    assert!(none.is_null());
}

#[test]
fn resource_locations() {
    let dir = std::env::temp_dir().join(format!("tsfmu res {}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let encoded = format!("file://{}", dir.display().to_string().replace(' ', "%20"));
    for loc in [
        Some(""),
        None,
        Some(encoded.as_str()),
        Some(&*format!("file:{}", dir.display()).replace(' ', "%20")),
    ] {
        let (f, msgs) = Fmu::try_new("r", lag_guid(), loc, false);
        assert!(f.is_some(), "{loc:?}: {msgs:?}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn illegal_call_sequences_return_error_and_log_the_function() {
    let f = Fmu::new("seq");
    assert_eq!(f.step(0.0, 0.1), ERROR);
    assert!(
        f.last_error()
            .starts_with("fmi2DoStep: Illegal call sequence"),
        "{}",
        f.last_error()
    );
    assert_eq!(f.get_reals(&[Y]).0, ERROR);
    assert!(f
        .last_error()
        .starts_with("fmi2GetReal: Illegal call sequence"));
    assert_eq!(f.exit_init(), ERROR);
    assert_eq!(unsafe { fmi2Terminate(f.c) }, ERROR);
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.setup(0.0, None), ERROR);
    assert!(f
        .last_error()
        .starts_with("fmi2SetupExperiment: Illegal call sequence"));
    assert_eq!(f.enter_init(), ERROR);
    assert_eq!(f.step(0.0, 0.1), ERROR);
    assert_eq!(f.exit_init(), OK);
    assert_eq!(f.step(0.0, 0.1), OK);
    assert_eq!(unsafe { fmi2Terminate(f.c) }, OK);
    assert_eq!(f.step(0.1, 0.1), ERROR);
    assert_eq!(f.set_real(U, 1.0), ERROR);
    assert!(f
        .last_error()
        .starts_with("fmi2SetReal: Illegal call sequence"));
    // Reading after termination is allowed.
    assert!(f.get_reals(&[Y]).0 == OK);
    assert_eq!(f.terminated(), (OK, 0));
}

/// Components are checked against the registry of live instances before anything is read:
/// a freed one (even when new instances were made since, which could reuse its memory), a
/// second fmi2FreeInstance and a pointer to foreign memory are refused or ignored, always.
#[test]
fn freed_and_foreign_components_are_refused_deterministically() {
    let a = Fmu::initialized("a");
    let stale = a.c;
    drop(a);
    let others: Vec<Fmu> = (0..8).map(|_| Fmu::initialized("b")).collect();
    let mut x = 0.0;
    unsafe {
        assert_eq!(fmi2GetReal(stale, &Y, 1, &mut x), ERROR);
        assert_eq!(fmi2DoStep(stale, 0.0, 0.1, 1), ERROR);
        assert_eq!(fmi2Reset(stale), ERROR);
        fmi2FreeInstance(stale); // a second free: nothing happens
        fmi2FreeInstance(stale);
    }
    for b in &others {
        assert_ne!(b.c, stale, "a freed component is never issued again");
        assert_eq!(b.step(0.0, 0.1), OK, "{:?}", b.messages());
        assert!(b.texts(ERROR).is_empty(), "{:?}", b.messages());
    }
    let mut foreign = [0u64; 64];
    let fp: fmi2Component = foreign.as_mut_ptr().cast();
    unsafe {
        assert_eq!(fmi2GetReal(fp, &Y, 1, &mut x), ERROR);
        assert_eq!(fmi2Terminate(fp), ERROR);
        fmi2FreeInstance(fp);
    }
    assert!(foreign.iter().all(|&w| w == 0), "foreign memory untouched");
}

#[test]
fn null_component_and_null_arrays() {
    let null = ptr::null_mut();
    let mut x = 0.0;
    let mut st: fmi2FMUstate = ptr::null_mut();
    unsafe {
        assert_eq!(fmi2GetReal(null, &Y, 1, &mut x), ERROR);
        assert_eq!(fmi2DoStep(null, 0.0, 0.1, 0), ERROR);
        assert_eq!(fmi2SetupExperiment(null, 0, 0.0, 0.0, 0, 0.0), ERROR);
        assert_eq!(fmi2GetFMUstate(null, &mut st), ERROR);
        assert_eq!(fmi2SetDebugLogging(null, 1, 0, ptr::null()), ERROR);
        fmi2FreeInstance(null);
    }
    let f = Fmu::initialized("nulls");
    unsafe {
        // nvr = 0: arrays are not touched, even when NULL.
        assert_eq!(fmi2GetReal(f.c, ptr::null(), 0, ptr::null_mut()), OK);
        assert_eq!(fmi2SetReal(f.c, ptr::null(), 0, ptr::null()), OK);
        assert_eq!(fmi2GetInteger(f.c, ptr::null(), 0, ptr::null_mut()), OK);
        assert_eq!(fmi2GetString(f.c, ptr::null(), 0, ptr::null_mut()), OK);
        assert_eq!(fmi2SetString(f.c, ptr::null(), 0, ptr::null()), OK);
        assert_eq!(fmi2GetReal(f.c, ptr::null(), 1, &mut x), ERROR);
        assert!(
            f.last_error().contains("vr[] is NULL"),
            "{}",
            f.last_error()
        );
        assert_eq!(fmi2GetReal(f.c, &Y, 1, ptr::null_mut()), ERROR);
        assert!(f.last_error().contains("value[] is NULL"));
        assert_eq!(fmi2SetBoolean(f.c, &ENABLED, 1, ptr::null()), ERROR);
        assert_eq!(fmi2GetFMUstate(f.c, ptr::null_mut()), ERROR);
        assert_eq!(
            fmi2SerializedFMUstateSize(f.c, ptr::null_mut(), ptr::null_mut()),
            ERROR
        );
        assert_eq!(
            fmi2GetRealStatus(f.c, fmi2StatusKind_fmi2LastSuccessfulTime, ptr::null_mut()),
            ERROR
        );
    }
    // Argument errors leave the instance usable.
    assert_eq!(f.step(0.0, 0.1), OK);
}

#[test]
fn unknown_value_references_change_nothing() {
    let f = Fmu::initialized("vr");
    let (s, out) = f.get_reals(&[Y, 99]);
    assert_eq!(s, ERROR);
    assert!(
        out.iter().all(|x| x.to_bits() == UNWRITTEN_BITS),
        "nothing written on error: {out:?}"
    );
    assert!(f
        .last_error()
        .contains("no Real variable has value reference 99"));
    assert_eq!(f.set_reals(&[U, 42], &[3.0, 1.0]), ERROR);
    assert_eq!(f.get_real(U), 0.0, "first vr not applied either");
    assert_eq!(f.get_integer(77).0, ERROR);
    let mut s = ptr::null();
    assert_eq!(unsafe { fmi2GetString(f.c, &Y, 1, &mut s) }, ERROR);
    assert!(f
        .last_error()
        .contains("no String variable has value reference 1"));
}

#[test]
fn what_may_be_set_in_which_state() {
    let f = Fmu::new("set");
    // Instantiated: inputs, parameters, exact and approx start values; not outputs/calculated.
    assert_eq!(f.set_real(U, 1.0), OK);
    assert_eq!(f.set_real(Y0, 0.25), OK);
    assert_eq!(f.set_real(9, 0.1), OK); // x_guess, initial="approx"
    assert_eq!(f.set_real(Y, 1.0), ERROR);
    assert!(
        f.last_error().contains("\"y\"") && f.last_error().contains("causality=output"),
        "{}",
        f.last_error()
    );
    assert_eq!(f.set_real(X, 1.0), ERROR);
    assert_eq!(f.set_real(INV_TAU, 1.0), ERROR);
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter_init(), OK);
    // Initialization Mode: approx values no longer.
    assert_eq!(f.set_real(9, 0.2), ERROR);
    assert_eq!(f.set_real(Y0, 0.5), OK);
    assert_eq!(f.set_integer(MODE, 2), OK);
    assert_eq!(f.exit_init(), OK);
    // Step Complete: inputs and tunable parameters only.
    assert_eq!(f.set_real(U, 2.0), OK);
    assert_eq!(f.set_real(TAU, 0.25), OK);
    assert_eq!(f.set_boolean(ENABLED, 0), OK);
    assert_eq!(f.set_real(Y0, 1.0), ERROR);
    assert!(
        f.last_error().contains("variability=fixed") && f.last_error().contains("StepComplete")
    );
    assert_eq!(f.set_integer(MODE, 0), ERROR);
    // Values are checked: NaN, below min, Integer range.
    assert_eq!(f.set_real(U, f64::NAN), ERROR);
    assert!(f.last_error().contains("NaN"));
    assert_eq!(f.set_real(TAU, 0.0), ERROR);
    assert!(
        f.last_error().contains("outside [min, max]"),
        "{}",
        f.last_error()
    );
    assert_eq!(f.get_real(TAU), 0.25);
    assert_eq!(
        f.get_real(INV_TAU),
        4.0,
        "parameters_changed ran for the tunable change"
    );
    let f2 = Fmu::new("range");
    assert_eq!(f2.set_integer(MODE, 3), ERROR);
    assert_eq!(f2.set_integer(MODE, -1), ERROR);
    assert_eq!(f2.set_boolean(ENABLED, 7), OK);
    assert_eq!(f2.setup(0.0, None), OK);
    assert_eq!(f2.enter_init(), OK);
    assert_eq!(f2.get_boolean(ENABLED), (OK, 1), "non-zero is true");
}

#[test]
fn initialization_mode_computes_from_parameters_lazily() {
    let f = Fmu::new("init");
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.get_real(Y), 0.0);
    assert_eq!(f.set_real(Y0, 0.7), OK);
    assert_eq!(
        f.get_real(Y),
        0.7,
        "initialize + calculate_values ran again after the set"
    );
    assert_eq!(f.set_real(U, 0.1), OK);
    assert_eq!(f.get_real(YU), 0.1 + 0.7);
    assert_eq!(f.exit_init(), OK);
    assert_eq!(f.get_real(Y), 0.7);
    assert_eq!(f.get_real(INV_TAU), 2.0);
}

#[test]
fn lag_response_matches_euler_substeps_and_direct_feedthrough_is_lazy() {
    let f = Fmu::initialized("lag");
    assert_eq!(f.set_real(U, 1.0), OK);
    assert_eq!(
        f.get_real(YU),
        1.0,
        "yu recomputed from the new input without a step"
    );
    let h = 0.1;
    run(&f, 0.0, h, 10);
    // 100 Euler sub-steps of 0.01 on dx/dt = (1 - x)/0.5 from 0.
    let want = 1.0 - (1.0f64 - 0.01 / 0.5).powi(100);
    let y = f.get_real(Y);
    assert!((y - want).abs() < 1e-12, "y {y} vs {want}");
    assert!(
        (y - (1.0 - (-2.0f64).exp())).abs() < 0.01,
        "close to the exact lag too"
    );
    assert_eq!(f.get_integer(STEPS), (OK, 100));
    let mut t = 0.0;
    assert_eq!(
        unsafe { fmi2GetRealStatus(f.c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut t) },
        OK
    );
    assert_eq!(t, 9.0 * h + h);
}

#[test]
fn do_step_checks_its_arguments() {
    let f = Fmu::new("args");
    assert_eq!(f.setup(1.0, Some(1.5)), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.exit_init(), OK);
    for h in [0.0, -0.1, f64::NAN, f64::INFINITY] {
        assert_eq!(f.step(1.0, h), ERROR, "h = {h}");
        assert!(
            f.last_error().contains("communicationStepSize"),
            "{}",
            f.last_error()
        );
    }
    assert_eq!(f.step(1.001, 0.1), ERROR);
    assert!(
        f.last_error().contains("is not the FMU's time 1"),
        "{}",
        f.last_error()
    );
    assert_eq!(f.step(f64::NAN, 0.1), ERROR);
    // The master's own rounding is tolerated, and its t + h becomes the FMU's time.
    assert_eq!(f.step(1.0 + 1e-12, 0.1), OK);
    assert_eq!(f.step(1.0 + 1e-12 + 0.1, 0.4), OK);
    assert_eq!(f.step(1.5 + 1e-12, 0.1), ERROR);
    assert!(
        f.last_error().contains("passes the stop time 1.5"),
        "{}",
        f.last_error()
    );
    assert_eq!(f.setup(0.0, None), ERROR);
    let g = Fmu::new("stop");
    assert_eq!(f.setup(2.0, Some(1.0)), ERROR); // f is past instantiated; g checks the values
    assert_eq!(g.setup(2.0, Some(1.0)), ERROR);
    assert!(
        g.last_error()
            .contains("stopTime 1 must be finite and >= startTime 2"),
        "{}",
        g.last_error()
    );
    assert_eq!(
        unsafe { fmi2SetupExperiment(g.c, 1, -1.0, 0.0, 0, 0.0) },
        ERROR
    );
    assert_eq!(
        unsafe { fmi2SetupExperiment(g.c, 1, 1e-6, 0.0, 0, 0.0) },
        OK
    );
}

#[test]
fn variable_communication_steps_take_fixed_substeps() {
    let f = Fmu::initialized("var");
    assert_eq!(f.set_real(U, 1.0), OK);
    for (t, h) in [(0.0, 0.05), (0.05, 0.013), (0.063, 0.2)] {
        assert_eq!(f.step(t, h), OK);
    }
    // 5 + 2 + 20 sub-steps.
    assert_eq!(f.get_integer(STEPS), (OK, 27));
}

#[test]
fn discard_leaves_step_failed_with_last_successful_time() {
    let f = Fmu::initialized("discard");
    assert_eq!(f.set_real(U, 1.0), OK);
    assert_eq!(f.set_real(DISCARD_ABOVE, 0.3), OK);
    assert_eq!(f.step(0.0, 0.1), OK);
    let y_before = f.get_real(Y);
    assert_eq!(f.step(0.1, 0.1), DISCARD);
    assert!(
        f.texts(DISCARD)[0].contains("above the limit"),
        "{:?}",
        f.messages()
    );
    assert_eq!(f.step(0.2, 0.1), ERROR, "no doStep from StepFailed");
    let mut t = -1.0;
    assert_eq!(
        unsafe { fmi2GetRealStatus(f.c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut t) },
        OK
    );
    assert_eq!(t, 0.1);
    assert_eq!(f.terminated(), (OK, 0));
    assert_eq!(
        f.get_real(Y),
        y_before,
        "outputs still those of the last successful time"
    );
    assert_eq!(f.set_real(U, 0.0), ERROR);
    assert_eq!(unsafe { fmi2Terminate(f.c) }, OK);
    assert_eq!(unsafe { fmi2Reset(f.c) }, OK);
}

#[test]
fn model_error_enters_the_error_state_and_reset_recovers() {
    let f = Fmu::initialized("err");
    assert_eq!(f.set_real(U, -2e6), OK);
    assert_eq!(f.step(0.0, 0.1), ERROR);
    assert!(f.last_error().contains("below -1e6"), "{}", f.last_error());
    assert_eq!(f.get_reals(&[Y]).0, OK, "values stay readable in Error");
    assert_eq!(f.step(0.0, 0.1), ERROR);
    assert!(f
        .last_error()
        .contains("Illegal call sequence: not allowed in state Error"));
    assert_eq!(unsafe { fmi2Terminate(f.c) }, ERROR);
    assert_eq!(unsafe { fmi2Reset(f.c) }, OK);
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.exit_init(), OK);
    assert_eq!(f.get_real(U), 0.0);
    assert_eq!(f.step(0.0, 0.1), OK);
}

#[test]
fn warnings_are_returned_and_logged() {
    let f = Fmu::initialized("warn");
    assert_eq!(f.set_real(U, 5e3), OK);
    assert_eq!(f.step(0.0, 0.1), WARNING);
    assert_eq!(f.texts(WARNING), ["fmi2DoStep: u = 5000 clipped to 1000"]);
    assert_eq!(
        f.step(0.1, 0.1),
        WARNING,
        "the step completed, stepping goes on"
    );
}

#[test]
fn unsupported_functions_return_error() {
    let f = Fmu::initialized("unsupported");
    let mut x = 0.0;
    let order = 1;
    unsafe {
        assert_eq!(
            fmi2GetDirectionalDerivative(f.c, &Y, 1, &U, 1, &1.0, &mut x),
            ERROR
        );
        assert!(f.last_error().contains("providesDirectionalDerivative"));
        assert_eq!(fmi2SetRealInputDerivatives(f.c, &U, 1, &order, &1.0), ERROR);
        assert_eq!(
            fmi2GetRealOutputDerivatives(f.c, &Y, 1, &order, &mut x),
            ERROR
        );
        assert_eq!(fmi2CancelStep(f.c), ERROR);
        assert!(f
            .last_error()
            .starts_with("fmi2CancelStep: Illegal call sequence"));
    }
    // FMI 2.0.4 (4.2.3): a status the FMU cannot provide is fmi2Discard, with the kind named.
    let (done, pending) = (
        fmi2StatusKind_fmi2DoStepStatus,
        fmi2StatusKind_fmi2PendingStatus,
    );
    let last = fmi2StatusKind_fmi2LastSuccessfulTime;
    let (mut st, mut i, mut s, mut x) = (OK, 0, ptr::null(), 0.0);
    let calls: [(&str, &mut dyn FnMut() -> fmi2Status); 5] = [
        (
            "fmi2GetStatus: status kind fmi2DoStepStatus",
            &mut || unsafe { fmi2GetStatus(f.c, done, &mut st) },
        ),
        (
            "fmi2GetIntegerStatus: status kind fmi2DoStepStatus",
            &mut || unsafe { fmi2GetIntegerStatus(f.c, done, &mut i) },
        ),
        ("fmi2PendingStatus", &mut || unsafe {
            fmi2GetStringStatus(f.c, pending, &mut s)
        }),
        (
            "fmi2GetRealStatus: status kind fmi2DoStepStatus",
            &mut || unsafe { fmi2GetRealStatus(f.c, done, &mut x) },
        ),
        (
            "fmi2GetBooleanStatus: status kind fmi2LastSuccessfulTime",
            &mut || {
                let mut b = 0;
                unsafe { fmi2GetBooleanStatus(f.c, last, &mut b) }
            },
        ),
    ];
    for (kind, call) in calls {
        assert_eq!(call(), DISCARD, "{kind}");
        let t = f.texts(DISCARD);
        assert!(
            t.last()
                .is_some_and(|m| m.contains(kind) && m.contains("not provided")),
            "{t:?}"
        );
    }
    assert_eq!(f.step(0.0, 0.1), OK);
}
