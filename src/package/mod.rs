//! What goes into the files tsfmu writes: the .fmu archive ([`fmu`], [`zip`]), the SSP
//! ([`ssp`]), the FMU kinds and their embedded binaries ([`registry`]), prebuilt binaries of
//! other platforms ([`binaries`]), and output files written as a set ([`atomic`]).

pub mod atomic;
pub mod binaries;
pub mod fmu;
pub mod registry;
pub mod ssp;
pub mod zip;
