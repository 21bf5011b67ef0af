//! Benchmarks of tsfmu against its peers, measured side by side (see BENCHMARKS.md):
//! - [`cref`]: the hand-written C reference of the controller step (bench/c, cc -O2);
//! - [`fmu_replay`]: the replay through a controller or plant FMU, loaded by `tsfmu::cosim`
//!   (the real FMI C API);
//! - [`replay`]: the Fig. 1 closed loop, recorded once and replayed through every peer so all
//!   of them do the same work (same y sequence, same branches of the injection);
//! - [`timing`]: interleaved rounds and their summaries.
//!
//! Random models come from `ts_model::synthetic` (feature `synthetic`).

pub mod cref;
pub mod fmu_replay;
pub mod replay;
pub mod timing;
