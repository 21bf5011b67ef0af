//! What one run records (docs/sweeps.md, "The table"). Every number is computed with plain
//! sequential f64 operations (norms summed in index order from 0.0, maxima by `>` so that NaN is
//! skipped) that the Dask path repeats word for word in Python: same inputs, same bits.

use crate::cosim::{Source, Trajectory};

/// Metric settings and the model's region (`[region] x`, one [low, high] per state).
#[derive(Clone, Debug)]
pub struct Settings {
    pub tolerance: f64,
    pub settling_band: f64,
    pub sliding_tolerance: f64,
    pub region: Option<Vec<[f64; 2]>>,
}

/// The metrics of a finished run; `None` = not reached (not settled, never sliding).
#[derive(Clone, Debug, PartialEq)]
pub struct Metrics {
    pub converged: bool,
    pub x_final_norm: f64,
    pub settling_time: Option<f64>,
    pub max_abs_u: f64,
    pub max_est_error: f64,
    pub sliding_time: Option<f64>,
    pub x_left_region: Option<bool>,
    pub x_hat_left_region: Option<bool>,
}

/// The metric columns of the table, in order.
pub const COLUMNS: [&str; 8] = [
    "converged",
    "x_final_norm",
    "settling_time",
    "max_abs_u",
    "max_est_error",
    "sliding_time",
    "x_left_region",
    "x_hat_left_region",
];

fn norm(vals: impl Iterator<Item = f64>) -> f64 {
    let mut s = 0.0;
    for v in vals {
        s += v * v;
    }
    s.sqrt()
}

/// The first sample time after which `within(k)` holds to the end; None if the last sample is
/// outside.
fn entry_time(t: &[f64], within: impl Fn(usize) -> bool) -> Option<f64> {
    let n = t.len();
    match (0..n).rev().find(|&k| !within(k)) {
        None => Some(t[0]),
        Some(k) if k + 1 == n => None,
        Some(k) => Some(t[k + 1]),
    }
}

fn left(region: &[[f64; 2]], fam: &[&[f64]], n: usize) -> bool {
    (0..n).any(|k| {
        fam.iter()
            .zip(region)
            .any(|(v, [lo, hi])| !(*lo..=*hi).contains(&v[k]))
    })
}

pub fn compute(traj: &Trajectory, s: &Settings) -> Metrics {
    let vals = |src, base| -> Vec<&[f64]> {
        traj.family(src, base)
            .into_iter()
            .map(|(_, sig)| sig.values.as_slice())
            .collect()
    };
    let x = vals(Source::Plant, "x");
    let xh = vals(Source::Controller, "x_hat");
    let u = vals(Source::Controller, "u");
    let ey = vals(Source::Controller, "e_y");
    let n = traj.len();
    let xn: Vec<f64> = (0..n).map(|k| norm(x.iter().map(|v| v[k]))).collect();
    let x_final_norm = xn[n - 1];
    let band = s.settling_band * xn[0];
    let mut max_abs_u = 0.0;
    let mut max_est_error = 0.0;
    for k in 0..n {
        for v in &u {
            let a = v[k].abs();
            if a > max_abs_u {
                max_abs_u = a;
            }
        }
        if xh.len() == x.len() {
            let e = norm(x.iter().zip(&xh).map(|(a, b)| a[k] - b[k]));
            if e > max_est_error {
                max_est_error = e;
            }
        }
    }
    let sliding_time = if ey.is_empty() {
        None
    } else {
        entry_time(&traj.t, |k| {
            norm(ey.iter().map(|v| v[k])) <= s.sliding_tolerance
        })
    };
    let flags = |fam: &[&[f64]]| {
        s.region
            .as_ref()
            .filter(|r| r.len() == fam.len())
            .map(|r| left(r, fam, n))
    };
    Metrics {
        converged: x_final_norm <= s.tolerance,
        x_final_norm,
        settling_time: entry_time(&traj.t, |k| xn[k] <= band),
        max_abs_u,
        max_est_error,
        sliding_time,
        x_left_region: flags(&x),
        x_hat_left_region: flags(&xh),
    }
}

impl Metrics {
    /// The metric fields of a table row, in [`COLUMNS`] order.
    pub fn fields(&self) -> Vec<String> {
        let f = super::slave::fmt_f64;
        let opt = |v: Option<f64>| v.map_or(String::new(), f);
        let flag = |v: Option<bool>| v.map_or(String::new(), |b| b.to_string());
        vec![
            self.converged.to_string(),
            f(self.x_final_norm),
            opt(self.settling_time),
            f(self.max_abs_u),
            f(self.max_est_error),
            opt(self.sliding_time),
            flag(self.x_left_region),
            flag(self.x_hat_left_region),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cosim::Signal;

    fn sig(source: Source, name: &str, values: &[f64]) -> Signal {
        Signal {
            source,
            name: name.into(),
            values: values.to_vec(),
        }
    }

    #[test]
    fn metrics_of_a_small_trajectory() {
        let traj = Trajectory {
            t: vec![0.0, 1.0, 2.0, 3.0],
            signals: vec![
                sig(Source::Plant, "x[1]", &[1.0, 0.5, 0.01, 0.0001]),
                sig(Source::Plant, "x[2]", &[0.0, 3.0, 0.0, 0.0]),
                sig(Source::Controller, "u[1]", &[-2.0, 7.0, 1.0, 0.0]),
                sig(Source::Controller, "x_hat[1]", &[0.0, 0.5, 0.01, 0.0001]),
                sig(Source::Controller, "x_hat[2]", &[0.0, 3.0, 0.0, 0.0]),
                sig(Source::Controller, "e_y[1]", &[1.0, 1e-3, 0.0, 0.0]),
            ],
        };
        let s = Settings {
            tolerance: 1e-3,
            settling_band: 0.02,
            sliding_tolerance: 1e-6,
            region: Some(vec![[-2.0, 2.0], [-2.0, 2.0]]),
        };
        let m = compute(&traj, &s);
        assert!(m.converged);
        assert_eq!(m.x_final_norm, 0.0001);
        assert_eq!(m.settling_time, Some(2.0));
        assert_eq!(m.max_abs_u, 7.0);
        assert_eq!(m.max_est_error, 1.0);
        assert_eq!(m.sliding_time, Some(2.0));
        assert_eq!(m.x_left_region, Some(true));
        assert_eq!(m.x_hat_left_region, Some(true));
        let tight = Settings {
            tolerance: 1e-5,
            ..s
        };
        let m = compute(&traj, &tight);
        assert!(!m.converged);
        assert_eq!(m.fields()[0], "false");
    }

    #[test]
    fn not_settled_is_empty() {
        let t = [0.0, 1.0, 2.0];
        assert_eq!(entry_time(&t, |k| k != 2), None);
        assert_eq!(entry_time(&t, |_| true), Some(0.0));
        assert_eq!(entry_time(&t, |k| k == 2), Some(2.0));
        // NaN is never within.
        let v = [1.0, f64::NAN, 0.0];
        assert_eq!(entry_time(&t, |k| v[k] <= 0.5), Some(2.0));
    }
}
