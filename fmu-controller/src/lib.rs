//! The controller FMU binary: the 34 FMI 2.0 co-simulation functions over
//! [`controller_model::ControllerFmu`] (the rlib is linked by the in-process tests).
#![forbid(unsafe_code)] // only fmi2 may be unsafe (ARCHITECTURE.md)

fmi2_export::export_fmi2!(controller_model::ControllerFmu);
