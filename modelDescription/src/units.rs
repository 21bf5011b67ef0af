//! The units tsfmu can declare in `<UnitDefinitions>` with their SI base units (FMI 2.0 2.2.2:
//! value_SI = factor * value + offset; value_display = factor * value + offset).
//!
//! A unit the catalogue does not know is still declared, without `<BaseUnit>`, which FMI 2.0
//! allows (tools then compare names only). A display unit must be in the catalogue: its factor
//! and offset are part of the declaration.

use crate::info::{BaseUnit, Unit};
use crate::variable::{Kind, ScalarVariable};

/// Exponents of the SI base units in FMI's order: kg, m, s, A, K, mol, cd, rad.
pub type Exponents = [i32; 8];

/// A unit of the catalogue: value_SI = factor * value + offset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KnownUnit {
    /// The unit's name.
    pub name: &'static str,
    /// Its SI base-unit exponents.
    pub exponents: Exponents,
    /// value in SI = factor * value + offset.
    pub factor: f64,
    /// See `factor`.
    pub offset: f64,
}

/// A display unit of the catalogue for `unit`: value_display = factor * value + offset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KnownDisplayUnit {
    /// The unit it displays.
    pub unit: &'static str,
    /// The display unit's name.
    pub name: &'static str,
    /// display value = factor * value + offset.
    pub factor: f64,
    /// See `factor`.
    pub offset: f64,
}

const fn si(name: &'static str, exponents: Exponents) -> KnownUnit {
    KnownUnit {
        name,
        exponents,
        factor: 1.0,
        offset: 0.0,
    }
}

/// The units tsfmu declares with a `<BaseUnit>` (exponents: kg, m, s, A, K, mol, cd, rad).
pub const KNOWN_UNITS: &[KnownUnit] = &[
    si("1", [0, 0, 0, 0, 0, 0, 0, 0]),
    si("kg", [1, 0, 0, 0, 0, 0, 0, 0]),
    si("m", [0, 1, 0, 0, 0, 0, 0, 0]),
    si("s", [0, 0, 1, 0, 0, 0, 0, 0]),
    si("A", [0, 0, 0, 1, 0, 0, 0, 0]),
    si("K", [0, 0, 0, 0, 1, 0, 0, 0]),
    si("mol", [0, 0, 0, 0, 0, 1, 0, 0]),
    si("cd", [0, 0, 0, 0, 0, 0, 1, 0]),
    si("rad", [0, 0, 0, 0, 0, 0, 0, 1]),
    si("1/s", [0, 0, -1, 0, 0, 0, 0, 0]),
    si("Hz", [0, 0, -1, 0, 0, 0, 0, 0]),
    si("m/s", [0, 1, -1, 0, 0, 0, 0, 0]),
    si("m/s2", [0, 1, -2, 0, 0, 0, 0, 0]),
    si("rad/s", [0, 0, -1, 0, 0, 0, 0, 1]),
    si("rad/s2", [0, 0, -2, 0, 0, 0, 0, 1]),
    si("N", [1, 1, -2, 0, 0, 0, 0, 0]),
    si("N.m", [1, 2, -2, 0, 0, 0, 0, 0]),
    si("Pa", [1, -1, -2, 0, 0, 0, 0, 0]),
    si("J", [1, 2, -2, 0, 0, 0, 0, 0]),
    si("W", [1, 2, -3, 0, 0, 0, 0, 0]),
    si("V", [1, 2, -3, -1, 0, 0, 0, 0]),
    si("Ohm", [1, 2, -3, -2, 0, 0, 0, 0]),
    si("m3", [0, 3, 0, 0, 0, 0, 0, 0]),
    si("m3/s", [0, 3, -1, 0, 0, 0, 0, 0]),
    si("kg/s", [1, 0, -1, 0, 0, 0, 0, 0]),
    si("kg/m3", [1, -3, 0, 0, 0, 0, 0, 0]),
    KnownUnit {
        name: "degC",
        exponents: [0, 0, 0, 0, 1, 0, 0, 0],
        factor: 1.0,
        offset: 273.15,
    },
    KnownUnit {
        name: "bar",
        exponents: [1, -1, -2, 0, 0, 0, 0, 0],
        factor: 1e5,
        offset: 0.0,
    },
];

const RAD_TO_DEG: f64 = 180.0 / std::f64::consts::PI;

const fn display(unit: &'static str, name: &'static str, factor: f64) -> KnownDisplayUnit {
    KnownDisplayUnit {
        unit,
        name,
        factor,
        offset: 0.0,
    }
}

/// The display units tsfmu can declare, per unit.
pub const KNOWN_DISPLAY_UNITS: &[KnownDisplayUnit] = &[
    display("rad", "deg", RAD_TO_DEG),
    display("rad/s", "deg/s", RAD_TO_DEG),
    display("rad/s", "rpm", 60.0 / (2.0 * std::f64::consts::PI)),
    display("rad/s2", "deg/s2", RAD_TO_DEG),
    display("m/s", "km/h", 3.6),
    display("m", "mm", 1e3),
    display("m", "cm", 1e2),
    display("m", "km", 1e-3),
    display("s", "ms", 1e3),
    display("s", "min", 1.0 / 60.0),
    display("s", "h", 1.0 / 3600.0),
    display("Pa", "kPa", 1e-3),
    display("Pa", "bar", 1e-5),
    display("1", "%", 1e2),
    display("A", "mA", 1e3),
    display("V", "mV", 1e3),
    KnownDisplayUnit {
        unit: "K",
        name: "degC",
        factor: 1.0,
        offset: -273.15,
    },
];

/// The catalogue entry of a unit name, if tsfmu knows its SI base units.
pub fn known_unit(name: &str) -> Option<&'static KnownUnit> {
    KNOWN_UNITS.iter().find(|u| u.name == name)
}

/// The catalogue entry of display unit `name` of `unit`.
pub fn known_display_unit(unit: &str, name: &str) -> Option<&'static KnownDisplayUnit> {
    KNOWN_DISPLAY_UNITS
        .iter()
        .find(|d| d.unit == unit && d.name == name)
}

/// The display units the catalogue has for `unit`, for error messages.
pub fn display_units_of(unit: &str) -> Vec<&'static str> {
    KNOWN_DISPLAY_UNITS
        .iter()
        .filter(|d| d.unit == unit)
        .map(|d| d.name)
        .collect()
}

/// `<UnitDefinitions>` for the (unit, display unit) pairs a table uses, plus "s" (time is always
/// in seconds): one `<Unit>` per unit name in first-use order, each with the display units used.
pub fn unit_definitions<'a>(
    used: impl IntoIterator<Item = (&'a str, Option<&'a str>)>,
) -> Vec<Unit> {
    let mut units: Vec<Unit> = Vec::new();
    for (name, display) in std::iter::once(("s", None)).chain(used) {
        let i = match units.iter().position(|u| u.name == name) {
            Some(i) => i,
            None => {
                let mut u = Unit::new(name);
                if let Some(k) = known_unit(name) {
                    let e = k.exponents;
                    u = u.with_base(BaseUnit {
                        kg: e[0],
                        m: e[1],
                        s: e[2],
                        a: e[3],
                        k: e[4],
                        mol: e[5],
                        cd: e[6],
                        rad: e[7],
                        factor: k.factor,
                        offset: k.offset,
                    });
                }
                units.push(u);
                units.len() - 1
            }
        };
        if let Some(d) = display.and_then(|d| known_display_unit(name, d)) {
            if !units[i].display_units.iter().any(|x| x.name == d.name) {
                units[i] = units[i].clone().with_display(d.name, d.factor, d.offset);
            }
        }
    }
    units
}

/// `<UnitDefinitions>` for exactly the units and display units the variables of a table name.
pub fn definitions_for(vars: &[ScalarVariable]) -> Vec<Unit> {
    unit_definitions(vars.iter().filter_map(|v| match &v.kind {
        Kind::Real(a) => a.unit.as_deref().map(|u| (u, a.display_unit.as_deref())),
        _ => None,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn catalogue_names_are_unique_and_display_units_belong_to_known_units() {
        for (i, u) in KNOWN_UNITS.iter().enumerate() {
            assert!(
                KNOWN_UNITS[..i].iter().all(|v| v.name != u.name),
                "{}",
                u.name
            );
        }
        for (i, d) in KNOWN_DISPLAY_UNITS.iter().enumerate() {
            assert!(known_unit(d.unit).is_some(), "{}", d.unit);
            assert!(KNOWN_DISPLAY_UNITS[..i]
                .iter()
                .all(|e| (e.unit, e.name) != (d.unit, d.name)));
        }
        // 90 deg is a right angle, 0 degC is 273.15 K.
        let deg = known_display_unit("rad", "deg").unwrap();
        assert!((deg.factor * std::f64::consts::FRAC_PI_2 - 90.0).abs() < 1e-12);
        let c = known_display_unit("K", "degC").unwrap();
        assert_eq!(c.factor * 273.15 + c.offset, 0.0);
    }

    #[test]
    fn definitions_declare_each_unit_once_with_its_display_units() {
        let u = unit_definitions([
            ("rad", Some("deg")),
            ("N", None),
            ("rad", None),
            ("furlong", None),
        ]);
        let names: Vec<&str> = u.iter().map(|u| u.name.as_str()).collect();
        assert_eq!(names, ["s", "rad", "N", "furlong"]);
        assert_eq!(u[1].display_units.len(), 1);
        assert_eq!(u[2].base.as_ref().unwrap().kg, 1);
        assert!(u[3].base.is_none());
    }
}
