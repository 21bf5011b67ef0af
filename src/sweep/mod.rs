//! Sweeps: many closed-loop co-simulations of one pair of FMUs over varied parameters and start
//! values, on all cores, with the built-in master (`cosim::master::run`, the same call sequence
//! as `tsfmu simulate`). The command is [`crate::commands::sweep`]; docs/sweeps.md describes the
//! spec, the plan, the table and the Dask path.

pub mod export;
pub mod metrics;
pub mod plan;
pub mod plot;
pub mod rng;
pub mod run;
pub mod slave;
pub mod spec;
pub mod summary;
pub mod table;

pub use spec::SpecError;
