//! The runtime's tests, one binary: the observer (31)/(19) and controller (34), the plant (1),
//! the memberships, the closed loop and its scipy reference. One binary so that every fixture of
//! `common` has a user (no `allow(dead_code)`); `runtime_alloc.rs` stays its own binary for its
//! counting allocator.

mod closed_loop;
mod closed_loop_reference;
mod common;
mod memberships;
mod observer;
mod plant;
