//! Offline design of the sliding-mode-observer-based fuzzy controller (paper Sections II-III).
//!
//! Steps, in the proof's order (docs/certificate.md derives each condition):
//! 1. dominant model A_j, B_j (5)/(62) and the transformation T of (10) ([`transform`]);
//! 2. the bounds of the Theorem proved on the model's region ([`bounds`]);
//! 3. observer gains G1, G2 (32) and the observer conditions (47) ([`observer`]);
//! 4. controller LMIs (55)-(58) with clarabel ([`controller`], builder in [`lmi`]);
//! 5. an independent nalgebra re-check of every condition ([`recheck`]), margins, decay rate and
//!    where the certificate holds ([`certificate`]).
//!
//! Entry point: [`design`] (its steps in `pipeline.rs`). The SDP's size is checked before it
//! is built ([`size`]): a model whose SDP would need more than
//! [`DesignOptions::max_memory_gb`] is refused with one line giving the size and the estimate.

#![warn(missing_docs)]
// OpenBLAS's thread setter, the one C call, is in the blas-threads crate.
#![forbid(unsafe_code)]
// `!(x > 0.0)` is meant: it also refuses NaN. Indices name matrix entries of the LMIs.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

extern crate openblas_src;

#[allow(missing_docs)] // moved from lmi with its helpers; to do
mod affine;
mod blas;
#[allow(missing_docs)] // fields and helpers documented by their module's text; to do
pub mod bounds;
#[allow(missing_docs)] // fields and helpers documented by their module's text; to do
pub mod certificate;
mod conic;
#[allow(missing_docs)] // fields and helpers documented by their module's text; to do
pub mod controller;
pub mod error;
mod failures;
pub(crate) mod interval;
pub mod linalg;
#[allow(missing_docs)] // fields and helpers documented by their module's text; to do
pub mod lmi;
#[allow(missing_docs)] // fields and helpers documented by their module's text; to do
pub mod observer;
mod pipeline;
pub mod recheck;
mod report;
pub mod rigorous;
pub mod sampled;
mod sampling;
pub mod size;
pub mod symbolic;
#[allow(missing_docs)] // fields and helpers documented by their module's text; to do
pub mod transform;

pub use bounds::{BoundsChoice, BoundsReport};
pub use controller::{Block22, ControllerResult};
pub use error::DesignError;
pub use observer::{ObserverGains, ObserverResult, Reading};
pub use pipeline::{controller_problem, design};
pub use transform::{DominantModel, Transform};

use nalgebra::DMatrix;
use ts_model::design_file::DesignFile;
use ts_model::model::Objective;

/// Choices that override the model file's `[design]`.
#[derive(Debug, Clone)]
pub struct DesignOptions {
    /// lambda of (47) and (55)-(58); default: the model's.
    pub lambda: Option<f64>,
    /// Controller objective; default: the model's (`design.objective`).
    pub objective: Option<Objective>,
    /// Stated or computed bounds; default: computed (where they can be), stated elsewhere.
    pub bounds: Option<BoundsChoice>,
    /// Export the model's published gains instead of the designed ones (they are verified).
    pub use_published_gains: bool,
    /// Verify the published K_l at lambda and report it.
    pub verify_gains: bool,
    /// Margin of the strict inequalities (`<= -delta I`); the re-check requires delta / 2.
    pub delta: f64,
    /// Reading of the (2,2) block of (53)-(58); default the sound one (W = (T'T)^1/2).
    pub block22: Block22,
    /// Sound conditions (default) or the paper's printed forms of (46)-(47).
    pub reading: Reading,
    /// Refuse a model whose SDP is estimated to need more memory than this (GB), before
    /// building it ([`size::estimate`]). Default [`size::DEFAULT_MAX_MEMORY_GB`].
    pub max_memory_gb: f64,
    /// Whether the certificate's H, mu come from a max-margin re-solve of (55)-(58) for the
    /// exported K ([`MarginSolve`]); default [`MarginSolve::Auto`].
    pub margin: MarginSolve,
}

/// Which H, mu the certificate (and the margin the report states) is built from. Either way
/// the certificate is re-checked with nalgebra from (K, H, mu) exactly as exported.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MarginSolve {
    /// [`MarginSolve::Always`] when the controller SDP has at most
    /// [`MARGIN_RESOLVE_MAX_ROWS`] rows (the examples, n_x <= 6 at s = 2, s <= 4 at n_x = 2),
    /// else [`MarginSolve::Never`]: the re-solve is as large as the design's SDP.
    #[default]
    Auto,
    /// A second SDP: H <= max(||H||, 1) I, mu with the largest margin d (every (55) <= -d I)
    /// for the exported K; the certificate's margin is that solution's re-checked margin.
    Always,
    /// No second SDP: the design's own H, mu; its re-checked margin (about delta for min-gain,
    /// whose optimum sits on the boundary) is what the report states.
    Never,
}

/// Rows of the controller SDP up to which [`MarginSolve::Auto`] re-solves for the margin.
pub const MARGIN_RESOLVE_MAX_ROWS: usize = 1000;

impl Default for DesignOptions {
    fn default() -> Self {
        DesignOptions {
            lambda: None,
            objective: None,
            bounds: None,
            use_published_gains: false,
            verify_gains: false,
            delta: 1e-4,
            block22: Block22::Sound,
            reading: Reading::Sound,
            max_memory_gb: size::DEFAULT_MAX_MEMORY_GB,
            margin: MarginSolve::Auto,
        }
    }
}

/// A finished design: design.json content plus every intermediate result for the report.
#[derive(Debug, Clone)]
pub struct Design {
    /// What design.json holds: the exported gains, alternatives and the report.
    pub file: DesignFile,
    /// The model's name.
    pub model_name: String,
    /// lambda of (47) and (55)-(58) used.
    pub lambda: f64,
    /// T of (10).
    pub transform: Transform,
    /// A_j, B_j (5) and the blocks of T A_j T^-1.
    pub dominant: DominantModel,
    /// A_j^s of the model file.
    pub a_s: DMatrix<f64>,
    /// (32) from the dominant model.
    pub gains32: ObserverGains,
    /// The bounds used, stated vs computed.
    pub bounds: BoundsReport,
    /// The observer conditions (47) for the exported G1, G2.
    pub observer: ObserverResult,
    /// The synthesised controller (55)-(58).
    pub controller: ControllerResult,
    /// The published K_l verified at lambda (when requested).
    pub verification: Option<ControllerResult>,
    /// The observer conditions' data for the exported gains.
    pub observer_data: observer::ObserverData,
    /// The certificate of the exported gains (docs/certificate.md).
    pub certificate: certificate::Certificate,
    /// The certificate's H, mu come from a max-margin verification of the exported K
    /// ([`DesignOptions::margin`]); false: from the design's own solution.
    pub margin_verified: bool,
    /// That max-margin verification (None when it failed or was not run).
    pub margin_verification: Option<ControllerResult>,
    /// Every failed condition; empty iff the exported gains are certified.
    pub failures: Vec<String>,
    /// Wall time of each step of the design, in order (not part of design.json).
    pub profile: Vec<Stage>,
}

/// One step of [`design`] and its wall time.
#[derive(Debug, Clone)]
pub struct Stage {
    /// What the step does.
    pub name: &'static str,
    /// Wall time (s).
    pub seconds: f64,
}

impl Design {
    /// True when every condition and re-check of the exported gains passed.
    pub fn passed(&self) -> bool {
        self.failures.is_empty()
    }

    /// `Ok(self)` if [`Design::passed`], else [`DesignError::NotCertified`] with the failures.
    pub fn require_passed(self) -> Result<Design, DesignError> {
        if self.passed() {
            Ok(self)
        } else {
            Err(DesignError::NotCertified(self.failures.join("\n")))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ts_model::TsModel;

    /// `Never` certifies with the design's own H, mu (its re-checked margin, and a note says
    /// so); `Always` re-solves and states a larger re-checked margin; `Auto` re-solves the
    /// paper's 103-row SDP.
    #[test]
    fn margin_solve_chooses_the_certificate_h_mu() {
        let m = TsModel::paper();
        let with = |margin| {
            design(
                &m,
                &DesignOptions {
                    margin,
                    ..DesignOptions::default()
                },
            )
            .expect("design")
        };
        let never = with(MarginSolve::Never);
        assert!(never.passed() && !never.margin_verified);
        assert!(never.margin_verification.is_none());
        assert!(never
            .controller
            .notes
            .iter()
            .any(|n| n.starts_with("margin: no")));
        let own = never
            .controller
            .checks
            .iter()
            .filter(|c| c.name.starts_with("(55)"))
            .map(|c| c.margin)
            .reduce(f64::min);
        assert_eq!(never.certificate.margin, own);
        let always = with(MarginSolve::Always);
        assert!(always.passed() && always.margin_verified);
        assert!(always.certificate.margin > never.certificate.margin);
        let auto = with(MarginSolve::Auto);
        assert!(auto.margin_verified);
        assert_eq!(auto.file.report, always.file.report);
    }
}
