//! Advancing time (FMI 2.0 section 4.2.2).

use crate::guard::{bad, call, model_failed};
use crate::mode::{allowed, Mode};
use crate::status::Status;
use crate::{sys, Model, StepOutcome};

/// Relative tolerance (to max(1, |t|)) of the communication point and the stop time against the
/// FMU's time: what a master's own accumulation of t + h may round away.
const TIME_TOL: f64 = 1e-9;

pub unsafe fn do_step<M: Model>(
    c: sys::fmi2Component,
    t: f64,
    h: f64,
    _no_set_prior: sys::fmi2Boolean,
) -> sys::fmi2Status {
    call::<M>(c, "fmi2DoStep", allowed::DO_STEP, |host, s| {
        if !(h > 0.0 && h.is_finite()) {
            return Err(bad(format!(
                "communicationStepSize {h} must be finite and > 0"
            )));
        }
        // The master's time must be ours up to rounding of its own accumulation (a NaN time
        // on either side compares false, so it is a mismatch).
        let tol = TIME_TOL * s.clock.time.abs().max(1.0);
        let on_time = (t - s.clock.time).abs() <= tol;
        if !t.is_finite() || !on_time {
            return Err(bad(format!(
                "currentCommunicationPoint {t} is not the FMU's time {}",
                s.clock.time
            )));
        }
        if !(t + h).is_finite() {
            return Err(bad(format!(
                "the step from {t:e} by {h:e} ends at {:e}, not a finite time",
                t + h
            )));
        }
        if let Some(stop) = s.clock.stop_time {
            if t + h > stop + TIME_TOL * stop.abs().max(1.0) {
                return Err(bad(format!(
                    "the step to {} passes the stop time {stop}",
                    t + h
                )));
            }
        }
        s.update_parameters()?;
        match s.model.do_step(&mut s.values, t, h).map_err(model_failed)? {
            StepOutcome::Discard { reason, terminate } => {
                s.mode = Mode::StepFailed;
                s.clock.terminated = terminate;
                s.clock.last_successful_time = t;
                host.log(
                    Status::Discard,
                    &format!("fmi2DoStep: step from {t} by {h} discarded: {reason}"),
                );
                Ok(Status::Discard)
            }
            outcome => {
                // t + h as the master gave them: no drift between FMU and master time.
                s.clock.time = t + h;
                s.clock.last_successful_time = s.clock.time;
                s.model
                    .calculate_values(s.clock.time, &mut s.values)
                    .map_err(model_failed)?;
                s.clock.dirty = false;
                if let StepOutcome::Warning(w) = outcome {
                    host.log(Status::Warning, &format!("fmi2DoStep: {w}"));
                    return Ok(Status::Warning);
                }
                Ok(Status::Ok)
            }
        }
    })
}

pub unsafe fn cancel_step<M: Model>(c: sys::fmi2Component) -> sys::fmi2Status {
    // Allowed only in StepInProgress, which this synchronous FMU never enters.
    call::<M>(c, "fmi2CancelStep", allowed::CANCEL_STEP, |_, _| {
        Err(bad("no step is in progress"))
    })
}
