//! Timing helpers. The machine is shared, so every peer is measured in the same round, rounds
//! are repeated, and each measurement within a round is the minimum of a few repetitions (the
//! least disturbed one: interference only ever adds time).

use std::collections::BTreeMap;
use std::hint::black_box;
use std::time::Instant;

/// Seconds of the fastest of `reps` runs of `f`.
pub fn min_secs<R>(reps: usize, mut f: impl FnMut() -> R) -> f64 {
    (0..reps.max(1))
        .map(|_| {
            let t0 = Instant::now();
            black_box(f());
            t0.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

/// Seconds of one run of `f`, after `f` ran for at least `warm` seconds as warm-up, as the
/// minimum over repetitions filling about `budget` seconds (at least 3).
pub fn adaptive_secs<R>(warm: f64, budget: f64, mut f: impl FnMut() -> R) -> f64 {
    let t0 = Instant::now();
    let mut once = f64::INFINITY;
    while t0.elapsed().as_secs_f64() < warm || once == f64::INFINITY {
        let t = Instant::now();
        black_box(f());
        once = once.min(t.elapsed().as_secs_f64());
    }
    let reps = ((budget / once) as usize).clamp(3, 1_000_000);
    min_secs(reps, f).min(once)
}

/// min / median / max of a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    pub min: f64,
    pub median: f64,
    pub max: f64,
    pub n: usize,
}

pub fn summary(xs: &[f64]) -> Summary {
    assert!(!xs.is_empty(), "summary of no values");
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let median = if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    };
    Summary {
        min: v[0],
        median,
        max: v[n - 1],
        n,
    }
}

impl Summary {
    /// `median (min-max)` with `digits` significant decimals.
    pub fn show(&self, decimals: usize) -> String {
        format!(
            "{:.d$} ({:.d$}-{:.d$})",
            self.median,
            self.min,
            self.max,
            d = decimals
        )
    }

    pub fn json(&self) -> serde_json::Value {
        serde_json::json!({"median": self.median, "min": self.min, "max": self.max, "n": self.n})
    }
}

/// Appends one round's samples, each to its named series (created on its first round).
pub fn push_round<'k>(
    series: &mut BTreeMap<&'k str, Vec<f64>>,
    round: impl IntoIterator<Item = (&'k str, f64)>,
) {
    for (key, x) in round {
        series.entry(key).or_default().push(x);
    }
}

/// The JSON object of named sample series, each name with the [`Summary`] of its samples:
/// the `json` of a report section.
pub fn summaries_json<K: ToString, V: AsRef<[f64]>>(
    series: impl IntoIterator<Item = (K, V)>,
) -> serde_json::Value {
    let map: serde_json::Map<String, serde_json::Value> = series
        .into_iter()
        .map(|(k, x)| (k.to_string(), summary(x.as_ref()).json()))
        .collect();
    serde_json::Value::Object(map)
}

/// Least-squares slope of log(y) against log(x): the exponent of a power law y ~ x^p.
pub fn loglog_slope(x: &[f64], y: &[f64]) -> f64 {
    assert_eq!(x.len(), y.len());
    assert!(x.len() >= 2, "a slope needs two points");
    let lx: Vec<f64> = x.iter().map(|v| v.ln()).collect();
    let ly: Vec<f64> = y.iter().map(|v| v.ln()).collect();
    let n = lx.len() as f64;
    let mx = lx.iter().sum::<f64>() / n;
    let my = ly.iter().sum::<f64>() / n;
    let sxy: f64 = lx.iter().zip(&ly).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = lx.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_of_even_and_odd_samples() {
        let s = summary(&[3.0, 1.0, 2.0]);
        assert_eq!((s.min, s.median, s.max), (1.0, 2.0, 3.0));
        assert_eq!(summary(&[4.0, 1.0, 2.0, 3.0]).median, 2.5);
    }

    #[test]
    fn slope_recovers_a_power_law() {
        let x = [2.0, 4.0, 8.0, 16.0];
        let y: Vec<f64> = x.iter().map(|v: &f64| 3.0 * v.powf(1.7)).collect();
        assert!((loglog_slope(&x, &y) - 1.7).abs() < 1e-12);
    }
}
