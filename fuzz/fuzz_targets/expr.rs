//! (b) The expression compiler and evaluator: any text compiles or gives an error with a column
//! inside the text; a compiled expression evaluates without panicking, deterministically, and
//! as its folded constant when it has one; recompiling its source gives the same program.
#![no_main]

use libfuzzer_sys::fuzz_target;
use ts_model::expr::Expr;

const VARS: [&str; 3] = ["x", "y", "z"];

fuzz_target!(|data: &[u8]| {
    // First 24 bytes: the values of x, y, z (any bits: NaN, inf, subnormals); the rest: text.
    if data.len() < 24 || data.len() > 4096 {
        return;
    }
    let (vals, text) = data.split_at(24);
    let values: Vec<f64> = vals
        .chunks_exact(8)
        .map(|c| f64::from_bits(u64::from_le_bytes(c.try_into().unwrap())))
        .collect();
    let src = String::from_utf8_lossy(text);
    let e = match Expr::parse(&src, &VARS) {
        Ok(e) => e,
        Err(err) => {
            assert!(err.column >= 1, "column 0 in {err}");
            assert!(!err.message.is_empty());
            return;
        }
    };
    let a = e.eval(&values);
    let b = e.eval(&values);
    assert_eq!(
        a.to_bits(),
        b.to_bits(),
        "eval is not deterministic for {src:?}"
    );
    if let Some(c) = e.constant() {
        assert!(
            c.to_bits() == a.to_bits() || (c.is_nan() && a.is_nan()),
            "constant {c} but eval {a} for {src:?}"
        );
    }
    // Missing values read as NaN, never out of bounds.
    let _ = e.eval(&[]);
    let again = Expr::parse(e.source(), &VARS).expect("a compiled source compiles again");
    assert_eq!(again.program_len(), e.program_len());
    let c = again.eval(&values);
    assert!(c.to_bits() == a.to_bits() || (c.is_nan() && a.is_nan()));
});
