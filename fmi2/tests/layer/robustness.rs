//! Panics, logging, independence of instances, threads and the exported symbol set.
use crate::common::*;
use fmi2_export::sys::*;
use std::ffi::{c_char, CString};
use std::ptr;
use std::sync::Mutex;

#[test]
fn a_panic_becomes_fatal_and_the_instance_refuses_further_calls() {
    let f = Fmu::initialized("panic");
    assert_eq!(f.set_real(PANIC_AT, 0.25), OK);
    assert_eq!(f.step(0.0, 0.1), OK);
    assert_eq!(f.step(0.1, 0.1), OK);
    assert_eq!(f.step(0.2, 0.1), FATAL);
    let fatal = f.texts(FATAL);
    assert_eq!(fatal.len(), 1);
    assert!(
        fatal[0].starts_with("fmi2DoStep: internal panic: test panic at t = 0.2"),
        "{}",
        fatal[0]
    );
    let mut s: fmi2FMUstate = ptr::null_mut();
    for status in [
        f.get_reals(&[Y]).0,
        f.set_real(U, 1.0),
        f.step(0.3, 0.1),
        unsafe { fmi2Reset(f.c) },
        unsafe { fmi2GetFMUstate(f.c, &mut s) },
        unsafe { fmi2SetDebugLogging(f.c, 1, 0, ptr::null()) },
        unsafe { fmi2Terminate(f.c) },
    ] {
        assert_eq!(status, ERROR);
        assert!(
            f.last_error()
                .contains("Illegal call sequence: not allowed in state Fatal"),
            "{}",
            f.last_error()
        );
    }
    drop(f); // fmi2FreeInstance is still accepted
}

#[test]
fn logger_gets_environment_instance_name_and_percent_text_intact() {
    let (f, msgs) = Fmu::try_new("inst %s", "{100% %s %n %d}", None, true);
    assert!(f.is_none());
    let m = &msgs[0];
    assert_eq!(m.format, "%s", "the message is an argument, never a format");
    assert!(m.text.contains("wrong GUID {100% %s %n %d}"), "{}", m.text);
    assert_eq!(m.instance, "inst %s");
    assert_eq!(m.category, "logStatusError");

    let f = Fmu::try_new("env", lag_guid(), None, true).0.unwrap();
    assert_eq!(f.set_real(U, -5e6), OK);
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.exit_init(), OK);
    assert_eq!(f.step(0.0, 0.1), ERROR);
    let msgs = f.messages();
    assert!(msgs.len() >= 3, "{msgs:?}");
    let env = &*f.sink as *const Sink as usize;
    assert!(
        msgs.iter()
            .all(|m| m.env == env && m.instance == "env" && m.format == "%s"),
        "{msgs:?}"
    );
    assert!(msgs.last().unwrap().text.contains("(100% out of range)"));
}

/// fmi-sys' C logger formats with vsnprintf: a message passed as the format would be expanded
/// (or crash on %n); passed as "%s" it arrives verbatim.
#[test]
fn a_real_variadic_c_logger_receives_the_text_verbatim() {
    struct Capture(Mutex<Vec<(String, String)>>);
    impl log::Log for Capture {
        fn enabled(&self, _: &log::Metadata) -> bool {
            true
        }
        fn log(&self, r: &log::Record) {
            self.0
                .lock()
                .unwrap()
                .push((r.target().to_string(), r.args().to_string()));
        }
        fn flush(&self) {}
    }
    static CAPTURE: Capture = Capture(Mutex::new(Vec::new()));
    let _ = log::set_logger(&CAPTURE);
    log::set_max_level(log::LevelFilter::Trace);

    let cb = fmi2CallbackFunctions {
        logger: Some(logger::callback_logger_handler),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: ptr::null_mut(),
    };
    let name = CString::new("c-logger").unwrap();
    let guid = CString::new("{50% %n %s %x}").unwrap();
    let c = unsafe {
        fmi2Instantiate(
            name.as_ptr(),
            fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            ptr::null(),
            &cb,
            0,
            0,
        )
    };
    assert!(c.is_null());
    let got = CAPTURE.0.lock().unwrap().clone();
    let mine: Vec<&String> = got
        .iter()
        .filter(|(t, _)| t == "c-logger")
        .map(|(_, m)| m)
        .collect();
    assert_eq!(mine.len(), 1, "{got:?}");
    assert!(
        mine[0]
            .starts_with("fmi2Instantiate: wrong GUID {50% %n %s %x}: fmuResourceLocation is NULL"),
        "{}",
        mine[0]
    );
}

fn set_logging(f: &Fmu, on: bool, cats: &[&str]) -> fmi2Status {
    let c: Vec<CString> = cats.iter().map(|s| CString::new(*s).unwrap()).collect();
    let p: Vec<*const c_char> = c.iter().map(|s| s.as_ptr()).collect();
    unsafe {
        fmi2SetDebugLogging(
            f.c,
            on as i32,
            p.len(),
            if p.is_empty() {
                ptr::null()
            } else {
                p.as_ptr()
            },
        )
    }
}

#[test]
fn debug_logging_categories() {
    let f = Fmu::initialized_quiet("cats");
    assert!(
        f.messages().is_empty(),
        "logging off at instantiate: no events"
    );
    for (name, _) in fmi2_export::model_description::LOG_CATEGORIES {
        assert_eq!(
            set_logging(&f, true, &[name]),
            OK,
            "{name} declared in the XML is accepted"
        );
    }
    assert_eq!(set_logging(&f, false, &[]), OK, "nCategories = 0: all off");
    // FMI 2.0 (2.1.5): nothing goes through a category that is off, errors included.
    assert_eq!(set_logging(&f, true, &["logEvents", "logBogus"]), ERROR);
    assert!(f.messages().is_empty(), "{:?}", f.messages());
    assert_eq!(set_logging(&f, true, &["logStatusError"]), OK);
    assert_eq!(set_logging(&f, true, &["logEvents", "logBogus"]), ERROR);
    assert!(
        f.last_error().contains("unknown log category \"logBogus\"")
            && f.last_error().contains("logStatusWarning")
    );
    assert!(
        f.messages().iter().all(|m| m.category == "logStatusError"),
        "errors go through logStatusError: {:?}",
        f.messages()
    );
    assert!(f.texts(OK).is_empty(), "the failed call changed nothing");
    assert_eq!(
        unsafe { fmi2SetDebugLogging(f.c, 1, 2, ptr::null()) },
        ERROR
    );

    assert_eq!(f.set_real(U, 2e3), OK);
    assert_eq!(f.step(0.0, 0.1), WARNING);
    assert!(f.texts(WARNING).is_empty(), "warnings switched off");
    assert_eq!(f.get_reals(&[123]).0, ERROR);
    assert!(f.last_error().contains("123"), "logStatusError is still on");
    assert_eq!(set_logging(&f, false, &["logStatusError"]), OK);
    let n = f.messages().len();
    assert_eq!(f.get_reals(&[124]).0, ERROR);
    assert_eq!(
        f.messages().len(),
        n,
        "logStatusError off: the error is not logged"
    );
    assert_eq!(set_logging(&f, true, &["logStatusError"]), OK);
    assert_eq!(set_logging(&f, true, &["logStatusWarning"]), OK);
    assert_eq!(f.step(0.1, 0.1), WARNING);
    assert_eq!(f.texts(WARNING).len(), 1);
    assert_eq!(set_logging(&f, true, &["logEvents"]), OK);
    assert_eq!(unsafe { fmi2Terminate(f.c) }, OK);
    let events: Vec<Msg> = f
        .messages()
        .into_iter()
        .filter(|m| m.status == OK)
        .collect();
    assert_eq!(events.len(), 1, "{events:?}");
    assert_eq!(events[0].category, "logEvents");
    assert!(
        events[0]
            .text
            .starts_with("fmi2Terminate: terminated at t = 0.2"),
        "{}",
        events[0].text
    );

    let on = Fmu::try_new("on", lag_guid(), None, true).0.unwrap();
    assert!(
        on.texts(OK)[0].starts_with("fmi2Instantiate: instantiated"),
        "{:?}",
        on.messages()
    );
}

#[test]
fn a_call_from_inside_the_logger_is_refused_not_deadlocked() {
    let f = Fmu::initialized("reenter");
    let r = reenter(&f, false);
    assert_eq!(f.get_reals(&[55]).0, ERROR);
    assert_eq!(*r.statuses.lock().unwrap(), [ERROR]);
    assert!(
        f.texts(ERROR)
            .iter()
            .any(|t| t.contains("called while another call on this instance is running")),
        "{:?}",
        f.messages()
    );
    assert_eq!(f.step(0.0, 0.1), OK);
}

/// A logger that calls into the FMU on every message it gets: the call from inside the logger
/// is refused (fmi2Error) and logged once, the call the logger makes from that message is
/// refused without a message, so the logger nests at most twice instead of without bound.
#[test]
fn a_logger_that_reenters_on_every_message_is_bounded() {
    let f = Fmu::initialized("reenter-always");
    let r = reenter(&f, true);
    assert_eq!(f.get_reals(&[55]).0, ERROR);
    let max = r.max_depth.load(std::sync::atomic::Ordering::SeqCst);
    assert!(
        max <= 2,
        "the logger nested {max} deep (capped by the test at {REENTER_CAP})"
    );
    let statuses = r.statuses.lock().unwrap().clone();
    assert!(
        !statuses.is_empty() && statuses.iter().all(|&s| s == ERROR),
        "{statuses:?}"
    );
    r.on.store(false, std::sync::atomic::Ordering::SeqCst);
    assert_eq!(f.step(0.0, 0.1), OK, "the instance is unharmed");
}

#[test]
fn two_instances_are_independent() {
    let a = Fmu::initialized("a");
    let b = Fmu::initialized("b");
    assert_eq!(a.set_real(U, 1.0), OK);
    assert_eq!(b.set_real(TAU, 2.0), OK);
    assert_eq!(b.set_real(U, -1.0), OK);
    let ra = run(&a, 0.0, 0.1, 5);
    assert_eq!(b.get_real(U), -1.0);
    let rb = run(&b, 0.0, 0.1, 5);
    assert_ne!(ra, rb);
    assert!(a.get_real(Y) > 0.0 && b.get_real(Y) < 0.0);
    // Freeing one leaves the other working; a reference run on a fresh instance agrees.
    drop(b);
    let c = Fmu::initialized("c");
    assert_eq!(c.set_real(U, 1.0), OK);
    assert_eq!(run(&c, 0.0, 0.1, 5), ra);
    assert_eq!(run(&a, 0.5, 0.1, 2), run(&c, 0.5, 0.1, 2));
}

#[test]
fn instances_on_several_threads_match_a_sequential_run() {
    let simulate = |f: &Fmu, tau: f64| {
        assert_eq!(f.set_real(TAU, tau), OK);
        assert_eq!(f.set_real(U, 1.0), OK);
        run(f, 0.0, 0.02, 200)
    };
    let taus = [0.1, 0.2, 0.3, 0.4];
    let sequential: Vec<_> = taus
        .iter()
        .map(|&tau| simulate(&Fmu::initialized("seq"), tau))
        .collect();
    let fmus: Vec<Fmu> = taus.iter().map(|_| Fmu::initialized("thread")).collect();
    let parallel: Vec<_> = std::thread::scope(|s| {
        let handles: Vec<_> = fmus
            .into_iter()
            .zip(taus)
            .map(|(f, tau)| s.spawn(move || simulate(&f, tau)))
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(parallel, sequential);
}

#[test]
fn exactly_the_34_functions_with_their_fmi_signatures() {
    // Each assignment fails to compile if a signature differs from fmi2Functions.h.
    macro_rules! sig {
        ($f:ident, $t:ty) => {{
            let p: $t = Some($f);
            (stringify!($f), p.unwrap() as usize)
        }};
    }
    let table: [(&str, usize); 34] = [
        sig!(fmi2GetTypesPlatform, fmi2GetTypesPlatformTYPE),
        sig!(fmi2GetVersion, fmi2GetVersionTYPE),
        sig!(fmi2SetDebugLogging, fmi2SetDebugLoggingTYPE),
        sig!(fmi2Instantiate, fmi2InstantiateTYPE),
        sig!(fmi2FreeInstance, fmi2FreeInstanceTYPE),
        sig!(fmi2SetupExperiment, fmi2SetupExperimentTYPE),
        sig!(fmi2EnterInitializationMode, fmi2EnterInitializationModeTYPE),
        sig!(fmi2ExitInitializationMode, fmi2ExitInitializationModeTYPE),
        sig!(fmi2Terminate, fmi2TerminateTYPE),
        sig!(fmi2Reset, fmi2ResetTYPE),
        sig!(fmi2GetReal, fmi2GetRealTYPE),
        sig!(fmi2GetInteger, fmi2GetIntegerTYPE),
        sig!(fmi2GetBoolean, fmi2GetBooleanTYPE),
        sig!(fmi2GetString, fmi2GetStringTYPE),
        sig!(fmi2SetReal, fmi2SetRealTYPE),
        sig!(fmi2SetInteger, fmi2SetIntegerTYPE),
        sig!(fmi2SetBoolean, fmi2SetBooleanTYPE),
        sig!(fmi2SetString, fmi2SetStringTYPE),
        sig!(fmi2GetFMUstate, fmi2GetFMUstateTYPE),
        sig!(fmi2SetFMUstate, fmi2SetFMUstateTYPE),
        sig!(fmi2FreeFMUstate, fmi2FreeFMUstateTYPE),
        sig!(fmi2SerializedFMUstateSize, fmi2SerializedFMUstateSizeTYPE),
        sig!(fmi2SerializeFMUstate, fmi2SerializeFMUstateTYPE),
        sig!(fmi2DeSerializeFMUstate, fmi2DeSerializeFMUstateTYPE),
        sig!(
            fmi2GetDirectionalDerivative,
            fmi2GetDirectionalDerivativeTYPE
        ),
        sig!(fmi2SetRealInputDerivatives, fmi2SetRealInputDerivativesTYPE),
        sig!(
            fmi2GetRealOutputDerivatives,
            fmi2GetRealOutputDerivativesTYPE
        ),
        sig!(fmi2DoStep, fmi2DoStepTYPE),
        sig!(fmi2CancelStep, fmi2CancelStepTYPE),
        sig!(fmi2GetStatus, fmi2GetStatusTYPE),
        sig!(fmi2GetRealStatus, fmi2GetRealStatusTYPE),
        sig!(fmi2GetIntegerStatus, fmi2GetIntegerStatusTYPE),
        sig!(fmi2GetBooleanStatus, fmi2GetBooleanStatusTYPE),
        sig!(fmi2GetStringStatus, fmi2GetStringStatusTYPE),
    ];
    let names: Vec<&str> = table.iter().map(|e| e.0).collect();
    assert_eq!(names, fmi2_export::FUNCTION_NAMES);
    let mut addrs: Vec<usize> = table.iter().map(|e| e.1).collect();
    addrs.sort_unstable();
    addrs.dedup();
    assert_eq!(addrs.len(), 34, "34 distinct functions");

    // The linked binary defines exactly these fmi2* symbols (when nm is available).
    let exe = std::env::current_exe().unwrap();
    let Ok(out) = std::process::Command::new("nm")
        .arg("--defined-only")
        .arg("-g")
        .arg(&exe)
        .output()
    else {
        eprintln!("nm not found: symbol table not checked");
        return;
    };
    let text = String::from_utf8_lossy(&out.stdout);
    let syms = text.lines().filter_map(|l| l.split_whitespace().nth(2));
    fmi2_testkit::assert_fmi2_functions(syms.filter(|s| s.starts_with("fmi2")), "the test binary");
}
