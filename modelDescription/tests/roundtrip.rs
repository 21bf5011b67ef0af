//! Renders small tables and parses them back with fmi-schema (an independent FMI 2.0 reader).

use fmi_schema::fmi2::{self as schema, Fmi2ModelDescription, ScalarVariableElement};
use model_description::*;
use std::str::FromStr;

mod common;
use common::{info, table};

fn rendered() -> (String, Fmi2ModelDescription) {
    let mut i = info();
    i.guid = model_guid(&i, &table(), &[b"design bytes"]).unwrap();
    let xml = render(&i, &table()).unwrap();
    let md = Fmi2ModelDescription::from_str(&xml).unwrap_or_else(|e| panic!("{e:?}\n{xml}"));
    (xml, md)
}

#[test]
fn variables_parse_back_with_their_attributes() {
    let (_, md) = rendered();
    let t = table();
    assert_eq!(md.fmi_version, "2.0");
    assert_eq!(md.model_name, "Lag & <friends>");
    assert_eq!(
        md.description.as_deref(),
        Some("first-order lag \"y' = (u - y)/tau\"")
    );
    assert_eq!(md.variable_naming_convention.as_deref(), Some("structured"));
    let vars = &md.model_variables.variables;
    assert_eq!(vars.len(), t.len());
    for (got, want) in vars.iter().zip(&t) {
        assert_eq!(got.name, want.name);
        assert_eq!(got.value_reference, want.value_reference, "{}", want.name);
        assert_eq!(
            got.causality.to_string(),
            want.causality.as_str(),
            "{}",
            want.name
        );
        assert_eq!(
            got.variability.map(|v| v.to_string()).as_deref(),
            Some(want.variability.as_str())
        );
        assert_eq!(
            got.initial.as_ref().map(|i| i.to_string()),
            want.initial.map(|i| i.as_str().to_string())
        );
        assert_eq!(got.description, want.description, "{}", want.name);
        match (&got.elem, want.start_value()) {
            (ScalarVariableElement::Real(r), Some(Start::Real(s))) => {
                assert_eq!(
                    r.start.map(f64::to_bits),
                    Some(s.to_bits()),
                    "{}",
                    want.name
                )
            }
            (ScalarVariableElement::Real(r), None) => assert_eq!(r.start, None, "{}", want.name),
            (ScalarVariableElement::Integer(i), Some(Start::Integer(s))) => {
                assert_eq!(i.start, Some(s))
            }
            (ScalarVariableElement::Boolean(b), Some(Start::Boolean(s))) => {
                assert_eq!(b.start, Some(s))
            }
            (e, s) => panic!("{}: element {e:?} vs start {s:?}", want.name),
        }
    }
    assert_eq!(vars[9].name, "K[1,1]");
    assert_eq!(vars[10].name, "K[1,2]");
}

#[test]
fn model_structure_has_one_based_indices_and_dependencies() {
    let (_, md) = rendered();
    let s = &md.model_structure;
    let pairs = |unknowns: &[schema::Fmi2VariableDependency]| -> Vec<(u32, Vec<u32>)> {
        unknowns
            .iter()
            .map(|u| (u.index, u.dependencies.clone()))
            .collect()
    };
    let outputs = pairs(&s.outputs.unknowns);
    // y (index 2) depends on nothing, v (5) on u (1), saturated (8) has no dependencies attribute.
    assert_eq!(outputs, [(2, vec![]), (5, vec![1]), (8, vec![])]);
    let initial = pairs(&s.initial_unknowns.unknowns);
    // Outputs with initial calculated (y, v) and the calculated parameter gain; not the exact output.
    assert_eq!(initial, [(2, vec![3]), (5, vec![]), (6, vec![4])]);
}

#[test]
fn omitted_and_empty_dependencies_are_distinguished_in_the_text() {
    let (xml, _) = rendered();
    assert!(
        xml.contains("<Unknown index=\"2\" dependencies=\"\"/>"),
        "{xml}"
    );
    assert!(xml.contains("<Unknown index=\"8\"/>"), "{xml}");
}

#[test]
fn model_level_sections() {
    let (xml, md) = rendered();
    let cs = md.co_simulation.as_ref().unwrap();
    assert_eq!(cs.model_identifier, "lag");
    assert_eq!(cs.can_handle_variable_communication_step_size, Some(true));
    assert_eq!(cs.can_get_and_set_fmu_state, Some(true));
    assert_eq!(cs.can_serialize_fmu_state, Some(true));
    assert_eq!(cs.needs_execution_tool, Some(false));
    assert!(md.model_exchange.is_none());
    let de = md.default_experiment.as_ref().unwrap();
    assert_eq!(
        (de.start_time, de.stop_time, de.tolerance, de.step_size),
        (Some(0.0), Some(10.0), Some(1e-7), Some(0.01))
    );
    let cats: Vec<&str> = md
        .log_categories
        .as_ref()
        .unwrap()
        .categories
        .iter()
        .map(|c| c.name.as_str())
        .collect();
    assert_eq!(cats, LOG_CATEGORIES.iter().map(|c| c.0).collect::<Vec<_>>());
    let units = &md.unit_definitions.as_ref().unwrap().units;
    assert_eq!(units.len(), 2);
    assert_eq!(
        units[0].base_unit,
        Some(schema::BaseUnit {
            s: Some(1),
            ..Default::default()
        })
    );
    let mm = &units[1].display_unit;
    assert_eq!((mm.len(), mm[0].name.as_str()), (1, "mm"));
    assert_eq!((mm[0].factor, mm[0].offset), (Some(1000.0), None));
    assert!(
        xml.contains(r#"<Real unit="m" displayUnit="mm" start="0.0"/>"#),
        "{xml}"
    );
    assert!(xml.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription"));
    assert!(
        md.guid.starts_with('{') && md.guid.len() == 38,
        "{}",
        md.guid
    );
}

#[test]
fn text_with_markup_characters_round_trips() {
    let (xml, md) = rendered();
    assert!(!xml.contains("<friends>"));
    assert_eq!(
        md.model_variables.variables[8].description.as_deref(),
        Some("state with tab\tand newline\n")
    );
}

#[test]
fn no_empty_sections() {
    let mut i = ModelInfo::new("m", "m");
    i.guid = "{g}".into();
    i.log_categories.clear();
    let vars = [ScalarVariable::real("p", 0).parameter().start(1.0)];
    let xml = render(&i, &vars).unwrap();
    for tag in [
        "UnitDefinitions",
        "LogCategories",
        "DefaultExperiment",
        "Outputs",
        "InitialUnknowns",
    ] {
        assert!(!xml.contains(tag), "{tag} in\n{xml}");
    }
    Fmi2ModelDescription::from_str(&xml).unwrap();
}

#[test]
fn same_table_same_bytes_and_guid_tracks_table_and_data() {
    let (a, _) = rendered();
    let (b, _) = rendered();
    assert_eq!(a, b);
    let g = |t: &[ScalarVariable], data: &[u8]| model_guid(&info(), t, &[data]).unwrap();
    let base = g(&table(), b"design bytes");
    assert_eq!(base, g(&table(), b"design bytes"));
    assert_ne!(base, g(&table(), b"design bytez"));
    let mut t = table();
    t[3] = ScalarVariable::real("tau", 3)
        .tunable_parameter()
        .start(0.2)
        .min(1e-3)
        .max(1e300)
        .unit("s");
    assert_ne!(base, g(&t, b"design bytes"));
    assert!(a.contains(&format!("guid=\"{base}\"")));
}

fn problems(info: &ModelInfo, vars: &[ScalarVariable]) -> Vec<Problem> {
    validate(info, vars).err().map(|e| e.0).unwrap_or_default()
}

#[test]
fn illegal_triples_are_rejected() {
    let i = ModelInfo::new("m", "m");
    let bad = [
        ScalarVariable::real("a", 0)
            .causality(Causality::Parameter)
            .variability(Variability::Continuous)
            .start(1.0),
        ScalarVariable::real("b", 1)
            .input()
            .variability(Variability::Fixed)
            .start(1.0),
        ScalarVariable::real("c", 2)
            .causality(Causality::Independent)
            .variability(Variability::Fixed),
        ScalarVariable::real("d", 3)
            .calculated_parameter()
            .variability(Variability::Constant),
    ];
    for v in bad {
        let p = problems(&i, std::slice::from_ref(&v));
        assert!(
            matches!(p.as_slice(), [Problem::IllegalPair { .. }]),
            "{}: {p:?}",
            v.name
        );
    }
    let bad_initial = [
        ScalarVariable::real("u", 0)
            .input()
            .initial(Initial::Exact)
            .start(0.0),
        ScalarVariable::real("p", 1)
            .parameter()
            .initial(Initial::Calculated),
        ScalarVariable::real("c", 2)
            .output()
            .variability(Variability::Constant)
            .initial(Initial::Approx)
            .start(1.0),
        ScalarVariable::real("l", 3)
            .variability(Variability::Fixed)
            .initial(Initial::Exact)
            .start(1.0),
    ];
    for v in bad_initial {
        let p = problems(&i, std::slice::from_ref(&v));
        assert!(
            p.iter()
                .any(|p| matches!(p, Problem::IllegalInitial { .. })),
            "{}: {p:?}",
            v.name
        );
    }
    let msg = problems(
        &i,
        &[ScalarVariable::real("u", 0)
            .input()
            .initial(Initial::Exact)
            .start(0.0)],
    )[0]
    .to_string();
    assert!(
        msg.contains("\"u\"") && msg.contains("initial must be omitted"),
        "{msg}"
    );
    let n = ScalarVariable::integer("n", 0)
        .output()
        .variability(Variability::Continuous);
    assert!(matches!(
        problems(&i, &[n]).as_slice(),
        [Problem::ContinuousNonReal { .. }]
    ));
}

#[test]
fn start_values_required_and_forbidden_where_the_spec_says() {
    let i = ModelInfo::new("m", "m");
    // (variable, true: a start value is required and missing; false: one is given but forbidden)
    for (v, missing) in [
        (ScalarVariable::real("u", 0).input(), true),
        (ScalarVariable::real("p", 0).parameter(), true),
        (ScalarVariable::real("x", 0).initial(Initial::Approx), true),
        (
            ScalarVariable::real("k", 0).variability(Variability::Constant),
            true,
        ),
        (ScalarVariable::real("y", 0).output().start(1.0), false),
        (
            ScalarVariable::real("t", 0)
                .causality(Causality::Independent)
                .start(0.0),
            false,
        ),
    ] {
        let found = problems(&i, std::slice::from_ref(&v));
        let expected = match found.as_slice() {
            [Problem::MissingStart { .. }] => missing,
            [Problem::UnexpectedStart { .. }] => !missing,
            _ => false,
        };
        assert!(expected, "{}: {found:?}", v.name);
    }
}

#[test]
fn duplicates_units_ranges_and_dependencies() {
    let i = ModelInfo::new("m", "m");
    let dup = [
        ScalarVariable::real("a", 0).parameter().start(1.0),
        ScalarVariable::real("a", 1).parameter().start(1.0),
        ScalarVariable::real("b", 1).parameter().start(1.0),
        ScalarVariable::integer("c", 1).parameter().start(1), // same vr, other type: legal
    ];
    let p = problems(&i, &dup);
    assert_eq!(p.len(), 2, "{p:?}");
    assert!(matches!(&p[0], Problem::DuplicateName { name, count: 2 } if name == "a"));
    assert!(
        matches!(&p[1], Problem::DuplicateValueReference { vr: 1, first, second, .. } if first == "a" && second == "b")
    );

    let p = problems(
        &i,
        &[ScalarVariable::real("x", 0)
            .parameter()
            .start(1.0)
            .unit("kg")],
    );
    assert!(
        matches!(p.as_slice(), [Problem::UndefinedUnit { .. }]),
        "{p:?}"
    );
    // A displayUnit must be one of its unit's DisplayUnits (FMI 2.0 2.2.7).
    let mut with_rad = i.clone();
    with_rad
        .units
        .push(model_description::Unit::new("rad").with_display("deg", 57.3, 0.0));
    let in_rad_shown_as = |display: &str| {
        let x = ScalarVariable::real("x", 0).parameter().start(1.0);
        problems(&with_rad, &[x.unit("rad").display_unit(display)])
    };
    let p = in_rad_shown_as("rpm");
    assert!(
        matches!(p.as_slice(), [Problem::UndefinedDisplayUnit { display, .. }] if display == "rpm"),
        "{p:?}"
    );
    let p = in_rad_shown_as("deg");
    assert!(p.is_empty(), "{p:?}");
    let p = problems(
        &i,
        &[ScalarVariable::real("x", 0).parameter().start(5.0).max(2.0)],
    );
    assert!(
        matches!(p.as_slice(), [Problem::StartOutOfRange { .. }]),
        "{p:?}"
    );
    let p = problems(
        &i,
        &[ScalarVariable::real("x", 0).parameter().start(f64::NAN)],
    );
    assert!(
        matches!(p.as_slice(), [Problem::NaN { what: "start", .. }]),
        "{p:?}"
    );

    let base = || {
        vec![
            ScalarVariable::real("u", 0).input().start(0.0),
            ScalarVariable::real("p", 1).parameter().start(1.0),
        ]
    };
    let with = |v: ScalarVariable| {
        let mut t = base();
        t.push(v);
        problems(&i, &t)
    };
    let p = with(ScalarVariable::real("y", 2).output().depends_on(&["p"]));
    assert!(
        matches!(p.as_slice(), [Problem::IllegalDependency { .. }]),
        "{p:?}"
    );
    let p = with(ScalarVariable::real("y", 2).output().depends_on(&["nope"]));
    assert!(
        matches!(p.as_slice(), [Problem::UnknownDependency { .. }]),
        "{p:?}"
    );
    let p = with(
        ScalarVariable::real("y", 2)
            .output()
            .depends_on(&["u", "u"]),
    );
    assert!(
        matches!(p.as_slice(), [Problem::DuplicateDependency { .. }]),
        "{p:?}"
    );
    let p = with(ScalarVariable::real("l", 2).depends_on(&["u"]));
    assert!(
        matches!(p.as_slice(), [Problem::DependenciesWithoutUnknown { .. }]),
        "{p:?}"
    );
    assert!(with(
        ScalarVariable::real("y", 2)
            .output()
            .depends_on(&["u"])
            .initially_depends_on(&["p", "u"])
    )
    .is_empty());
}

#[test]
fn model_info_problems() {
    let mut i = ModelInfo::new("m", "9bad-id");
    i.default_experiment.step_size = Some(0.0);
    i.default_experiment.start_time = Some(2.0);
    i.default_experiment.stop_time = Some(1.0);
    let p = problems(&i, &[]);
    let fields: Vec<&str> = p
        .iter()
        .map(|p| match p {
            Problem::BadModelInfo { field, .. } => *field,
            _ => "?",
        })
        .collect();
    assert_eq!(fields, ["modelIdentifier", "stepSize", "stopTime"], "{p:?}");
    i = ModelInfo::new("m", "m");
    assert!(render(&i, &[]).unwrap_err().to_string().contains("guid"));
}
