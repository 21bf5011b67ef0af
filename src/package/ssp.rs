//! The closed loop as an SSP 1.0 package (System Structure and Parameterization): `closed_loop.ssp`
//! holds `SystemStructure.ssd` and the two FMUs under `resources/`.
//!
//! The SSD is derived from the FMUs' own modelDescription.xml, so it cannot disagree with them:
//! - one component per FMU, with a connector for every Real input and output;
//! - connections by name, as the built-in master links them (src/cosim/master.rs): every
//!   controller input `y[j]` from the plant output `y[j]`, every plant input `u[k]` from the
//!   controller output `u[k]`;
//! - one inline `ssv:ParameterSet` per component binding every parameter: its start value in the
//!   FMU unless the caller gives another one;
//! - `DefaultExperiment` from the controller's DefaultExperiment.
//!
//! Same inputs, same bytes ([`super::zip::zip_bytes`], no timestamps in the XML).

use super::zip::{zip_bytes, Entry};
use anyhow::{anyhow, bail, Context, Result};
use fmi::schema::fmi2::{Causality, Fmi2ModelDescription, ScalarVariableElement};
use fmi::schema::traits::FmiModelDescription;
use model_description::{escape_attr, format_f64};
use std::fmt::Write as _;
use std::io::{Cursor, Read};

const NS: &str = concat!(
    r#"xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" "#,
    r#"xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" "#,
    r#"xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" "#,
    r#"xmlns:oms="https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd""#
);

/// Communication step written into the OMSimulator annotation when the controller FMU has no
/// DefaultExperiment stepSize (the built-in master's default).
const DEFAULT_STEP: f64 = 1e-3;

/// A parameter's value as bound in the SSD (the FMU's type).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

/// What the SSD needs from one FMU's modelDescription.xml.
#[derive(Debug)]
struct Component {
    /// Also the FMU's file name under resources/.
    name: &'static str,
    inputs: Vec<String>,
    outputs: Vec<String>,
    /// Causality parameter with a start value, in modelDescription order.
    parameters: Vec<(String, Value)>,
    experiment: Option<(f64, f64, Option<f64>)>,
}

/// The bytes of `closed_loop.ssp` for the two exported FMUs.
///
/// `controller_params` / `plant_params` override the FMUs' start values in the bindings; each
/// name must be a parameter of that FMU (Integer parameters take integral values, Boolean ones
/// 0 or 1).
pub fn closed_loop_ssp(
    controller_fmu: &[u8],
    plant_fmu: &[u8],
    controller_params: &[(String, f64)],
    plant_params: &[(String, f64)],
) -> Result<Vec<u8>> {
    let mut ctrl = read_component("controller", controller_fmu)?;
    let mut plant = read_component("plant", plant_fmu)?;
    apply_overrides(&mut ctrl, controller_params)?;
    apply_overrides(&mut plant, plant_params)?;
    let ssd = system_structure(&ctrl, &plant)?;
    zip_bytes(vec![
        Entry {
            name: "SystemStructure.ssd".into(),
            bytes: ssd.into_bytes(),
            executable: false,
        },
        Entry {
            name: "resources/controller.fmu".into(),
            bytes: controller_fmu.to_vec(),
            executable: false,
        },
        Entry {
            name: "resources/plant.fmu".into(),
            bytes: plant_fmu.to_vec(),
            executable: false,
        },
    ])
}

fn read_component(name: &'static str, fmu: &[u8]) -> Result<Component> {
    let mut zip = ::zip::ZipArchive::new(Cursor::new(fmu))
        .with_context(|| format!("{name} FMU: not a ZIP archive"))?;
    let mut xml = String::new();
    zip.by_name("modelDescription.xml")
        .with_context(|| format!("{name} FMU: no modelDescription.xml"))?
        .read_to_string(&mut xml)
        .with_context(|| format!("{name} FMU: modelDescription.xml is not UTF-8 text"))?;
    let md = Fmi2ModelDescription::deserialize(&xml)
        .map_err(|e| anyhow!("{name} FMU: modelDescription.xml does not parse: {e}"))?;
    if md.co_simulation.is_none() {
        bail!(
            "{name} FMU: model `{}` has no CoSimulation interface",
            md.model_name
        );
    }
    let mut c = Component {
        name,
        inputs: Vec::new(),
        outputs: Vec::new(),
        parameters: Vec::new(),
        experiment: md
            .default_experiment
            .as_ref()
            .map(|e| (e.start_time(), e.stop_time(), e.step_size())),
    };
    for v in &md.model_variables.variables {
        let real = matches!(v.elem, ScalarVariableElement::Real(_));
        match v.causality {
            Causality::Input if real => c.inputs.push(v.name.clone()),
            Causality::Output if real => c.outputs.push(v.name.clone()),
            Causality::Input | Causality::Output => bail!(
                "{name} FMU: {} `{}` is not Real; the closed loop connects Real signals only",
                v.causality,
                v.name
            ),
            Causality::Parameter => {
                let value = match &v.elem {
                    ScalarVariableElement::Real(r) => r.start.map(Value::Real),
                    ScalarVariableElement::Integer(i) => i.start.map(Value::Integer),
                    ScalarVariableElement::Boolean(b) => b.start.map(Value::Boolean),
                    _ => bail!(
                        "{name} FMU: parameter `{}` is neither Real, Integer nor Boolean",
                        v.name
                    ),
                };
                let value = value.ok_or_else(|| {
                    anyhow!("{name} FMU: parameter `{}` has no start value", v.name)
                })?;
                c.parameters.push((v.name.clone(), value));
            }
            _ => {}
        }
    }
    Ok(c)
}

fn apply_overrides(c: &mut Component, values: &[(String, f64)]) -> Result<()> {
    for (name, x) in values {
        let Some((_, slot)) = c.parameters.iter_mut().find(|(n, _)| n == name) else {
            let known: Vec<&str> = c.parameters.iter().map(|(n, _)| n.as_str()).collect();
            bail!(
                "{} FMU has no parameter `{name}` to bind to {x} (its parameters: {})",
                c.name,
                known.join(", ")
            );
        };
        *slot = match *slot {
            Value::Real(_) => Value::Real(*x),
            Value::Integer(_) if x.fract() == 0.0 && x.abs() <= i32::MAX as f64 => {
                Value::Integer(*x as i32)
            }
            Value::Boolean(_) if *x == 0.0 || *x == 1.0 => Value::Boolean(*x == 1.0),
            Value::Integer(_) => bail!(
                "{} FMU: Integer parameter `{name}` cannot take the value {x}",
                c.name
            ),
            Value::Boolean(_) => bail!(
                "{} FMU: Boolean parameter `{name}` takes 0 or 1, not {x}",
                c.name
            ),
        };
    }
    Ok(())
}

/// `(start element, connector, end element)` for every input of `to`, fed by the same-named
/// output of `from`.
fn links<'a>(from: &'a Component, to: &'a Component) -> Result<Vec<(&'a str, &'a str, &'a str)>> {
    to.inputs
        .iter()
        .map(|name| {
            if from.outputs.contains(name) {
                Ok((from.name, name.as_str(), to.name))
            } else {
                bail!(
                    "input `{name}` of the {} FMU has no output of that name in the {} FMU (its outputs: {})",
                    to.name,
                    from.name,
                    from.outputs.join(", ")
                )
            }
        })
        .collect()
}

fn system_structure(ctrl: &Component, plant: &Component) -> Result<String> {
    let mut connections = links(plant, ctrl)?;
    connections.extend(links(ctrl, plant)?);
    let step = match ctrl.experiment.and_then(|e| e.2) {
        Some(h) => format!(" at h = {} s", format_f64(h)),
        None => String::new(),
    };
    let description = format!(
        "Closed loop of the sliding-mode observer-based fuzzy controller and the TS plant; tsfmu's \
         master steps the plant first, then the controller with the new y (Gauss-Seidel){step}"
    );

    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    writeln!(
        s,
        "<ssd:SystemStructureDescription {NS} version=\"1.0\" name=\"closed_loop\" \
         generationTool=\"tsfmu {}\">",
        env!("CARGO_PKG_VERSION")
    )?;
    writeln!(
        s,
        "  <ssd:System name=\"closed_loop\" description=\"{}\">",
        escape_attr(&description)
    )?;
    s.push_str("    <ssd:Elements>\n");
    // Plant first: tools that step the elements in document order in turn (e.g. fmucontainer
    // -sequential) then couple as tsfmu's master does.
    for c in [plant, ctrl] {
        component(&mut s, c)?;
    }
    s.push_str("    </ssd:Elements>\n    <ssd:Connections>\n");
    for (from, name, to) in connections {
        let n = escape_attr(name);
        writeln!(
            s,
            "      <ssd:Connection startElement=\"{from}\" startConnector=\"{n}\" \
             endElement=\"{to}\" endConnector=\"{n}\"/>"
        )?;
    }
    s.push_str("    </ssd:Connections>\n");
    // OMSimulator takes the system's master algorithm and communication step from its vendor
    // annotation (legal SSP 1.0: ssc:Annotation of any type, last child of ssd:System); without
    // it the SSD does not load there. "oms-ma" is its fixed-step master (Jacobi coupling).
    let h = ctrl.experiment.and_then(|e| e.2).unwrap_or(DEFAULT_STEP);
    writeln!(
        s,
        "    <ssd:Annotations>\n      <ssc:Annotation type=\"org.openmodelica\">\n        \
         <oms:Annotations>\n          <oms:SimulationInformation>\n            \
         <oms:FixedStepMaster description=\"oms-ma\" stepSize=\"{}\" \
         absoluteTolerance=\"0.0001\" relativeTolerance=\"0.0001\"/>\n          \
         </oms:SimulationInformation>\n        </oms:Annotations>\n      </ssc:Annotation>\n    \
         </ssd:Annotations>",
        format_f64(h)
    )?;
    s.push_str("  </ssd:System>\n");
    if let Some((start, stop, _)) = ctrl.experiment {
        // OMSimulator reads a DefaultExperiment without its annotation as deprecated content.
        writeln!(
            s,
            "  <ssd:DefaultExperiment startTime=\"{}\" stopTime=\"{}\">\n    <ssd:Annotations>\n      \
             <ssc:Annotation type=\"org.openmodelica\">\n        <oms:Annotations>\n          \
             <oms:SimulationInformation loggingInterval=\"0\"/>\n        </oms:Annotations>\n      \
             </ssc:Annotation>\n    </ssd:Annotations>\n  </ssd:DefaultExperiment>",
            format_f64(start),
            format_f64(stop)
        )?;
    }
    s.push_str("</ssd:SystemStructureDescription>\n");
    Ok(s)
}

fn component(s: &mut String, c: &Component) -> Result<()> {
    writeln!(
        s,
        "      <ssd:Component name=\"{0}\" type=\"application/x-fmu-sharedlibrary\" \
         source=\"resources/{0}.fmu\" implementation=\"CoSimulation\">",
        c.name
    )?;
    let connectors: Vec<(&str, &str)> = c
        .inputs
        .iter()
        .map(|n| (n.as_str(), "input"))
        .chain(c.outputs.iter().map(|n| (n.as_str(), "output")))
        .collect();
    if !connectors.is_empty() {
        s.push_str("        <ssd:Connectors>\n");
        for (name, kind) in connectors {
            writeln!(
                s,
                "          <ssd:Connector name=\"{}\" kind=\"{kind}\"><ssc:Real/></ssd:Connector>",
                escape_attr(name)
            )?;
        }
        s.push_str("        </ssd:Connectors>\n");
    }
    if !c.parameters.is_empty() {
        s.push_str("        <ssd:ParameterBindings>\n          <ssd:ParameterBinding>\n");
        s.push_str("            <ssd:ParameterValues>\n");
        writeln!(
            s,
            "              <ssv:ParameterSet version=\"1.0\" name=\"{}\">\n                <ssv:Parameters>",
            c.name
        )?;
        for (name, value) in &c.parameters {
            let (tag, text) = match *value {
                Value::Real(x) => ("Real", format_f64(x)),
                Value::Integer(i) => ("Integer", i.to_string()),
                Value::Boolean(b) => ("Boolean", b.to_string()),
            };
            writeln!(
                s,
                "                  <ssv:Parameter name=\"{}\"><ssv:{tag} value=\"{text}\"/></ssv:Parameter>",
                escape_attr(name)
            )?;
        }
        s.push_str("                </ssv:Parameters>\n              </ssv:ParameterSet>\n");
        s.push_str("            </ssd:ParameterValues>\n          </ssd:ParameterBinding>\n");
        s.push_str("        </ssd:ParameterBindings>\n");
    }
    s.push_str("      </ssd:Component>\n");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A minimal co-simulation FMU archive: only the modelDescription.xml matters here.
    fn fake_fmu(model: &str, variables: &str, experiment: &str) -> Vec<u8> {
        let xml = format!(
            r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="{model}" guid="{{00000000-0000-0000-0000-000000000000}}">
  <CoSimulation modelIdentifier="{model}"/>
  {experiment}
  <ModelVariables>
{variables}
  </ModelVariables>
  <ModelStructure/>
</fmiModelDescription>
"#
        );
        zip_bytes(vec![Entry {
            name: "modelDescription.xml".into(),
            bytes: xml.into_bytes(),
            executable: false,
        }])
        .unwrap()
    }

    fn controller() -> Vec<u8> {
        fake_fmu(
            "ctrl",
            r#"<ScalarVariable name="y[1]" valueReference="0" causality="input"><Real start="0"/></ScalarVariable>
<ScalarVariable name="u[1]" valueReference="1" causality="output"><Real/></ScalarVariable>
<ScalarVariable name="x_hat[1]" valueReference="2" causality="output"><Real/></ScalarVariable>
<ScalarVariable name="alpha" valueReference="3" causality="parameter" variability="fixed"><Real start="16"/></ScalarVariable>
<ScalarVariable name="injection" valueReference="4" causality="parameter" variability="fixed"><Integer start="1"/></ScalarVariable>
<ScalarVariable name="G1[2,1]" valueReference="5" causality="parameter" variability="fixed"><Real start="11.5"/></ScalarVariable>"#,
            r#"<DefaultExperiment startTime="0" stopTime="10" stepSize="0.001"/>"#,
        )
    }

    fn plant() -> Vec<u8> {
        fake_fmu(
            "plant",
            r#"<ScalarVariable name="u[1]" valueReference="0" causality="input"><Real start="0"/></ScalarVariable>
<ScalarVariable name="y[1]" valueReference="1" causality="output"><Real/></ScalarVariable>
<ScalarVariable name="c" valueReference="2" causality="parameter" variability="fixed"><Real start="0.5"/></ScalarVariable>"#,
            "",
        )
    }

    fn ssd_of(ssp: &[u8]) -> String {
        let mut z = ::zip::ZipArchive::new(Cursor::new(ssp)).unwrap();
        let mut s = String::new();
        z.by_name("SystemStructure.ssd")
            .unwrap()
            .read_to_string(&mut s)
            .unwrap();
        s
    }

    #[test]
    fn connects_by_name_and_binds_every_parameter() {
        let ssp = closed_loop_ssp(&controller(), &plant(), &[("alpha".into(), 20.0)], &[]).unwrap();
        let ssd = ssd_of(&ssp);
        assert!(ssd.contains(
            r#"<ssd:Connection startElement="plant" startConnector="y[1]" endElement="controller" endConnector="y[1]"/>"#
        ));
        assert!(ssd.contains(
            r#"<ssd:Connection startElement="controller" startConnector="u[1]" endElement="plant" endConnector="u[1]"/>"#
        ));
        assert_eq!(
            ssd.matches("<ssd:Connection ").count(),
            2,
            "x_hat[1] feeds nothing"
        );
        assert!(ssd.contains(r#"<ssd:Connector name="x_hat[1]" kind="output">"#));
        // The override wins, the others keep the FMU's start values and types.
        assert!(ssd.contains(r#"<ssv:Parameter name="alpha"><ssv:Real value="20.0"/>"#));
        assert!(ssd.contains(r#"<ssv:Parameter name="G1[2,1]"><ssv:Real value="11.5"/>"#));
        assert!(ssd.contains(r#"<ssv:Parameter name="injection"><ssv:Integer value="1"/>"#));
        assert!(ssd.contains(r#"<ssv:Parameter name="c"><ssv:Real value="0.5"/>"#));
        assert!(ssd.contains(r#"<ssd:DefaultExperiment startTime="0.0" stopTime="10.0">"#));
        assert!(ssd.contains("at h = 0.001 s"));
        // OMSimulator's vendor annotation carries the master and the step.
        assert!(
            ssd.contains(r#"<ssc:Annotation type="org.openmodelica">"#),
            "{ssd}"
        );
        assert!(
            ssd.contains(r#"<oms:FixedStepMaster description="oms-ma" stepSize="0.001" "#),
            "{ssd}"
        );
        let annotations = ssd.find("<ssd:Annotations>").unwrap();
        assert!(
            ssd.find("</ssd:Connections>").unwrap() < annotations
                && annotations < ssd.find("</ssd:System>").unwrap(),
            "the annotation is the last child of ssd:System (SSP 1.0 schema order)"
        );

        let z = ::zip::ZipArchive::new(Cursor::new(&ssp[..])).unwrap();
        let mut names: Vec<String> = z.file_names().map(|n| n.unwrap().to_string()).collect();
        names.sort();
        assert_eq!(
            names,
            [
                "SystemStructure.ssd",
                "resources/controller.fmu",
                "resources/plant.fmu"
            ]
        );
    }

    #[test]
    fn embeds_the_fmus_unchanged_and_is_deterministic() {
        let (c, p) = (controller(), plant());
        let a = closed_loop_ssp(&c, &p, &[], &[]).unwrap();
        assert_eq!(a, closed_loop_ssp(&c, &p, &[], &[]).unwrap());
        let mut z = ::zip::ZipArchive::new(Cursor::new(&a[..])).unwrap();
        let mut inner = Vec::new();
        z.by_name("resources/plant.fmu")
            .unwrap()
            .read_to_end(&mut inner)
            .unwrap();
        assert_eq!(inner, p);
    }

    #[test]
    fn errors_name_the_problem() {
        let err = |c: &[u8], p: &[u8], cp: &[(String, f64)]| {
            format!("{:#}", closed_loop_ssp(c, p, cp, &[]).unwrap_err())
        };
        let e = err(&controller(), &plant(), &[("beta".into(), 1.0)]);
        assert!(
            e.contains("no parameter `beta`") && e.contains("alpha"),
            "{e}"
        );
        let e = err(&controller(), &plant(), &[("injection".into(), 0.5)]);
        assert!(
            e.contains("Integer parameter `injection`") && e.contains("0.5"),
            "{e}"
        );
        let e = err(b"not a zip", &plant(), &[]);
        assert!(e.contains("controller FMU: not a ZIP"), "{e}");
        // A plant without the y[1] the controller reads.
        let mute = fake_fmu(
            "plant",
            r#"<ScalarVariable name="u[1]" valueReference="0" causality="input"><Real start="0"/></ScalarVariable>
<ScalarVariable name="x[1]" valueReference="1" causality="output"><Real/></ScalarVariable>"#,
            "",
        );
        let e = err(&controller(), &mute, &[]);
        assert!(
            e.contains("input `y[1]` of the controller FMU") && e.contains("x[1]"),
            "{e}"
        );
    }

    #[test]
    fn names_are_escaped() {
        let fmu = fake_fmu(
            "plant",
            r#"<ScalarVariable name="u[1]" valueReference="0" causality="input"><Real start="0"/></ScalarVariable>
<ScalarVariable name="y[1]" valueReference="1" causality="output"><Real/></ScalarVariable>
<ScalarVariable name="a&lt;b" valueReference="2" causality="parameter" variability="fixed"><Real start="1"/></ScalarVariable>"#,
            "",
        );
        let ssd = ssd_of(&closed_loop_ssp(&controller(), &fmu, &[], &[]).unwrap());
        assert!(ssd.contains(r#"<ssv:Parameter name="a&lt;b">"#), "{ssd}");
    }
}
