//! Everything in modelDescription.xml that is not a variable.

/// The log categories the fmi2-export layer honours in `fmi2SetDebugLogging` (FMI 2.0 spec 2.4.5
/// standard names). `ModelInfo::new` declares exactly these.
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    (
        "logEvents",
        "Events and informational messages (debug logging)",
    ),
    (
        "logStatusWarning",
        "Messages of calls returning fmi2Warning",
    ),
    (
        "logStatusDiscard",
        "Messages of calls returning fmi2Discard",
    ),
    ("logStatusError", "Messages of calls returning fmi2Error"),
    ("logStatusFatal", "Messages of calls returning fmi2Fatal"),
    ("logAll", "All of the above"),
];

/// One `<Category>` of `<LogCategories>`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LogCategory {
    /// The category name (`logEvents`, ...).
    pub name: String,
    /// What it logs.
    pub description: Option<String>,
}

/// SI base-unit exponents, factor and offset of a `<BaseUnit>` (value_SI = factor * value + offset).
#[derive(Clone, Debug, PartialEq)]
pub struct BaseUnit {
    /// Exponent of kilogram.
    pub kg: i32,
    /// Exponent of metre.
    pub m: i32,
    /// Exponent of second.
    pub s: i32,
    /// Exponent of ampere.
    pub a: i32,
    /// Exponent of kelvin.
    pub k: i32,
    /// Exponent of mole.
    pub mol: i32,
    /// Exponent of candela.
    pub cd: i32,
    /// Exponent of radian.
    pub rad: i32,
    /// value in SI = factor * value + offset.
    pub factor: f64,
    /// See `factor`.
    pub offset: f64,
}

impl Default for BaseUnit {
    fn default() -> Self {
        BaseUnit {
            kg: 0,
            m: 0,
            s: 0,
            a: 0,
            k: 0,
            mol: 0,
            cd: 0,
            rad: 0,
            factor: 1.0,
            offset: 0.0,
        }
    }
}

/// A `<DisplayUnit>` of a unit (FMI 2.0 2.2.2): value_display = factor * value_unit + offset.
#[derive(Clone, Debug, PartialEq)]
pub struct DisplayUnit {
    /// Its name (what `displayUnit` refers to).
    pub name: String,
    /// display value = factor * value + offset.
    pub factor: f64,
    /// See `factor`.
    pub offset: f64,
}

/// One `<Unit>` of `<UnitDefinitions>`.
#[derive(Clone, Debug, PartialEq)]
pub struct Unit {
    /// The unit's name (what `unit` refers to).
    pub name: String,
    /// Its SI base unit, if given.
    pub base: Option<BaseUnit>,
    /// The display units a variable of this unit may name in `displayUnit`.
    pub display_units: Vec<DisplayUnit>,
}

impl Unit {
    /// A unit with only a name.
    pub fn new(name: impl Into<String>) -> Self {
        Unit {
            name: name.into(),
            base: None,
            display_units: Vec::new(),
        }
    }
    /// With its SI base unit.
    pub fn with_base(mut self, base: BaseUnit) -> Self {
        self.base = Some(base);
        self
    }
    /// Adds a display unit (value_display = factor * value + offset).
    pub fn with_display(mut self, name: impl Into<String>, factor: f64, offset: f64) -> Self {
        self.display_units.push(DisplayUnit {
            name: name.into(),
            factor,
            offset,
        });
        self
    }
}

/// `<DefaultExperiment>`; all attributes optional.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DefaultExperiment {
    /// startTime in s.
    pub start_time: Option<f64>,
    /// stopTime in s.
    pub stop_time: Option<f64>,
    /// Relative tolerance.
    pub tolerance: Option<f64>,
    /// Communication step size in s.
    pub step_size: Option<f64>,
}

impl DefaultExperiment {
    /// Whether no attribute is set (the element is then omitted).
    pub fn is_empty(&self) -> bool {
        self.start_time.is_none()
            && self.stop_time.is_none()
            && self.tolerance.is_none()
            && self.step_size.is_none()
    }
}

/// `variableNamingConvention`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NamingConvention {
    /// `flat`: names are arbitrary strings.
    Flat,
    /// `structured`: `a.b[1,2]` names (FMI 2.0 2.2.9).
    Structured,
}

/// Capability flags of `<CoSimulation>`. The defaults are what the fmi2-export layer implements.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CoSimulationCapabilities {
    /// needsExecutionTool
    pub needs_execution_tool: bool,
    /// canHandleVariableCommunicationStepSize
    pub can_handle_variable_communication_step_size: bool,
    /// canInterpolateInputs
    pub can_interpolate_inputs: bool,
    /// maxOutputDerivativeOrder
    pub max_output_derivative_order: u32,
    /// canRunAsynchronuously (the spelling of the FMI 2.0 schema)
    pub can_run_asynchronuously: bool,
    /// canBeInstantiatedOnlyOncePerProcess
    pub can_be_instantiated_only_once_per_process: bool,
    /// canNotUseMemoryManagementFunctions
    pub can_not_use_memory_management_functions: bool,
    /// canGetAndSetFMUstate
    pub can_get_and_set_fmu_state: bool,
    /// canSerializeFMUstate
    pub can_serialize_fmu_state: bool,
    /// providesDirectionalDerivative
    pub provides_directional_derivative: bool,
}

impl Default for CoSimulationCapabilities {
    fn default() -> Self {
        CoSimulationCapabilities {
            needs_execution_tool: false,
            can_handle_variable_communication_step_size: true,
            can_interpolate_inputs: false,
            max_output_derivative_order: 0,
            can_run_asynchronuously: false,
            can_be_instantiated_only_once_per_process: false,
            // The layer allocates with Rust's allocator, never with the host's callbacks.
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivative: false,
        }
    }
}

/// The model-level attributes and sections of modelDescription.xml.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelInfo {
    /// modelName
    pub model_name: String,
    /// Name of the binary (binaries/<platform>/<id>.so) and of the `<CoSimulation>` element.
    pub model_identifier: String,
    /// Rendered as the `guid` attribute; see [`crate::model_guid`] to derive it.
    pub guid: String,
    /// description
    pub description: Option<String>,
    /// author
    pub author: Option<String>,
    /// version
    pub version: Option<String>,
    /// generationTool
    pub generation_tool: Option<String>,
    /// `generationDateAndTime` (xs:dateTime, e.g. "2026-01-02T03:04:05Z"). Not part of the GUID
    /// (`model_guid` hashes what the binary renders, which has none); `tsfmu export` sets it
    /// from a fixed source so that the same inputs give the same bytes.
    pub generation_date_and_time: Option<String>,
    /// variableNamingConvention
    pub naming: NamingConvention,
    /// `<DefaultExperiment>`
    pub default_experiment: DefaultExperiment,
    /// `<LogCategories>`
    pub log_categories: Vec<LogCategory>,
    /// `<UnitDefinitions>`
    pub units: Vec<Unit>,
    /// `<CoSimulation>` capabilities
    pub co_simulation: CoSimulationCapabilities,
}

impl ModelInfo {
    /// Structured naming, the standard log categories, the layer's capabilities, no GUID yet.
    pub fn new(model_name: impl Into<String>, model_identifier: impl Into<String>) -> Self {
        ModelInfo {
            model_name: model_name.into(),
            model_identifier: model_identifier.into(),
            guid: String::new(),
            description: None,
            author: None,
            version: None,
            generation_tool: None,
            generation_date_and_time: None,
            naming: NamingConvention::Structured,
            default_experiment: DefaultExperiment::default(),
            log_categories: LOG_CATEGORIES
                .iter()
                .map(|(n, d)| LogCategory {
                    name: n.to_string(),
                    description: Some(d.to_string()),
                })
                .collect(),
            units: Vec::new(),
            co_simulation: CoSimulationCapabilities::default(),
        }
    }
}
