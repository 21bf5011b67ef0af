//! The FMU kinds tsfmu exports and their linux64 binaries, built and embedded by build.rs.

/// The controller FMU's binary (`tsfmu_controller`).
pub const CONTROLLER: &[u8] = include_bytes!(env!("TSFMU_CONTROLLER_SO"));
/// The plant FMU's binary (`tsfmu_plant`).
pub const PLANT: &[u8] = include_bytes!(env!("TSFMU_PLANT_SO"));
