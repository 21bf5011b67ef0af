//! 64 instances of the controller FMU stepped in parallel threads, one after the other and
//! round-robin in one thread: bit-identical results (no state shared between instances).
#![cfg(not(target_vendor = "apple"))]

#[path = "reliability_common/mod.rs"]
#[macro_use]
mod reliability_common;

use reliability_common::checks::*;
use reliability_common::Target;

fn target() -> Target {
    let d = controller_model::ControllerData::paper_default()
        .description()
        .unwrap();
    Target::new(
        fmi_api!(tsfmu_controller),
        "tsfmu_controller",
        d.info.guid,
        &d.variables,
    )
}

#[test]
fn sixty_four_parallel_instances_equal_sequential_bit_for_bit() {
    let n = parallel_equals_sequential(&target(), 64, 200);
    eprintln!("controller: 64 instances x 200 steps, {n} values bit-identical");
}
