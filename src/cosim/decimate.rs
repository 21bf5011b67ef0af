//! The figure of a run of any length from bounded memory: [`Decimator`] records the rows the
//! PNG needs as the master streams them (`tsfmu simulate --png`).

use super::plot::ZOOM;
use super::trajectory::{index_of, Record, Source, Trajectory};
use anyhow::Result;

/// Values a [`Decimator`] keeps at most (64 MB): a shorter run is kept whole.
pub const KEEP_VALUES: usize = 8 << 20;
/// Buckets per window (the zoom window and the rest) of a long run; each panel is less than
/// 1000 pixels wide.
const BUCKETS: usize = 2048;

/// One row copied out of the stream.
#[derive(Clone, Debug)]
struct Kept {
    k: usize,
    t: f64,
    values: Vec<f64>,
}

/// Records what the figure needs of a run of any length in bounded memory: a short run whole;
/// of a long one, per bucket of consecutive rows, the first and the last row and the rows where
/// each plotted signal (x[i], x_hat[i]) has its minimum and its maximum, so that every line
/// keeps its envelope (as the plot's own decimation does per line). The zoom window (the first [`ZOOM`] s)
/// has buckets of its own, so it keeps its detail.
pub struct Decimator {
    step: f64,
    plotted: Vec<usize>,
    keep_all: bool,
    zoom_rows: usize,
    zoom_buckets: usize,
    bucket_zoom: usize,
    bucket_rest: usize,
    k: usize,
    bucket: usize,
    first: Option<Kept>,
    last: Option<Kept>,
    /// Per plotted signal: the row of its minimum and of its maximum in the bucket.
    extremes: Vec<(Option<Kept>, Option<Kept>)>,
    out: Trajectory,
}

impl Decimator {
    /// For a run with communication step `step`.
    pub fn new(step: f64) -> Self {
        Decimator {
            step,
            plotted: Vec::new(),
            keep_all: true,
            zoom_rows: 0,
            zoom_buckets: 0,
            bucket_zoom: 1,
            bucket_rest: 1,
            k: 0,
            bucket: 0,
            first: None,
            last: None,
            extremes: Vec::new(),
            out: Trajectory::default(),
        }
    }

    fn bucket_of(&self, k: usize) -> usize {
        if k < self.zoom_rows {
            k / self.bucket_zoom
        } else {
            self.zoom_buckets + (k - self.zoom_rows) / self.bucket_rest
        }
    }

    fn flush(&mut self) {
        let mut rows: Vec<Kept> = self.first.take().into_iter().collect();
        rows.extend(self.last.take());
        for (lo, hi) in &mut self.extremes {
            rows.extend(lo.take());
            rows.extend(hi.take());
        }
        rows.sort_by_key(|r| r.k);
        rows.dedup_by_key(|r| r.k);
        for r in rows {
            self.out.t.push(r.t);
            for (s, v) in self.out.signals.iter_mut().zip(&r.values) {
                s.values.push(*v);
            }
        }
    }

    /// The rows kept, in time order.
    pub fn finish(mut self) -> Trajectory {
        self.flush();
        self.out
    }
}

fn keep(slot: &mut Option<Kept>, k: usize, t: f64, values: &[f64]) {
    match slot {
        Some(r) => {
            r.k = k;
            r.t = t;
            r.values.copy_from_slice(values);
        }
        None => {
            *slot = Some(Kept {
                k,
                t,
                values: values.to_vec(),
            })
        }
    }
}

impl Record for Decimator {
    fn begin(&mut self, signals: &[(Source, String)], rows: usize) -> Result<()> {
        self.out
            .begin(signals, rows.min(KEEP_VALUES / signals.len().max(1)))?;
        self.plotted = (0..signals.len())
            .filter(|&i| {
                let (source, name) = &signals[i];
                match source {
                    Source::Plant => index_of(name, "x").is_some(),
                    Source::Controller => index_of(name, "x_hat").is_some(),
                }
            })
            .collect();
        let width = signals.len().max(1);
        self.keep_all = rows.saturating_mul(width) <= KEEP_VALUES;
        let per_bucket = (2 * self.plotted.len() + 2) * width;
        let buckets = (KEEP_VALUES / 2 / per_bucket).clamp(16, BUCKETS);
        // Rows with t <= ZOOM, and one past it (see window_end).
        let zoom = (ZOOM / self.step).floor();
        self.zoom_rows = if zoom < rows as f64 {
            (zoom as usize + 2).min(rows)
        } else {
            rows
        };
        self.bucket_zoom = self.zoom_rows.div_ceil(buckets).max(1);
        self.zoom_buckets = self.zoom_rows.div_ceil(self.bucket_zoom);
        self.bucket_rest = (rows - self.zoom_rows).div_ceil(buckets).max(1);
        self.extremes = vec![(None, None); self.plotted.len()];
        Ok(())
    }

    fn row(&mut self, t: f64, values: &[f64]) -> Result<()> {
        let k = self.k;
        self.k += 1;
        if self.keep_all {
            return self.out.row(t, values);
        }
        let b = self.bucket_of(k);
        if b != self.bucket {
            self.flush();
            self.bucket = b;
        }
        if self.first.is_none() {
            keep(&mut self.first, k, t, values);
        }
        keep(&mut self.last, k, t, values);
        for (&i, (lo, hi)) in self.plotted.iter().zip(&mut self.extremes) {
            let v = values[i];
            if !v.is_finite() {
                continue;
            }
            if lo.as_ref().is_none_or(|r| v < r.values[i]) {
                keep(lo, k, t, values);
            }
            if hi.as_ref().is_none_or(|r| v > r.values[i]) {
                keep(hi, k, t, values);
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn signals() -> Vec<(Source, String)> {
        vec![
            (Source::Plant, "x[1]".into()),
            (Source::Plant, "y[1]".into()),
            (Source::Controller, "x_hat[1]".into()),
        ]
    }

    fn run(rows: usize, step: f64, value: impl Fn(usize) -> [f64; 3]) -> Trajectory {
        let mut d = Decimator::new(step);
        d.begin(&signals(), rows).unwrap();
        for k in 0..rows {
            d.row(k as f64 * step, &value(k)).unwrap();
        }
        d.finish()
    }

    #[test]
    fn a_short_run_is_kept_whole() {
        let t = run(1000, 1e-3, |k| [k as f64, 0.0, -(k as f64)]);
        assert_eq!(t.len(), 1000);
        assert_eq!(t.signals[2].values[999], -999.0);
    }

    #[test]
    fn a_long_run_keeps_ends_extremes_and_the_zoom_window_in_bounded_rows() {
        let rows = 5_000_000;
        // A spike of x[1] at row 3_333_333, a dip of x_hat[1] at row 4_000_001.
        let t = run(rows, 1e-4, |k| {
            let x = if k == 3_333_333 {
                7.0
            } else {
                (k % 100) as f64 * 1e-3
            };
            let xh = if k == 4_000_001 { -9.0 } else { 0.0 };
            [x, 1e9, xh]
        });
        assert!(t.len() < 2 * 2 * BUCKETS * 6, "{} rows", t.len());
        assert!(t.t.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(t.t[0], 0.0);
        assert_eq!(*t.t.last().unwrap(), (rows - 1) as f64 * 1e-4);
        assert!(t.signals[0].values.contains(&7.0));
        assert!(t.signals[2].values.contains(&-9.0));
        // The first ZOOM s (1000 rows at 1e-4) are kept whole.
        let zoom = t.t.iter().take_while(|&&v| v <= ZOOM).count();
        assert_eq!(zoom, 1001);
    }
}
