//! The plant FMU binary: the 34 FMI 2.0 co-simulation functions over [`plant_model::PlantFmu`]
//! (the rlib is linked by the in-process tests).
#![forbid(unsafe_code)] // only fmi2 may be unsafe (ARCHITECTURE.md)

fmi2_export::export_fmi2!(plant_model::PlantFmu);
