//! Every function called with a component that is not a live instance of this FMU: NULL, a
//! freed one, a pointer to other memory.

use super::H;
use crate::inst::Inst;
use crate::target::Target;
use fmi2_export::sys::*;
use std::ffi::c_char;
use std::ptr;

/// Calls `func` with a NULL component (fmi2FreeInstance too); must not crash.
pub fn call_null(t: &Target, func: &str) -> Option<fmi2Status> {
    call_on(t, func, ptr::null_mut())
}

/// The components a host must not use, but may pass by mistake: NULL, one of this FMU freed
/// before new instances were made (which may reuse its memory; they are returned, with their
/// messages cleared, so that the caller can check that nothing reached them), and a pointer to
/// memory the FMU never handed out (`foreign` must stay alive while it is used).
pub fn dead_components(
    t: &Target,
    foreign: &mut [u64; 64],
) -> (Vec<(&'static str, fmi2Component)>, Vec<Inst>) {
    let freed = t.instance("freed").c; // the temporary is dropped here: fmi2FreeInstance
    let live: Vec<Inst> = (0..3).map(|_| t.instance("live")).collect();
    for i in &live {
        i.clear();
    }
    let dead = vec![
        ("NULL", ptr::null_mut()),
        ("freed", freed),
        ("foreign", foreign.as_mut_ptr().cast()),
    ];
    (dead, live)
}

/// Calls `func` on `c` with otherwise valid arguments; fmi2FreeInstance gives None.
pub fn call_on(t: &Target, func: &str, c: fmi2Component) -> Option<fmi2Status> {
    let api = &t.api;
    let mut v = [0.0f64; 1];
    let mut i = [0i32; 1];
    let vr = [0u32];
    let mut st: fmi2FMUstate = ptr::null_mut();
    let mut size = 0usize;
    let mut bytes = [0u8; 8];
    let mut s: fmi2String = ptr::null();
    let mut ss = [ptr::null::<c_char>(); 1];
    let o = [1i32];
    // SAFETY: every array argument is valid; the layer looks the component up before using it.
    unsafe {
        Some(match func {
            "fmi2FreeInstance" => {
                (api.free_instance.unwrap())(c);
                return None;
            }
            "fmi2SetDebugLogging" => (api.set_debug_logging.unwrap())(c, 1, 0, ptr::null()),
            "fmi2SetupExperiment" => (api.setup_experiment.unwrap())(c, 0, 0.0, 0.0, 0, 0.0),
            "fmi2EnterInitializationMode" => (api.enter_initialization_mode.unwrap())(c),
            "fmi2ExitInitializationMode" => (api.exit_initialization_mode.unwrap())(c),
            "fmi2Terminate" => (api.terminate.unwrap())(c),
            "fmi2Reset" => (api.reset.unwrap())(c),
            "fmi2GetReal" => (api.get_real.unwrap())(c, vr.as_ptr(), 1, v.as_mut_ptr()),
            "fmi2GetInteger" => (api.get_integer.unwrap())(c, vr.as_ptr(), 1, i.as_mut_ptr()),
            "fmi2GetBoolean" => (api.get_boolean.unwrap())(c, vr.as_ptr(), 1, i.as_mut_ptr()),
            "fmi2GetString" => (api.get_string.unwrap())(c, vr.as_ptr(), 1, ss.as_mut_ptr()),
            "fmi2SetReal" => (api.set_real.unwrap())(c, vr.as_ptr(), 1, v.as_ptr()),
            "fmi2SetInteger" => (api.set_integer.unwrap())(c, vr.as_ptr(), 1, i.as_ptr()),
            "fmi2SetBoolean" => (api.set_boolean.unwrap())(c, vr.as_ptr(), 1, i.as_ptr()),
            "fmi2SetString" => (api.set_string.unwrap())(c, vr.as_ptr(), 1, ss.as_ptr()),
            "fmi2GetFMUstate" => (api.get_fmu_state.unwrap())(c, &mut st),
            "fmi2SetFMUstate" => (api.set_fmu_state.unwrap())(c, st),
            "fmi2FreeFMUstate" => (api.free_fmu_state.unwrap())(c, &mut st),
            "fmi2SerializedFMUstateSize" => {
                (api.serialized_fmu_state_size.unwrap())(c, st, &mut size)
            }
            "fmi2SerializeFMUstate" => {
                (api.serialize_fmu_state.unwrap())(c, st, bytes.as_mut_ptr().cast(), 8)
            }
            "fmi2DeSerializeFMUstate" => {
                (api.deserialize_fmu_state.unwrap())(c, bytes.as_ptr().cast(), 8, &mut st)
            }
            "fmi2GetDirectionalDerivative" => {
                let dk = [1.0];
                (api.get_directional_derivative.unwrap())(
                    c,
                    vr.as_ptr(),
                    1,
                    vr.as_ptr(),
                    1,
                    dk.as_ptr(),
                    v.as_mut_ptr(),
                )
            }
            "fmi2SetRealInputDerivatives" => {
                (api.set_real_input_derivatives.unwrap())(c, vr.as_ptr(), 1, o.as_ptr(), v.as_ptr())
            }
            "fmi2GetRealOutputDerivatives" => (api.get_real_output_derivatives.unwrap())(
                c,
                vr.as_ptr(),
                1,
                o.as_ptr(),
                v.as_mut_ptr(),
            ),
            "fmi2DoStep" => (api.do_step.unwrap())(c, 0.0, H, 1),
            "fmi2CancelStep" => (api.cancel_step.unwrap())(c),
            "fmi2GetStatus" => {
                let mut st: fmi2Status = 0;
                (api.get_status.unwrap())(c, 0, &mut st)
            }
            "fmi2GetRealStatus" => (api.get_real_status.unwrap())(c, 2, v.as_mut_ptr()),
            "fmi2GetIntegerStatus" => (api.get_integer_status.unwrap())(c, 0, i.as_mut_ptr()),
            "fmi2GetBooleanStatus" => (api.get_boolean_status.unwrap())(c, 3, i.as_mut_ptr()),
            "fmi2GetStringStatus" => (api.get_string_status.unwrap())(c, 1, &mut s),
            _ => panic!("unknown function {func}"),
        })
    }
}
