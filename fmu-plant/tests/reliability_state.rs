//! FMU state of the plant FMU: get/set and serialize/deserialize round trips continue bit for
//! bit; truncated, bit-flipped and edited bytes give fmi2Error (or a usable state), never a crash.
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
fn state_round_trips_continue_bit_for_bit() {
    let n = state_round_trips(&target());
    eprintln!("plant: {n} state round trips bit-identical");
}

#[test]
fn damaged_state_bytes_are_rejected_without_effect() {
    let (rejected, accepted) = damaged_state_bytes(&target(), 3000);
    eprintln!("plant: damaged state bytes: {rejected} rejected, {accepted} edits accepted");
    assert!(rejected > 1000);
}
