//! [`design`] as named steps, in the proof's order: sizes, transformation, bounds, observer,
//! controller, published gains, the gain sets, failures, certificate, assembly.

use crate::bounds::{self, BoundsChoice, BoundsReport};
use crate::controller::{self, ControllerProblem, ControllerResult, ControllerTask};
use crate::failures::{bound_failures, collect_failures, infeasible_reason, observer_failures};
use crate::linalg::{self, to_rows};
use crate::observer::{self, ObserverData, ObserverGains, ObserverResult, Reading};
use crate::transform::{DominantModel, Transform};
use crate::{certificate, report, sampled, size, Design, DesignError, DesignOptions, MarginSolve};
use crate::{Stage, MARGIN_RESOLVE_MAX_ROWS};
use nalgebra::DMatrix;
use std::time::Instant;
use ts_model::design_file::{digest, ControllerGains, DesignFile, GainSource, FORMAT};
use ts_model::model::{Objective, PublishedGains};
use ts_model::TsModel;

/// Design the observer (32)/(47) and the controller (55)-(58) for `model`.
///
/// Errors: the model does not fit the method (no T of (10), sizes), its SDP would need more
/// memory than [`DesignOptions::max_memory_gb`], the bounds cannot be evaluated, or the
/// controller LMIs have no solution. A design whose observer conditions or re-checks fail is
/// returned with [`Design::passed`] false (the CLI must exit non-zero).
pub fn design(model: &TsModel, opts: &DesignOptions) -> Result<Design, DesignError> {
    let mut front = front_end(model, opts)?;
    let problem = controller_problem(model, &front.tr, front.lambda, front.bounds.used.k8, opts);
    let objective = opts.objective.unwrap_or(model.design.objective);
    let ctrl = solve_controller(&problem, objective);
    front.clock.lap("controller (55)-(58)");

    let lambda = front.lambda;
    let mut failures = bound_failures(&front.bounds, opts.reading);
    failures.extend(observer_failures(&front.observer, &front.bounds));
    if !ctrl.status.has_solution() {
        let reason = infeasible_reason(&ctrl, opts.delta, front.bounds.used.k8);
        if failures.is_empty() {
            return Err(DesignError::ControllerInfeasible { lambda, reason });
        }
        // The observer (earlier in the proof) already fails: report it first.
        failures.push(format!(
            "controller LMIs (55)-(58) at lambda = {lambda}: {reason}"
        ));
    }
    let verification = verify_published(model, &problem, opts)?;
    front.clock.lap("published K verified");
    collect_failures(&ctrl, verification.as_ref(), lambda, &mut failures);
    Ok(certify(
        model,
        opts,
        &problem,
        front,
        ctrl,
        verification,
        failures,
    ))
}

/// The steps before the controller: sizes, T (10), the dominant model, (32), the bounds, (47).
struct FrontEnd {
    clock: Clock,
    lambda: f64,
    a_s: DMatrix<f64>,
    tr: Transform,
    dom: DominantModel,
    g: ObserverGains,
    published_g: ObserverGains,
    bounds: BoundsReport,
    observer_data: ObserverData,
    observer: ObserverResult,
}

fn front_end(model: &TsModel, opts: &DesignOptions) -> Result<FrontEnd, DesignError> {
    let mut clock = Clock::default();
    let (lambda, a_s) = check_sizes(model, opts)?;
    let tr = Transform::new(&model.c, &model.r)?;
    let dom = DominantModel::new(model, &tr)?;
    let g = observer::gains(&tr, &dom.blocks, &a_s);
    clock.lap("sizes, T (10), dominant model, (32)");

    let bounds = choose_bounds(model, &tr, &dom, opts)?;
    clock.lap("bounds a posteriori");

    let published_g = published_observer_gains(model, &g)?;
    let exported_g = if opts.use_published_gains {
        &published_g
    } else {
        &g
    };
    let observer_data = observer_data(model, &tr, &dom, exported_g, &bounds, lambda, opts)?;
    let observer = observer::solve(&observer_data);
    clock.lap("observer (47)");
    Ok(FrontEnd {
        clock,
        lambda,
        a_s,
        tr,
        dom,
        g,
        published_g,
        bounds,
        observer_data,
        observer,
    })
}

/// The data of (55)-(58) for `model` with the design's T, lambda and k8.
pub fn controller_problem(
    model: &TsModel,
    tr: &Transform,
    lambda: f64,
    k8: f64,
    opts: &DesignOptions,
) -> ControllerProblem {
    ControllerProblem {
        rules: model
            .rules
            .iter()
            .map(|r| (r.a.clone(), r.b.clone()))
            .collect(),
        t: tr.t.clone(),
        w: tr.w.clone(),
        lambda,
        k8,
        delta: opts.delta,
        block22: opts.block22,
    }
}

/// The exported gains, the certificate's H, mu (the design's own or the max-margin re-solve's,
/// [`MarginSolve`]), h_max, the certificate and the report.
fn certify(
    model: &TsModel,
    opts: &DesignOptions,
    problem: &ControllerProblem,
    mut f: FrontEnd,
    mut ctrl: ControllerResult,
    mut verification: Option<ControllerResult>,
    failures: Vec<String>,
) -> Design {
    let exported_g = if opts.use_published_gains {
        &f.published_g
    } else {
        &f.g
    };
    let p21 = f.observer.p21_for_runtime(&f.observer_data.a_s);
    let (gains, alternatives) = gain_sets(model, opts, &f.g, &f.published_g, &ctrl.k, &p21);
    let exported_ctrl = if opts.use_published_gains {
        verification.as_mut().expect("verified above")
    } else {
        &mut ctrl
    };
    let margin_verification = margin_step(problem, exported_ctrl, opts.margin);
    f.clock.lap("margin of the exported K");
    let exported_ctrl = margin_verification.as_ref().unwrap_or(exported_ctrl);
    let h_max = sampling_limits(model, &f.tr, exported_g, exported_ctrl);
    f.clock.lap("h_max of the sampled loop");
    let certificate = certificate::Certificate::new(
        model,
        &f.tr,
        &f.observer_data,
        &f.observer,
        exported_ctrl,
        &f.bounds,
        &failures,
        h_max,
    );
    let margin_verified = certificate.margin.is_some() && margin_verification.is_some();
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
        lambda: f.lambda,
        transform: f.tr,
        dominant: f.dom,
        a_s: f.a_s,
        gains32: f.g,
        bounds: f.bounds,
        observer: f.observer,
        controller: ctrl,
        verification,
        observer_data: f.observer_data,
        certificate,
        margin_verified,
        margin_verification,
        failures,
        profile: Vec::new(),
    };
    d.file.report = report::json(&d);
    f.clock.lap("certificate and report");
    d.profile = f.clock.stages;
    d
}

/// Wall time of each step, for [`Design::profile`].
#[derive(Default)]
struct Clock {
    last: Option<Instant>,
    stages: Vec<Stage>,
}

impl Clock {
    fn lap(&mut self, name: &'static str) {
        let now = Instant::now();
        // The first lap starts when the clock is first read: at the start of design().
        let start = *self.last.get_or_insert(now);
        self.stages.push(Stage {
            name,
            seconds: (now - start).as_secs_f64(),
        });
        self.last = Some(now);
    }
}

/// Shapes, lambda and the SDP size guard; returns lambda and A_j^s.
fn check_sizes(model: &TsModel, opts: &DesignOptions) -> Result<(f64, DMatrix<f64>), DesignError> {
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
    size::check(model, opts)?;
    Ok((lambda, a_s))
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

/// Computed where they can be (k2..k5 always: vertices), stated elsewhere.
fn choose_bounds(
    model: &TsModel,
    tr: &Transform,
    dom: &DominantModel,
    opts: &DesignOptions,
) -> Result<BoundsReport, DesignError> {
    let choice = opts.bounds.unwrap_or(BoundsChoice::Computed);
    let computed = bounds::compute(model, tr, dom)?;
    Ok(bounds::compare(&model.bounds, &computed, choice))
}

/// The model's published G1, G2 where given, else those of (32).
fn published_observer_gains(
    model: &TsModel,
    g: &ObserverGains,
) -> Result<ObserverGains, DesignError> {
    let (nx, ny) = (model.nx(), model.ny());
    let mut out = g.clone();
    if let Some(p) = &model.published {
        if let Some(g1) = &p.g1 {
            check_shape("published G1", g1, (nx, ny))?;
            out.g1 = g1.clone();
        }
        if let Some(g2) = &p.g2 {
            check_shape("published G2", g2, (nx, ny))?;
            out.g2 = g2.clone();
        }
    }
    Ok(out)
}

/// (55)-(58) with the objective; when the objective's normalisation (H >= I, H <= 100 I) is
/// what is infeasible, the feasibility problem instead (with a note).
fn solve_controller(problem: &ControllerProblem, objective: Objective) -> ControllerResult {
    let ctrl = controller::solve(problem, &ControllerTask::Synthesize(objective));
    if ctrl.status.has_solution() || objective == Objective::Feasibility {
        return ctrl;
    }
    let mut feas = controller::solve(problem, &ControllerTask::Synthesize(Objective::Feasibility));
    if !feas.status.has_solution() {
        return ctrl;
    }
    feas.notes.push(format!(
        "objective {} had no solution ({}): its normalisation is infeasible; used feasibility",
        controller::objective_name(objective),
        ctrl.solver_status
    ));
    feas
}

/// The published K_l verified at lambda, when asked for (or exported).
fn verify_published(
    model: &TsModel,
    problem: &ControllerProblem,
    opts: &DesignOptions,
) -> Result<Option<ControllerResult>, DesignError> {
    if !(opts.verify_gains || opts.use_published_gains) {
        return Ok(None);
    }
    let p = published_k(model)?;
    Ok(Some(controller::solve(
        problem,
        &ControllerTask::Verify(p.k.clone()),
    )))
}

/// The published gains, with one K_l of the right shape per rule.
fn published_k(model: &TsModel) -> Result<&PublishedGains, DesignError> {
    let (nx, nu, ns) = (model.nx(), model.nu(), model.s());
    let p = model.published.as_ref().ok_or_else(|| {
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
    Ok(p)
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

/// The gains exported and the alternatives written next to them (designed vs published).
fn gain_sets(
    model: &TsModel,
    opts: &DesignOptions,
    g: &ObserverGains,
    published_g: &ObserverGains,
    designed_k: &[DMatrix<f64>],
    p21: &DMatrix<f64>,
) -> (ControllerGains, Vec<ControllerGains>) {
    let alpha = model.design.alpha;
    let designed = controller_gains(GainSource::Designed, g, designed_k, alpha, p21);
    let published = match &model.published {
        Some(p) if p.k.len() == model.s() => Some(controller_gains(
            GainSource::Published,
            published_g,
            &p.k,
            alpha,
            p21,
        )),
        _ => None,
    };
    if opts.use_published_gains {
        (
            published.expect("checked by verify_published"),
            vec![designed],
        )
    } else {
        (designed, published.into_iter().collect())
    }
}

/// The certificate's H, mu: the largest margin for the exported K (an objective's own
/// normalisation, e.g. min-gain's, leaves a margin of about delta), when `choice` asks for the
/// re-solve. None: the certificate uses the design's own H, mu, and a note on `exported` says so.
fn margin_step(
    problem: &ControllerProblem,
    exported: &mut ControllerResult,
    choice: MarginSolve,
) -> Option<ControllerResult> {
    exported.h.as_ref().filter(|_| exported.passed)?;
    let rows = exported.full_rows;
    let resolve = match choice {
        MarginSolve::Auto => rows <= MARGIN_RESOLVE_MAX_ROWS,
        MarginSolve::Always => true,
        MarginSolve::Never => false,
    };
    if !resolve {
        exported.notes.push(format!(
            "margin: no max-margin re-solve ({rows} rows, option {choice:?}); the certificate's \
             H, mu and margin are this solution's own, re-checked"
        ));
        return None;
    }
    verify_margin(problem, exported)
}

/// The max-margin verification of the exported K (a second SDP as large as the controller's).
fn verify_margin(
    problem: &ControllerProblem,
    exported: &ControllerResult,
) -> Option<ControllerResult> {
    let h = exported.h.as_ref().filter(|_| exported.passed)?;
    let hb = linalg::norm2(h).max(1.0);
    let v = controller::solve(
        problem,
        &ControllerTask::VerifyMaxMargin(exported.k.clone(), hb),
    );
    v.passed.then_some(v)
}

/// (c) of docs/certificate.md, section 5, for both coupling orders of the master.
fn sampling_limits(
    model: &TsModel,
    tr: &Transform,
    g: &ObserverGains,
    ctrl: &ControllerResult,
) -> Option<(Option<f64>, Option<f64>)> {
    if ctrl.k.len() != model.s() {
        return None;
    }
    let dt = ts_model::runtime::observer::DEFAULT_DT;
    let sampled_loop = sampled::SampledLoop {
        model,
        tr,
        g1: &g.g1,
        k: &ctrl.k,
        dt,
    };
    Some(sampled_loop.h_max_both())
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
) -> Result<ObserverData, DesignError> {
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
    Ok(ObserverData {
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
