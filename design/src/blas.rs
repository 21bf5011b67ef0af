//! BLAS threads: clarabel's PSD cones call LAPACK/BLAS on matrices of side <= 3 n_x, far too
//! small for threads. The pthread OpenBLAS spins (sched_yield) between calls, which on a loaded
//! 2-core machine doubled the design's wall time (BENCHMARKS.md, "BLAS threads"), so the design
//! runs OpenBLAS single-threaded.

use std::sync::Once;

extern "C" {
    /// OpenBLAS's own setter (cblas.h); takes effect for every later BLAS call of the process.
    fn openblas_set_num_threads(n: std::os::raw::c_int);
}

static ONCE: Once = Once::new();

/// One BLAS thread, set once per process before the first solve.
pub(crate) fn single_thread() {
    ONCE.call_once(|| {
        // SAFETY: a plain C setter with an int argument, no pointers; OpenBLAS documents it as
        // callable at any time (it waits for running BLAS calls).
        #[allow(unsafe_code)]
        unsafe {
            openblas_set_num_threads(1)
        }
    });
}
