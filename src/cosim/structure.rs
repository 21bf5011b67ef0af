//! Whether an FMU's outputs depend on its inputs at the same instant (FMI 2.0, 2.2.8
//! ModelStructure/Outputs): when none does, the master reads them once per step, right after
//! doStep, instead of once for the exchange and again after the inputs are set.
//!
//! Read from modelDescription.xml itself: the fmi crate's schema turns an absent `dependencies`
//! attribute (the output may depend on every input) and an empty one (on none) into the same
//! empty list. Anything this reader does not understand counts as "depends".

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::schema::{Causality, ScalarVariableElement};
use fmi::traits::FmiImport;

/// [`outputs_independent_of_inputs`] for the Real outputs of an unpacked FMU (what the master
/// reads and records); false when its modelDescription.xml cannot be read.
pub fn real_outputs_independent(import: &Fmi2Import) -> bool {
    let vars = &import.model_description().model_variables.variables;
    let outputs: Vec<usize> = (1..=vars.len())
        .filter(|&i| {
            let v = &vars[i - 1];
            matches!(v.causality, Causality::Output)
                && matches!(v.elem, ScalarVariableElement::Real(_))
        })
        .collect();
    let path = import.archive_path().join("modelDescription.xml");
    let Ok(xml) = std::fs::read_to_string(path) else {
        return false;
    };
    // An index that names no variable counts as an input.
    let is_input = |i: usize| match i.checked_sub(1).and_then(|k| vars.get(k)) {
        Some(v) => matches!(v.causality, Causality::Input),
        None => true,
    };
    outputs_independent_of_inputs(&xml, &outputs, is_input)
}

/// True when every output (1-based indices into ModelVariables, `outputs`) has an `<Unknown>`
/// in `<ModelStructure><Outputs>` whose `dependencies` attribute is present and names no input
/// (`is_input(index)`); false otherwise, and for XML this reader cannot follow.
pub fn outputs_independent_of_inputs(
    xml: &str,
    outputs: &[usize],
    is_input: impl Fn(usize) -> bool,
) -> bool {
    let Some(entries) = output_entries(&strip_comments(xml)) else {
        return false;
    };
    outputs.iter().all(|&o| {
        let mut of_o = entries.iter().filter(|(i, _)| *i == o);
        match (of_o.next(), of_o.next()) {
            (Some((_, Some(deps))), None) => !deps.iter().any(|&d| is_input(d)),
            _ => false, // not listed, listed twice, or no `dependencies`: may depend on inputs
        }
    })
}

fn strip_comments(xml: &str) -> String {
    let mut out = String::with_capacity(xml.len());
    let mut rest = xml;
    while let Some(i) = rest.find("<!--") {
        out.push_str(&rest[..i]);
        match rest[i..].find("-->") {
            Some(j) => rest = &rest[i + j + 3..],
            None => return out,
        }
    }
    out.push_str(rest);
    out
}

/// (index, dependencies if the attribute is present) of each `<Unknown>` of `<Outputs>`.
fn output_entries(xml: &str) -> Option<Vec<(usize, Option<Vec<usize>>)>> {
    let ms = &xml[xml.find("<ModelStructure")?..];
    let ms = &ms[..ms.find("</ModelStructure>").unwrap_or(ms.len())];
    let Some(at) = find_tag(ms, "Outputs") else {
        return Some(Vec::new());
    };
    let body = &ms[at..];
    let head_end = body.find('>')?;
    if body[..head_end].ends_with('/') {
        return Some(Vec::new()); // <Outputs/>
    }
    let body = &body[head_end + 1..body.find("</Outputs>")?];
    let mut entries = Vec::new();
    let mut rest = body;
    while let Some(i) = find_tag(rest, "Unknown") {
        let tag = &rest[i + "<Unknown".len()..];
        let end = tag.find('>')?;
        let attrs = attributes(tag[..end].trim_end_matches('/'))?;
        let get = |name: &str| attrs.iter().find(|(n, _)| *n == name).map(|(_, v)| *v);
        let index = get("index")?.trim().parse().ok()?;
        let deps = match get("dependencies") {
            Some(v) => Some(
                v.split_whitespace()
                    .map(|d| d.parse().ok())
                    .collect::<Option<Vec<usize>>>()?,
            ),
            None => None,
        };
        entries.push((index, deps));
        rest = &tag[end..];
    }
    Some(entries)
}

/// Where `<name` starts as a tag of that name (not a longer name) in `s`.
fn find_tag(s: &str, name: &str) -> Option<usize> {
    let open = format!("<{name}");
    let mut from = 0;
    while let Some(i) = s[from..].find(&open) {
        let at = from + i;
        match s[at + open.len()..].chars().next() {
            Some(c) if c.is_whitespace() || c == '/' || c == '>' => return Some(at),
            _ => from = at + open.len(),
        }
    }
    None
}

/// `name="value"` / `name='value'` pairs; None for anything else.
fn attributes(mut s: &str) -> Option<Vec<(&str, &str)>> {
    let mut out = Vec::new();
    loop {
        s = s.trim_start();
        if s.is_empty() {
            return Some(out);
        }
        let eq = s.find('=')?;
        let name = s[..eq].trim();
        let after = s[eq + 1..].trim_start();
        let quote = after.chars().next().filter(|&q| q == '"' || q == '\'')?;
        let close = after[1..].find(quote)?;
        out.push((name, &after[1..1 + close]));
        s = &after[close + 2..];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn xml(outputs: &str) -> String {
        format!(
            "<fmiModelDescription><ModelVariables/><ModelStructure>{outputs}\
             <InitialUnknowns><Unknown index=\"2\" dependencies=\"\"/></InitialUnknowns>\
             </ModelStructure></fmiModelDescription>"
        )
    }

    /// Variable 1 is the input; 2-4 are outputs, 5 a state.
    fn independent(outputs: &str) -> bool {
        outputs_independent_of_inputs(&xml(outputs), &[2, 3], |i| i == 1)
    }

    #[test]
    fn empty_or_non_input_dependencies_are_independent() {
        let o = "<Outputs><Unknown index=\"2\" dependencies=\"\"/>\n\
                 <Unknown dependencies='5 4' index='3' /></Outputs>";
        assert!(independent(o));
    }

    #[test]
    fn an_input_or_an_absent_attribute_or_a_missing_output_means_dependent() {
        for o in [
            "<Outputs><Unknown index=\"2\" dependencies=\"\"/><Unknown index=\"3\" dependencies=\"5 1\"/></Outputs>",
            "<Outputs><Unknown index=\"2\" dependencies=\"\"/><Unknown index=\"3\"/></Outputs>",
            "<Outputs><Unknown index=\"2\" dependencies=\"\"/></Outputs>",
            "<Outputs/>",
            "",
            "<Outputs><Unknown index=\"2\" dependencies=\"\"/><Unknown index=\"3\" dependencies=\"\"/><Unknown index=\"3\"/></Outputs>",
            "<Outputs><Unknown index=\"2\" dependencies=\"x\"/><Unknown index=\"3\" dependencies=\"\"/></Outputs>",
        ] {
            assert!(!independent(o), "{o}");
        }
    }

    /// The two tsfmu FMUs' own modelDescription.xml: the plant's outputs (x, y = C x) depend on
    /// no input, the controller's u (34) depends on y.
    #[test]
    fn the_tsfmu_plant_is_read_once_per_step_the_controller_is_not() {
        use model_description::{Causality as C, FmuPackage, Kind, ScalarVariable};
        fn check(table: (model_description::ModelInfo, Vec<ScalarVariable>)) -> bool {
            let (info, vars) = table;
            let xml = model_description::render(&info, &vars).unwrap();
            let outputs: Vec<usize> = (1..=vars.len())
                .filter(|&i| {
                    let v = &vars[i - 1];
                    v.causality == C::Output && matches!(v.kind, Kind::Real(_))
                })
                .collect();
            assert!(!outputs.is_empty());
            outputs_independent_of_inputs(&xml, &outputs, |i| vars[i - 1].causality == C::Input)
        }
        assert!(check(
            plant_model::PlantData::paper_default().table().unwrap()
        ));
        assert!(!check(
            controller_model::ControllerData::paper_default()
                .table()
                .unwrap()
        ));
    }

    #[test]
    fn comments_are_not_read() {
        let o = "<Outputs><!-- <Unknown index=\"3\" dependencies=\"\"/> -->\
                 <Unknown index=\"2\" dependencies=\"\"/><Unknown index=\"3\"/></Outputs>";
        assert!(!independent(o));
        let o = "<Outputs><Unknown index=\"2\" dependencies=\"\"/><!-- <Unknown index=\"3\"/> -->\
                 <Unknown index=\"3\" dependencies=\"\"/></Outputs>";
        assert!(independent(o));
    }
}
