//! Fixed internal sub-steps inside one communication step: `t_k = t0 + k * dt` (no accumulated
//! drift), with `dt = h / n` and `n` the smallest count with `dt <= max_dt`.

/// Iterator over `(t_k, dt)`, `k = 0 .. n`.
#[derive(Clone, Debug)]
pub struct Substeps {
    t0: f64,
    dt: f64,
    n: u64,
    k: u64,
}

/// Sub-steps covering `[t0, t0 + h]` with at most `max_dt` each. A step that is a whole multiple
/// of `max_dt` up to rounding (h = 0.1, max_dt = 0.01) takes exactly that many sub-steps.
pub fn substeps(t0: f64, h: f64, max_dt: f64) -> Substeps {
    assert!(
        h > 0.0 && h.is_finite(),
        "substeps: step size {h} must be finite and > 0"
    );
    assert!(
        max_dt > 0.0 && max_dt.is_finite(),
        "substeps: max_dt {max_dt} must be finite and > 0"
    );
    let r = h / max_dt;
    let n = if (r - r.round()).abs() <= 1e-9 * r.max(1.0) {
        r.round()
    } else {
        r.ceil()
    }
    .max(1.0);
    let n = n as u64;
    Substeps {
        t0,
        dt: h / n as f64,
        n,
        k: 0,
    }
}

impl Substeps {
    pub fn count(&self) -> u64 {
        self.n
    }
    pub fn dt(&self) -> f64 {
        self.dt
    }
}

impl Iterator for Substeps {
    type Item = (f64, f64);
    fn next(&mut self) -> Option<(f64, f64)> {
        if self.k == self.n {
            return None;
        }
        let t = self.t0 + self.k as f64 * self.dt;
        self.k += 1;
        Some((t, self.dt))
    }
    fn size_hint(&self) -> (usize, Option<usize>) {
        let left = (self.n - self.k) as usize;
        (left, Some(left))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn whole_multiples_and_remainders() {
        assert_eq!(substeps(0.0, 0.1, 0.01).count(), 10);
        assert_eq!(substeps(0.0, 0.3, 0.1).count(), 3); // 0.3/0.1 = 2.9999999999999996
        assert_eq!(substeps(0.0, 0.105, 0.01).count(), 11);
        assert_eq!(substeps(0.0, 0.001, 0.01).count(), 1);
    }

    #[test]
    fn times_are_t0_plus_k_dt_without_drift() {
        let s = substeps(1.0, 1.0, 1e-3);
        let dt = s.dt();
        let times: Vec<f64> = s.map(|(t, _)| t).collect();
        assert_eq!(times.len(), 1000);
        for (k, t) in times.iter().enumerate() {
            assert_eq!(*t, 1.0 + k as f64 * dt);
        }
        assert!(
            (times[999] + dt - 2.0).abs() <= 4.0 * f64::EPSILON,
            "{}",
            times[999] + dt
        );
    }
}
