//! No heap allocation in the per-step FMI calls of the controller FMU: fmi2SetReal (y and a
//! tunable parameter), fmi2GetReal (outputs, recomputed after the new y), fmi2SetInteger
//! (injection) and fmi2DoStep, called through the exported C functions of the rlib, counted by
//! a global allocator (issue #6: "no allocation inside doStep").
#![cfg(in_process_host)] // Linux on x86_64, aarch64 (fmi2/build-support)

const API: Api = fmi_api!(tsfmu_controller);

use controller_model::{ControllerData, Layout};
use fmi2_testkit::alloc::{allocations, Counting};
use fmi2_testkit::*;
use ts_model::runtime::Injection;
use tsfmu_controller::*;

#[global_allocator]
static ALLOC: Counting = Counting;

#[test]
fn stepping_the_controller_fmu_does_not_allocate() {
    let d = ControllerData::paper_default();
    let guid = d.description().unwrap().info.guid;
    let l = Layout::of(&d.model);
    let f = Inst::new(&API, &guid, None);
    f.init();
    let c = f.c;
    let outputs: Vec<u32> = (l.u..l.u + l.nu as u32)
        .chain(l.x_hat..l.x_hat + l.nx as u32)
        .chain(l.e_y..l.e_y + l.ny as u32)
        .collect();
    let mut out = vec![0.0; outputs.len()];
    let (h, mut t) = (1e-3, 0.0f64);
    let mut status = Vec::with_capacity(8 * 3 * 1000);
    let n = allocations(|| {
        for inj in Injection::ALL {
            // SAFETY: c is a live, initialised instance; every pointer/length pair is valid.
            unsafe {
                status.push(fmi2SetInteger(c, &l.injection, 1, &inj.code()));
                status.push(fmi2SetReal(c, &l.alpha, 1, &(16.0 + inj.code() as f64)));
            }
            for _ in 0..1000 {
                let y = 0.5 * (3.0 * t).cos() + 0.1 * (17.0 * t).sin();
                unsafe {
                    status.push(fmi2SetReal(c, &l.y, 1, &y));
                    status.push(fmi2GetReal(
                        c,
                        outputs.as_ptr(),
                        outputs.len(),
                        out.as_mut_ptr(),
                    ));
                    status.push(fmi2DoStep(c, t, h, 1));
                }
                t += h;
            }
        }
    });
    assert!(status.iter().all(|s| *s == OK), "{:?}", f.messages());
    // The steps did something: the estimate moved away from x_hat0 = 0.
    assert!(
        out[l.nu..l.nu + l.nx].iter().any(|x| x.abs() > 1e-3),
        "{out:?}"
    );
    assert_eq!(n, 0, "heap allocations in the per-step FMI calls");
    // The counter counts (a refused call formats its message on the heap).
    assert!(
        allocations(|| unsafe {
            fmi2DoStep(c, t, -1.0, 1);
        }) > 0
    );
}
