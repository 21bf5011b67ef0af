//! Errors of the design.

/// Why a design could not be made (or was made but must not be used).
#[derive(Debug, thiserror::Error)]
pub enum DesignError {
    /// The model's matrices do not fit the method (sizes, ranks).
    #[error("model: {0}")]
    Input(String),
    /// No transformation T of (10) exists.
    #[error("no transformation T of (10): {0}")]
    NoTransform(String),
    /// A plant/premise/membership expression could not be evaluated for the bounds.
    #[error("bounds a posteriori: {0}")]
    Bounds(String),
    /// The controller LMIs (55)-(58) have no solution (or the solver could not find one).
    #[error("controller LMIs (55)-(58) at lambda = {lambda}: {reason}")]
    ControllerInfeasible {
        /// lambda of (55)-(58).
        lambda: f64,
        /// The solver's status and the notes that explain it.
        reason: String,
    },
    /// The SDP would need more memory than the limit (estimated before it is built).
    #[error("design too large: {0}")]
    TooLarge(String),
    /// The options ask for something the model does not have.
    #[error("options: {0}")]
    Options(String),
    /// The design was computed but some condition or re-check failed (see the report).
    #[error("design not certified:\n{0}")]
    NotCertified(String),
}
