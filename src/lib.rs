//! tsfmu: design a sliding-mode-observer-based fuzzy controller for a TS model and export it as
//! FMI 2.0 co-simulation FMUs.
//!
//! The crate is a library with a thin binary (`src/main.rs`, clap dispatch only):
//! - [`commands`]: one module per CLI command (`design`, `export`, `simulate`, `fig1`);
//! - [`package`]: what goes into a file: the .fmu archive and its documentation, the SSP, the
//!   FMU kinds and their embedded binaries, prebuilt binaries of other platforms, and writing a
//!   set of output files atomically;
//! - [`cosim`]: the built-in co-simulation master, its FMU slaves (through the `fmi` crate), the
//!   recorded trajectory, CSV and PNG output;
//! - [`interrupt`]: Ctrl-C / SIGTERM stop a command cleanly (no temporary file left);
//! - [`sweep`]: many co-simulations over varied quantities (spec, plan, worker threads, table,
//!   summary, plots), used by `tsfmu sweep`.

#![forbid(unsafe_code)]

pub mod commands;
pub mod cosim;
pub mod interrupt;
pub mod package;
pub mod sweep;

/// Read a model file, or the embedded paper example when none is given.
pub fn load_model(path: Option<&std::path::PathBuf>) -> anyhow::Result<ts_model::TsModel> {
    match path {
        None => Ok(ts_model::TsModel::paper()),
        Some(p) => {
            // Regular files only, non-blocking, capped: a FIFO must not make tsfmu wait.
            let text = ts_model::regular_file::read_regular_to_string(
                p,
                ts_model::regular_file::MAX_FILE_BYTES,
            )
            .map_err(|e| anyhow::anyhow!("cannot read model file {}: {e}", p.display()))?;
            Ok(ts_model::file::parse_model(
                &text,
                &p.display().to_string(),
            )?)
        }
    }
}
