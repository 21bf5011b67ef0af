//! Interpreter of tests/reliability/MISUSE.md (the same tables tests/reliability/misuse.py runs
//! through ctypes): brings a fresh instance into a state, makes one call ([`call`], one function
//! per FMI function family), checks the status, the logged message and that a failed call had no
//! effect.

mod call;
mod null;

pub use call::call;
pub use null::{call_null, call_on, dead_components};

use crate::api::{status_name, DISCARD, ERROR, OK};
use crate::inst::{Callbacks, Inst};
use crate::logger::Msg;
use crate::target::{Target, Ty, Var};
use fmi2_export::model_description::{Causality, Variability};
use fmi2_export::sys::*;
use std::collections::HashMap;

/// The matrix, read at compile time: documentation and test data in one file.
pub const MATRIX: &str = include_str!("../../../../tests/reliability/MISUSE.md");

/// States reachable through the FMI API (MISUSE.md, "States").
pub const STATES: [&str; 7] = [
    "instantiated",
    "init",
    "done",
    "done-stop",
    "failed",
    "terminated",
    "error",
];

/// The rows of the first table after the heading `## {section}`, header and rule dropped.
pub fn table(section: &str, nth: usize) -> Vec<Vec<String>> {
    let start = MATRIX
        .find(&format!("## {section}\n"))
        .unwrap_or_else(|| panic!("MISUSE.md has no section {section}"));
    let body = &MATRIX[start..];
    let body = &body[..body[3..].find("\n## ").map_or(body.len(), |e| e + 3)];
    let mut tables: Vec<Vec<Vec<String>>> = Vec::new();
    let mut in_table = false;
    for line in body.lines() {
        if line.starts_with('|') {
            if !in_table {
                tables.push(Vec::new());
                in_table = true;
            }
            let cells: Vec<String> = line
                .trim()
                .trim_matches('|')
                .split(" | ")
                .map(|c| c.trim().to_string())
                .collect();
            tables.last_mut().unwrap().push(cells);
        } else {
            in_table = false;
        }
    }
    let t = tables.into_iter().nth(nth).expect("table");
    t.into_iter().skip(2).collect()
}

/// One row of the "Arguments" table.
#[derive(Clone, Debug)]
pub struct Case {
    pub name: String,
    pub state: String,
    pub func: String,
    pub args: HashMap<String, String>,
    pub returns: String,
    pub logs: String,
    pub after: String,
}

pub fn cases() -> Vec<Case> {
    table("Arguments", 0)
        .into_iter()
        .map(|r| {
            let mut words = r[2].split_whitespace();
            let func = words.next().unwrap().to_string();
            let args = words
                .map(|w| {
                    let (k, v) = w
                        .split_once('=')
                        .unwrap_or_else(|| panic!("bad argument {w}"));
                    (k.to_string(), v.to_string())
                })
                .collect();
            Case {
                name: r[0].clone(),
                state: r[1].clone(),
                func,
                args,
                returns: r[3].clone(),
                logs: r[4].clone(),
                after: r[5].clone(),
            }
        })
        .collect()
}

/// (function, states where it is allowed) of the "Call sequence" table.
pub fn allowed() -> Vec<(String, Vec<String>)> {
    table("Call sequence", 0)
        .into_iter()
        .map(|r| {
            let states = r.get(1).map_or(vec![], |s| {
                s.split_whitespace().map(str::to_string).collect()
            });
            (r[0].clone(), states)
        })
        .collect()
}

/// The recipe that makes `state` reachable for `identifier`: (variable, value) pairs.
pub fn recipe(identifier: &str, state: &str) -> Option<Vec<(String, f64)>> {
    table("States", 1)
        .into_iter()
        .find(|r| r[0] == identifier && r[1] == state)
        .map(|r| {
            r[2].split(';')
                .map(|a| {
                    let (n, v) = a.split_once(" = ").expect("name = value");
                    (n.trim().to_string(), v.trim().parse().unwrap())
                })
                .collect()
        })
}

pub const H: f64 = 1e-3;

/// A fresh instance in `state`, or None if the state is not reachable for this FMU.
pub fn bring(t: &Target, state: &str) -> Option<Inst> {
    let i = t.instance("misuse");
    match state {
        "instantiated" => {}
        "init" => {
            assert_eq!(i.setup(0.0, None), OK);
            assert_eq!(i.enter_init(), OK);
        }
        "done" | "done-stop" | "failed" | "terminated" | "error" => {
            i.initialize((state == "done-stop").then_some(2.0 * H));
            assert_eq!(i.advance(H), OK, "{:?}", i.messages());
            match state {
                "failed" => {
                    let ins = t.real_inputs();
                    assert_eq!(i.set_reals(&ins, &vec![f64::MAX; ins.len()]), OK);
                    assert_eq!(i.advance(H), DISCARD, "{:?}", i.messages());
                }
                "terminated" => assert_eq!(i.terminate(), OK),
                "error" => {
                    let r = recipe(t.identifier, "error")?;
                    for (name, v) in r {
                        assert_eq!(
                            i.set_reals(&[t.vr_of(&name)], &[v]),
                            OK,
                            "{:?}",
                            i.messages()
                        );
                    }
                    assert_eq!(i.advance(H), ERROR, "{:?}", i.messages());
                }
                _ => {}
            }
        }
        _ => panic!("unknown state {state}"),
    }
    i.clear();
    Some(i)
}

/// The outcome of one call.
#[derive(Debug, PartialEq)]
pub enum Outcome {
    Status(fmi2Status),
    Instance,
    Null,
    Void,
}

impl Outcome {
    pub fn describe(&self) -> String {
        match self {
            Outcome::Status(s) => status_name(*s).to_string(),
            Outcome::Instance => "instance".into(),
            Outcome::Null => "NULL".into(),
            Outcome::Void => "void".into(),
        }
    }
}

/// Why a case was not run for this FMU.
#[derive(Debug)]
pub struct Skip(pub String);

pub(crate) fn ty_of(func: &str) -> Ty {
    if func.contains("Real") {
        Ty::Real
    } else if func.contains("Integer") {
        Ty::Integer
    } else if func.contains("Boolean") {
        Ty::Boolean
    } else {
        Ty::String
    }
}

pub(crate) fn class_vr(t: &Target, class: &str, ty: Ty) -> Result<u32, Skip> {
    let max = t.vars.iter().map(|v| v.vr).max().unwrap_or(0);
    let of = |pred: &dyn Fn(&Var) -> bool| {
        t.vars
            .iter()
            .find(|v| v.ty == ty && pred(v))
            .map(|v| v.vr)
            .ok_or_else(|| Skip(format!("no {ty:?} variable of class {class}")))
    };
    match class {
        "INPUT" => of(&|v| v.causality == Causality::Input),
        "OUTPUT" => of(&|v| v.causality == Causality::Output),
        "TUNABLE" => {
            of(&|v| v.causality == Causality::Parameter && v.variability == Variability::Tunable)
        }
        "FIXED" => {
            of(&|v| v.causality == Causality::Parameter && v.variability == Variability::Fixed)
        }
        "UNKNOWN" => Ok(max + 1000),
        "OTHER_TYPE" => t
            .vars
            .iter()
            .find(|v| v.ty != ty && !t.vars.iter().any(|w| w.ty == ty && w.vr == v.vr))
            .map(|v| v.vr)
            .ok_or_else(|| Skip(format!("every value reference is also a {ty:?}"))),
        _ => panic!("unknown value reference class {class}"),
    }
}

pub(crate) fn parse_f64(s: &str, time: f64) -> f64 {
    match s {
        "nan" => f64::NAN,
        "inf" => f64::INFINITY,
        "-inf" => f64::NEG_INFINITY,
        _ => {
            if let Some(rest) = s.strip_prefix('T') {
                if rest.is_empty() {
                    return time;
                }
                return time + rest.parse::<f64>().unwrap();
            }
            s.parse().unwrap_or_else(|_| panic!("bad number {s}"))
        }
    }
}

pub(crate) fn list(s: &str) -> Vec<String> {
    s.trim_matches(|c| c == '[' || c == ']')
        .split(',')
        .map(|x| x.trim_matches('"').to_string())
        .collect()
}

pub(crate) fn status_kind(s: &str) -> fmi2StatusKind {
    match s {
        "DoStepStatus" => fmi2StatusKind_fmi2DoStepStatus,
        "PendingStatus" => fmi2StatusKind_fmi2PendingStatus,
        "LastSuccessfulTime" => fmi2StatusKind_fmi2LastSuccessfulTime,
        "Terminated" => fmi2StatusKind_fmi2Terminated,
        _ => panic!("unknown status kind {s}"),
    }
}

/// Runs `case` on `t`: the outcome and the messages logged during the call.
pub fn run(t: &Target, case: &Case) -> Result<(Outcome, Vec<Msg>), Skip> {
    if case.func == "fmi2Instantiate" {
        return Ok(instantiate(t, &case.args));
    }
    let inst =
        bring(t, &case.state).ok_or_else(|| Skip(format!("state {} not reachable", case.state)))?;
    let before = inst.real_bits(&t.all_reals());
    let outcome = call(t, &inst, &case.func, &case.args)?;
    let msgs = inst.messages();
    if case.after == "same" || case.after == "values" {
        let after = inst.real_bits(&t.all_reals());
        assert_eq!(
            before, after,
            "{}: values changed by a call that must have no effect",
            case.name
        );
        if case.after == "same" && case.state == "done" {
            let i = inst;
            let st = i.advance(H);
            assert_eq!(
                st,
                OK,
                "{}: a valid step after the call: {:?}",
                case.name,
                i.messages()
            );
        }
    }
    Ok((outcome, msgs))
}

fn instantiate(t: &Target, a: &HashMap<String, String>) -> (Outcome, Vec<Msg>) {
    let unquote = |s: &str| s.trim_matches('"').to_string();
    let name = match a.get("name").map(String::as_str) {
        Some("NULL") => None,
        Some(s) => Some(unquote(s)),
        None => Some("misuse".to_string()),
    };
    let guid = match a.get("guid").map(String::as_str) {
        Some("NULL") => None,
        Some(s) => Some(unquote(s)),
        None => Some(t.guid.clone()),
    };
    let kind = match a.get("type").map(String::as_str) {
        Some("ModelExchange") => fmi2Type_fmi2ModelExchange,
        _ => fmi2Type_fmi2CoSimulation,
    };
    let res = a.get("resources").map(|s| unquote(s));
    let (inst, msgs) = Inst::create(
        &t.api,
        name.as_deref(),
        kind,
        guid.as_deref(),
        res.as_deref(),
        Callbacks {
            no_functions: a.get("functions").map(String::as_str) == Some("NULL"),
            no_logger: a.get("logger").map(String::as_str) == Some("NULL"),
            logging_off: false,
        },
    );
    let outcome = if inst.is_some() {
        Outcome::Instance
    } else {
        Outcome::Null
    };
    (outcome, msgs)
}

/// Runs the whole matrix on `t`; returns (cases run, cases skipped with reasons) and panics
/// with every failing case listed.
pub fn run_all(t: &Target) -> (usize, Vec<String>) {
    let mut failures = Vec::new();
    let mut skipped = Vec::new();
    let mut ran = 0;
    // Call sequence: every function in every reachable state.
    for (func, ok_states) in allowed() {
        for state in STATES {
            let Some(inst) = bring(t, state) else {
                skipped.push(format!("{func} in {state}: not reachable"));
                continue;
            };
            let outcome = call(t, &inst, &func, &HashMap::new());
            let Ok(Outcome::Status(s)) = outcome else {
                skipped.push(format!("{func} in {state}: {outcome:?}"));
                continue;
            };
            ran += 1;
            let illegal = inst
                .messages()
                .iter()
                .any(|m| m.status == ERROR && m.text.contains("Illegal call sequence"));
            // done-stop is StepComplete too.
            let fmi_state = if state == "done-stop" { "done" } else { state };
            let allowed_here = ok_states.iter().any(|s| s == fmi_state);
            if allowed_here && illegal {
                failures.push(format!(
                    "{func} in {state}: refused as an illegal call sequence"
                ));
            }
            if !allowed_here && (s != ERROR || !illegal) {
                failures.push(format!(
                    "{func} in {state}: returned {} without logging an illegal call sequence ({:?})",
                    status_name(s),
                    inst.messages()
                ));
            }
        }
        // NULL, freed and foreign components: fmi2Error, and nothing happens to anything.
        let mut foreign = [0u64; 64];
        let (dead, live) = dead_components(t, &mut foreign);
        for (what, c) in dead {
            ran += 1;
            if let Some(s) = call_on(t, &func, c) {
                if s != ERROR {
                    failures.push(format!(
                        "{func}({what} component): returned {}",
                        status_name(s)
                    ));
                }
            }
        }
        if foreign.iter().any(|&w| w != 0) {
            failures.push(format!(
                "{func}: wrote into foreign memory passed as the component"
            ));
        }
        if let Some(i) = live.iter().find(|i| !i.messages().is_empty()) {
            failures.push(format!(
                "{func} on a freed component reached a live instance: {:?}",
                i.messages()
            ));
        }
    }
    // fmi2FreeInstance on each (a second free for the freed one) returns without effect.
    let mut foreign = [0u64; 64];
    let (dead, live) = dead_components(t, &mut foreign);
    for (_, c) in dead {
        call_on(t, "fmi2FreeInstance", c);
    }
    for i in &live {
        assert_eq!(
            i.setup(0.0, None),
            OK,
            "a second free freed a live instance"
        );
    }
    for case in cases() {
        match run(t, &case) {
            Err(Skip(why)) => skipped.push(format!("{}: {why}", case.name)),
            Ok((outcome, msgs)) => {
                ran += 1;
                if outcome.describe() != case.returns {
                    failures.push(format!(
                        "{}: returned {}, documented {} ({msgs:?})",
                        case.name,
                        outcome.describe(),
                        case.returns
                    ));
                    continue;
                }
                if let Some(bad) = msgs.iter().find(|m| m.format != "%s") {
                    failures.push(format!(
                        "{}: logged with format {:?}",
                        case.name, bad.format
                    ));
                }
                if case.logs != "-" {
                    let want = match outcome {
                        Outcome::Status(s) => s,
                        _ => ERROR,
                    };
                    if !msgs
                        .iter()
                        .any(|m| m.status == want && m.text.contains(&case.logs))
                    {
                        failures.push(format!(
                            "{}: no {} message containing {:?} ({msgs:?})",
                            case.name,
                            status_name(want),
                            case.logs
                        ));
                    }
                } else if matches!(outcome, Outcome::Status(s) if s == ERROR)
                    && !msgs.iter().any(|m| m.status == ERROR)
                {
                    failures.push(format!("{}: fmi2Error without a message", case.name));
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{}: {} of {ran} misuse cases differ from tests/reliability/MISUSE.md:\n{}",
        t.identifier,
        failures.len(),
        failures.join("\n")
    );
    (ran, skipped)
}
