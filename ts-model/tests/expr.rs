//! Expr: values against hand computation, precedence, associativity, errors, no panics.

use fmi2_testkit::checks::Xorshift;
use std::f64::consts::{E, PI};
use ts_model::expr::{Expr, ExprError, MAX_NESTING, STACK_SIZE};
use ts_model::file::parse_model;
use ts_model::PAPER_EXAMPLE_TOML;

fn ev(src: &str, vars: &[&str], vals: &[f64]) -> f64 {
    match Expr::parse(src, vars) {
        Ok(e) => e.eval(vals),
        Err(e) => panic!("{src}: {e}"),
    }
}

fn c(src: &str) -> f64 {
    ev(src, &[], &[])
}

fn err(src: &str, vars: &[&str]) -> ExprError {
    match Expr::parse(src, vars) {
        Ok(_) => panic!("{src} should not compile"),
        Err(e) => e,
    }
}

/// Each constant expression of the table against its value, exactly.
fn values(cases: &[(&str, f64)]) {
    for (src, want) in cases {
        assert_eq!(c(src), *want, "{src:?}");
    }
}

#[test]
fn numbers() {
    values(&[
        ("1", 1.0),
        ("1.5", 1.5),
        ("1e-3", 0.001),
        ("2.5E+2", 250.0),
        (".25", 0.25),
        ("  7  ", 7.0),
    ]);
}

#[test]
fn precedence() {
    values(&[
        ("1 + 2 * 3", 7.0),
        ("(1 + 2) * 3", 9.0),
        ("2 * 3 ^ 2", 18.0),
        ("-2 ^ 2", -4.0), // ^ binds tighter than unary minus
        ("(-2) ^ 2", 4.0),
        ("2 ^ -1", 0.5),
        ("1 - 2 * -3", 7.0),
        ("8 / 2 * 4", 16.0),
        ("--3", 3.0),
        ("+3 - +1", 2.0),
    ]);
}

#[test]
fn associativity() {
    values(&[
        ("10 - 4 - 3", 3.0),  // left
        ("64 / 4 / 2", 8.0),  // left
        ("2 ^ 3 ^ 2", 512.0), // right: 2^9, not 8^2 = 64
    ]);
    assert_eq!(ev("a - b - c", &["a", "b", "c"], &[10.0, 4.0, 3.0]), 3.0);
    assert_eq!(ev("a ^ b ^ c", &["a", "b", "c"], &[2.0, 3.0, 2.0]), 512.0);
}

#[test]
fn constants_and_functions() {
    assert_eq!(c("pi"), PI);
    assert_eq!(c("e"), E);
    let x = 0.7_f64;
    // One family a line.
    #[rustfmt::skip]
    let cases: &[(&str, f64)] = &[
        ("sin(k)", x.sin()), ("cos(k)", x.cos()), ("tan(k)", x.tan()),
        ("asin(k)", x.asin()), ("acos(k)", x.acos()), ("atan(k)", x.atan()), ("atan2(k, -1)", x.atan2(-1.0)),
        ("sinh(k)", x.sinh()), ("cosh(k)", x.cosh()), ("tanh(k)", x.tanh()),
        ("exp(k)", x.exp()), ("ln(k)", x.ln()), ("log(k)", x.ln()), ("log10(k)", x.log10()),
        ("sqrt(k)", x.sqrt()), ("pow(k, 3)", x.powf(3.0)),
        ("abs(-k)", x), ("sign(-k)", -1.0), ("sign(k - k)", 0.0),
        ("min(k, 0.2)", 0.2), ("max(k, 0.2)", x), ("min(3, k, 1)", x),
        ("floor(k + 2)", 2.0), ("ceil(k + 2)", 3.0),
    ];
    for (src, want) in cases {
        let got = ev(src, &["k"], &[x]);
        assert!(
            (got - want).abs() <= 1e-15 * want.abs().max(1.0),
            "{src}: {got} vs {want}"
        );
        // The same formula on a constant folds to the same value.
        let folded = Expr::parse(&src.replace('k', "0.7"), &[]).unwrap();
        assert_eq!(folded.constant(), Some(got), "{src} folded");
    }
}

#[test]
fn paper_memberships_and_plant() {
    // (61): h1 = (sin z + 1)/2 at z = 1: (0.841470984807897 + 1)/2 computed by hand.
    let h1 = ev("(sin(z) + 1) / 2", &["z"], &[1.0]);
    assert!((h1 - 0.920_735_492_403_948_6).abs() < 1e-15);
    // (59), second row at x1 = 1, x2 = 0, u = 2: 3/2 * 1 + 0 - 0 + 4 - 0 = 5.5.
    let f2 = "(3 - sin(x2)) / 2 * x1 + 6 * x2 - 2 * sin(x2) * x2 + 2 * u - sin(x2) * u";
    assert_eq!(ev(f2, &["x1", "x2", "u"], &[1.0, 0.0, 2.0]), 5.5);
}

#[test]
fn nan_propagates_through_min_max() {
    assert!(ev("min(x, 1)", &["x"], &[f64::NAN]).is_nan());
    assert!(ev("max(1, x)", &["x"], &[f64::NAN]).is_nan());
}

#[test]
fn variables_used_after_folding() {
    let e = Expr::parse("c * x2 + 0 * 1", &["x1", "x2", "u", "c"]).unwrap();
    assert_eq!(e.variables_used(), vec!["x2", "c"]);
    assert_eq!(e.used_indices(), &[1, 3]);
    assert_eq!(e.source(), "c * x2 + 0 * 1");
}

#[test]
fn variable_shadows_constant() {
    assert_eq!(ev("e + 1", &["e"], &[2.0]), 3.0);
}

#[test]
fn missing_value_reads_as_nan() {
    assert!(ev("x + y", &["x", "y"], &[1.0]).is_nan());
}

#[test]
fn unknown_variable_names_it_and_lists_known() {
    let e = err("x1 + q", &["x1", "x2"]);
    assert_eq!(e.column, 6);
    assert!(e.message.contains("'q'"), "{}", e.message);
    assert!(e.message.contains("x1, x2"), "{}", e.message);
    let e = err("y", &[]);
    assert!(e.message.contains("no variables"), "{}", e.message);
}

#[test]
fn arity_errors() {
    let e = err("sin(1, 2)", &[]);
    assert!(
        e.message.contains("sin takes 1 argument, found 2"),
        "{}",
        e.message
    );
    assert_eq!(e.column, 1);
    assert!(err("atan2(1)", &[])
        .message
        .contains("takes 2 arguments, found 1"));
    assert!(err("pow()", &[]).message.contains("found 0"));
    assert!(err("min(1)", &[]).message.contains("2 or more"));
}

#[test]
fn syntax_errors_with_columns() {
    let cases: &[(&str, usize, &str)] = &[
        ("", 1, "ended"),
        ("1 +", 4, "ended"),
        ("(1 + 2", 7, "expected ')' to close '(' at column 1"),
        ("1 + 2)", 6, "unmatched ')'"),
        ("1 2", 3, "unexpected number"),
        ("2 $ 3", 3, "unexpected character '$'"),
        ("1.2.3", 1, "malformed number"),
        ("1e", 1, "malformed number"),
        ("1e999", 1, "out of range"),
        ("foo(1)", 1, "unknown function 'foo'"),
        ("sin", 1, "needs arguments"),
        ("sin(1,)", 7, "found ')'"),
        ("* 2", 1, "found '*'"),
        ("é + 1", 1, "unexpected character 'é'"),
    ];
    for (src, col, msg) in cases {
        let e = err(src, &[]);
        assert!(e.message.contains(msg), "{src:?}: {}", e.message);
        assert_eq!(e.column, *col, "{src:?}: {}", e.message);
        assert_eq!(e.source_text, *src);
    }
}

#[test]
fn display_has_column_and_source() {
    let e = err("1 + ?", &[]);
    assert_eq!(
        e.to_string(),
        "unexpected character '?' at column 5 in \"1 + ?\""
    );
}

#[test]
fn nesting_limit() {
    let ok = format!("{}1{}", "(".repeat(MAX_NESTING), ")".repeat(MAX_NESTING));
    assert_eq!(c(&ok), 1.0);
    let deep = format!(
        "{}1{}",
        "(".repeat(MAX_NESTING + 1),
        ")".repeat(MAX_NESTING + 1)
    );
    assert!(err(&deep, &[]).message.contains("nested deeper"));
    // Very deep input must fail cleanly, not overflow the parser's stack.
    let huge = "(".repeat(100_000);
    assert!(err(&huge, &[]).message.contains("nested deeper"));
    assert!(err(&"-".repeat(100_000), &[])
        .message
        .contains("nested deeper"));
}

#[test]
fn stack_limit() {
    // x + (x + (x + ...)): n right-nested sums need n + 1 slots.
    let nest = |n: usize| format!("{}x{}", "x + (".repeat(n), ")".repeat(n));
    let fits = Expr::parse(&nest(STACK_SIZE - 1), &["x"]).unwrap();
    assert_eq!(fits.stack_depth(), STACK_SIZE);
    assert_eq!(fits.eval(&[1.0]), STACK_SIZE as f64);
    let e = err(&nest(STACK_SIZE), &["x"]);
    assert!(e.message.contains("evaluation stack"), "{}", e.message);
    // A long flat sum needs two slots however long it is.
    let flat = vec!["x"; 10_000].join(" + ");
    let e = Expr::parse(&flat, &["x"]).unwrap();
    assert_eq!(e.stack_depth(), 2);
    assert_eq!(e.eval(&[1.0]), 10_000.0);
}

/// Deterministic random strings over the expression alphabet: parse must return, never panic,
/// and whatever compiles must evaluate.
#[test]
fn random_strings_never_panic() {
    let pieces = [
        "x", "y", "1", "2.5", "1e3", "e", "pi", "+", "-", "*", "/", "^", "(", ")", ",", " ", "sin",
        "atan2", "min", "max", "sqrt", ".", "1e", "é", "$", "q", "(", ")",
    ];
    let mut rng = Xorshift(0x9e37_79b9_7f4a_7c15);
    let mut next = || rng.next_u64();
    let mut compiled = 0;
    for _ in 0..20_000 {
        let len = (next() % 16) as usize;
        let src: String = (0..len)
            .map(|_| pieces[(next() % pieces.len() as u64) as usize])
            .collect();
        if let Ok(e) = Expr::parse(&src, &["x", "y"]) {
            compiled += 1;
            let _ = e.eval(&[0.3, -1.2]);
            assert!(e.stack_depth() <= STACK_SIZE);
        }
    }
    // The generator must exercise the success path too, not only errors.
    assert!(compiled > 100, "only {compiled} strings compiled");
}

/// Random expressions with their value computed alongside by direct f64 arithmetic in the same
/// order: compiled evaluation (folding, operand fusion, register top) must agree bit for bit.
#[test]
fn random_expressions_match_direct_evaluation() {
    struct Gen(Xorshift);
    impl Gen {
        fn next(&mut self, n: usize) -> usize {
            self.0.below(n)
        }
        fn expr(&mut self, depth: u32, x: f64, y: f64) -> (String, f64) {
            if depth == 0 || self.next(4) == 0 {
                return match self.next(4) {
                    0 => ("x".into(), x),
                    1 => ("y".into(), y),
                    2 => ("2.5".into(), 2.5),
                    _ => ("0.75".into(), 0.75),
                };
            }
            let (a, va) = self.expr(depth - 1, x, y);
            let (b, vb) = self.expr(depth - 1, x, y);
            match self.next(9) {
                0 => (format!("({a} + {b})"), va + vb),
                1 => (format!("({a} - {b})"), va - vb),
                2 => (format!("({a} * {b})"), va * vb),
                3 => (format!("({a} / {b})"), va / vb),
                4 => (format!("atan2({a}, {b})"), va.atan2(vb)),
                5 => (format!("pow({a}, {b})"), va.powf(vb)),
                6 => (format!("-({a})"), -va),
                7 => (format!("sin({a})"), va.sin()),
                // Expr's max propagates NaN (f64::max would drop it).
                _ => {
                    let m = if va.is_nan() || vb.is_nan() {
                        f64::NAN
                    } else {
                        va.max(vb)
                    };
                    (format!("max({a}, {b})"), m)
                }
            }
        }
    }
    let mut g = Gen(Xorshift(0x2545_f491_4f6c_dd1d));
    for case in 0..3000 {
        let (x, y) = (0.7 + case as f64 * 1e-3, -1.3);
        let (src, want) = g.expr(5, x, y);
        let e = Expr::parse(&src, &["x", "y"]).unwrap_or_else(|e| panic!("{e}"));
        let got = e.eval(&[x, y]);
        assert!(
            got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
            "{src}: {got} vs {want}"
        );
    }
}

// ---------------------------------------------------------------- size (issue 12)

fn sum_of(n: usize) -> String {
    vec!["x1"; n].join(" + ")
}

/// Best of three, to see the algorithm through the noise of a shared machine.
fn parse_secs(src: &str) -> f64 {
    (0..3)
        .map(|_| {
            let t = std::time::Instant::now();
            Expr::parse(src, &["x1"]).expect("within the caps");
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn a_million_terms_parse_in_linear_time() {
    let (small, large) = (sum_of(250_000), sum_of(1_000_000));
    let (ts, tl) = (parse_secs(&small), parse_secs(&large));
    // 4x the terms: linear is ~4x, quadratic would be ~16x.
    assert!(
        tl < 8.0 * ts && tl < 10.0,
        "250k terms {ts:.3} s, 1M terms {tl:.3} s"
    );
    let e = Expr::parse(&large, &["x1"]).unwrap();
    assert_eq!(e.eval(&[1.0]), 1e6);
}

#[test]
fn more_operands_than_the_cap_are_refused_naming_the_field() {
    let n = ts_model::expr::MAX_OPERANDS + 1;
    let toml = PAPER_EXAMPLE_TOML.replacen(
        "\"-x1 + (3 + sin(x2)) / 2 * x2\"",
        &format!("\"-x1 + 0 * ({}) + (3 + sin(x2)) / 2 * x2\"", sum_of(n)),
        1,
    );
    let t = std::time::Instant::now();
    let e = parse_model(&toml, "big.toml").unwrap_err();
    let msg = e.to_string();
    assert_eq!(e.field, "plant.f[0]");
    assert!(msg.contains("operands"), "{msg}");
    assert!(
        !msg.contains('\n') && msg.len() < 400,
        "{} chars: {msg}",
        msg.len()
    );
    assert!(t.elapsed().as_secs_f64() < 20.0, "took {:?}", t.elapsed());
}

#[test]
fn errors_in_long_expressions_quote_only_around_the_column() {
    let src = format!("{} + )", sum_of(10_000));
    let e = Expr::parse(&src, &["x1"]).unwrap_err();
    let msg = e.to_string();
    assert!(msg.len() < 200, "{msg}");
    assert!(msg.contains("x1 + )"), "{msg}");
    assert_eq!(e.source_text, src);
    // Short sources are quoted whole, as before.
    let e = Expr::parse("x1 + )", &["x1"]).unwrap_err();
    assert!(e.to_string().ends_with("in \"x1 + )\""), "{e}");
}
