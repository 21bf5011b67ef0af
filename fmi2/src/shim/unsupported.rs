//! What these FMUs do not provide (FMI 2.0 sections 2.1.9 and 4.2.1): each call is refused with
//! fmi2Error and names the capability flag of modelDescription.xml that says so.

use crate::fail::bad;
use crate::guard::call;
use crate::mode::allowed;
use crate::{sys, Model};

/// The refusal every function of this file makes: fmi2Error, naming the flag that says so.
fn refuse<M: Model>(
    c: sys::fmi2Component,
    func: &'static str,
    allowed: u32,
    flag: &'static str,
) -> sys::fmi2Status {
    call::<M>(c, func, allowed, |_, _| {
        Err(bad(format!("not supported ({flag})")))
    })
}

pub unsafe fn get_directional_derivative<M: Model>(
    c: sys::fmi2Component,
    _unknown: *const u32,
    _n_unknown: usize,
    _known: *const u32,
    _n_known: usize,
    _dv_known: *const f64,
    _dv_unknown: *mut f64,
) -> sys::fmi2Status {
    refuse::<M>(
        c,
        "fmi2GetDirectionalDerivative",
        allowed::GET_DIRECTIONAL_DERIVATIVE,
        "providesDirectionalDerivative=\"false\"",
    )
}

pub unsafe fn set_real_input_derivatives<M: Model>(
    c: sys::fmi2Component,
    _vr: *const u32,
    _nvr: usize,
    _order: *const i32,
    _value: *const f64,
) -> sys::fmi2Status {
    refuse::<M>(
        c,
        "fmi2SetRealInputDerivatives",
        allowed::SET_REAL_INPUT_DERIVATIVES,
        "canInterpolateInputs=\"false\"",
    )
}

pub unsafe fn get_real_output_derivatives<M: Model>(
    c: sys::fmi2Component,
    _vr: *const u32,
    _nvr: usize,
    _order: *const i32,
    _value: *mut f64,
) -> sys::fmi2Status {
    refuse::<M>(
        c,
        "fmi2GetRealOutputDerivatives",
        allowed::GET_REAL_OUTPUT_DERIVATIVES,
        "maxOutputDerivativeOrder=\"0\"",
    )
}
