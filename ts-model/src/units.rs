//! Physical units of a model's variables: the model file's optional `[units]` table. The unit
//! catalogue (SI base units, display units) is FMI's and lives in `model_description::units`.

use model_description::ScalarVariable;
use std::collections::BTreeMap;

/// The unit (and optional display unit) of one variable, as named in `[units]`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct VariableUnit {
    /// The unit, e.g. `rad`.
    pub unit: String,
    /// The display unit, e.g. `deg`, if given.
    pub display: Option<String>,
}

/// `[units]` by variable name (states, inputs, outputs, plant parameters). Empty: no units.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Units {
    /// Variable name -> its unit.
    pub of: BTreeMap<String, VariableUnit>,
}

impl Units {
    /// The unit of a variable, if the file gives one.
    pub fn get(&self, name: &str) -> Option<&VariableUnit> {
        self.of.get(name)
    }

    /// The Real `name` at value reference `vr` with the unit the file gives `quantity`.
    pub fn real(&self, name: impl Into<String>, vr: u32, quantity: &str) -> ScalarVariable {
        self.apply(ScalarVariable::real(name, vr), quantity)
    }

    /// `v` with the unit and display unit the file gives variable `name` (unchanged if none).
    pub fn apply(&self, v: ScalarVariable, name: &str) -> ScalarVariable {
        match self.get(name) {
            None => v,
            Some(u) => {
                let v = v.unit(u.unit.as_str());
                match &u.display {
                    Some(d) => v.display_unit(d.as_str()),
                    None => v,
                }
            }
        }
    }
}
