//! The per-step functions run inside fmi2DoStep: they must not touch the heap.

mod runtime_common;
use runtime_common::*;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use ts_model::runtime::{Injection, ObserverController, Plant};

struct Counting;

thread_local! {
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        COUNT.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        COUNT.with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

/// Allocations made by `f` on this thread (the test harness runs other tests on other threads).
fn allocations(f: impl FnOnce()) -> usize {
    let before = COUNT.with(Cell::get);
    f();
    COUNT.with(Cell::get) - before
}

#[test]
fn steps_control_and_prepare_do_not_allocate() {
    let model = paper();
    let mut plant = Plant::new(&model).unwrap();
    let mut oc = ObserverController::new(&model, &published(&model)).unwrap();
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
    assert!(norm(&x) < 1.0, "the loop ran: x = {x:?}");
    assert_eq!(n, 0, "heap allocations in the step functions");
    // The counter works.
    assert!(allocations(|| drop(std::hint::black_box(vec![1u8; 16]))) >= 1);
}
