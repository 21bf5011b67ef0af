//! FMU states (FMI 2.0 section 2.1.8): snapshots handed out as pointers that only this
//! instance's set of live states vouches for, and their byte form.

use super::non_null;
use crate::fmustate::Snapshot;
use crate::guard::{bad, call, CallResult, Fail};
use crate::instance::InstanceState;
use crate::mode::allowed;
use crate::status::Status;
use crate::{sys, Model};
use std::ptr;

/// A state pointer this instance handed out and has not freed.
fn known_state<M>(s: &InstanceState<M>, p: sys::fmi2FMUstate) -> Result<&Snapshot, Fail> {
    if p.is_null() {
        return Err(bad("FMUstate is NULL"));
    }
    if !s.states.contains(&(p as usize)) {
        return Err(bad(format!(
            "FMUstate {p:?} is not a live FMU state of this instance"
        )));
    }
    // SAFETY: registered pointers come from Box<Snapshot>::into_raw and are not freed yet.
    Ok(unsafe { &*(p as *const Snapshot) })
}

/// Stores `snap` into `*state`: a new state for NULL, in place for one of ours.
unsafe fn store_state<M>(
    s: &mut InstanceState<M>,
    state: *mut sys::fmi2FMUstate,
    snap: Snapshot,
) -> CallResult {
    // SAFETY: `state` is non-NULL and readable/writable (the callers check, module docs).
    let p = unsafe { *state };
    if p.is_null() {
        let b = Box::into_raw(Box::new(snap));
        s.states.insert(b as usize);
        // SAFETY: as above.
        unsafe { *state = b.cast() };
    } else {
        known_state(s, p).map_err(|_| {
            bad(format!(
                "*FMUstate {p:?} is neither NULL nor a live FMU state of this instance"
            ))
        })?;
        // SAFETY: `p` is one of this instance's live states (checked just above).
        unsafe { *(p as *mut Snapshot) = snap };
    }
    Ok(Status::Ok)
}

pub unsafe fn get_fmu_state<M: Model>(
    c: sys::fmi2Component,
    state: *mut sys::fmi2FMUstate,
) -> sys::fmi2Status {
    call::<M>(c, "fmi2GetFMUstate", allowed::FMU_STATE, |_, s| {
        non_null(state, "FMUstate")?;
        let snap = s.snapshot();
        // SAFETY: `state` is non-NULL (checked) and writable (module docs).
        unsafe { store_state(s, state, snap) }
    })
}

pub unsafe fn set_fmu_state<M: Model>(
    c: sys::fmi2Component,
    state: sys::fmi2FMUstate,
) -> sys::fmi2Status {
    call::<M>(c, "fmi2SetFMUstate", allowed::FMU_STATE, |_, s| {
        let snap = known_state(s, state)?.clone();
        s.check_snapshot(&snap)
            .map_err(|e| bad(format!("refused: {e}")))?;
        s.restore(&snap)?;
        Ok(Status::Ok)
    })
}

pub unsafe fn free_fmu_state<M: Model>(
    c: sys::fmi2Component,
    state: *mut sys::fmi2FMUstate,
) -> sys::fmi2Status {
    call::<M>(c, "fmi2FreeFMUstate", allowed::FMU_STATE, |_, s| {
        non_null(state, "FMUstate")?;
        // SAFETY: `state` is non-NULL (checked) and readable/writable (module docs).
        let p = unsafe { *state };
        if p.is_null() {
            return Ok(Status::Ok);
        }
        known_state(s, p)?;
        s.states.remove(&(p as usize));
        // SAFETY: `p` was a live state of this instance (checked), now removed from its set.
        drop(unsafe { Box::from_raw(p as *mut Snapshot) });
        // SAFETY: as for the read above.
        unsafe { *state = ptr::null_mut() };
        Ok(Status::Ok)
    })
}

pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: sys::fmi2Component,
    state: sys::fmi2FMUstate,
    size: *mut usize,
) -> sys::fmi2Status {
    call::<M>(
        c,
        "fmi2SerializedFMUstateSize",
        allowed::FMU_STATE,
        |_, s| {
            non_null(size, "size")?;
            let n = known_state(s, state)?.serialize(&s.guid).len();
            // SAFETY: `size` is non-NULL (checked) and writable (module docs).
            unsafe { *size = n };
            Ok(Status::Ok)
        },
    )
}

pub unsafe fn serialize_fmu_state<M: Model>(
    c: sys::fmi2Component,
    state: sys::fmi2FMUstate,
    bytes: *mut sys::fmi2Byte,
    size: usize,
) -> sys::fmi2Status {
    call::<M>(c, "fmi2SerializeFMUstate", allowed::FMU_STATE, |_, s| {
        let b = known_state(s, state)?.serialize(&s.guid);
        non_null(bytes, "serializedState")?;
        if size != b.len() {
            return Err(bad(format!(
                "size {size}, but the state has {} bytes (see fmi2SerializedFMUstateSize)",
                b.len()
            )));
        }
        // SAFETY: `bytes` is non-NULL (checked) and holds `size` = b.len() bytes (module docs).
        unsafe { ptr::copy_nonoverlapping(b.as_ptr(), bytes.cast(), b.len()) };
        Ok(Status::Ok)
    })
}

pub unsafe fn deserialize_fmu_state<M: Model>(
    c: sys::fmi2Component,
    bytes: *const sys::fmi2Byte,
    size: usize,
    state: *mut sys::fmi2FMUstate,
) -> sys::fmi2Status {
    call::<M>(c, "fmi2DeSerializeFMUstate", allowed::FMU_STATE, |_, s| {
        non_null(state, "FMUstate")?;
        if size == 0 {
            return Err(bad("size is 0"));
        }
        non_null(bytes, "serializedState")?;
        // SAFETY: `bytes` is non-NULL (checked) and holds `size` bytes (module docs).
        let data = unsafe { std::slice::from_raw_parts(bytes.cast::<u8>(), size) };
        let snap = Snapshot::deserialize(data, &s.guid, s.counts())
            .map_err(|e| bad(format!("rejected: {e}")))?;
        s.check_snapshot(&snap)
            .map_err(|e| bad(format!("rejected: {e}")))?;
        if snap.mode.bit() & allowed::FMU_STATE == 0 {
            return Err(bad(format!(
                "rejected: the state is in state {:?}",
                snap.mode
            )));
        }
        // SAFETY: `state` is non-NULL (checked) and writable (module docs).
        unsafe { store_state(s, state, snap) }
    })
}
