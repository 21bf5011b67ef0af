//! A progress bar on stderr for long runs; absent when stderr is not a terminal or the run is short.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;

/// Runs with fewer communication steps finish in well under a second: no bar.
const MIN_STEPS: usize = 20_000;

pub struct Progress {
    bar: Option<ProgressBar>,
    every: usize,
}

impl Progress {
    pub fn new(wanted: bool, steps: usize) -> Self {
        let show = wanted && steps >= MIN_STEPS && std::io::stderr().is_terminal();
        let bar = show.then(|| {
            let bar =
                ProgressBar::with_draw_target(Some(steps as u64), ProgressDrawTarget::stderr());
            let style =
                ProgressStyle::with_template("co-simulation {bar:40} {pos}/{len} steps, eta {eta}")
                    .expect("valid progress template");
            bar.set_style(style);
            bar
        });
        // Touching the bar every step would cost more than a step of the small FMUs.
        Progress {
            bar,
            every: (steps / 500).max(1),
        }
    }

    pub fn tick(&self, done: usize) {
        if let Some(bar) = &self.bar {
            #[allow(clippy::manual_is_multiple_of)] // is_multiple_of needs Rust 1.87 > MSRV 1.80
            if done % self.every == 0 {
                bar.set_position(done as u64);
            }
        }
    }

    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
