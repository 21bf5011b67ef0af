//! Ctrl-C (SIGINT), SIGTERM and SIGHUP: the first one asks the running command to stop; it
//! stops at the next check (every communication step of a co-simulation, before output files
//! are renamed into place) and returns an error, so that every temporary file and every
//! unpacked FMU folder is removed on the way out (they are removed when dropped). A second
//! signal exits at once.

use anyhow::{bail, Result};
use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// Exit status after an interruption (128 + SIGINT, as shells report it).
pub const EXIT_STATUS: u8 = 130;

/// Installs the handler (once per process; later calls do nothing).
pub fn install() -> Result<()> {
    static INSTALLED: std::sync::OnceLock<Result<(), String>> = std::sync::OnceLock::new();
    INSTALLED
        .get_or_init(|| {
            ctrlc::set_handler(|| {
                if REQUESTED.swap(true, Ordering::SeqCst) {
                    std::process::exit(i32::from(EXIT_STATUS));
                }
            })
            .map_err(|e| format!("cannot install the Ctrl-C / SIGTERM handler: {e}"))
        })
        .clone()
        .map_err(anyhow::Error::msg)
}

/// True once a signal asked the command to stop.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}

/// An error if a signal asked the command to stop; `doing` says what stops.
pub fn check(doing: &str) -> Result<()> {
    if requested() {
        bail!("interrupted (Ctrl-C or SIGTERM) {doing}; nothing was written");
    }
    Ok(())
}
