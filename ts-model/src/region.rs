//! The region grid: every point of a box sampled with a fixed number of values per axis.
//!
//! Model-independent, so that the file checks, psi (3) and the design's bounds share one grid.

/// Call `f` on every point of the grid with `points` values per axis over `axes` ([lo, hi] each),
/// endpoints included. A degenerate axis (lo = hi) contributes one value. Odometer order, no
/// allocation per point.
pub fn for_each_point(axes: &[[f64; 2]], points: usize, mut f: impl FnMut(&[f64])) {
    let points = points.max(2);
    let n_on = |a: &[f64; 2]| if a[0] == a[1] { 1 } else { points };
    let value = |a: &[f64; 2], i: usize, n: usize| {
        if n == 1 {
            a[0]
        } else {
            a[0] + (a[1] - a[0]) * i as f64 / (n - 1) as f64
        }
    };
    let mut idx = vec![0usize; axes.len()];
    let mut p: Vec<f64> = axes.iter().map(|a| a[0]).collect();
    loop {
        f(&p);
        // Advance the odometer; done when every digit wrapped.
        let mut k = 0;
        loop {
            if k == axes.len() {
                return;
            }
            let n = n_on(&axes[k]);
            idx[k] += 1;
            if idx[k] < n {
                p[k] = value(&axes[k], idx[k], n);
                break;
            }
            idx[k] = 0;
            p[k] = axes[k][0];
            k += 1;
        }
    }
}
