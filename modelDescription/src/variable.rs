//! The variable table: one `ScalarVariable` per FMI 2.0 scalar, built with small builder methods.

use std::fmt;

/// FMI 2.0 `causality` (spec 2.2.7).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Causality {
    /// `parameter`: set by the host, fixed or tunable.
    Parameter,
    /// `calculatedParameter`: computed from parameters.
    CalculatedParameter,
    /// `input`
    Input,
    /// `output`
    Output,
    /// `local`
    Local,
    /// `independent` (time)
    Independent,
}

/// FMI 2.0 `variability` (spec 2.2.7).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Variability {
    /// `constant`
    Constant,
    /// `fixed`: changes only before initialization ends.
    Fixed,
    /// `tunable`: may change between steps.
    Tunable,
    /// `discrete`
    Discrete,
    /// `continuous`
    Continuous,
}

/// FMI 2.0 `initial` (spec 2.2.7).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Initial {
    /// `exact`: the start value is the value.
    Exact,
    /// `approx`: the start value is a guess for an iteration.
    Approx,
    /// `calculated`: computed at initialization.
    Calculated,
}

impl Causality {
    /// The XML attribute value.
    pub fn as_str(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
            Causality::Independent => "independent",
        }
    }
}

impl Variability {
    /// The XML attribute value.
    pub fn as_str(self) -> &'static str {
        match self {
            Variability::Constant => "constant",
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

impl Initial {
    /// The XML attribute value.
    pub fn as_str(self) -> &'static str {
        match self {
            Initial::Exact => "exact",
            Initial::Approx => "approx",
            Initial::Calculated => "calculated",
        }
    }
}

macro_rules! display_as_str {
    ($($t:ty),*) => {$(
        impl fmt::Display for $t {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.as_str())
            }
        }
    )*};
}
display_as_str!(Causality, Variability, Initial);

/// Attributes of a `<Real>` element.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RealAttrs {
    /// start
    pub start: Option<f64>,
    /// Must name a unit of `ModelInfo::units`.
    pub unit: Option<String>,
    /// Must name a display unit of `unit` (FMI 2.0 2.2.7: only with a unit).
    pub display_unit: Option<String>,
    /// min
    pub min: Option<f64>,
    /// max
    pub max: Option<f64>,
    /// nominal
    pub nominal: Option<f64>,
}

/// Attributes of an `<Integer>` element.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct IntegerAttrs {
    /// start
    pub start: Option<i32>,
    /// min
    pub min: Option<i32>,
    /// max
    pub max: Option<i32>,
}

/// The base type of a variable with its type-specific attributes.
#[derive(Clone, Debug, PartialEq)]
pub enum Kind {
    /// `<Real>`
    Real(RealAttrs),
    /// `<Integer>`
    Integer(IntegerAttrs),
    /// `<Boolean>`
    Boolean {
        /// start
        start: Option<bool>,
    },
}

/// The three base types this crate supports (no String or Enumeration variables).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BaseType {
    /// Real
    Real,
    /// Integer
    Integer,
    /// Boolean
    Boolean,
}

impl fmt::Display for BaseType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            BaseType::Real => "Real",
            BaseType::Integer => "Integer",
            BaseType::Boolean => "Boolean",
        })
    }
}

/// A start value of any base type, for [`ScalarVariable::start`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Start {
    /// A Real start value.
    Real(f64),
    /// An Integer start value.
    Integer(i32),
    /// A Boolean start value.
    Boolean(bool),
}

impl From<f64> for Start {
    fn from(v: f64) -> Self {
        Start::Real(v)
    }
}
impl From<i32> for Start {
    fn from(v: i32) -> Self {
        Start::Integer(v)
    }
}
impl From<bool> for Start {
    fn from(v: bool) -> Self {
        Start::Boolean(v)
    }
}

/// One FMI 2.0 scalar variable.
///
/// Dependencies name other variables of the table; `None` omits the `dependencies` attribute
/// (meaning "depends on all knowns"), `Some(vec![])` renders `dependencies=""` (depends on none).
#[derive(Clone, Debug, PartialEq)]
pub struct ScalarVariable {
    /// name
    pub name: String,
    /// valueReference
    pub value_reference: u32,
    /// description
    pub description: Option<String>,
    /// causality
    pub causality: Causality,
    /// variability
    pub variability: Variability,
    /// `None`: the spec's default for the causality/variability pair (see [`Self::effective_initial`]).
    pub initial: Option<Initial>,
    /// The base type and its attributes.
    pub kind: Kind,
    /// For `ModelStructure/Outputs`: the inputs this output depends on directly.
    pub output_dependencies: Option<Vec<String>>,
    /// For `ModelStructure/InitialUnknowns`: the knowns (inputs, exact/approx start values) this
    /// initial unknown depends on.
    pub initial_dependencies: Option<Vec<String>>,
}

impl ScalarVariable {
    fn new(
        name: impl Into<String>,
        value_reference: u32,
        kind: Kind,
        variability: Variability,
    ) -> Self {
        ScalarVariable {
            name: name.into(),
            value_reference,
            description: None,
            causality: Causality::Local,
            variability,
            initial: None,
            kind,
            output_dependencies: None,
            initial_dependencies: None,
        }
    }

    /// A local continuous Real; refine with the builder methods.
    pub fn real(name: impl Into<String>, value_reference: u32) -> Self {
        Self::new(
            name,
            value_reference,
            Kind::Real(RealAttrs::default()),
            Variability::Continuous,
        )
    }

    /// A local discrete Integer.
    pub fn integer(name: impl Into<String>, value_reference: u32) -> Self {
        Self::new(
            name,
            value_reference,
            Kind::Integer(IntegerAttrs::default()),
            Variability::Discrete,
        )
    }

    /// A local discrete Boolean.
    pub fn boolean(name: impl Into<String>, value_reference: u32) -> Self {
        Self::new(
            name,
            value_reference,
            Kind::Boolean { start: None },
            Variability::Discrete,
        )
    }

    /// With a description.
    pub fn describe(mut self, text: impl Into<String>) -> Self {
        self.description = Some(text.into());
        self
    }

    /// With this causality.
    pub fn causality(mut self, c: Causality) -> Self {
        self.causality = c;
        self
    }
    /// With this variability.
    pub fn variability(mut self, v: Variability) -> Self {
        self.variability = v;
        self
    }
    /// With this initial.
    pub fn initial(mut self, i: Initial) -> Self {
        self.initial = Some(i);
        self
    }

    /// Causality input (keeps the variability: continuous for Real, discrete otherwise).
    pub fn input(self) -> Self {
        self.causality(Causality::Input)
    }
    /// Causality output (keeps the variability).
    pub fn output(self) -> Self {
        self.causality(Causality::Output)
    }
    /// Causality parameter, variability fixed (set before initialisation only).
    pub fn parameter(self) -> Self {
        self.causality(Causality::Parameter)
            .variability(Variability::Fixed)
    }
    /// Causality parameter, variability tunable (may also be set between steps).
    pub fn tunable_parameter(self) -> Self {
        self.causality(Causality::Parameter)
            .variability(Variability::Tunable)
    }
    /// Causality calculatedParameter, variability fixed.
    pub fn calculated_parameter(self) -> Self {
        self.causality(Causality::CalculatedParameter)
            .variability(Variability::Fixed)
    }

    /// Sets the start value. Panics if the value's type is not the variable's base type: that is
    /// a bug in the table's source, caught the first time the table is built.
    pub fn start(mut self, value: impl Into<Start>) -> Self {
        match (&mut self.kind, value.into()) {
            (Kind::Real(a), Start::Real(v)) => a.start = Some(v),
            (Kind::Integer(a), Start::Integer(v)) => a.start = Some(v),
            (Kind::Boolean { start }, Start::Boolean(v)) => *start = Some(v),
            (_, v) => panic!(
                "variable {}: start value {v:?} does not match its type {}",
                self.name,
                self.base_type()
            ),
        }
        self
    }

    /// Unit of a Real (panics on other types, see [`Self::start`]).
    pub fn unit(mut self, unit: impl Into<String>) -> Self {
        self.real_attrs_mut("unit").unit = Some(unit.into());
        self
    }
    /// Display unit of a Real (panics on other types, see [`Self::start`]).
    pub fn display_unit(mut self, unit: impl Into<String>) -> Self {
        self.real_attrs_mut("displayUnit").display_unit = Some(unit.into());
        self
    }
    /// Nominal value of a Real.
    pub fn nominal(mut self, v: f64) -> Self {
        self.real_attrs_mut("nominal").nominal = Some(v);
        self
    }
    /// Minimum of a Real or Integer, of the variable's type (panics otherwise, see [`Self::start`]).
    pub fn min(self, value: impl Into<Start>) -> Self {
        self.limit("min", value.into(), |a| &mut a.min, |a| &mut a.min)
    }
    /// Maximum of a Real or Integer, of the variable's type.
    pub fn max(self, value: impl Into<Start>) -> Self {
        self.limit("max", value.into(), |a| &mut a.max, |a| &mut a.max)
    }
    /// Sets the limit `which` (min or max) that `real` and `integer` select.
    fn limit(
        mut self,
        which: &str,
        value: Start,
        real: fn(&mut RealAttrs) -> &mut Option<f64>,
        integer: fn(&mut IntegerAttrs) -> &mut Option<i32>,
    ) -> Self {
        match (&mut self.kind, value) {
            (Kind::Real(a), Start::Real(v)) => *real(a) = Some(v),
            (Kind::Integer(a), Start::Integer(v)) => *integer(a) = Some(v),
            (_, v) => panic!(
                "variable {}: {which} {v:?} does not fit its type {}",
                self.name,
                self.base_type()
            ),
        }
        self
    }

    /// The inputs this output depends on directly (`&[]` for none: `dependencies=""`).
    pub fn depends_on<S: AsRef<str>>(mut self, names: &[S]) -> Self {
        self.output_dependencies = Some(names.iter().map(|s| s.as_ref().to_string()).collect());
        self
    }

    /// The knowns this initial unknown depends on during initialisation (`&[]` for none).
    pub fn initially_depends_on<S: AsRef<str>>(mut self, names: &[S]) -> Self {
        self.initial_dependencies = Some(names.iter().map(|s| s.as_ref().to_string()).collect());
        self
    }

    fn real_attrs_mut(&mut self, what: &str) -> &mut RealAttrs {
        match &mut self.kind {
            Kind::Real(a) => a,
            _ => panic!(
                "variable {}: {what} is only defined for Real variables",
                self.name
            ),
        }
    }

    /// Real, Integer or Boolean.
    pub fn base_type(&self) -> BaseType {
        match self.kind {
            Kind::Real(_) => BaseType::Real,
            Kind::Integer(_) => BaseType::Integer,
            Kind::Boolean { .. } => BaseType::Boolean,
        }
    }

    /// The start value, if any.
    pub fn start_value(&self) -> Option<Start> {
        match &self.kind {
            Kind::Real(a) => a.start.map(Start::Real),
            Kind::Integer(a) => a.start.map(Start::Integer),
            Kind::Boolean { start } => start.map(Start::Boolean),
        }
    }
}

/// Structured name of a vector entry, 1-based: `vector_name("x", 2)` is `x[2]`.
pub fn vector_name(base: &str, i: usize) -> String {
    assert!(
        i >= 1,
        "{base}: FMI structured names are 1-based, got index 0"
    );
    format!("{base}[{i}]")
}

/// Structured name of a matrix entry, 1-based: `matrix_name("K", 1, 2)` is `K[1,2]`.
pub fn matrix_name(base: &str, i: usize, j: usize) -> String {
    assert!(
        i >= 1 && j >= 1,
        "{base}: FMI structured names are 1-based, got [{i},{j}]"
    );
    format!("{base}[{i},{j}]")
}

/// All entry names of a `rows x cols` matrix in row-major order (`K[1,1]`, `K[1,2]`, ...).
pub fn matrix_names(base: &str, rows: usize, cols: usize) -> Vec<String> {
    (1..=rows)
        .flat_map(|i| (1..=cols).map(move |j| matrix_name(base, i, j)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn structured_names_are_one_based_row_major() {
        assert_eq!(vector_name("x", 3), "x[3]");
        assert_eq!(
            matrix_names("K", 2, 2),
            ["K[1,1]", "K[1,2]", "K[2,1]", "K[2,2]"]
        );
    }

    #[test]
    #[should_panic(expected = "1-based")]
    fn zero_index_is_refused() {
        vector_name("x", 0);
    }

    #[test]
    fn default_initial_follows_the_spec_table() {
        assert_eq!(
            ScalarVariable::real("p", 0).parameter().effective_initial(),
            Some(Initial::Exact)
        );
        assert_eq!(
            ScalarVariable::real("y", 0).output().effective_initial(),
            Some(Initial::Calculated)
        );
        assert_eq!(
            ScalarVariable::real("c", 0)
                .calculated_parameter()
                .effective_initial(),
            Some(Initial::Calculated)
        );
        assert_eq!(
            ScalarVariable::real("u", 0).input().effective_initial(),
            None
        );
        let explicit = ScalarVariable::real("x", 0).initial(Initial::Exact);
        assert_eq!(explicit.effective_initial(), Some(Initial::Exact));
    }

    #[test]
    #[should_panic(expected = "does not match its type Integer")]
    fn start_of_the_wrong_type_panics() {
        let _ = ScalarVariable::integer("n", 0).start(1.5);
    }
}
