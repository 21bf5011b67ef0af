//! The optional `[units]` table: `name = "unit"` or `name = { unit = "...", display = "..." }`
//! for states, inputs, outputs and plant parameters.

use super::convert::{bad, known_keys, Bad};
use crate::units::{Units, VariableUnit};
use model_description::units::{display_units_of, known_display_unit};
use toml::Value;

/// `allowed` are the names a unit may be given to (states, inputs, outputs, plant parameters).
pub(super) fn units(table: Option<&toml::Table>, allowed: &[&str]) -> Result<Units, Bad> {
    let mut out = Units::default();
    let Some(table) = table else {
        return Ok(out);
    };
    for (name, v) in table {
        let field = format!("units.{name}");
        if !allowed.contains(&name.as_str()) {
            return bad(
                field,
                format!(
                    "\"{name}\" is not a state, input, output or plant parameter ({})",
                    allowed.join(", ")
                ),
            );
        }
        let (unit, display) =
            match v {
                Value::String(u) => (u.clone(), None),
                Value::Table(t) => {
                    let expected = "unknown key: expected unit and display";
                    known_keys(t, &["unit", "display"], &field, expected)?;
                    let text = |key: &str| match t.get(key) {
                        None => Ok(None),
                        Some(Value::String(s)) => Ok(Some(s.clone())),
                        Some(_) => bad(format!("{field}.{key}"), "expected a string"),
                    };
                    let Some(unit) = text("unit")? else {
                        return bad(format!("{field}.unit"), "missing: the unit of the variable");
                    };
                    (unit, text("display")?)
                }
                _ => return bad(
                    field,
                    "expected a unit name (\"m\") or a table { unit = \"rad\", display = \"deg\" }",
                ),
            };
        check_unit_name(&unit, &field)?;
        if let Some(d) = &display {
            if known_display_unit(&unit, d).is_none() {
                let known = display_units_of(&unit);
                let hint = if known.is_empty() {
                    format!("tsfmu knows no display unit of \"{unit}\"")
                } else {
                    format!("known display units of \"{unit}\": {}", known.join(", "))
                };
                return bad(
                    format!("{field}.display"),
                    format!("unknown display unit \"{d}\" ({hint})"),
                );
            }
        }
        out.of.insert(name.clone(), VariableUnit { unit, display });
    }
    Ok(out)
}

/// Unit names go into XML attributes: printable, no surrounding blanks, not empty.
fn check_unit_name(unit: &str, field: &str) -> Result<(), Bad> {
    if unit.is_empty() || unit.trim() != unit || unit.len() > 64 {
        return bad(
            field,
            format!("unit \"{unit}\" must be 1 to 64 characters without surrounding spaces"),
        );
    }
    if let Some(c) = unit
        .chars()
        .find(|&c| c.is_control() || c == '\u{FFFE}' || c == '\u{FFFF}')
    {
        return bad(
            field,
            format!("unit contains the control character U+{:04X}", c as u32),
        );
    }
    Ok(())
}
