//! parse_model on damaged model files: always an error or a model, never a panic or a hang.

use fmi2_testkit::checks::Xorshift;
use ts_model::file::parse_model;
use ts_model::PAPER_EXAMPLE_TOML;

const THREE: &str = include_str!("../../examples/three_state.toml");

fn mutate(text: &str, rng: &mut Xorshift) -> String {
    let mut chars: Vec<char> = text.chars().collect();
    let alphabet: Vec<char> = "[]{}\"'=,.#\n -+e0123456789xzAnaninf".chars().collect();
    for _ in 0..1 + rng.below(3) {
        let at = rng.below(chars.len());
        match rng.below(4) {
            0 => {
                let end = (at + 1 + rng.below(12)).min(chars.len());
                chars.drain(at..end);
            }
            1 => chars.insert(at, alphabet[rng.below(alphabet.len())]),
            2 => {
                let i = at.min(chars.len() - 1);
                chars[i] = alphabet[rng.below(alphabet.len())];
            }
            _ => {
                // Duplicate a line (duplicate keys, repeated tables).
                let s: String = chars.iter().collect();
                let lines: Vec<&str> = s.lines().collect();
                let k = rng.below(lines.len());
                let mut out: Vec<&str> = lines.clone();
                out.insert(k, lines[k]);
                chars = out.join("\n").chars().collect();
            }
        }
    }
    chars.into_iter().collect()
}

#[test]
fn damaged_files_give_errors_not_panics() {
    let mut rng = Xorshift(0x1234_5678_9abc_def1);
    let (mut ok, mut errors) = (0, 0);
    for k in 0..2000 {
        let base = if k % 2 == 0 {
            PAPER_EXAMPLE_TOML
        } else {
            THREE
        };
        let text = mutate(base, &mut rng);
        match parse_model(&text, "fuzz.toml") {
            Ok(m) => {
                ok += 1;
                assert_eq!(m.source, text);
            }
            Err(e) => {
                errors += 1;
                assert!(!e.message.is_empty(), "empty message for field {}", e.field);
            }
        }
    }
    // Both outcomes occur: harmless edits (comments, spaces) pass, the rest fail cleanly.
    assert!(ok > 30 && errors > 700, "ok = {ok}, errors = {errors}");
}

#[test]
fn many_outputs_without_region_is_an_error_not_a_hang() {
    let n = 17;
    let names = |p: &str| {
        (0..n)
            .map(|k| format!("\"{p}{k}\""))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let eye = |s: f64| {
        let rows: Vec<String> = (0..n)
            .map(|i| {
                let r: Vec<String> = (0..n)
                    .map(|j| format!("{}", if i == j { s } else { 0.0 }))
                    .collect();
                format!("[{}]", r.join(", "))
            })
            .collect();
        format!("[{}]", rows.join(", "))
    };
    let col = format!("[{}]", vec!["[1.0]"; n].join(", "));
    let text = format!(
        "name = \"big\"\nstates = [{}]\ninputs = [\"u\"]\noutputs = [{}]\nC = {}\nR = {col}\n\
         [[rules]]\nA = {}\nB = {col}\nmembership = \"1\"\n\
         [bounds]\nk1 = 0\nk2 = 0\nk3 = 0\nk4 = 0\nk5 = 0\nk6 = 0\nk7 = 0\nk8 = 0\nev11 = 1\nev21 = 1\n\
         [design]\nAs = {}\nlambda = 1\nalpha = 1\n",
        names("x"),
        names("y"),
        eye(1.0),
        eye(-1.0),
        eye(-1.0),
    );
    let e = parse_model(&text, "big.toml").unwrap_err();
    assert_eq!(e.field, "region", "{e}");
    assert!(e.message.contains("n_y = 17"), "{e}");
}
