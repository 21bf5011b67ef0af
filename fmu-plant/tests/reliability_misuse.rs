//! The misuse matrix of tests/reliability/MISUSE.md on the plant FMU, in-process.
#![cfg(not(target_vendor = "apple"))]

#[path = "../../fmu-controller/tests/reliability_common/mod.rs"]
#[macro_use]
mod reliability_common;

use reliability_common::matrix::run_all;
use reliability_common::Target;

fn target() -> Target {
    let d = plant_model::PlantData::paper_default()
        .description()
        .unwrap();
    Target::new(
        fmi_api!(tsfmu_plant),
        "tsfmu_plant",
        d.info.guid,
        &d.variables,
    )
}

#[test]
fn every_misuse_returns_the_documented_status_and_logs_why() {
    let (ran, skipped) = run_all(&target());
    eprintln!("plant: {ran} misuse cases passed; skipped: {skipped:#?}");
    assert!(ran > 280, "only {ran} cases ran");
}
