//! `tsfmu export` end to end, one test binary: [`package`] checks the archives it writes,
//! [`fmu`] loads and runs them through the `fmi` importer; [`common`] holds their shared helpers.

mod common;
mod fmu;
mod package;
