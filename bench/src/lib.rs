//! Benchmarks of tsfmu against its peers, measured side by side (see BENCHMARKS.md):
//! - [`cref`]: the hand-written C reference of the controller step (bench/c, cc -O2);
//! - [`fmu_replay`]: the replay through a controller or plant FMU, loaded by `tsfmu::cosim`
//!   (the real FMI C API);
//! - [`replay`]: the Fig. 1 closed loop, recorded once and replayed through every peer so all
//!   of them do the same work (same y sequence, same branches of the injection);
//! - [`synth`]: random TS models with n_y >= 1 outputs for the scaling runs;
//! - [`timing`]: interleaved rounds and their summaries.

pub mod cref;
pub mod fmu_replay;
pub mod replay;
pub mod synth;
pub mod timing;
