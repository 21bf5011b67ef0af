//! Runtime of the paper's loop: observer (31) with injection (19), controller (34), plant (1).
//!
//! Everything called per communication step ([`ObserverController::control`],
//! [`ObserverController::step`], [`PlantIntegrator::step`]) works on preallocated buffers: no heap
//! allocation, no panic on numeric input (non-finite values are reported as [`StepError`] and
//! leave the caller's state untouched). Matrices are plain row-major `f64` slices.

pub mod closed_loop;
mod linalg;
pub mod observer;
pub mod plant;
mod validity;

pub use observer::{Injection, ObserverController, ObserverParams, ParamError};
pub use plant::{PlantError, PlantIntegrator};

pub use validity::Validity;

/// Why a step (or a control evaluation) was refused; the caller's state is left unchanged.
#[allow(missing_docs)] // The variants' fields are named by their messages.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum StepError {
    #[error("{quantity}[{index}] is not finite ({value})")]
    NonFinite {
        quantity: &'static str,
        index: usize,
        value: f64,
    },
    #[error("{quantity} has length {got}, expected {expected}")]
    Size {
        quantity: &'static str,
        expected: usize,
        got: usize,
    },
    #[error("communication step h = {0} must be finite and >= 0")]
    BadStep(f64),
    #[error(
        "communication step h = {h} needs {needed:e} sub-steps of dt = {dt} (at most {limit:e} \
         per step): use shorter communication steps or a larger dt"
    )]
    TooManySubsteps {
        h: f64,
        dt: f64,
        needed: f64,
        limit: f64,
    },
    #[error("{quantity} reached norm {norm:e} during the step (limit {limit:e}): diverging")]
    Diverged {
        quantity: &'static str,
        norm: f64,
        limit: f64,
    },
}

impl StepError {
    /// Whether the same step from the same state could still succeed when shortened (too many
    /// sub-steps for one communication step). A non-finite or diverging state cannot be
    /// continued with the inputs held: FMUs report such a step as unrecoverable
    /// (fmi2Terminated = true), the master can still restore an earlier FMU state.
    pub fn shorter_step_may_succeed(&self) -> bool {
        matches!(
            self,
            StepError::TooManySubsteps { .. } | StepError::BadStep(_)
        )
    }
}

/// Index and value of the first non-finite entry of `v`: the content of both NonFinite errors
/// (a step's [`StepError`], a parameter set's [`observer::ParamError`]).
pub(crate) fn first_non_finite(v: &[f64]) -> Option<(usize, f64)> {
    v.iter().position(|x| !x.is_finite()).map(|i| (i, v[i]))
}

/// First non-finite entry of `v`, as an error naming `quantity`.
pub(crate) fn check_finite(quantity: &'static str, v: &[f64]) -> Result<(), StepError> {
    match first_non_finite(v) {
        Some((index, value)) => Err(StepError::NonFinite {
            quantity,
            index,
            value,
        }),
        None => Ok(()),
    }
}

pub(crate) fn check_len(
    quantity: &'static str,
    v: &[f64],
    expected: usize,
) -> Result<(), StepError> {
    if v.len() == expected {
        Ok(())
    } else {
        Err(StepError::Size {
            quantity,
            expected,
            got: v.len(),
        })
    }
}

/// Most internal sub-steps one step call may take (about 0.1-1 s of work): a longer step is
/// refused instead of blocking the caller (an FMU host) for minutes or hours.
pub const MAX_SUBSTEPS: f64 = 1e6;

/// Slack, in sub-steps, that keeps h = 10 dt from becoming 11 sub-steps through rounding.
const SUBSTEP_SLACK: f64 = 1e-9;

/// The one sub-step rule of the runtime: the number of equal sub-steps (h/n each) of at most
/// `dt` that cover `h`, or [`StepError::TooManySubsteps`] beyond [`MAX_SUBSTEPS`].
pub(crate) fn substep_count(h: f64, dt: f64) -> Result<usize, StepError> {
    let needed = (h / dt - SUBSTEP_SLACK).ceil();
    if needed > MAX_SUBSTEPS {
        return Err(StepError::TooManySubsteps {
            h,
            dt,
            needed,
            limit: MAX_SUBSTEPS,
        });
    }
    Ok(substeps(h, dt))
}

/// Number of sub-steps of at most `dt` that cover `h` exactly (h/n each), by the rule of
/// [`substep_count`] without its cap. Public so that analyses of the sampled loop (ts-design's
/// `sampled`) use exactly the runtime's sub-steps.
pub fn substeps(h: f64, dt: f64) -> usize {
    let n = (h / dt - SUBSTEP_SLACK).ceil();
    if n < 1.0 {
        1
    } else {
        // Callers validated h and dt; the cap only guards absurd ratios from looping forever.
        n.min(1e9) as usize
    }
}
