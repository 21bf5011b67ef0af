//! The failures of a design, in the proof's order: unproved bounds, the observer (47), the
//! controller (55)-(58) and the published K's verdict.

use crate::bounds::BoundsReport;
use crate::controller::ControllerResult;
use crate::observer::{ObserverResult, Reading};

pub(crate) fn infeasible_reason(ctrl: &ControllerResult, delta: f64, k8: f64) -> String {
    let mut reason = format!(
        "solver status {} ({:?}) with margin delta = {delta:e}, k8 = {k8}",
        ctrl.solver_status, ctrl.status
    );
    for n in &ctrl.notes {
        reason.push_str("; ");
        reason.push_str(n);
    }
    reason
}

/// The controller's failed re-checks and the published K's verdict.
pub(crate) fn collect_failures(
    ctrl: &ControllerResult,
    verification: Option<&ControllerResult>,
    lambda: f64,
    failures: &mut Vec<String>,
) {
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
    if let Some(v) = verification.filter(|v| !v.passed) {
        let bad: Vec<String> = v
            .checks
            .iter()
            .filter(|c| !c.passed)
            .map(|c| format!("{} = {:e}", c.name, c.value))
            .collect();
        failures.push(format!(
            "published K not certified at lambda = {lambda} ({}){}{}",
            v.solver_status,
            if bad.is_empty() { "" } else { ": " },
            bad.join(", ")
        ));
    }
}

/// In the sound reading every bound used must be proved.
pub(crate) fn bound_failures(b: &BoundsReport, reading: Reading) -> Vec<String> {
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

pub(crate) fn observer_failures(o: &ObserverResult, b: &BoundsReport) -> Vec<String> {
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
