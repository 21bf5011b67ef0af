//! One BLAS thread for the design (ts-design), the one C call it needs.
//!
//! clarabel's PSD cones call LAPACK/BLAS on matrices of side <= 3 n_x, far too small for
//! threads. The pthread OpenBLAS spins (sched_yield) between calls, which on a loaded 2-core
//! machine doubled the design's wall time (BENCHMARKS.md, "BLAS threads"), so the design runs
//! OpenBLAS single-threaded. The setter is a C function, so it lives here and ts-design keeps
//! `#![forbid(unsafe_code)]`. The environment variable OPENBLAS_NUM_THREADS is no alternative:
//! OpenBLAS reads it once, when the library is loaded, before `main`.

#![warn(missing_docs)]
#![deny(unsafe_op_in_unsafe_fn)]

// Links OpenBLAS, which defines the setter.
extern crate openblas_src;

use std::sync::Once;

extern "C" {
    /// OpenBLAS's own setter (cblas.h); takes effect for every later BLAS call of the process.
    fn openblas_set_num_threads(n: std::os::raw::c_int);
}

static ONCE: Once = Once::new();

/// One BLAS thread, set once per process; call it before the first BLAS call.
pub fn single_thread() {
    ONCE.call_once(|| {
        // SAFETY: a plain C setter with an int argument, no pointers; OpenBLAS documents it as
        // callable at any time (it waits for running BLAS calls).
        unsafe { openblas_set_num_threads(1) }
    });
}
