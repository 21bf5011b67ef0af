//! A progress bar on stderr for long runs: it appears only once a run has taken longer than
//! [`SHOW_AFTER`], and never when stderr is not a terminal.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::time::{Duration, Instant};

pub const SHOW_AFTER: Duration = Duration::from_millis(800);

pub struct Progress {
    enabled: bool,
    steps: usize,
    started: Instant,
    bar: Option<ProgressBar>,
    /// Look at the clock / redraw every this many steps: once per step would cost more than a
    /// step of the small FMUs.
    every: usize,
}

impl Progress {
    pub fn new(wanted: bool, steps: usize) -> Self {
        Progress {
            enabled: wanted && std::io::stderr().is_terminal(),
            steps,
            started: Instant::now(),
            bar: None,
            every: (steps / 1000).max(1),
        }
    }

    pub fn tick(&mut self, done: usize) {
        // `enabled` first: no division on every step of a quiet run.
        #[allow(clippy::manual_is_multiple_of)] // is_multiple_of needs Rust 1.87 > MSRV 1.80
        let due = self.enabled && done % self.every == 0;
        if !due {
            return;
        }
        if self.bar.is_none() && self.started.elapsed() >= SHOW_AFTER {
            let bar = ProgressBar::with_draw_target(
                Some(self.steps as u64),
                ProgressDrawTarget::stderr(),
            );
            let style = ProgressStyle::with_template(
                "co-simulation {bar:40} {pos}/{len} steps, {elapsed} elapsed, eta {eta}",
            )
            .expect("valid progress template");
            bar.set_style(style);
            self.bar = Some(bar);
        }
        if let Some(bar) = &self.bar {
            bar.set_position(done as u64);
        }
    }
}

/// Also on an early return with an error: the bar never stays on the terminal.
impl Drop for Progress {
    fn drop(&mut self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
