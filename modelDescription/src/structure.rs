//! `<ModelStructure>` derived from the table (FMI 2.0 spec 2.2.8).

use crate::rules::is_initial_unknown;
use crate::variable::{Causality, ScalarVariable};
use std::collections::HashMap;

/// One `<Unknown>`: the 1-based `ModelVariables` index and the 1-based indices it depends on
/// (`None`: attribute omitted, i.e. depends on all knowns).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Unknown {
    /// 1-based index in ModelVariables.
    pub index: usize,
    /// 1-based indices of the knowns it depends on; None: all.
    pub dependencies: Option<Vec<usize>>,
}

#[derive(Clone, Debug, Default, PartialEq, Eq)]
/// `<ModelStructure>`: the Outputs and InitialUnknowns lists.
pub struct ModelStructure {
    /// `<Outputs>`, in ModelVariables order.
    pub outputs: Vec<Unknown>,
    /// `<InitialUnknowns>`, in ModelVariables order.
    pub initial_unknowns: Vec<Unknown>,
}

impl ModelStructure {
    /// For a table that passed validation (names of dependencies resolve).
    pub(crate) fn build(vars: &[ScalarVariable]) -> ModelStructure {
        let index: HashMap<&str, usize> = vars
            .iter()
            .enumerate()
            .map(|(i, v)| (v.name.as_str(), i + 1))
            .collect();
        let resolve = |deps: &Option<Vec<String>>| {
            deps.as_ref().map(|names| {
                let mut ix: Vec<usize> = names
                    .iter()
                    .filter_map(|n| index.get(n.as_str()).copied())
                    .collect();
                ix.sort_unstable();
                ix
            })
        };
        let mut s = ModelStructure::default();
        for (i, v) in vars.iter().enumerate() {
            if v.causality == Causality::Output {
                s.outputs.push(Unknown {
                    index: i + 1,
                    dependencies: resolve(&v.output_dependencies),
                });
            }
            if is_initial_unknown(v) {
                s.initial_unknowns.push(Unknown {
                    index: i + 1,
                    dependencies: resolve(&v.initial_dependencies),
                });
            }
        }
        s
    }
}
