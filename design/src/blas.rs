//! BLAS threads: the design runs OpenBLAS single-threaded (clarabel's PSD cones are far too
//! small for threads; why and the measurement: the `blas-threads` crate, which holds the one
//! C call so that this crate forbids unsafe code).

pub(crate) use blas_threads::single_thread;
