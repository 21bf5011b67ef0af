//! fmi2Reset and FMU states: get/set, serialize/deserialize, continuing bit for bit.
use crate::common::*;
use fmi2_export::sys::*;
use std::ptr;

/// A run with inputs and a tunable parameter changing, so that states differ step to step.
fn drive(f: &Fmu, t0: f64, n: usize) -> Vec<Vec<u64>> {
    let h = 0.05;
    (0..n)
        .map(|k| {
            let t = t0 + k as f64 * h;
            assert_eq!(f.set_real(U, (3.0 * t).sin()), OK);
            assert_eq!(f.step(t, h), OK, "{:?}", f.messages());
            f.all_bits()
        })
        .collect()
}

#[test]
fn reset_restores_start_values_and_the_model_state() {
    let fresh = Fmu::initialized("fresh");
    let f = Fmu::initialized("used");
    assert_eq!(f.set_real(TAU, 0.2), OK);
    drive(&f, 0.0, 7);
    assert_ne!(f.all_bits(), fresh.all_bits());
    assert_eq!(unsafe { fmi2Reset(f.c) }, OK);
    assert_eq!(f.get_reals(&[Y]).0, ERROR, "Reset returns to Instantiated");
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.exit_init(), OK);
    assert_eq!(f.all_bits(), fresh.all_bits());
    assert_eq!(
        f.get_integer(STEPS),
        (OK, 0),
        "the model's own step counter was reset too"
    );
    assert_eq!(drive(&f, 0.0, 5), drive(&fresh, 0.0, 5));
}

#[test]
fn restored_state_continues_bit_for_bit() {
    let f = Fmu::initialized("state");
    drive(&f, 0.0, 10);
    let s = f.get_state();
    let first = drive(&f, 0.5, 8);
    assert_eq!(
        f.set_real(TAU, 0.9),
        OK,
        "a tunable change after the snapshot is undone too"
    );
    drive(&f, 0.9, 3);
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, s) }, OK);
    assert_eq!(f.get_real(TAU), 0.5);
    assert_eq!(drive(&f, 0.5, 8), first);
    let mut s2 = s;
    assert_eq!(unsafe { fmi2FreeFMUstate(f.c, &mut s2) }, OK);
    assert!(s2.is_null());
    assert_eq!(
        unsafe { fmi2FreeFMUstate(f.c, &mut s2) },
        OK,
        "freeing NULL is a no-op"
    );
    assert_eq!(
        unsafe { fmi2SetFMUstate(f.c, s) },
        ERROR,
        "a freed state is refused, not read"
    );
    assert!(f.last_error().contains("not a live FMU state"));
}

#[test]
fn get_fmu_state_into_an_existing_state_overwrites_it() {
    let f = Fmu::initialized("overwrite");
    let mut s = f.get_state();
    drive(&f, 0.0, 4);
    let after4 = f.all_bits();
    let before = s;
    assert_eq!(unsafe { fmi2GetFMUstate(f.c, &mut s) }, OK);
    assert_eq!(s, before, "same state object reused");
    drive(&f, 0.2, 4);
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, s) }, OK);
    assert_eq!(f.all_bits(), after4);
    let mut foreign = 0x1000usize as fmi2FMUstate;
    assert_eq!(unsafe { fmi2GetFMUstate(f.c, &mut foreign) }, ERROR);
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, foreign) }, ERROR);
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, ptr::null_mut()) }, ERROR);
}

#[test]
fn serialized_state_continues_bit_for_bit_in_another_instance() {
    let a = Fmu::initialized("a");
    drive(&a, 0.0, 6);
    let s = a.get_state();
    let bytes = a.serialize(s);
    assert_eq!(bytes, a.serialize(s), "serialization is deterministic");
    let expected = drive(&a, 0.3, 10);

    let b = Fmu::new("b"); // still Instantiated: the state carries the mode along
    let (st, sb) = b.deserialize_status(&bytes);
    assert_eq!(st, OK, "{:?}", b.messages());
    assert_eq!(unsafe { fmi2SetFMUstate(b.c, sb) }, OK);
    assert_eq!(drive(&b, 0.3, 10), expected);

    let mut n = 0;
    assert_eq!(unsafe { fmi2SerializedFMUstateSize(a.c, s, &mut n) }, OK);
    let mut small = vec![0u8; n - 1];
    assert_eq!(
        unsafe { fmi2SerializeFMUstate(a.c, s, small.as_mut_ptr().cast(), n - 1) },
        ERROR
    );
    assert!(
        a.last_error().contains(&format!("has {n} bytes")),
        "{}",
        a.last_error()
    );
}

#[test]
fn truncated_corrupted_or_foreign_bytes_are_rejected() {
    let a = Fmu::initialized("a");
    drive(&a, 0.0, 3);
    let bytes = a.serialize(a.get_state());
    for n in [0, 1, 8, 12, bytes.len() / 2, bytes.len() - 1] {
        let (st, s) = a.deserialize_status(&bytes[..n]);
        assert_eq!(st, ERROR, "truncated to {n}");
        assert!(s.is_null());
    }
    for i in (0..bytes.len()).step_by(7) {
        let mut c = bytes.clone();
        c[i] = c[i].wrapping_add(1);
        assert_eq!(a.deserialize_status(&c).0, ERROR, "byte {i} changed");
    }
    let mut v2 = bytes.clone();
    v2[8] = 9;
    assert_eq!(a.deserialize_status(&v2).0, ERROR);
    assert!(
        a.last_error().contains("format version 9"),
        "{}",
        a.last_error()
    );
    assert_eq!(
        unsafe { fmi2DeSerializeFMUstate(a.c, ptr::null(), 10, &mut ptr::null_mut()) },
        ERROR
    );

    // Bytes of another FMU (another GUID), through the generic layer for a second model type.
    let other = unsafe {
        fmi2_export::shim::instantiate::<OtherLag>(
            c"o".as_ptr(),
            fmi2Type_fmi2CoSimulation,
            c"{other}".as_ptr(),
            ptr::null(),
            a.callbacks(),
            0,
            // loggingOn: errors are logged only when logging is on (FMI 2.0, 2.1.5).
            1,
        )
    };
    assert!(!other.is_null());
    let mut so: fmi2FMUstate = ptr::null_mut();
    let st = unsafe {
        fmi2_export::shim::deserialize_fmu_state::<OtherLag>(
            other,
            bytes.as_ptr().cast(),
            bytes.len(),
            &mut so,
        )
    };
    assert_eq!(st, ERROR);
    assert!(
        a.last_error().contains("not of this FMU ({other})"),
        "{}",
        a.last_error()
    );
    // A component of another FMU type is refused (the registry holds it as an OtherLag), without
    // logging; this FMU's fmi2FreeInstance leaves it alone.
    let mut x = 0.0;
    assert_eq!(unsafe { fmi2GetReal(other, &Y, 1, &mut x) }, ERROR);
    unsafe { fmi2FreeInstance(other) };
    let mut t = -1.0;
    assert_eq!(
        unsafe {
            fmi2_export::shim::get_real_status::<OtherLag>(
                other,
                fmi2StatusKind_fmi2LastSuccessfulTime,
                &mut t,
            )
        },
        ERROR,
        "Instantiated: not allowed, but the instance is still there to say so"
    );
    assert!(a.last_error().contains("Illegal call sequence"));
    unsafe { fmi2_export::shim::free_instance::<OtherLag>(other) };
    assert_eq!(
        a.step(0.15, 0.05),
        OK,
        "rejections did not disturb the instance"
    );
}
