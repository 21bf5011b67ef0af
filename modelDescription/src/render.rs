//! modelDescription.xml text: deterministic (same input, same bytes), escaped, schema element order.

use crate::info::{ModelInfo, NamingConvention};
use crate::structure::{ModelStructure, Unknown};
use crate::validate::{validate, validate_variables, Problem, ValidationErrors};
use crate::variable::{Kind, ScalarVariable};
use std::fmt::Write;

/// An xs:double lexical form that parses back to the same f64: Rust's shortest round-trip `{:?}`
/// ("0.1", "1e-7", "1.0", "-0.0") is valid xs:double; infinities are spelled INF/-INF.
pub fn format_f64(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else if x.is_infinite() {
        if x > 0.0 {
            "INF".into()
        } else {
            "-INF".into()
        }
    } else {
        format!("{x:?}")
    }
}

/// Escapes text for a double-quoted attribute; tab/LF/CR as character references so that
/// attribute-value normalisation does not turn them into spaces.
pub fn escape_attr(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\t' => out.push_str("&#9;"),
            '\n' => out.push_str("&#10;"),
            '\r' => out.push_str("&#13;"),
            c => out.push(c),
        }
    }
    out
}

/// Attribute list builder: `name="value"` pairs in insertion order.
struct Attrs(String);

impl Attrs {
    fn new() -> Self {
        Attrs(String::new())
    }
    fn s(mut self, name: &str, value: &str) -> Self {
        let _ = write!(self.0, " {name}=\"{}\"", escape_attr(value));
        self
    }
    fn opt_s(self, name: &str, value: Option<&str>) -> Self {
        match value {
            Some(v) => self.s(name, v),
            None => self,
        }
    }
    fn f(self, name: &str, value: Option<f64>) -> Self {
        match value {
            Some(v) => self.s(name, &format_f64(v)),
            None => self,
        }
    }
    fn b(self, name: &str, value: bool) -> Self {
        self.s(name, if value { "true" } else { "false" })
    }
}

/// Renders modelDescription.xml after [`validate`]; `info.guid` must be set. The elements in
/// the schema's order, one step each.
pub fn render(info: &ModelInfo, vars: &[ScalarVariable]) -> Result<String, ValidationErrors> {
    validate(info, vars)?;
    if info.guid.is_empty() {
        return Err(ValidationErrors(vec![Problem::BadModelInfo {
            field: "guid",
            value: String::new(),
            reason: "must be set before rendering (see model_guid)".into(),
        }]));
    }
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    render_root(&mut x, info);
    render_co_simulation(&mut x, info);
    // Schema order: UnitDefinitions, TypeDefinitions, LogCategories, DefaultExperiment.
    render_units(&mut x, info);
    render_categories(&mut x, info);
    render_experiment(&mut x, info);
    x.push_str("  <ModelVariables>\n");
    for v in vars {
        render_variable(&mut x, v);
    }
    x.push_str("  </ModelVariables>\n");
    let structure = ModelStructure::build(vars);
    x.push_str("  <ModelStructure>\n");
    render_unknowns(&mut x, "Outputs", &structure.outputs);
    render_unknowns(&mut x, "InitialUnknowns", &structure.initial_unknowns);
    x.push_str("  </ModelStructure>\n");
    x.push_str("</fmiModelDescription>\n");
    Ok(x)
}

impl ModelStructure {
    /// Validates the table, then lists Outputs and InitialUnknowns in ModelVariables order.
    pub fn from_table(vars: &[ScalarVariable]) -> Result<ModelStructure, ValidationErrors> {
        validate_variables(vars)?;
        Ok(Self::build(vars))
    }
}

/// The `<fmiModelDescription ...>` start tag.
fn render_root(x: &mut String, info: &ModelInfo) {
    let naming = match info.naming {
        NamingConvention::Flat => "flat",
        NamingConvention::Structured => "structured",
    };
    let root = Attrs::new()
        .s("fmiVersion", "2.0")
        .s("modelName", &info.model_name)
        .s("guid", &info.guid)
        .opt_s("description", info.description.as_deref())
        .opt_s("author", info.author.as_deref())
        .opt_s("version", info.version.as_deref())
        .opt_s("generationTool", info.generation_tool.as_deref())
        .opt_s(
            "generationDateAndTime",
            info.generation_date_and_time.as_deref(),
        )
        .s("variableNamingConvention", naming)
        .s("numberOfEventIndicators", "0");
    let _ = writeln!(x, "<fmiModelDescription{}>", root.0);
}

/// `<CoSimulation .../>`: the model identifier and the capability flags.
fn render_co_simulation(x: &mut String, info: &ModelInfo) {
    let cs = &info.co_simulation;
    let cs_attrs = Attrs::new()
        .s("modelIdentifier", &info.model_identifier)
        .b("needsExecutionTool", cs.needs_execution_tool)
        .b(
            "canHandleVariableCommunicationStepSize",
            cs.can_handle_variable_communication_step_size,
        )
        .b("canInterpolateInputs", cs.can_interpolate_inputs)
        .s(
            "maxOutputDerivativeOrder",
            &cs.max_output_derivative_order.to_string(),
        )
        .b("canRunAsynchronuously", cs.can_run_asynchronuously)
        .b(
            "canBeInstantiatedOnlyOncePerProcess",
            cs.can_be_instantiated_only_once_per_process,
        )
        .b(
            "canNotUseMemoryManagementFunctions",
            cs.can_not_use_memory_management_functions,
        )
        .b("canGetAndSetFMUstate", cs.can_get_and_set_fmu_state)
        .b("canSerializeFMUstate", cs.can_serialize_fmu_state)
        .b(
            "providesDirectionalDerivative",
            cs.provides_directional_derivative,
        );
    let _ = writeln!(x, "  <CoSimulation{}/>", cs_attrs.0);
}

/// `<UnitDefinitions>` (omitted when there are no units).
fn render_units(x: &mut String, info: &ModelInfo) {
    if !info.units.is_empty() {
        x.push_str("  <UnitDefinitions>\n");
        for u in &info.units {
            let name = Attrs::new().s("name", &u.name).0;
            if u.base.is_none() && u.display_units.is_empty() {
                let _ = writeln!(x, "    <Unit{name}/>");
                continue;
            }
            let _ = writeln!(x, "    <Unit{name}>");
            match &u.base {
                None => {}
                Some(b) => {
                    let mut a = Attrs::new();
                    for (n, e) in [
                        ("kg", b.kg),
                        ("m", b.m),
                        ("s", b.s),
                        ("A", b.a),
                        ("K", b.k),
                        ("mol", b.mol),
                        ("cd", b.cd),
                        ("rad", b.rad),
                    ] {
                        if e != 0 {
                            a = a.s(n, &e.to_string());
                        }
                    }
                    let a = a
                        .f("factor", (b.factor != 1.0).then_some(b.factor))
                        .f("offset", (b.offset != 0.0).then_some(b.offset));
                    let _ = writeln!(x, "      <BaseUnit{}/>", a.0);
                }
            }
            for d in &u.display_units {
                let a = Attrs::new()
                    .s("name", &d.name)
                    .f("factor", (d.factor != 1.0).then_some(d.factor))
                    .f("offset", (d.offset != 0.0).then_some(d.offset));
                let _ = writeln!(x, "      <DisplayUnit{}/>", a.0);
            }
            x.push_str("    </Unit>\n");
        }
        x.push_str("  </UnitDefinitions>\n");
    }
}

/// `<LogCategories>` (omitted when there are none).
fn render_categories(x: &mut String, info: &ModelInfo) {
    if !info.log_categories.is_empty() {
        x.push_str("  <LogCategories>\n");
        for c in &info.log_categories {
            let a = Attrs::new()
                .s("name", &c.name)
                .opt_s("description", c.description.as_deref());
            let _ = writeln!(x, "    <Category{}/>", a.0);
        }
        x.push_str("  </LogCategories>\n");
    }
}

/// `<DefaultExperiment .../>` (omitted when empty).
fn render_experiment(x: &mut String, info: &ModelInfo) {
    let de = &info.default_experiment;
    if !de.is_empty() {
        let a = Attrs::new()
            .f("startTime", de.start_time)
            .f("stopTime", de.stop_time)
            .f("tolerance", de.tolerance)
            .f("stepSize", de.step_size);
        let _ = writeln!(x, "  <DefaultExperiment{}/>", a.0);
    }
}

fn render_variable(x: &mut String, v: &ScalarVariable) {
    let a = Attrs::new()
        .s("name", &v.name)
        .s("valueReference", &v.value_reference.to_string())
        .opt_s("description", v.description.as_deref())
        .s("causality", v.causality.as_str())
        .s("variability", v.variability.as_str())
        .opt_s("initial", v.initial.map(|i| i.as_str()));
    let _ = writeln!(x, "    <ScalarVariable{}>", a.0);
    let (tag, t) = match &v.kind {
        Kind::Real(r) => (
            "Real",
            Attrs::new()
                .opt_s("unit", r.unit.as_deref())
                .opt_s("displayUnit", r.display_unit.as_deref())
                .f("min", r.min)
                .f("max", r.max)
                .f("nominal", r.nominal)
                .f("start", r.start),
        ),
        Kind::Integer(n) => {
            let i = |v: Option<i32>| v.map(|v| v.to_string());
            (
                "Integer",
                Attrs::new()
                    .opt_s("min", i(n.min).as_deref())
                    .opt_s("max", i(n.max).as_deref())
                    .opt_s("start", i(n.start).as_deref()),
            )
        }
        Kind::Boolean { start } => (
            "Boolean",
            Attrs::new().opt_s("start", start.map(|b| if b { "true" } else { "false" })),
        ),
    };
    let _ = writeln!(x, "      <{tag}{}/>\n    </ScalarVariable>", t.0);
}

fn render_unknowns(x: &mut String, tag: &str, list: &[Unknown]) {
    if list.is_empty() {
        return; // an empty <Outputs/> would be schema-legal but is noise
    }
    let _ = writeln!(x, "    <{tag}>");
    for u in list {
        let mut a = Attrs::new().s("index", &u.index.to_string());
        if let Some(d) = &u.dependencies {
            let d: Vec<String> = d.iter().map(|i| i.to_string()).collect();
            a = a.s("dependencies", &d.join(" "));
        }
        let _ = writeln!(x, "      <Unknown{}/>", a.0);
    }
    let _ = writeln!(x, "    </{tag}>");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn doubles_round_trip_and_use_xs_double_spellings() {
        for x in [
            0.1,
            1e-7,
            1.0,
            -0.0,
            1e300,
            5e-324,
            123456.789,
            -2.5e21,
            f64::MAX,
        ] {
            let s = format_f64(x);
            assert!(!s.contains("inf") && !s.contains('+'), "{s}");
            let back: f64 = s.parse().unwrap();
            assert_eq!(back.to_bits(), x.to_bits(), "{s}");
        }
        assert_eq!(format_f64(f64::INFINITY), "INF");
        assert_eq!(format_f64(f64::NEG_INFINITY), "-INF");
    }

    #[test]
    fn attribute_escaping() {
        assert_eq!(
            escape_attr("a<b & \"c\" 'd'\n"),
            "a&lt;b &amp; &quot;c&quot; &apos;d&apos;&#10;"
        );
    }
}
