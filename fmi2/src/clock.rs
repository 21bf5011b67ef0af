//! The time and flags of one instance, shared by the instance and the FMU states it saves.

/// Where an instance is in its experiment, besides its mode and values: what fmi2SetupExperiment,
/// fmi2DoStep and the lazy evaluation change, and what an FMU state saves with the values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Clock {
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub tolerance: Option<f64>,
    pub last_successful_time: f64,
    /// Inputs or parameters changed since outputs were last calculated.
    pub dirty: bool,
    /// fmi2Terminated as fmi2GetBooleanStatus reports it.
    pub terminated: bool,
}

impl Clock {
    /// After fmi2Instantiate and fmi2Reset: no experiment, nothing calculated yet.
    pub const START: Clock = Clock {
        time: 0.0,
        start_time: 0.0,
        stop_time: None,
        tolerance: None,
        last_successful_time: 0.0,
        dirty: true,
        terminated: false,
    };
}
