//! Defect 8 of issue 12: characters that XML 1.0 cannot carry (C0 controls other than tab, LF,
//! CR; U+FFFE, U+FFFF) in any text of the model file are refused when the file is parsed, with
//! one line naming the file and the field, instead of later by `tsfmu export` when the
//! modelDescription.xml is rendered.

use ts_model::file::parse_model;
use ts_model::PAPER_EXAMPLE_TOML;

fn edit(from: &str, to: &str) -> String {
    assert!(
        PAPER_EXAMPLE_TOML.contains(from),
        "paper.toml has no {from:?}"
    );
    PAPER_EXAMPLE_TOML.replacen(from, to, 1)
}

/// `text` is refused naming `field` and the code point, in one line.
fn refused(text: &str, field: &str, code: &str) {
    let e = match parse_model(text, "m.toml") {
        Ok(_) => panic!("accepted a model with {code} in {field}"),
        Err(e) => e,
    };
    let line = e.to_string();
    assert_eq!(e.file, "m.toml", "{line}");
    assert_eq!(e.field, field, "{line}");
    assert!(line.starts_with(&format!("m.toml: {field}: ")), "{line}");
    assert!(line.contains(code), "{line} does not name {code}");
    assert!(line.contains("XML"), "{line} does not say why");
    assert!(!line.contains('\n'), "not one line: {line:?}");
    // The message must not carry the character itself (the terminal would get it).
    assert!(
        line.chars()
            .all(|c| c >= ' ' && c != '\u{FFFE}' && c != '\u{FFFF}'),
        "{line:?}"
    );
}

const DESCRIPTION: &str = "description = \"Example of Section IV";

#[test]
fn control_characters_in_description() {
    for (escape, code) in [
        ("\\u0001", "U+0001"),
        ("\\u0000", "U+0000"),
        ("\\uFFFE", "U+FFFE"),
        ("\\uFFFF", "U+FFFF"),
        ("\\u001F", "U+001F"),
        ("\\u000B", "U+000B"),
        ("\\b", "U+0008"),
        ("\\f", "U+000C"),
        ("\\u001b[31m", "U+001B"),
    ] {
        let text = edit(DESCRIPTION, &format!("{DESCRIPTION} {escape}"));
        refused(&text, "description", code);
    }
}

#[test]
fn control_characters_in_every_text_field() {
    let cases: [(&str, &str, &str); 9] = [
        ("name = \"paper\"", "name = \"pa\\u0001per\"", "name"),
        (
            "states = [\"x1\", \"x2\"]",
            "states = [\"x1\", \"x\\u00022\"]",
            "states[1]",
        ),
        ("inputs = [\"u\"]", "inputs = [\"u\\uFFFE\"]", "inputs[0]"),
        (
            "outputs = [\"y\"]",
            "outputs = [\"\\u0000y\"]",
            "outputs[0]",
        ),
        (
            "names = [\"z\"]",
            "names = [\"z\\u0003\"]",
            "premise.names[0]",
        ),
        (
            "expressions = [\"y\"]",
            "expressions = [\"y\\u0004\"]",
            "premise.expressions[0]",
        ),
        (
            "membership = \"1 - (sin(z) + 1) / 2\"",
            "membership = \"1 - (sin(z) + 1) / 2\\u0005\"",
            "rules[1].membership",
        ),
        (
            "xi = [\"c * x2\"]",
            "xi = [\"c * x2\\u0006\"]",
            "plant.xi[0]",
        ),
        (
            "parameters = { c = 0.5 }",
            "parameters = { \"c\\u0007\" = 0.5 }",
            "plant.parameters",
        ),
    ];
    for (from, to, field) in cases {
        let code = format!(
            "U+{:04X}",
            to.split("\\u")
                .nth(1)
                .map_or(0, |h| u32::from_str_radix(&h[..4], 16).unwrap())
        );
        refused(&edit(from, to), field, &code);
    }
    // A string inside a matrix is also text of the file.
    refused(
        &edit("As = [[-5.0]]", "As = [[\"\\u0001\"]]"),
        "design.As[0][0]",
        "U+0001",
    );
    // f[1] of the plant (the second right-hand side).
    refused(
        &edit("2 * u - sin(x2) * u\"", "2 * u - sin(x2) * u\\u0008\""),
        "plant.f[1]",
        "U+0008",
    );
}

#[test]
fn the_line_of_the_field_is_given() {
    let text = edit(DESCRIPTION, &format!("{DESCRIPTION} \\u0001"));
    let e = parse_model(&text, "m.toml").unwrap_err();
    assert!(e.message.contains("line 4"), "{e}");
}

#[test]
fn legal_text_is_accepted() {
    // Tab, LF, CR, U+FFFD, non-BMP and other non-ASCII text are XML 1.0 characters.
    for ok in [
        "\\t",
        "\\n",
        "\\r",
        "\\uFFFD",
        "\\U0001F600",
        "é ü Δ",
        "\\u007F",
        "\\uE000",
    ] {
        let text = edit(DESCRIPTION, &format!("{DESCRIPTION} {ok}"));
        if let Err(e) = parse_model(&text, "m.toml") {
            panic!("{ok}: {e}");
        }
    }
}
