//! The contract between a model and the layer: [`Model`], [`StepOutcome`], [`ModelError`].

use crate::values::Values;
use model_description::ScalarVariable;
use std::path::Path;

/// Errors a model reports; shown to the host through its logger, with fmi2Error.
pub type ModelError = Box<dyn std::error::Error + Send + Sync>;

/// How a communication step ended when it did not fail with an error.
#[derive(Clone, Debug, PartialEq)]
pub enum StepOutcome {
    /// The step reached `t + h`.
    Ok,
    /// The step reached `t + h`; the message is logged and fmi2DoStep returns fmi2Warning.
    Warning(String),
    /// The step could not be completed: fmi2DoStep returns fmi2Discard, the instance is in
    /// StepFailed with fmi2LastSuccessfulTime = `t`; `terminate` is reported as fmi2Terminated
    /// (true: the model cannot go on at all; false: the master may retry from a saved state).
    Discard { reason: String, terminate: bool },
}

/// A co-simulation model behind the layer. One value per FMU instance; calls are serialised by
/// the layer, so methods take `&mut self` and need no locking (but `Send`: hosts may move
/// instances between threads).
///
/// Call order: `instantiate`, then lazily (when a value is read and inputs or parameters
/// changed since the last computation, at fmi2ExitInitializationMode, after each step):
/// `parameters_changed` (if a parameter was set), `initialize` (only in Initialization Mode),
/// `calculate_values`. `do_step` advances. Any `Err` puts the instance into the Error state;
/// a panic makes it Fatal.
pub trait Model: Sized + Send + 'static {
    /// Builds the model; `resources` is the FMU's resources folder (None when the host passed a
    /// NULL or empty location). Errors make fmi2Instantiate return NULL with the message logged.
    fn instantiate(resources: Option<&Path>) -> Result<Self, ModelError>;

    /// The variable table (same as rendered into modelDescription.xml); read once at
    /// fmi2Instantiate. Start values in it are the values after instantiate and fmi2Reset.
    fn variables(&self) -> &[ScalarVariable];

    /// The GUID the host must pass to fmi2Instantiate (see `model_description::model_guid`).
    fn guid(&self) -> &str;

    /// A parameter was set (and at the first computation after instantiate/reset/state restore):
    /// precompute what depends on parameters, reject inconsistent ones.
    fn parameters_changed(&mut self, values: &mut Values) -> Result<(), ModelError> {
        let _ = values;
        Ok(())
    }

    /// Initialization Mode only: set the initial states from parameters and start values. Runs
    /// before every `calculate_values` in that mode, so it must only depend on `values`.
    fn initialize(&mut self, time: f64, values: &mut Values) -> Result<(), ModelError> {
        let _ = (time, values);
        Ok(())
    }

    /// Outputs (and calculated parameters) from the current state, parameters and inputs.
    fn calculate_values(&mut self, time: f64, values: &mut Values) -> Result<(), ModelError>;

    /// Advances the state from `t` to `t + h` (the layer has checked `h > 0`, `t` = the
    /// instance's time); read inputs from `values`, write states there. Fixed internal steps
    /// belong to the model (both FMUs use `ts_model::runtime::substeps`).
    fn do_step(&mut self, values: &mut Values, t: f64, h: f64) -> Result<StepOutcome, ModelError>;

    /// State kept outside `values` (appended to `out`) for FMU states and fmi2Reset. Models that
    /// keep all their state in `values` need not implement this.
    fn save_state(&self, out: &mut Vec<u8>) {
        let _ = out;
    }

    /// Restores what `save_state` wrote; bytes come from this model's `save_state` (checked by
    /// checksum and GUID) but may be of an older instance.
    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        if bytes.is_empty() {
            Ok(())
        } else {
            Err(format!(
                "{} bytes of model state, but this model keeps none",
                bytes.len()
            )
            .into())
        }
    }
}
