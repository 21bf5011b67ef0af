//! Getting and setting variable values (FMI 2.0 section 2.1.7): all or nothing, every value
//! reference and value checked first against the variable table.

use super::non_null;
use crate::fail::{bad, CallResult};
use crate::guard::call;
use crate::instance::{InstanceState, VarMeta};
use crate::mode::{allowed, Mode};
use crate::status::Status;
use crate::values::Values;
use crate::{sys, Model};

/// Per-base-type access to the value arrays and variable metadata.
trait Access {
    type T: Copy;
    const KIND: &'static str;
    fn slot(v: &Values, vr: u32) -> Option<usize>;
    fn array(v: &Values) -> &[Self::T];
    fn metas<M>(s: &InstanceState<M>) -> &[VarMeta];
}

/// One [`Access`] per base type: its value-reference lookup, value array and metadata.
macro_rules! access {
    ($($name:ident: $t:ty, $kind:literal, $slot:ident, $array:ident, $meta:ident;)*) => {$(
        struct $name;

        impl Access for $name {
            type T = $t;
            const KIND: &'static str = $kind;
            #[inline]
            fn slot(v: &Values, vr: u32) -> Option<usize> {
                v.$slot(vr)
            }
            #[inline]
            fn array(v: &Values) -> &[$t] {
                v.$array()
            }
            #[inline]
            fn metas<M>(s: &InstanceState<M>) -> &[VarMeta] {
                &s.$meta
            }
        }
    )*};
}

access! {
    RealAccess: f64, "Real", real_slot, real_values, real_meta;
    IntegerAccess: i32, "Integer", integer_slot, integer_values, integer_meta;
    BooleanAccess: bool, "Boolean", boolean_slot, boolean_values, boolean_meta;
}

/// Copies the values of `vr[..nvr]` out, after checking every reference (all or nothing).
unsafe fn get_values<M: Model, A: Access, U>(
    s: &mut InstanceState<M>,
    vr: *const sys::fmi2ValueReference,
    nvr: usize,
    out: *mut U,
    convert: fn(A::T) -> U,
) -> CallResult {
    if nvr == 0 {
        return Ok(Status::Ok);
    }
    non_null(vr, "vr[]")?;
    non_null(out, "value[]")?;
    // SAFETY: non-NULL arrays hold nvr elements (module docs).
    let vrs = unsafe { std::slice::from_raw_parts(vr, nvr) };
    if let Some(&r) = vrs.iter().find(|&&r| A::slot(&s.values, r).is_none()) {
        return Err(bad(format!(
            "no {} variable has value reference {r}",
            A::KIND
        )));
    }
    if s.clock.dirty && matches!(s.mode, Mode::InitializationMode | Mode::StepComplete) {
        s.refresh()?;
    }
    let a = A::array(&s.values);
    for (i, &r) in vrs.iter().enumerate() {
        // SAFETY: `out` is non-NULL and holds nvr elements (module docs).
        unsafe { *out.add(i) = convert(a[A::slot(&s.values, r).unwrap()]) };
    }
    Ok(Status::Ok)
}

/// There are no String variables: any value reference is unknown.
unsafe fn no_strings<M, T>(
    _: &mut InstanceState<M>,
    vr: *const u32,
    nvr: usize,
    value: *const T,
) -> CallResult {
    if nvr == 0 {
        return Ok(Status::Ok);
    }
    non_null(vr, "vr[]")?;
    non_null(value, "value[]")?;
    // SAFETY: `vr` is non-NULL and holds nvr > 0 elements (module docs).
    let first = unsafe { *vr };
    Err(bad(format!(
        "no String variable has value reference {first} (this FMU has no Strings)"
    )))
}

/// Checks every (vr, value) pair, then writes them all (all or nothing).
unsafe fn set_values<M: Model, A: Access, T: Copy + std::fmt::Display>(
    s: &mut InstanceState<M>,
    vr: *const u32,
    nvr: usize,
    value: *const T,
    check: impl Fn(&InstanceState<M>, usize, T) -> Result<(), String>,
    mut write: impl FnMut(&mut Values, usize, T),
) -> CallResult {
    if nvr == 0 {
        return Ok(Status::Ok);
    }
    non_null(vr, "vr[]")?;
    non_null(value, "value[]")?;
    // SAFETY: both arrays are non-NULL and hold nvr elements (module docs).
    let (vrs, xs) = unsafe {
        (
            std::slice::from_raw_parts(vr, nvr),
            std::slice::from_raw_parts(value, nvr),
        )
    };
    let (kind, slot_of, metas) = (A::KIND, A::slot, A::metas(s));
    let mut any_parameter = false;
    for (&r, &x) in vrs.iter().zip(xs) {
        let slot = slot_of(&s.values, r)
            .ok_or_else(|| bad(format!("no {kind} variable has value reference {r}")))?;
        let m = &metas[slot];
        if m.settable & s.mode.bit() == 0 {
            return Err(bad(format!(
                "variable \"{}\" (vr {r}, {}) cannot be set in state {:?}",
                m.name, m.describe, s.mode
            )));
        }
        check(s, slot, x).map_err(|why| {
            bad(format!(
                "variable \"{}\" (vr {r}) = {x} rejected: {why}",
                m.name
            ))
        })?;
        any_parameter |= m.parameter;
    }
    for (&r, &x) in vrs.iter().zip(xs) {
        let slot = slot_of(&s.values, r).unwrap();
        write(&mut s.values, slot, x);
    }
    s.clock.dirty = true;
    s.params_dirty |= any_parameter;
    Ok(Status::Ok)
}

/// The FMI functions of this file, one row each: name, its C name, the states it may be called
/// in, the C type of `value[]`, and the body ([`get_values`], [`set_values`] with the base
/// type's access, conversion, check and write, or [`no_strings`]).
macro_rules! value_functions {
    ($($name:ident: $fmi:literal, $mask:ident, $value:ty => $body:expr $(, $extra:expr)*;)*) => {$(
        pub unsafe fn $name<M: Model>(
            c: sys::fmi2Component,
            vr: *const u32,
            nvr: usize,
            value: $value,
        ) -> sys::fmi2Status {
            call::<M>(c, $fmi, allowed::$mask, |_, s| {
                // SAFETY: the host's arrays, as the module docs require.
                unsafe { $body(s, vr, nvr, value $(, $extra)*) }
            })
        }
    )*};
}

value_functions! {
    get_real: "fmi2GetReal", GET, *mut f64 => get_values::<M, RealAccess, _>, |x| x;
    get_integer: "fmi2GetInteger", GET, *mut i32 => get_values::<M, IntegerAccess, _>, |x| x;
    get_boolean: "fmi2GetBoolean", GET, *mut sys::fmi2Boolean =>
        get_values::<M, BooleanAccess, _>, |b| b as sys::fmi2Boolean;
    get_string: "fmi2GetString", GET, *mut sys::fmi2String => no_strings;
    set_real: "fmi2SetReal", SET, *const f64 => set_values::<M, RealAccess, _>, check_real,
        |v, slot, x| v.arrays_mut().0[slot] = x;
    set_integer: "fmi2SetInteger", SET, *const i32 => set_values::<M, IntegerAccess, _>,
        check_integer, |v, slot, x| v.arrays_mut().1[slot] = x;
    // Any non-zero fmi2Boolean is true, as in C.
    set_boolean: "fmi2SetBoolean", SET, *const sys::fmi2Boolean =>
        set_values::<M, BooleanAccess, _>, |_, _, _| Ok(()),
        |v, slot, x| v.arrays_mut().2[slot] = x != 0;
    set_string: "fmi2SetString", SET, *const sys::fmi2String => no_strings;
}
/// A Real to set: finite (no model here has a use for NaN or infinity; refusing them at the
/// door keeps them out of every integrator) and within [min, max].
fn check_real<M>(s: &InstanceState<M>, slot: usize, x: f64) -> Result<(), String> {
    if !x.is_finite() {
        return Err(format!("{x} is not a finite number"));
    }
    within(x, s.real_range[slot])
}

/// An Integer to set: within [min, max].
fn check_integer<M>(s: &InstanceState<M>, slot: usize, x: i32) -> Result<(), String> {
    within(x, s.integer_range[slot])
}

fn within<T: PartialOrd + std::fmt::Display>(x: T, (lo, hi): (T, T)) -> Result<(), String> {
    if x < lo || x > hi {
        Err(format!("outside [min, max] = [{lo}, {hi}]"))
    } else {
        Ok(())
    }
}
