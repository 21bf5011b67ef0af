//! Numerical faults on the plant FMU: huge inputs, extreme tunable parameters, random input
//! sequences. A step is fmi2OK with finite outputs, or fmi2Discard/fmi2Error with a message and
//! fmi2LastSuccessfulTime where it stopped; never NaN outputs with fmi2OK.
#![cfg(not(target_vendor = "apple"))]

#[path = "../../fmu-controller/tests/reliability_common/mod.rs"]
#[macro_use]
mod reliability_common;

use reliability_common::checks::*;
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
fn huge_inputs_are_stepped_or_discarded_never_nan() {
    let tally = huge_inputs(&target());
    eprintln!("plant huge inputs: {tally:?}");
    assert!(tally.discard > 0 && tally.ok > 0, "{tally:?}");
}

#[test]
fn extreme_tunable_parameters_never_give_nan_as_ok() {
    let tally = extreme_parameters(&target());
    eprintln!("plant extreme parameters: {tally:?}");
}

#[test]
fn random_input_sequences_never_give_nan_as_ok() {
    let (steps, discards) = random_inputs(&target(), 0x7a11_5eed, 3000);
    eprintln!("plant random inputs: {steps} steps, {discards} discarded and restored");
    assert!(discards > 0, "no input was large enough to fail a step");
}
