//! Conversions from TOML values with errors that name the field and the entry.

use crate::expr::{is_identifier, is_reserved, Expr};
use nalgebra::DMatrix;
use toml::Value;

/// A problem in one field; the file name is added by `parse_model`.
#[derive(Debug)]
pub(super) struct Bad {
    pub field: String,
    pub message: String,
}

pub(super) fn bad<T>(field: impl Into<String>, message: impl Into<String>) -> Result<T, Bad> {
    Err(Bad {
        field: field.into(),
        message: message.into(),
    })
}

/// The keys of the inline table `field` are among `known`; else the first other key, with
/// `message` (which lists the known ones).
pub(super) fn known_keys(
    t: &toml::Table,
    known: &[&str],
    field: &str,
    message: &str,
) -> Result<(), Bad> {
    match t.keys().find(|k| !known.contains(&k.as_str())) {
        Some(k) => bad(format!("{field}.{k}"), message),
        None => Ok(()),
    }
}

fn type_name(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a number",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a date",
        Value::Array(_) => "an array",
        Value::Table(_) => "a table",
    }
}

pub(super) fn number(v: &Value, field: &str, what: &str) -> Result<f64, Bad> {
    let x = match v {
        Value::Float(x) => *x,
        Value::Integer(i) => *i as f64,
        other => {
            return bad(
                field,
                format!("{what} is {}, expected a number", type_name(other)),
            )
        }
    };
    finite(x, field, what)
}

pub(super) fn finite(x: f64, field: &str, what: &str) -> Result<f64, Bad> {
    if x.is_finite() {
        Ok(x)
    } else {
        bad(field, format!("{what} is {x}, expected a finite number"))
    }
}

/// A matrix written as a list of rows, `[[1.0, 2.0], [3.0, 4.0]]`.
pub(super) fn matrix(v: &Value, field: &str) -> Result<DMatrix<f64>, Bad> {
    let Value::Array(rows) = v else {
        return bad(
            field,
            format!("expected a matrix (a list of rows), found {}", type_name(v)),
        );
    };
    let mut data: Vec<Vec<f64>> = Vec::with_capacity(rows.len());
    for (i, row) in rows.iter().enumerate() {
        let Value::Array(entries) = row else {
            return bad(
                field,
                format!(
                    "row {i} is {}, expected a list of numbers (write [[..], [..]])",
                    type_name(row)
                ),
            );
        };
        let mut r = Vec::with_capacity(entries.len());
        for (j, e) in entries.iter().enumerate() {
            r.push(number(e, field, &format!("entry [{i}][{j}]"))?);
        }
        if let Some(first) = data.first() {
            if r.len() != first.len() {
                return bad(
                    field,
                    format!(
                        "ragged rows: row {i} has {} entries, row 0 has {}",
                        r.len(),
                        first.len()
                    ),
                );
            }
        }
        data.push(r);
    }
    let ncols = data.first().map_or(0, Vec::len);
    Ok(DMatrix::from_fn(data.len(), ncols, |i, j| data[i][j]))
}

/// Check a matrix size; `why` explains where the expected size comes from.
pub(super) fn expect_size(
    m: &DMatrix<f64>,
    rows: usize,
    cols: usize,
    field: &str,
    why: &str,
) -> Result<(), Bad> {
    if m.nrows() == rows && m.ncols() == cols {
        Ok(())
    } else {
        bad(
            field,
            format!(
                "expected {rows}x{cols} ({why}), found {}x{}",
                m.nrows(),
                m.ncols()
            ),
        )
    }
}

pub(super) fn sized_matrix(
    v: &Value,
    rows: usize,
    cols: usize,
    field: &str,
    why: &str,
) -> Result<DMatrix<f64>, Bad> {
    let m = matrix(v, field)?;
    expect_size(&m, rows, cols, field, why)?;
    Ok(m)
}

/// A list of finite numbers of a given length.
pub(super) fn vector(xs: &[f64], len: usize, field: &str, why: &str) -> Result<Vec<f64>, Bad> {
    if xs.len() != len {
        return bad(
            field,
            format!("expected {len} values ({why}), found {}", xs.len()),
        );
    }
    for (k, x) in xs.iter().enumerate() {
        finite(*x, field, &format!("entry [{k}]"))?;
    }
    Ok(xs.to_vec())
}

/// A name usable as an FMU variable and an expression variable.
pub(super) fn check_name(name: &str, field: &str) -> Result<(), Bad> {
    if !is_identifier(name) {
        return bad(
            field,
            format!(
                "\"{name}\" is not an identifier (letters, digits, '_', not starting with a digit)"
            ),
        );
    }
    if is_reserved(name) {
        return bad(
            field,
            format!("\"{name}\" is a built-in function or constant name"),
        );
    }
    Ok(())
}

/// Compile an expression; `hint` is added to errors about unknown variables.
pub(super) fn expr(source: &str, vars: &[&str], field: &str, hint: &str) -> Result<Expr, Bad> {
    Expr::parse(source, vars).map_err(|e| {
        let mut message = e.to_string();
        if e.message.starts_with("unknown variable") && !hint.is_empty() {
            message.push_str("; ");
            message.push_str(hint);
        }
        Bad {
            field: field.into(),
            message,
        }
    })
}
