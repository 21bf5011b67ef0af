//! Offline design of the sliding-mode-observer-based fuzzy controller (paper Sections II-III).
//!
//! Steps, with the readings of NOTES.md:
//! 1. dominant model A_j, B_j (5)/(62) and the transformation T of (10) ([`transform`]);
//! 2. observer gains G1, G2 (32) and the observer conditions (47) ([`observer`]);
//! 3. the bounds of the Theorem verified a posteriori on the model's region ([`bounds`]);
//! 4. controller LMIs (55)-(58) with clarabel ([`controller`], builder in [`lmi`]);
//! 5. an independent nalgebra re-check of every condition ([`recheck`]).
//!
//! Entry point: [`design`].

extern crate openblas_src;

pub mod bounds;
pub mod controller;
pub mod error;
pub mod linalg;
pub mod lmi;
pub mod observer;
pub mod recheck;
mod report;
pub mod sampled;
pub mod synthetic;
pub mod transform;

pub use bounds::{BoundsChoice, BoundsReport};
pub use controller::{Block22, ControllerResult};
pub use error::DesignError;
pub use observer::{ObserverGains, ObserverResult};
pub use transform::{DominantModel, Transform};

use linalg::to_rows;
use nalgebra::DMatrix;
use ts_model::design_file::{digest, ControllerGains, DesignFile, GainSource, FORMAT};
use ts_model::model::Objective;
use ts_model::TsModel;

/// Choices that override the model file's `[design]`.
#[derive(Debug, Clone)]
pub struct DesignOptions {
    /// lambda of (47) and (55)-(58); default: the model's.
    pub lambda: Option<f64>,
    /// Controller objective; default: the model's (`design.objective`).
    pub objective: Option<Objective>,
    /// Stated or computed bounds; default: computed when the model has a region, else stated.
    pub bounds: Option<BoundsChoice>,
    /// Export the model's published gains instead of the designed ones (they are verified).
    pub use_published_gains: bool,
    /// Verify the published K_l at lambda and report it.
    pub verify_gains: bool,
    /// Margin of the strict inequalities (`<= -delta I`); the re-check requires delta / 2.
    pub delta: f64,
    /// Reading of the (2,2) block of (53)-(58); default NOTES.md's correction.
    pub block22: Block22,
}

impl Default for DesignOptions {
    fn default() -> Self {
        DesignOptions {
            lambda: None,
            objective: None,
            bounds: None,
            use_published_gains: false,
            verify_gains: false,
            delta: 1e-4,
            block22: Block22::Corrected,
        }
    }
}

/// A finished design: design.json content plus every intermediate result for the report.
#[derive(Debug, Clone)]
pub struct Design {
    pub file: DesignFile,
    pub model_name: String,
    pub lambda: f64,
    pub transform: Transform,
    pub dominant: DominantModel,
    pub a_s: DMatrix<f64>,
    /// (32) from the dominant model.
    pub gains32: ObserverGains,
    pub bounds: BoundsReport,
    pub observer: ObserverResult,
    /// The synthesised controller (55)-(58).
    pub controller: ControllerResult,
    /// The published K_l verified at lambda (when requested).
    pub verification: Option<ControllerResult>,
    /// Every failed condition; empty iff the exported gains are certified.
    pub failures: Vec<String>,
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

fn controller_gains(
    source: GainSource,
    g: &ObserverGains,
    k: &[DMatrix<f64>],
    alpha: f64,
    p21: &DMatrix<f64>,
) -> ControllerGains {
    ControllerGains {
        source,
        g1: to_rows(&g.g1),
        g2: to_rows(&g.g2),
        k: k.iter().map(to_rows).collect(),
        alpha,
        p21: to_rows(p21),
    }
}

fn check_shape(what: &str, m: &DMatrix<f64>, shape: (usize, usize)) -> Result<(), DesignError> {
    if m.shape() != shape {
        return Err(DesignError::Input(format!(
            "{what} is {}x{}, expected {}x{}",
            m.nrows(),
            m.ncols(),
            shape.0,
            shape.1
        )));
    }
    Ok(())
}

/// Design the observer (32)/(47) and the controller (55)-(58) for `model`.
///
/// Errors: the model does not fit the method (no T of (10), sizes), the bounds cannot be
/// evaluated, or the controller LMIs have no solution. A design whose observer conditions or
/// re-checks fail is returned with [`Design::passed`] false (the CLI must exit non-zero).
pub fn design(model: &TsModel, opts: &DesignOptions) -> Result<Design, DesignError> {
    let (nx, ny, nu, ns) = (model.nx(), model.ny(), model.nu(), model.s());
    if ns == 0 {
        return Err(DesignError::Input("the model has no rules".into()));
    }
    for (i, r) in model.rules.iter().enumerate() {
        check_shape(&format!("rule {} A", i + 1), &r.a, (nx, nx))?;
        check_shape(&format!("rule {} B", i + 1), &r.b, (nx, nu))?;
    }
    let a_s = model.design.a_s.clone();
    check_shape("design.a_s (A_j^s)", &a_s, (ny, ny))?;
    let lambda = opts.lambda.unwrap_or(model.design.lambda);
    if !(lambda > 0.0 && lambda.is_finite()) {
        return Err(DesignError::Options(format!(
            "lambda = {lambda} must be positive"
        )));
    }
    let tr = Transform::new(&model.c, &model.r)?;
    let dom = DominantModel::new(model, &tr)?;
    let g = observer::gains(&tr, &dom.blocks, &a_s);

    let choice = opts.bounds.unwrap_or(if model.region.is_some() {
        BoundsChoice::Computed
    } else {
        BoundsChoice::Stated
    });
    let computed = bounds::compute(model, &tr, &dom)?;
    let bounds = bounds::compare(&model.bounds, &computed, choice);
    let k = bounds.used;
    let alpha = model.design.alpha;

    let observer = observer::solve(&dom.blocks, &a_s, &k, lambda, alpha, opts.delta);

    let problem = controller::ControllerProblem {
        rules: model
            .rules
            .iter()
            .map(|r| (r.a.clone(), r.b.clone()))
            .collect(),
        t: tr.t.clone(),
        lambda,
        k8: k.k8,
        delta: opts.delta,
        block22: opts.block22,
    };
    let objective = opts.objective.unwrap_or(model.design.objective);
    let mut ctrl = controller::solve(&problem, &controller::Mode::Synthesize(objective));
    if !ctrl.status.has_solution() && objective != Objective::Feasibility {
        // The objective's normalisation (H >= I, H <= 100 I) may be what is infeasible.
        let feas = controller::solve(
            &problem,
            &controller::Mode::Synthesize(Objective::Feasibility),
        );
        if feas.status.has_solution() {
            let mut feas = feas;
            feas.notes.push(format!(
                "objective {} had no solution ({}): its normalisation is infeasible; used feasibility",
                controller::objective_name(objective),
                ctrl.solver_status
            ));
            ctrl = feas;
        }
    }
    if !ctrl.status.has_solution() {
        let mut reason = format!(
            "solver status {} ({:?}) with margin delta = {:e}, k8 = {}",
            ctrl.solver_status, ctrl.status, opts.delta, k.k8
        );
        for n in &ctrl.notes {
            reason.push_str("; ");
            reason.push_str(n);
        }
        return Err(DesignError::ControllerInfeasible { lambda, reason });
    }

    let published = model.published.as_ref();
    let verification = if opts.verify_gains || opts.use_published_gains {
        let p = published.ok_or_else(|| {
            DesignError::Options(format!(
                "model {} has no published gains to verify or use",
                model.name
            ))
        })?;
        if p.k.len() != ns {
            return Err(DesignError::Input(format!(
                "published: {} K matrices for {ns} rules",
                p.k.len()
            )));
        }
        for (l, kl) in p.k.iter().enumerate() {
            check_shape(&format!("published K_{}", l + 1), kl, (nu, nx))?;
        }
        Some(controller::solve(
            &problem,
            &controller::Mode::Verify(p.k.clone()),
        ))
    } else {
        None
    };

    let p21 = observer.p21_for_runtime(&a_s);
    let designed = controller_gains(GainSource::Designed, &g, &ctrl.k, alpha, &p21);
    let published_gains = match published {
        Some(p) if p.k.len() == ns => {
            let mut pg = g.clone();
            if let Some(g1) = &p.g1 {
                check_shape("published G1", g1, (nx, ny))?;
                pg.g1 = g1.clone();
            }
            if let Some(g2) = &p.g2 {
                check_shape("published G2", g2, (nx, ny))?;
                pg.g2 = g2.clone();
            }
            Some(controller_gains(
                GainSource::Published,
                &pg,
                &p.k,
                alpha,
                &p21,
            ))
        }
        _ => None,
    };
    let (gains, alternatives) = if opts.use_published_gains {
        (
            published_gains.clone().expect("checked above"),
            vec![designed.clone()],
        )
    } else {
        (designed.clone(), published_gains.into_iter().collect())
    };

    let mut failures = Vec::new();
    if !observer.passed {
        let why = if observer.necessary.is_empty() {
            observer.diagnosis.join("; ")
        } else {
            observer.necessary.join("; ")
        };
        failures.push(format!(
            "observer (47) not certified ({}, bounds {:?}): {why}",
            observer.solver_status, bounds.choice
        ));
        failures.extend(observer.checks.iter().filter(|c| !c.passed).map(|c| {
            format!(
                "observer re-check {}: {} = {:e}",
                c.name, c.requirement, c.value
            )
        }));
    }
    if !ctrl.passed {
        failures.extend(ctrl.checks.iter().filter(|c| !c.passed).map(|c| {
            format!(
                "controller re-check {}: {} fails, value {:e}",
                c.name, c.requirement, c.value
            )
        }));
        if failures.is_empty() || ctrl.checks.is_empty() {
            failures.push("controller re-check failed".into());
        }
    }
    if let Some(v) = &verification {
        if !v.passed {
            let bad: Vec<String> = v
                .checks
                .iter()
                .filter(|c| !c.passed)
                .map(|c| format!("{} = {:e}", c.name, c.value))
                .collect();
            let msg = format!(
                "published K not certified at lambda = {lambda} ({}){}{}",
                v.solver_status,
                if bad.is_empty() { "" } else { ": " },
                bad.join(", ")
            );
            failures.push(msg);
        }
    }

    let mut d = Design {
        file: DesignFile {
            format: FORMAT,
            model: model.name.clone(),
            model_digest: digest(model.source.as_bytes()),
            gains,
            alternatives,
            report: serde_json::Value::Null,
        },
        model_name: model.name.clone(),
        lambda,
        transform: tr,
        dominant: dom,
        a_s,
        gains32: g,
        bounds,
        observer,
        controller: ctrl,
        verification,
        failures,
    };
    d.file.report = report::json(&d);
    Ok(d)
}
