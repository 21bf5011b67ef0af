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
//! Entry point: [`design`].

extern crate openblas_src;

pub mod bounds;
pub mod certificate;
pub mod controller;
pub mod error;
pub mod interval;
pub mod linalg;
pub mod lmi;
pub mod observer;
pub mod recheck;
mod report;
pub mod rigorous;
pub mod sampled;
pub mod symbolic;
pub mod synthetic;
pub mod transform;

pub use bounds::{BoundsChoice, BoundsReport};
pub use controller::{Block22, ControllerResult};
pub use error::DesignError;
pub use observer::{ObserverGains, ObserverResult, Reading};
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
            block22: Block22::Sound,
            reading: Reading::Sound,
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
    /// The observer conditions' data for the exported gains.
    pub observer_data: observer::ObserverData,
    /// The certificate of the exported gains (docs/certificate.md).
    pub certificate: certificate::Certificate,
    /// The certificate's H, mu come from a max-margin verification of the exported K.
    pub margin_verified: bool,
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

    // Computed where they can be (k2..k5 always: vertices), stated elsewhere.
    let choice = opts.bounds.unwrap_or(BoundsChoice::Computed);
    let computed = bounds::compute(model, &tr, &dom)?;
    let bounds = bounds::compare(&model.bounds, &computed, choice);
    let k = bounds.used;
    let alpha = model.design.alpha;

    // The gains that will be exported: (32) or the published override.
    let published = model.published.as_ref();
    let mut published_g = g.clone();
    if let Some(p) = published {
        if let Some(g1) = &p.g1 {
            check_shape("published G1", g1, (nx, ny))?;
            published_g.g1 = g1.clone();
        }
        if let Some(g2) = &p.g2 {
            check_shape("published G2", g2, (nx, ny))?;
            published_g.g2 = g2.clone();
        }
    }
    let exported_g = if opts.use_published_gains {
        &published_g
    } else {
        &g
    };
    let observer_data = observer_data(model, &tr, &dom, exported_g, &bounds, lambda, opts)?;
    let observer = observer::solve(&observer_data);

    let problem = controller::ControllerProblem {
        rules: model
            .rules
            .iter()
            .map(|r| (r.a.clone(), r.b.clone()))
            .collect(),
        t: tr.t.clone(),
        w: tr.w.clone(),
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
    let mut failures = bound_failures(&bounds, opts.reading);
    failures.extend(observer_failures(&observer, &bounds));
    if !ctrl.status.has_solution() {
        let mut reason = format!(
            "solver status {} ({:?}) with margin delta = {:e}, k8 = {}",
            ctrl.solver_status, ctrl.status, opts.delta, k.k8
        );
        for n in &ctrl.notes {
            reason.push_str("; ");
            reason.push_str(n);
        }
        if failures.is_empty() {
            return Err(DesignError::ControllerInfeasible { lambda, reason });
        }
        // The observer (earlier in the proof) already fails: report it first.
        failures.push(format!(
            "controller LMIs (55)-(58) at lambda = {lambda}: {reason}"
        ));
    }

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

    let p21 = observer.p21_for_runtime(&observer_data.a_s);
    let designed = controller_gains(GainSource::Designed, &g, &ctrl.k, alpha, &p21);
    let published_gains = match published {
        Some(p) if p.k.len() == ns => Some(controller_gains(
            GainSource::Published,
            &published_g,
            &p.k,
            alpha,
            &p21,
        )),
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

    if ctrl.status.has_solution() && !ctrl.passed {
        failures.extend(ctrl.checks.iter().filter(|c| !c.passed).map(|c| {
            format!(
                "controller re-check {}: {} fails, value {:e}",
                c.name, c.requirement, c.value
            )
        }));
        if ctrl.checks.is_empty() {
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
    let exported_ctrl = if opts.use_published_gains {
        verification.as_ref().expect("verified above")
    } else {
        &ctrl
    };
    // The certificate's H, mu: the largest margin for the exported K (an objective's own
    // normalisation, e.g. min-gain's, leaves a margin of about delta). Falls back to the design's.
    let margin_verification = match &exported_ctrl.h {
        Some(h) if exported_ctrl.passed => {
            let hb = linalg::norm2(h).max(1.0);
            let v = controller::solve(
                &problem,
                &controller::Mode::VerifyMaxMargin(exported_ctrl.k.clone(), hb),
            );
            v.passed.then_some(v)
        }
        _ => None,
    };
    let exported_ctrl = margin_verification.as_ref().unwrap_or(exported_ctrl);
    // (c) of docs/certificate.md, section 5, for both coupling orders of the master.
    let h_max = if exported_ctrl.k.len() == ns {
        let dt = ts_model::runtime::observer::DEFAULT_DT;
        let hm = |c| sampled::h_max_coupled(model, &tr, &exported_g.g1, &exported_ctrl.k, dt, c);
        Some((
            hm(sampled::Coupling::GaussSeidel),
            hm(sampled::Coupling::Jacobi),
        ))
    } else {
        None
    };
    let certificate = certificate::Certificate::new(
        model,
        &tr,
        &observer_data,
        &observer,
        exported_ctrl,
        &bounds,
        &failures,
        h_max,
    );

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
        observer_data,
        certificate,
        margin_verified: false,
        failures,
    };
    d.margin_verified = d.certificate.margin.is_some() && margin_verification.is_some();
    d.file.report = report::json(&d);
    Ok(d)
}

/// The observer conditions' data for the exported gains G1, G2 (docs/certificate.md, section 0).
fn observer_data(
    model: &TsModel,
    tr: &Transform,
    dom: &DominantModel,
    g: &ObserverGains,
    bounds: &BoundsReport,
    lambda: f64,
    opts: &DesignOptions,
) -> Result<observer::ObserverData, DesignError> {
    let (n1, ny) = (tr.n1, tr.ny);
    let tg2 = &tr.t * &g.g2;
    let mut want = DMatrix::zeros(n1 + ny, ny);
    want.rows_mut(n1, ny).fill_with_identity();
    if (&tg2 - &want).amax() > 1e-9 * g.g2.amax().max(1.0) {
        return Err(DesignError::Input(format!(
            "G2 = {} gives T G2 = {}, not [0; I]: the injection (19) would enter the unmeasured \
             error e_v^11 and no condition of the Theorem covers that",
            linalg::fmt_rows(&g.g2),
            linalg::fmt_rows(&tg2)
        )));
    }
    let tg1 = &tr.t * &g.g1;
    let b = &dom.blocks;
    let d12 = &b.a12 - tg1.rows(0, n1);
    let a_s = &b.a22 - tg1.rows(n1, ny);
    let k = bounds.used;
    let cr = linalg::norm2(&(&model.c * &model.r));
    let xi21 = match opts.reading {
        Reading::Sound if k.k1 == 0.0 || cr == 0.0 => 0.0,
        Reading::Sound => cr * k.k1 * bounds.y_max.unwrap_or(f64::INFINITY),
        Reading::Paper => 0.0,
    };
    Ok(observer::ObserverData {
        a11: b.a11.clone(),
        a21: b.a21.clone(),
        a_s,
        omega: tr.omega.clone(),
        k3e: k.k3 + linalg::norm2(&d12),
        k,
        xi21,
        lambda,
        alpha: model.design.alpha,
        delta: opts.delta,
        reading: opts.reading,
    })
}

/// In the sound reading every bound used must be proved.
fn bound_failures(b: &BoundsReport, reading: Reading) -> Vec<String> {
    if reading == Reading::Paper {
        return Vec::new();
    }
    b.rows
        .iter()
        .filter(|r| !r.proved)
        .map(|r| match r.computed {
            Some(c) => format!(
                "bound {} = {} ({:?}) is not proved: the proved upper bound is {c} ({})",
                r.name, r.used, r.origin, r.method
            ),
            None => format!(
                "bound {} = {} ({:?}) is not proved: {}",
                r.name,
                r.used,
                r.origin,
                if b.notes.is_empty() {
                    "it could not be computed".to_string()
                } else {
                    b.notes.join("; ")
                }
            ),
        })
        .collect()
}

fn observer_failures(o: &ObserverResult, b: &BoundsReport) -> Vec<String> {
    if o.passed {
        return Vec::new();
    }
    let first = o.first_failure.as_deref().unwrap_or("(47)");
    let why = if o.necessary.is_empty() {
        o.diagnosis.join("; ")
    } else {
        o.necessary.join("; ")
    };
    let mut out = vec![format!(
        "observer condition {first} fails ({}, bounds {:?}): {why}",
        o.solver_status, b.choice
    )];
    out.extend(o.checks.iter().filter(|c| !c.passed).map(|c| {
        format!(
            "observer re-check {}: {} = {:e}",
            c.name, c.requirement, c.value
        )
    }));
    out
}
