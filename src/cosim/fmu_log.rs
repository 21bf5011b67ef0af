//! Keeps the last messages an FMU logged, so that an error status can be reported with the FMU's
//! own explanation. The fmi crate forwards the FMU's logger callback to the `log` facade with
//! module path "logger" and the instance name as target; nothing else is kept.

use std::collections::{HashMap, VecDeque};
use std::sync::Mutex;

const KEEP: usize = 4;

struct Capture {
    by_instance: Mutex<HashMap<String, VecDeque<String>>>,
}

static CAPTURE: std::sync::LazyLock<Capture> = std::sync::LazyLock::new(|| Capture {
    by_instance: Mutex::new(HashMap::new()),
});

impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }

    fn log(&self, record: &log::Record) {
        if record.module_path() != Some("logger") {
            return;
        }
        let mut map = self.by_instance.lock().unwrap_or_else(|e| e.into_inner());
        let q = map.entry(record.target().to_string()).or_default();
        if q.len() == KEEP {
            q.pop_front();
        }
        q.push_back(format!("{}: {}", record.level(), record.args()));
    }

    fn flush(&self) {}
}

/// Installs the capture as the `log` logger, unless the program already installed one.
pub fn install() {
    if log::set_logger(&*CAPTURE).is_ok() {
        log::set_max_level(log::LevelFilter::Trace);
    }
}

/// The messages logged by `instance` since the last call, oldest first.
pub fn take(instance: &str) -> Vec<String> {
    let mut map = CAPTURE
        .by_instance
        .lock()
        .unwrap_or_else(|e| e.into_inner());
    map.remove(instance).map(Vec::from).unwrap_or_default()
}
