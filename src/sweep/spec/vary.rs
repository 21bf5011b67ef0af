//! One `[[vary]]` entry: which FMU and variable, and its values (`values`, `range` with
//! `points`, or a `distribution`). Errors are (field, message), the field relative to the spec.

use super::raw::RawVary;
use super::{FieldError, Role, Values, Vary};

/// The entry's fields, named in messages as `vary[i].<field>`.
struct Fields {
    field: String,
}

impl Fields {
    fn err(&self, f: &str, m: String) -> FieldError {
        (format!("{}.{f}", self.field), m)
    }

    fn finite(&self, f: &str, x: f64) -> Result<f64, FieldError> {
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.err(f, format!("must be finite, got {x}")))
        }
    }

    fn need(&self, f: &str, x: Option<f64>, dist: &str) -> Result<f64, FieldError> {
        x.ok_or_else(|| self.err(f, format!("missing: distribution `{dist}` needs it")))
            .and_then(|x| self.finite(f, x))
    }

    /// None of the fields `names` is given in `v` (the first one that is, is the error).
    fn unused(&self, v: &RawVary, names: &[&str]) -> Result<(), FieldError> {
        match names.iter().find(|n| given(v, n)) {
            Some(n) => Err(self.err(n, "does not apply here".into())),
            None => Ok(()),
        }
    }
}

/// Whether the optional number field `name` of the entry is given.
fn given(v: &RawVary, name: &str) -> bool {
    match name {
        "points" => v.points.is_some(),
        "low" => v.low.is_some(),
        "high" => v.high.is_some(),
        "mean" => v.mean.is_some(),
        "std" => v.std.is_some(),
        other => unreachable!("vary has no optional number field {other}"),
    }
}

pub(super) fn parse_vary(i: usize, v: RawVary) -> Result<Vary, FieldError> {
    let f = Fields {
        field: format!("vary[{}]", i + 1),
    };
    let role = match v.fmu.as_str() {
        "plant" => Role::Plant,
        "controller" => Role::Controller,
        other => {
            return Err(f.err(
                "fmu",
                format!("unknown FMU `{other}` (expected plant or controller)"),
            ))
        }
    };
    if v.name.trim().is_empty() {
        return Err(f.err("name", "is empty".into()));
    }
    let given: Vec<&str> = [
        ("values", v.values.is_some()),
        ("range", v.range.is_some()),
        ("distribution", v.distribution.is_some()),
    ]
    .into_iter()
    .filter(|(_, g)| *g)
    .map(|(n, _)| n)
    .collect();
    if given.len() != 1 {
        return Err((
            f.field.clone(),
            format!(
                "give exactly one of values, range (with points) or distribution (got {})",
                if given.is_empty() {
                    "none".to_string()
                } else {
                    given.join(", ")
                }
            ),
        ));
    }
    let values = if let Some(list) = &v.values {
        listed(&f, &v, list)?
    } else if let Some(r) = &v.range {
        range(&f, &v, r)?
    } else {
        distribution(&f, &v)?
    };
    Ok(Vary {
        field: f.field,
        role,
        name: v.name.trim().to_string(),
        values,
    })
}

/// `values = [...]`.
fn listed(f: &Fields, v: &RawVary, list: &[f64]) -> Result<Values, FieldError> {
    f.unused(v, &["points", "low", "high", "mean", "std"])?;
    if list.is_empty() {
        return Err(f.err("values", "is empty".into()));
    }
    for x in list {
        f.finite("values", *x)?;
    }
    Ok(Values::Discrete(list.to_vec()))
}

/// `range = [low, high]` with `points`.
fn range(f: &Fields, v: &RawVary, r: &[f64]) -> Result<Values, FieldError> {
    f.unused(v, &["low", "high", "mean", "std"])?;
    let [lo, hi] = r[..] else {
        return Err(f.err(
            "range",
            format!("needs two numbers [low, high], got {}", r.len()),
        ));
    };
    f.finite("range", lo)?;
    f.finite("range", hi)?;
    if lo > hi {
        return Err(f.err("range", format!("is empty: low {lo} > high {hi}")));
    }
    let n = v.points.ok_or_else(|| {
        f.err(
            "points",
            "missing: a range needs its number of points".into(),
        )
    })?;
    if n < 1 || (n == 1 && lo != hi) || n > 1_000_000 {
        return Err(f.err(
            "points",
            format!("must be in 2..=1000000 (or 1 when low = high), got {n}"),
        ));
    }
    if lo == hi && n != 1 {
        return Err(f.err("range", format!("is a single point {lo}: use points = 1")));
    }
    let n = n as usize;
    // Endpoints exact; interior points lo + k (hi - lo) / (n - 1).
    Ok(Values::Discrete(
        (0..n)
            .map(|k| {
                if k == 0 {
                    lo
                } else if k + 1 == n {
                    hi
                } else {
                    lo + k as f64 * (hi - lo) / (n - 1) as f64
                }
            })
            .collect(),
    ))
}

/// `distribution = "uniform" | "log-uniform" | "normal"` with its parameters.
fn distribution(f: &Fields, v: &RawVary) -> Result<Values, FieldError> {
    let dist = v.distribution.as_deref().unwrap_or_default();
    f.unused(v, &["points"])?;
    match dist {
        "uniform" | "log-uniform" => {
            f.unused(v, &["mean", "std"])?;
            let low = f.need("low", v.low, dist)?;
            let high = f.need("high", v.high, dist)?;
            if low >= high {
                return Err(f.err("high", format!("must be above low ({low}), got {high}")));
            }
            if dist == "uniform" {
                Ok(Values::Uniform { low, high })
            } else if low <= 0.0 {
                Err(f.err(
                    "low",
                    format!("must be positive for log-uniform, got {low}"),
                ))
            } else {
                Ok(Values::LogUniform { low, high })
            }
        }
        "normal" => {
            f.unused(v, &["low", "high"])?;
            let mean = f.need("mean", v.mean, dist)?;
            let std = f.need("std", v.std, dist)?;
            if std <= 0.0 {
                return Err(f.err("std", format!("must be positive, got {std}")));
            }
            Ok(Values::Normal { mean, std })
        }
        d => Err(f.err(
            "distribution",
            format!("unknown distribution `{d}` (expected uniform, normal or log-uniform)"),
        )),
    }
}
