//! The model file: the paper example parses into every field; each class of error names its field.

use ts_model::file::{parse_model, ModelFileError};
use ts_model::model::{Dominant, Objective};
use ts_model::{TsModel, PAPER_EXAMPLE_TOML};

#[test]
fn paper_fills_every_field() {
    let m = TsModel::paper();
    assert_eq!(m.name, "paper");
    assert!(!m.description.is_empty());
    assert_eq!((m.nx(), m.nu(), m.ny(), m.s()), (2, 1, 1, 2));
    assert_eq!(m.state_names, ["x1", "x2"]);
    assert_eq!(m.input_names, ["u"]);
    assert_eq!(m.output_names, ["y"]);
    assert_eq!(m.premise_names, ["z"]);
    assert_eq!(m.premise[0].eval(&[0.3]), 0.3);
    // (61)
    assert_eq!(m.rules[0].a.as_slice(), &[-1.0, 1.0, 2.0, 4.0]); // column-major
    assert_eq!(m.rules[1].a.as_slice(), &[-1.0, 2.0, 1.0, 8.0]);
    assert_eq!(m.rules[0].b.as_slice(), &[0.0, 1.0]);
    assert_eq!(m.rules[1].b.as_slice(), &[0.0, 3.0]);
    assert_eq!(m.c.as_slice(), &[0.0, 1.0]);
    assert_eq!(m.r.as_slice(), &[0.0, 1.0]);
    let z = 0.4_f64;
    assert!((m.rules[0].membership.eval(&[z]) - (z.sin() + 1.0) / 2.0).abs() < 1e-15);
    // (59): xi = c x2 with c = 0.5
    let p = m.plant.as_ref().unwrap();
    assert_eq!(p.parameters, vec![("c".to_string(), 0.5)]);
    assert_eq!(p.x0, [1.0, 0.5]);
    assert_eq!(m.plant_variables(), ["x1", "x2", "u", "c"]);
    assert_eq!(p.xi[0].eval(&[9.0, 3.0, 7.0, 0.5]), 1.5);
    // Section IV
    let b = m.bounds;
    assert_eq!(
        [b.k1, b.k2, b.k3, b.k4, b.k5, b.k6, b.k7, b.k8],
        [0.5, 1.0, 1.0, 1.0, 1.0, 1.5, 1.5, 1.0]
    );
    assert_eq!((b.ev11, b.ev21), (1.5, 3.0));
    assert!(matches!(m.design.dominant, Dominant::MeanOfRules));
    assert_eq!(m.design.a_s.as_slice(), &[-5.0]);
    assert_eq!((m.design.lambda, m.design.alpha), (10.0, 16.0));
    assert_eq!(m.design.objective, Objective::MinGain);
    // (63)-(64)
    let g = m.published.as_ref().unwrap();
    assert_eq!(g.g1.as_ref().unwrap().as_slice(), &[1.5, 11.5]);
    assert_eq!(g.g2.as_ref().unwrap().as_slice(), &[0.0, 1.0]);
    assert_eq!(g.k[0].as_slice(), &[3.21, 9.20]);
    assert_eq!(g.k[1].as_slice(), &[1.87, 6.23]);
    let r = m.region.as_ref().unwrap();
    assert_eq!(r.x, vec![[-2.0, 2.0], [-2.0, 2.0]]);
    assert_eq!(r.u, vec![[-20.0, 20.0]]);
    assert_eq!(r.points, 21);
    assert_eq!(m.source, PAPER_EXAMPLE_TOML);
}

/// The TS model (61) is exact for (59): h1 A11 + h2 A21 = the plant's Jacobian-free form.
#[test]
fn paper_ts_model_reproduces_plant() {
    let m = TsModel::paper();
    let p = m.plant.as_ref().unwrap();
    let mut vals = vec![0.0; p.n_values(m.nu())];
    for &(x1, x2, u) in &[(1.0, 0.5, 0.0), (-1.3, 1.7, 4.0), (0.2, -2.9, -11.0)] {
        p.values_into(&[x1, x2], &[u], &mut vals);
        let h1 = m.rules[0].membership.eval(&[x2]);
        let h2 = m.rules[1].membership.eval(&[x2]);
        for k in 0..2 {
            let ts: f64 = [(h1, 0), (h2, 1)]
                .iter()
                .map(|&(h, i)| {
                    let r = &m.rules[i];
                    h * (r.a[(k, 0)] * x1 + r.a[(k, 1)] * x2 + r.b[(k, 0)] * u)
                })
                .sum();
            let f = p.f[k].eval(&vals);
            assert!(
                (f - ts).abs() < 1e-12,
                "row {k} at {x1},{x2},{u}: f = {f}, TS = {ts}"
            );
        }
    }
}

/// Replace the first occurrence of `from` in the paper file (which must contain it).
fn edit(from: &str, to: &str) -> String {
    assert!(
        PAPER_EXAMPLE_TOML.contains(from),
        "paper.toml has no {from:?}"
    );
    PAPER_EXAMPLE_TOML.replacen(from, to, 1)
}

fn fails(text: &str) -> ModelFileError {
    match parse_model(text, "m.toml") {
        Ok(_) => panic!("should fail:\n{text}"),
        Err(e) => e,
    }
}

/// The error names `field` and its message contains every one of `words`.
fn check(text: &str, field: &str, words: &[&str]) {
    let e = fails(text);
    assert_eq!(e.file, "m.toml");
    assert_eq!(e.field, field, "{e}");
    for w in words {
        assert!(e.message.contains(w), "{e} lacks {w:?}");
    }
    assert!(
        e.to_string().starts_with(&format!("m.toml: {field}: ")),
        "{e}"
    );
}

#[test]
fn toml_syntax_error_keeps_line_and_column() {
    let text = edit("lambda = 10.0", "lambda = = 10.0");
    let line = text.lines().position(|l| l.starts_with("lambda")).unwrap() + 1;
    check(&text, "design.lambda", &[&format!("line {line}, column")]);
}

#[test]
fn unknown_fields() {
    check(
        &edit("lambda = 10.0", "lambda = 10.0\ngamma = 1.0"),
        "design.gamma",
        &["unknown field", "gamma"],
    );
    check(
        &edit("name = \"paper\"", "name = \"paper\"\nversion = 2"),
        "version",
        &["unknown field"],
    );
    check(
        &edit(
            "membership = \"1 - (sin(z) + 1) / 2\"",
            "membership = \"1 - (sin(z) + 1) / 2\"\nD = 1",
        ),
        "rules[1].D",
        &["unknown field"],
    );
    check(
        &edit(
            "dominant = \"mean\"",
            "dominant = { A = [[0.0, 1.0], [1.0, 0.0]], B = [[0.0], [1.0]], E = 1 }",
        ),
        "design.dominant.E",
        &["unknown field"],
    );
}

#[test]
fn missing_sections() {
    let no_bounds = {
        let s = PAPER_EXAMPLE_TOML;
        let a = s.find("[bounds]").unwrap();
        let b = s.find("[design]").unwrap();
        format!("{}{}", &s[..a], &s[b..])
    };
    check(&no_bounds, "bounds", &["missing field"]);
    check(
        &edit("lambda = 10.0\n", ""),
        "design.lambda",
        &["missing field"],
    );
    // plant, published and region are optional.
    let cut = |s: &str, from: &str, to: Option<&str>| {
        let a = s.find(from).unwrap();
        let b = to.map_or(s.len(), |t| s.find(t).unwrap());
        format!("{}{}", &s[..a], &s[b..])
    };
    let minimal = cut(
        &cut(
            &cut(PAPER_EXAMPLE_TOML, "[plant]", Some("[bounds]")),
            "[published]",
            Some("[region]"),
        ),
        "[region]",
        None,
    );
    let m = parse_model(&minimal, "m.toml").unwrap();
    assert!(m.plant.is_none() && m.published.is_none() && m.region.is_none());
}

#[test]
fn non_numeric_entries() {
    check(
        &edit(
            "A = [[-1.0, 2.0], [1.0, 4.0]]",
            "A = [[-1.0, \"two\"], [1.0, 4.0]]",
        ),
        "rules[0].A",
        &["entry [0][1]", "string"],
    );
    check(
        &edit("k3 = 1.0", "k3 = \"one\""),
        "bounds.k3",
        &["invalid type"],
    );
    check(
        &edit("C = [[0.0, 1.0]]", "C = [0.0, 1.0]"),
        "C",
        &["row 0", "list of numbers"],
    );
}

#[test]
fn wrong_matrix_sizes() {
    check(
        &edit(
            "A = [[-1.0, 1.0], [2.0, 8.0]]",
            "A = [[-1.0, 1.0, 0.0], [2.0, 8.0, 0.0]]",
        ),
        "rules[1].A",
        &["expected 2x2 (n_x = 2 states), found 2x3"],
    );
    check(
        &edit("B = [[0.0], [1.0]]", "B = [[0.0, 1.0], [1.0, 0.0]]"),
        "rules[0].B",
        &["expected 2x1", "found 2x2"],
    );
    check(
        &edit("C = [[0.0, 1.0]]", "C = [[0.0, 1.0, 0.0]]"),
        "C",
        &["expected 1x2", "found 1x3"],
    );
    check(
        &edit("R = [[0.0], [1.0]]", "R = [[1.0]]"),
        "R",
        &["expected 2 rows", "found 1x1"],
    );
    check(
        &edit("As = [[-5.0]]", "As = [[-5.0, 0.0], [0.0, -5.0]]"),
        "design.As",
        &["expected 1x1", "found 2x2"],
    );
    check(
        &edit("G1 = [[1.5], [11.5]]", "G1 = [[1.5, 11.5]]"),
        "published.G1",
        &["expected 2x1", "found 1x2"],
    );
    check(
        &edit("x = [[-2.0, 2.0], [-2.0, 2.0]]", "x = [[-2.0, 2.0]]"),
        "region.x",
        &["expected 2x2"],
    );
}

#[test]
fn ragged_rows() {
    check(
        &edit("A = [[-1.0, 2.0], [1.0, 4.0]]", "A = [[-1.0, 2.0], [1.0]]"),
        "rules[0].A",
        &["ragged", "row 1 has 1", "row 0 has 2"],
    );
}

#[test]
fn nan_and_inf() {
    check(
        &edit(
            "A = [[-1.0, 2.0], [1.0, 4.0]]",
            "A = [[-1.0, nan], [1.0, 4.0]]",
        ),
        "rules[0].A",
        &["entry [0][1] is NaN", "finite"],
    );
    check(
        &edit("lambda = 10.0", "lambda = inf"),
        "design.lambda",
        &["inf", "finite"],
    );
    check(&edit("k8 = 1.0", "k8 = -inf"), "bounds.k8", &["finite"]);
    check(
        &edit("x0 = [1.0, 0.5]", "x0 = [1.0, nan]"),
        "plant.x0",
        &["entry [1]"],
    );
    check(
        &edit("c = 0.5", "c = nan"),
        "plant.parameters.c",
        &["finite"],
    );
}

#[test]
fn empty_rule_list() {
    let s = PAPER_EXAMPLE_TOML;
    let a = s.find("# (61): rule 1").unwrap();
    let b = s.find("[plant]").unwrap();
    let text = format!("{}rules = []\n\n{}", &s[..a], &s[b..]);
    // serde needs the key before any table: place it at the top level.
    let text = text.replacen("rules = []\n", "", 1).replacen(
        "R = [[0.0], [1.0]]",
        "R = [[0.0], [1.0]]\nrules = []",
        1,
    );
    check(&text, "rules", &["at least one rule"]);
}

#[test]
fn unknown_variable_names_expression_field() {
    check(
        &edit("\"c * x2\"", "\"c * x3\""),
        "plant.xi[0]",
        &["'x3'", "x1, x2, u, c"],
    );
    check(
        &edit("-x1 + (3", "-x1 + q * (3"),
        "plant.f[0]",
        &["unknown variable 'q'"],
    );
}

#[test]
fn premise_uses_only_outputs() {
    check(
        &edit("expressions = [\"y\"]", "expressions = [\"x2\"]"),
        "premise.expressions[0]",
        &["'x2'", "measured", "(y)"],
    );
}

#[test]
fn memberships_use_only_premise_names() {
    check(
        &edit(
            "membership = \"(sin(z) + 1) / 2\"",
            "membership = \"(sin(x2) + 1) / 2\"",
        ),
        "rules[0].membership",
        &["'x2'", "premise names (z)"],
    );
    check(
        &edit(
            "membership = \"(sin(z) + 1) / 2\"",
            "membership = \"(sin(y) + 1) / 2\"",
        ),
        "rules[0].membership",
        &["'y'"],
    );
}

#[test]
fn memberships_leave_unit_interval() {
    // sin(z) + 1 reaches 2 on z in [-2, 2]; the complement keeps the sum at 1.
    let text = edit(
        "membership = \"(sin(z) + 1) / 2\"",
        "membership = \"sin(z) + 1\"",
    )
    .replacen(
        "membership = \"1 - (sin(z) + 1) / 2\"",
        "membership = \"-sin(z)\"",
        1,
    );
    check(&text, "rules[0].membership", &["[0, 1]", "region.x"]);
}

#[test]
fn memberships_do_not_sum_to_one() {
    check(
        &edit(
            "\"1 - (sin(z) + 1) / 2\"",
            "\"1 - (sin(z) + 1) / 2 - 1e-6\"",
        ),
        "rules",
        &["sum to", "tolerance 1e-9"],
    );
    // Within the tolerance passes.
    parse_model(
        &edit(
            "\"1 - (sin(z) + 1) / 2\"",
            "\"1 - (sin(z) + 1) / 2 - 1e-12\"",
        ),
        "m.toml",
    )
    .unwrap();
}

#[test]
fn memberships_checked_on_default_grid_without_region() {
    let s = PAPER_EXAMPLE_TOML;
    let no_region = &s[..s.find("[region]").unwrap()];
    // h1 = z/10 + 0.5 stays in [0, 1] only for |z| <= 5: the default grid is |y| <= 10.
    let text = no_region
        .replacen("\"(sin(z) + 1) / 2\"", "\"z / 10 + 0.5\"", 1)
        .replacen("\"1 - (sin(z) + 1) / 2\"", "\"0.5 - z / 10\"", 1);
    check(&text, "rules[0].membership", &["no [region]"]);
}

#[test]
fn c_without_full_row_rank() {
    let text = edit("outputs = [\"y\"]", "outputs = [\"y\", \"w\"]")
        .replacen("C = [[0.0, 1.0]]", "C = [[0.0, 1.0], [0.0, 2.0]]", 1)
        .replacen("As = [[-5.0]]", "As = [[-5.0, 0.0], [0.0, -5.0]]", 1)
        .replacen("G1 = [[1.5], [11.5]]\nG2 = [[0.0], [1.0]]\n", "", 1);
    check(&text, "C", &["full row rank", "rank 1"]);
    check(
        &edit("C = [[0.0, 1.0]]", "C = [[0.0, 0.0]]"),
        "C",
        &["rank 0"],
    );
}

#[test]
fn design_scalars_and_as() {
    check(
        &edit("lambda = 10.0", "lambda = 0.0"),
        "design.lambda",
        &["> 0"],
    );
    check(
        &edit("alpha = 16.0", "alpha = -1"),
        "design.alpha",
        &["> 0", "-1"],
    );
    check(
        &edit("As = [[-5.0]]", "As = [[5.0]]"),
        "design.As",
        &["Hurwitz"],
    );
    check(
        &edit("objective = \"min-gain\"", "objective = \"fastest\""),
        "design.objective",
        &["fastest"],
    );
    check(
        &edit("dominant = \"mean\"", "dominant = \"median\""),
        "design.dominant",
        &["\"mean\""],
    );
    check(&edit("k2 = 1.0", "k2 = -0.5"), "bounds.k2", &[">= 0"]);
    check(&edit("ev21 = 3.0", "ev21 = 0"), "bounds.ev21", &["> 0"]);
}

#[test]
fn given_dominant_model() {
    let m = parse_model(
        &edit(
            "dominant = \"mean\"",
            "dominant = { A = [[-1.0, 1.5], [1.5, 6.0]], B = [[0.0], [2.0]] }",
        ),
        "m.toml",
    )
    .unwrap();
    match m.design.dominant {
        Dominant::Given { a, b } => assert_eq!((a[(1, 1)], b[(1, 0)]), (6.0, 2.0)),
        Dominant::MeanOfRules => panic!("expected the given model"),
    }
    check(
        &edit(
            "dominant = \"mean\"",
            "dominant = { A = [[-1.0]], B = [[0.0], [2.0]] }",
        ),
        "design.dominant.A",
        &["expected 2x2"],
    );
}

#[test]
fn published_gain_sizes() {
    check(
        &edit(
            "K = [[[3.21, 9.20]], [[1.87, 6.23]]]",
            "K = [[[3.21, 9.20]]]",
        ),
        "published.K",
        &["expected 2 gains", "found 1"],
    );
    check(
        &edit(
            "K = [[[3.21, 9.20]], [[1.87, 6.23]]]",
            "K = [[[3.21, 9.20]], [[1.87], [6.23]]]",
        ),
        "published.K[1]",
        &["expected 1x2", "found 2x1"],
    );
}

#[test]
fn vector_lengths() {
    check(
        &edit("x0 = [1.0, 0.5]", "x0 = [1.0]"),
        "plant.x0",
        &["expected 2 values", "found 1"],
    );
    check(
        &edit("xi = [\"c * x2\"]", "xi = []"),
        "plant.xi",
        &["one per column of R"],
    );
    check(
        &edit("expressions = [\"y\"]", "expressions = [\"y\", \"y\"]"),
        "premise.expressions",
        &["expected 1"],
    );
}

#[test]
fn duplicate_and_bad_names() {
    check(
        &edit("inputs = [\"u\"]", "inputs = [\"x1\"]"),
        "inputs[0]",
        &["duplicate", "states[0]"],
    );
    check(
        &edit("names = [\"z\"]", "names = [\"y\"]"),
        "premise.names[0]",
        &["duplicate", "outputs[0]"],
    );
    check(
        &edit("c = 0.5", "x2 = 0.5"),
        "plant.parameters.x2",
        &["duplicate"],
    );
    check(
        &edit("states = [\"x1\", \"x2\"]", "states = [\"x1\", \"2x\"]"),
        "states[1]",
        &["not an identifier"],
    );
    check(
        &edit("outputs = [\"y\"]", "outputs = [\"sin\"]"),
        "outputs[0]",
        &["built-in"],
    );
    check(
        &edit("name = \"paper\"", "name = \"my paper\""),
        "name",
        &["letter"],
    );
}

#[test]
fn region_checks() {
    check(
        &edit("u = [[-20.0, 20.0]]", "u = [[20.0, -20.0]]"),
        "region.u",
        &["lo = 20 > hi = -20"],
    );
    check(
        &edit("points = 21", "points = 1"),
        "region.points",
        &["2..="],
    );
    check(
        &edit("points = 21", "points = 1000"),
        "region.points",
        &["grid points"],
    );
}

#[test]
fn expression_syntax_error_names_field() {
    check(
        &edit("\"(sin(z) + 1) / 2\"", "\"(sin(z) + 1 / 2\""),
        "rules[0].membership",
        &["expected ')'", "column"],
    );
}

#[test]
fn errors_after_parsing_give_the_line() {
    let line_of = |text: &str, prefix: &str, nth: usize| {
        text.lines()
            .enumerate()
            .filter(|(_, l)| l.starts_with(prefix))
            .nth(nth)
            .unwrap()
            .0
            + 1
    };
    let text = edit(
        "A = [[-1.0, 1.0], [2.0, 8.0]]",
        "A = [[-1.0, 1.0, 0.0], [2.0, 8.0, 0.0]]",
    );
    let e = fails(&text);
    assert_eq!(e.field, "rules[1].A");
    assert!(
        e.message
            .ends_with(&format!("(line {})", line_of(&text, "A = ", 1))),
        "{e}"
    );
    let text = edit("c = 0.5", "c = nan");
    let e = fails(&text);
    assert!(
        e.message
            .ends_with(&format!("(line {})", line_of(&text, "parameters", 0))),
        "{e}"
    );
    let text = edit("C = [[0.0, 1.0]]", "C = [[0.0, 0.0]]");
    assert!(fails(&text)
        .message
        .ends_with(&format!("(line {})", line_of(&text, "C = ", 0))));
    let text = edit("\"1 - (sin(z) + 1) / 2\"", "\"0.5\"");
    let e = fails(&text);
    assert_eq!(e.field, "rules");
    assert!(
        e.message
            .ends_with(&format!("(line {})", line_of(&text, "[[rules]]", 0))),
        "{e}"
    );
}

fn with_units(table: &str) -> String {
    format!("{PAPER_EXAMPLE_TOML}\n[units]\n{table}\n")
}

#[test]
fn units_name_states_inputs_outputs_and_parameters() {
    let m = parse_model(
        &with_units("x1 = \"m\"\nx2 = { unit = \"rad\", display = \"deg\" }\nu = \"N\"\nc = \"1\""),
        "m.toml",
    )
    .unwrap();
    let u = |n: &str| {
        m.units
            .get(n)
            .map(|u| (u.unit.as_str(), u.display.as_deref()))
    };
    assert_eq!(u("x1"), Some(("m", None)));
    assert_eq!(u("x2"), Some(("rad", Some("deg"))));
    assert_eq!(u("u"), Some(("N", None)));
    assert_eq!(u("c"), Some(("1", None)));
    assert_eq!(u("y"), None);
    // No [units]: no units (the paper example).
    assert!(TsModel::paper().units.of.is_empty());
    // A unit outside the catalogue is accepted (declared without BaseUnit).
    assert!(parse_model(&with_units("x1 = \"furlong\""), "m.toml").is_ok());
}

#[test]
fn bad_units_name_their_field() {
    check(
        &with_units("z = \"m\""),
        "units.z",
        &[
            "not a state, input, output or plant parameter",
            "x1, x2, u, y, c",
        ],
    );
    check(
        &with_units("x2 = { unit = \"rad\", display = \"grad\" }"),
        "units.x2.display",
        &["unknown display unit \"grad\"", "deg"],
    );
    check(
        &with_units("x2 = { unit = \"furlong\", display = \"mile\" }"),
        "units.x2.display",
        &["knows no display unit of \"furlong\""],
    );
    check(&with_units("x1 = 3"), "units.x1", &["expected a unit name"]);
    check(
        &with_units("x1 = { display = \"deg\" }"),
        "units.x1.unit",
        &["missing"],
    );
    check(
        &with_units("x1 = { unit = \"m\", scale = 2 }"),
        "units.x1.scale",
        &["unknown key"],
    );
    check(
        &with_units("x1 = \" m\""),
        "units.x1",
        &["surrounding spaces"],
    );
    check(
        &with_units("x1 = \"\""),
        "units.x1",
        &["1 to 64 characters"],
    );
}
