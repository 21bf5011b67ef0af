//! The size guard (issue 12, defect 6): the SDPs' sizes and the solver's memory, estimated from
//! the model's sizes before anything is built, so that a model too large for the machine is
//! refused with one line instead of the process aborting inside the solver.
//!
//! The largest SDP is the controller's (55)-(58): `s^2` PSD cones of side `3 n_x` (one for
//! s = 1; side `2 n_x` and one more in the reduced form, `controller::reduced`), the min-gain cones `[[H, S_l'], [S_l, t I]]` of side `n_x + n_u`, `H >= I`.
//! clarabel's KKT matrix holds, for each PSD cone of side d, a dense block of `m^2` entries
//! (`m = d(d+1)/2`, the cone's rows), and its LDL factor fills it; A has about `n_x` nonzeros
//! per row of a (55) cone. The constants are fitted to the peak RSS measured by
//! `bench/python/scale_bench.py` (BENCHMARKS.md, "Design at scale"), rounded up.

use crate::error::DesignError;
use ts_model::TsModel;

/// Default limit of [`crate::DesignOptions::max_memory_gb`].
pub const DEFAULT_MAX_MEMORY_GB: f64 = 4.0;

/// Bytes per entry of the PSD cones' dense KKT blocks (`m^2` per cone), value and factor.
const BYTES_PER_DENSE_ENTRY: f64 = 8.0 * 3.0;
/// Bytes per nonzero of A over its life (triplets, CSC, the KKT copy, the affine terms).
const BYTES_PER_NONZERO: f64 = 8.0 * 12.0;
/// The process without the solver (the CLI, the model, the bounds).
const BASE_BYTES: f64 = 32e6;

/// The controller SDP's sizes and the memory estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// Scalar decision variables.
    pub vars: usize,
    /// Side of each PSD cone (the (55) cones first), run-length: (side, count).
    pub psd: Vec<(usize, usize)>,
    /// Rows of A (cone entries).
    pub rows: usize,
    /// Estimated peak memory (bytes).
    pub bytes: f64,
}

impl std::fmt::Display for Estimate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let cones: Vec<String> = self
            .psd
            .iter()
            .map(|(d, k)| format!("{k} of side {d}"))
            .collect();
        write!(
            f,
            "{} variables, {} cone rows, PSD cones {}, about {:.2} GB",
            self.vars,
            self.rows,
            cones.join(", "),
            self.bytes / 1e9
        )
    }
}

/// The controller SDP (55)-(58) with the min-gain objective for `nx` states, `nu` inputs and
/// `s` rules (the largest SDP of a design).
pub fn estimate(nx: usize, nu: usize, s: usize) -> Estimate {
    let (n, nu_f, s_f) = (nx as f64, nu as f64, s as f64);
    let pairs = if s == 1 { 1 } else { s * s };
    let tri = |d: usize| (d * (d + 1) / 2) as f64;
    let gain = nx + nu;
    // The reduced form (controller::reduced): side 2 n_x and one shared cone of side 2 n_x
    // whose Z adds n_x (n_x + 1) / 2 variables and one nonzero per (1,1) entry.
    let reduced = crate::controller::reduced(nx, s);
    let (big, shared, z_vars) = if reduced {
        (2 * nx, 1, nx * (nx + 1) / 2)
    } else {
        (3 * nx, 0, 0)
    };
    let cones55 = (pairs + shared) as f64;
    let mut psd = vec![(big, pairs)];
    if reduced {
        psd.push((big, shared));
    }
    psd.extend([(nx, 2), (gain, s)]);
    let rows_f = cones55 * tri(big) + 2.0 * tri(nx) + s_f * tri(gain) + 2.0;
    let dense = cones55 * tri(big).powi(2) + 2.0 * tri(nx).powi(2) + s_f * tri(gain).powi(2);
    let per_row = n + 2.0 * nu_f + 1.0 + if reduced { 1.0 } else { 0.0 };
    let nnz = cones55 * tri(big) * per_row + s_f * tri(gain) * 2.0;
    let vars = nx * (nx + 1) / 2 + s * nu * nx + 2 + z_vars;
    Estimate {
        vars,
        psd,
        rows: rows_f as usize,
        bytes: BASE_BYTES + BYTES_PER_DENSE_ENTRY * dense + BYTES_PER_NONZERO * nnz,
    }
}

/// Refuse the model when its SDP's estimate exceeds the limit.
pub fn check(model: &TsModel, opts: &crate::DesignOptions) -> Result<(), DesignError> {
    let e = estimate(model.nx(), model.nu(), model.s());
    let limit = opts.max_memory_gb;
    if !(limit > 0.0) {
        return Err(DesignError::Options(format!(
            "max_memory_gb = {limit} must be positive"
        )));
    }
    if e.bytes > limit * 1e9 {
        return Err(DesignError::TooLarge(format!(
            "n_x = {}, n_u = {}, s = {}: the controller SDP (55)-(58) has {e}, above the limit \
             of {limit} GB (raise it with --max-memory GB)",
            model.nx(),
            model.nu(),
            model.s()
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_of_the_paper_example() {
        // n_x = 2, n_u = 1, s = 2: 4 cones of side 6, H > 0 and H >= I of side 2, 2 of side 3.
        let e = estimate(2, 1, 2);
        assert_eq!(e.psd, vec![(6, 4), (2, 2), (3, 2)]);
        assert_eq!(e.vars, 3 + 4 + 2);
        assert_eq!(e.rows, 4 * 21 + 2 * 3 + 2 * 6 + 2);
        assert!(e.bytes < 0.1e9, "{e}");
    }

    #[test]
    fn sizes_in_the_reduced_form() {
        // n_x = 2, s = 64: 4096 cones of side 4 and the shared one; Z adds 3 variables.
        let e = estimate(2, 1, 64);
        assert_eq!(e.psd, vec![(4, 4096), (4, 1), (2, 2), (3, 64)]);
        assert_eq!(e.vars, 3 + 128 + 2 + 3);
        assert_eq!(e.rows, 4097 * 10 + 2 * 3 + 64 * 6 + 2);
    }

    #[test]
    fn memory_grows_like_n_to_the_fourth() {
        // m^2 entries per cone, m ~ (3 n_x)^2 / 2: doubling n_x multiplies them by ~16.
        let f = |n| estimate(n, 1, 2).bytes - BASE_BYTES;
        let r = f(40) / f(20);
        assert!(r > 12.0 && r < 17.0, "ratio {r}");
    }
}
