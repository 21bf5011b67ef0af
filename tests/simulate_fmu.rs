//! `simulate()` on .fmu files: the errors found before any binary runs (missing file, not a zip,
//! no co-simulation, missing coupling variable, bad start value, missing binary), on small
//! hand-written archives that have a modelDescription.xml but no (or a bogus) binary.

use tsfmu::cosim as simulate;

use simulate::{simulate, SimOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("tsfmu-simulate-fmu-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// (name, causality, initial) of Real variables, value references 0, 1, ...
fn model_description(id: &str, vars: &[(&str, &str, Option<&str>)], cs: bool) -> String {
    let mut s = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription fmiVersion=\"2.0\" \
         modelName=\"{id}\" guid=\"{{00000000-0000-0000-0000-000000000000}}\" \
         variableNamingConvention=\"structured\" numberOfEventIndicators=\"0\">\n"
    );
    if cs {
        s += &format!("  <CoSimulation modelIdentifier=\"{id}\"/>\n");
    } else {
        s += &format!("  <ModelExchange modelIdentifier=\"{id}\"/>\n");
    }
    s += "  <ModelVariables>\n";
    for (vr, (name, causality, initial)) in vars.iter().enumerate() {
        let initial = initial
            .map(|i| format!(" initial=\"{i}\""))
            .unwrap_or_default();
        // Names starting with i_ / b_ are Integer / Boolean parameters.
        let (elem, zero) = match name.get(..2) {
            Some("i_") => ("Integer", "0"),
            Some("b_") => ("Boolean", "false"),
            _ => ("Real", "0"),
        };
        let start = if *causality == "output" && initial.is_empty() {
            String::new()
        } else {
            format!(" start=\"{zero}\"")
        };
        let variability = if *causality == "parameter" {
            "fixed"
        } else {
            "continuous"
        };
        s += &format!(
            "    <ScalarVariable name=\"{name}\" valueReference=\"{vr}\" causality=\"{causality}\" \
             variability=\"{variability}\"{initial}><{elem}{start}/></ScalarVariable>\n"
        );
    }
    s += "  </ModelVariables>\n  <ModelStructure>\n    <Outputs>\n";
    for (i, (_, c, _)) in vars.iter().enumerate() {
        if *c == "output" {
            s += &format!("      <Unknown index=\"{}\"/>\n", i + 1);
        }
    }
    s += "    </Outputs>\n  </ModelStructure>\n</fmiModelDescription>\n";
    s
}

fn write_fmu(path: &Path, md: &str, binary: Option<(&str, &[u8])>) {
    let mut z = zip::ZipWriter::new(std::fs::File::create(path).unwrap());
    let o = zip::write::SimpleFileOptions::default();
    z.start_file("modelDescription.xml", o).unwrap();
    z.write_all(md.as_bytes()).unwrap();
    if let Some((name, bytes)) = binary {
        z.start_file(name, o).unwrap();
        z.write_all(bytes).unwrap();
    }
    z.finish().unwrap();
}

const PLANT: &[(&str, &str, Option<&str>)] = &[
    ("u[1]", "input", None),
    ("y[1]", "output", None),
    ("x[1]", "output", None),
    ("x0[1]", "parameter", None),
];
const CONTROLLER: &[(&str, &str, Option<&str>)] = &[
    ("y[1]", "input", None),
    ("u[1]", "output", None),
    ("x_hat[1]", "output", None),
    ("alpha", "parameter", None),
];

/// A plant and a controller FMU with the given variables and no binaries.
fn pair(
    name: &str,
    plant: &[(&str, &str, Option<&str>)],
    ctrl: &[(&str, &str, Option<&str>)],
) -> (PathBuf, PathBuf) {
    let d = dir();
    let (p, c) = (
        d.join(format!("{name}_plant.fmu")),
        d.join(format!("{name}_controller.fmu")),
    );
    write_fmu(&p, &model_description("plant", plant, true), None);
    write_fmu(&c, &model_description("controller", ctrl, true), None);
    (c, p)
}

fn err(c: &Path, p: &Path, opts: &SimOptions) -> String {
    format!("{:#}", simulate(c, p, opts).unwrap_err())
}

/// The error of a run with `opts` that must fail: it names every one of `words`.
fn refused_by(c: &Path, p: &Path, opts: &SimOptions, words: &[&str]) {
    let e = err(c, p, opts);
    for w in words {
        assert!(e.contains(w), "{w:?} is not in: {e}");
    }
}

/// [`refused_by`] with the default options.
fn refused(c: &Path, p: &Path, words: &[&str]) {
    refused_by(c, p, &SimOptions::default(), words);
}

#[test]
fn a_missing_file_is_named() {
    let (c, _) = pair("missing", PLANT, CONTROLLER);
    let nowhere = dir().join("nowhere.fmu");
    refused(&c, &nowhere, &["plant FMU", "nowhere.fmu", "no such file"]);
}

#[test]
fn a_file_that_is_not_a_zip_is_named() {
    let (_, p) = pair("notzip", PLANT, CONTROLLER);
    let text = dir().join("text.fmu");
    std::fs::write(&text, "this is not a zip archive\n").unwrap();
    refused(
        &text,
        &p,
        &["controller FMU", "text.fmu", "not a readable FMI 2.0 FMU"],
    );
}

#[test]
fn model_exchange_only_is_refused() {
    let (c, _) = pair("me", PLANT, CONTROLLER);
    let p = dir().join("me_only.fmu");
    write_fmu(&p, &model_description("plant", PLANT, false), None);
    refused(&c, &p, &["me_only.fmu", "no CoSimulation interface"]);
}

#[test]
fn a_missing_coupling_variable_is_named_before_loading_binaries() {
    // The controller reads y[1] but this plant only outputs x[1].
    let plant = &[("u[1]", "input", None), ("x[1]", "output", None)];
    let (c, p) = pair("novar", plant, CONTROLLER);
    refused(
        &c,
        &p,
        &[
            "input `y[1]`",
            "controller FMU",
            "plant FMU",
            "its outputs: x[1]",
        ],
    );
    // The plant reads u[2], which the controller does not produce.
    let plant = &[
        ("u[1]", "input", None),
        ("u[2]", "input", None),
        ("y[1]", "output", None),
    ];
    let (c, p) = pair("novar2", plant, CONTROLLER);
    refused(&c, &p, &["input `u[2]`", "u[1], x_hat[1]"]);
}

#[test]
fn start_values_are_checked_against_the_model_description() {
    let (c, p) = pair("starts", PLANT, CONTROLLER);
    let with = |plant: &[(&str, f64)], ctrl: &[(&str, f64)]| SimOptions {
        overrides_plant: plant.iter().map(|(n, v)| (n.to_string(), *v)).collect(),
        overrides_controller: ctrl.iter().map(|(n, v)| (n.to_string(), *v)).collect(),
        ..SimOptions::default()
    };
    refused_by(
        &c,
        &p,
        &with(&[("x0[3]", 1.0)], &[]),
        &["no variable `x0[3]`", "settable start values: u[1], x0[1]"],
    );
    refused_by(
        &c,
        &p,
        &with(&[], &[("x_hat[1]", 1.0)]),
        &["cannot set start value of `x_hat[1]`", "causality output"],
    );
    refused_by(
        &c,
        &p,
        &with(&[], &[("alpha", f64::NAN)]),
        &["`alpha` must be finite"],
    );
    // Valid names pass the check and the run fails later, at the missing binary.
    refused_by(
        &c,
        &p,
        &with(&[("x0[1]", 0.5)], &[("alpha", 16.0)]),
        &["cannot load its binary", "plant.so"],
    );
}

#[test]
fn a_missing_or_bogus_binary_is_reported_with_the_fmu() {
    let (c, p) = pair("nobin", PLANT, CONTROLLER);
    // It names the binary it looked for.
    refused(
        &c,
        &p,
        &["plant FMU", "nobin_plant.fmu", "binaries/linux64/plant.so"],
    );

    let bogus = dir().join("bogus_plant.fmu");
    let md = model_description("plant", PLANT, true);
    write_fmu(
        &bogus,
        &md,
        Some(("binaries/linux64/plant.so", b"not an ELF file")),
    );
    refused(&c, &bogus, &["bogus_plant.fmu", "cannot load its binary"]);
}

#[test]
fn a_bad_grid_is_refused_before_opening_anything() {
    let nowhere = dir().join("nowhere.fmu");
    let e = err(
        &nowhere,
        &nowhere,
        &SimOptions {
            step: 0.0,
            ..SimOptions::default()
        },
    );
    assert!(
        e.contains("communication step") && !e.contains("nowhere"),
        "{e}"
    );
}

#[test]
fn integer_and_boolean_start_values_must_fit_their_type() {
    let ctrl = &[
        ("y[1]", "input", None),
        ("u[1]", "output", None),
        ("i_mode", "parameter", None),
        ("b_on", "parameter", None),
    ];
    let (c, p) = pair("types", PLANT, ctrl);
    let with = |name: &str, v: f64| SimOptions {
        overrides_controller: vec![(name.to_string(), v)],
        ..SimOptions::default()
    };
    refused_by(
        &c,
        &p,
        &with("i_mode", 0.5),
        &["`i_mode` is an Integer", "0.5"],
    );
    refused_by(&c, &p, &with("i_mode", 3e9), &["`i_mode` is an Integer"]);
    refused_by(
        &c,
        &p,
        &with("b_on", 2.0),
        &["`b_on` is a Boolean, give 0 or 1"],
    );
    // Values that fit pass the check (and the run stops at the missing binary).
    for (n, v) in [("i_mode", -3.0), ("b_on", 1.0)] {
        let e = err(&c, &p, &with(n, v));
        assert!(e.contains("cannot load its binary"), "{n} = {v}: {e}");
    }
}
