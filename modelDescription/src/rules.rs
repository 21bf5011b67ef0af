//! The FMI 2.0 rules about one variable, each written once: which causality/variability pairs
//! are legal and which `initial` each allows (spec 2.2.7), which variables are knowns and
//! unknowns of `<ModelStructure>` (2.2.8), and in which states fmi2SetXXX may set a variable
//! (4.2.4). [`validate`](crate::validate), [`ModelStructure`](crate::ModelStructure) and the
//! fmi2-export layer all ask these functions.

use crate::variable::{Causality, Initial, ScalarVariable, Variability};

/// Whether a causality/variability pair is legal in FMI 2.0 (spec 2.2.7 table; fmpy's list).
pub fn legal_pair(c: Causality, v: Variability) -> bool {
    use Causality as C;
    use Variability as V;
    matches!(
        (c, v),
        (C::Parameter | C::CalculatedParameter, V::Fixed | V::Tunable)
            | (C::Input, V::Discrete | V::Continuous)
            | (C::Output, V::Constant | V::Discrete | V::Continuous)
            | (C::Local, _)
            | (C::Independent, V::Continuous)
    )
}

/// For a legal causality/variability pair: the default `initial` and all allowed ones; `None` when
/// `initial` must not be given (input, independent) or the pair is illegal.
/// FMI 2.0 spec 2.2.7, cases A (exact only), B (calculated/approx), C (any), D/E (none).
pub fn allowed_initials(c: Causality, v: Variability) -> Option<(Initial, &'static [Initial])> {
    use Causality as C;
    use Initial::*;
    use Variability as V;
    const A: &[Initial] = &[Exact];
    const B: &[Initial] = &[Calculated, Approx];
    const CASE_C: &[Initial] = &[Calculated, Exact, Approx];
    match (c, v) {
        (C::Parameter, V::Fixed | V::Tunable) => Some((Exact, A)),
        (C::CalculatedParameter, V::Fixed | V::Tunable) => Some((Calculated, B)),
        (C::Output, V::Constant) | (C::Local, V::Constant) => Some((Exact, A)),
        (C::Output, V::Discrete | V::Continuous) | (C::Local, V::Discrete | V::Continuous) => {
            Some((Calculated, CASE_C))
        }
        (C::Local, V::Fixed | V::Tunable) => Some((Calculated, B)),
        _ => None,
    }
}

impl ScalarVariable {
    /// The `initial` in force: the declared one, else the spec's default (FMI 2.0 table in
    /// 2.2.7); `None` where `initial` is not defined (inputs, independent variables) or the pair
    /// is illegal.
    pub fn effective_initial(&self) -> Option<Initial> {
        if self.initial.is_some() {
            return self.initial;
        }
        allowed_initials(self.causality, self.variability).map(|(default, _)| default)
    }
}

/// Whether a variable belongs in `ModelStructure/InitialUnknowns`: outputs with initial approx or
/// calculated, and every calculatedParameter. (Co-simulation FMUs here expose no state
/// derivatives, so the spec's third group is empty.)
pub fn is_initial_unknown(v: &ScalarVariable) -> bool {
    match v.causality {
        Causality::Output => matches!(
            v.effective_initial(),
            Some(Initial::Approx | Initial::Calculated)
        ),
        Causality::CalculatedParameter => true,
        _ => false,
    }
}

/// Whether `v` may appear in an output's `dependencies` (CS: the knowns at a communication point).
pub fn is_output_known(v: &ScalarVariable) -> bool {
    matches!(v.causality, Causality::Input | Causality::Independent)
}

/// Whether `v` may appear in an initial unknown's `dependencies`: inputs, the independent
/// variable and variables whose value is fixed by an exact start value.
pub fn is_initial_known(v: &ScalarVariable) -> bool {
    matches!(v.causality, Causality::Input | Causality::Independent)
        || (!is_initial_unknown(v) && v.effective_initial() == Some(Initial::Exact))
}

/// In which co-simulation states fmi2SetXXX may set a variable (FMI 2.0 spec 4.2.4, the
/// conditions on fmi2SetReal & co.; the other states allow no set at all).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Settable {
    /// After fmi2Instantiate, before fmi2EnterInitializationMode.
    pub instantiated: bool,
    /// Between fmi2EnterInitializationMode and fmi2ExitInitializationMode.
    pub initialization_mode: bool,
    /// Between communication steps (stepComplete).
    pub step_complete: bool,
}

/// Where `v` may be set: inputs and tunable parameters always (before and during the run),
/// other variables with initial exact before the run, initial approx only before
/// initialization; constants, the independent variable and calculated values never.
pub fn settable(v: &ScalarVariable) -> Settable {
    let (before_init, always, only_instantiated) = (
        Settable {
            instantiated: true,
            initialization_mode: true,
            step_complete: false,
        },
        Settable {
            instantiated: true,
            initialization_mode: true,
            step_complete: true,
        },
        Settable {
            instantiated: true,
            ..Settable::default()
        },
    );
    match (v.causality, v.variability, v.effective_initial()) {
        (_, Variability::Constant, _) | (Causality::Independent, _, _) => Settable::default(),
        (Causality::Input, _, _) => always,
        (Causality::Parameter, Variability::Tunable, _) => always,
        (_, _, Some(Initial::Exact)) => before_init,
        (_, _, Some(Initial::Approx)) => only_instantiated,
        _ => Settable::default(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settable_follows_section_4_2_4() {
        let s = |v: ScalarVariable| settable(&v);
        let never = Settable::default();
        assert!(s(ScalarVariable::real("u", 0).input()).step_complete);
        assert!(s(ScalarVariable::real("p", 0).tunable_parameter()).step_complete);
        let fixed = s(ScalarVariable::real("p", 0).parameter());
        assert!(fixed.initialization_mode && !fixed.step_complete);
        let approx = s(ScalarVariable::real("g", 0).initial(Initial::Approx));
        assert!(approx.instantiated && !approx.initialization_mode);
        assert_eq!(s(ScalarVariable::real("y", 0).output()), never);
        assert_eq!(
            s(ScalarVariable::real("c", 0).calculated_parameter()),
            never
        );
        let constant = ScalarVariable::real("k", 0)
            .output()
            .variability(Variability::Constant);
        assert_eq!(s(constant), never);
    }
}
