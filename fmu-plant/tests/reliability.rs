//! The reliability suite of fmi2-testkit on the plant FMU: the misuse matrix of
//! tests/reliability/MISUSE.md, numerical faults, FMU state round trips and damaged bytes, 64
//! parallel instances.
#![cfg(not(target_vendor = "apple"))]

fmi2_testkit::reliability_suite!(
    tsfmu_plant,
    plant_model::PlantData::paper_default(),
    min_cases = 280
);
