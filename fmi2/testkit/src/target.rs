//! The FMU under test: its functions, model identifier, GUID and variables.

use crate::api::Api;
use crate::inst::{Callbacks, Inst};
use fmi2_export::model_description::{BaseType, Causality, ScalarVariable, Variability};
use fmi2_export::sys::fmi2Type_fmi2CoSimulation;

/// Base type of a variable, as MISUSE.md names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ty {
    Real,
    Integer,
    Boolean,
    String,
}

/// What the tests need of one variable.
#[derive(Clone, Debug)]
pub struct Var {
    pub name: String,
    pub vr: u32,
    pub ty: Ty,
    pub causality: Causality,
    pub variability: Variability,
}

/// The FMU under test: its functions, model identifier, GUID and variables.
#[derive(Clone)]
pub struct Target {
    pub api: Api,
    pub identifier: &'static str,
    pub guid: String,
    pub vars: Vec<Var>,
}

impl Target {
    pub fn new(
        api: Api,
        identifier: &'static str,
        guid: String,
        table: &[ScalarVariable],
    ) -> Target {
        let vars = table
            .iter()
            .map(|v| Var {
                name: v.name.clone(),
                vr: v.value_reference,
                ty: match v.base_type() {
                    BaseType::Real => Ty::Real,
                    BaseType::Integer => Ty::Integer,
                    BaseType::Boolean => Ty::Boolean,
                },
                causality: v.causality,
                variability: v.variability,
            })
            .collect();
        Target {
            api,
            identifier,
            guid,
            vars,
        }
    }

    pub fn vrs(&self, ty: Ty, pred: impl Fn(&Var) -> bool) -> Vec<u32> {
        self.vars
            .iter()
            .filter(|v| v.ty == ty && pred(v))
            .map(|v| v.vr)
            .collect()
    }
    pub fn real_inputs(&self) -> Vec<u32> {
        self.vrs(Ty::Real, |v| v.causality == Causality::Input)
    }
    pub fn real_outputs(&self) -> Vec<u32> {
        self.vrs(Ty::Real, |v| v.causality == Causality::Output)
    }
    pub fn all_reals(&self) -> Vec<u32> {
        self.vrs(Ty::Real, |_| true)
    }
    pub fn tunable_reals(&self) -> Vec<u32> {
        self.vrs(Ty::Real, |v| {
            v.causality == Causality::Parameter && v.variability == Variability::Tunable
        })
    }
    pub fn vr_of(&self, name: &str) -> u32 {
        self.vars
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("{}: no variable {name}", self.identifier))
            .vr
    }

    /// A fresh instance (NULL resource location: the built-in example).
    pub fn instance(&self, name: &str) -> Inst {
        self.try_instance(name, Some(&self.guid), None)
            .expect("fmi2Instantiate returned NULL")
    }

    pub fn try_instance(
        &self,
        name: &str,
        guid: Option<&str>,
        resources: Option<&str>,
    ) -> Option<Inst> {
        let (inst, _) = Inst::create(
            &self.api,
            Some(name),
            fmi2Type_fmi2CoSimulation,
            guid,
            resources,
            Callbacks::default(),
        );
        inst
    }
}
