//! The per-step functions run inside fmi2DoStep: they must not touch the heap.

use fmi2_testkit::alloc::{allocations, Counting};
use ts_model::runtime::closed_loop::published_gains;
use ts_model::runtime::{Injection, ObserverController, PlantIntegrator};
use ts_model::TsModel;

#[global_allocator]
static ALLOC: Counting = Counting;

#[test]
fn steps_control_and_prepare_do_not_allocate() {
    let model = TsModel::paper();
    let mut plant = PlantIntegrator::new(&model).unwrap();
    let mut oc = ObserverController::new(&model, &published_gains(&model).unwrap()).unwrap();
    let (mut x, mut x_hat, mut y, mut u) = ([1.0, 0.5], [0.0, 0.0], [0.0], [0.0]);
    let n = allocations(|| {
        for injection in Injection::ALL {
            oc.params.injection = injection;
            oc.params.alpha = 16.0 + injection.code() as f64;
            oc.prepare().unwrap();
            plant.set_parameter_index(0, 0.5).unwrap();
            for _ in 0..300 {
                plant.output(&x, &mut y).unwrap();
                oc.control(&y, &x_hat, &mut u).unwrap();
                plant.step(&mut x, &u, 1e-3).unwrap();
                oc.step(&mut x_hat, &y, &u, 1e-3).unwrap();
            }
            // Error paths too.
            assert!(oc.step(&mut x_hat, &[f64::NAN], &u, 1e-3).is_err());
            assert!(plant.step(&mut x, &[f64::NAN], 1e-3).is_err());
            assert!(oc.control(&y, &[f64::NAN, 0.0], &mut u).is_err());
        }
    });
    assert!(x[0].hypot(x[1]) < 1.0, "the loop ran: x = {x:?}");
    assert_eq!(n, 0, "heap allocations in the step functions");
    // The counter works.
    assert!(allocations(|| drop(std::hint::black_box(vec![1u8; 16]))) >= 1);
}
