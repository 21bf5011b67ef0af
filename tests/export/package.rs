//! `tsfmu export`: byte-identical archives, their structure, modelDescription.xml parsed back
//! with the fmi importer, the three_state example, refused designs and output folders, and the
//! symbols and libraries of the shipped binaries.

use crate::common::*;
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::schema::Causality;
use fmi::traits::FmiImport;
use std::path::{Path, PathBuf};
use ts_model::design_file::{DesignFile, GainSource};

fn import(fmu: &Path) -> Fmi2Import {
    fmi::import::from_path(fmu).unwrap_or_else(|e| panic!("{}: {e}", fmu.display()))
}

fn names(imp: &Fmi2Import) -> Vec<String> {
    let md = imp.model_description();
    md.model_variables
        .variables
        .iter()
        .map(|v| v.name.clone())
        .collect()
}

#[test]
fn paper_default_is_byte_identical_and_well_formed() {
    let (a, said) = export("paper-a", &[]);
    let (b, _) = export("paper-b", &[]);
    assert!(said.contains("published gains"), "{said}");
    for f in ["controller.fmu", "plant.fmu"] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f} differs between two exports"
        );
    }

    let c = a.join("controller.fmu");
    let listed: Vec<(String, Option<u32>)> = entries(&c)
        .into_iter()
        .map(|e| (e.0, e.1.map(|m| m & 0o777)))
        .collect();
    assert_eq!(
        listed,
        [
            (
                "binaries/linux64/tsfmu_controller.so".to_string(),
                Some(0o755)
            ),
            ("documentation/index.html".to_string(), Some(0o644)),
            ("modelDescription.xml".to_string(), Some(0o644)),
            ("resources/design.json".to_string(), Some(0o644)),
            ("resources/model.toml".to_string(), Some(0o644)),
        ]
    );
    let p = a.join("plant.fmu");
    let plant_entries: Vec<String> = entries(&p).into_iter().map(|e| e.0).collect();
    assert_eq!(
        plant_entries,
        [
            "binaries/linux64/tsfmu_plant.so",
            "documentation/index.html",
            "modelDescription.xml",
            "resources/model.toml"
        ]
    );
    assert_eq!(
        text(&entry(&c, "resources/model.toml")),
        ts_model::PAPER_EXAMPLE_TOML
    );
    let design: DesignFile = serde_json::from_slice(&entry(&c, "resources/design.json")).unwrap();
    assert_eq!(design.gains.source, GainSource::Published);
    assert_eq!(design.gains.k[1], [[1.87, 6.23]]);

    // The default FMU is the one the binary builds without resources: same table, same GUID.
    let default = controller_model::ControllerData::paper_default()
        .description()
        .unwrap();
    let imp = import(&c);
    let md = imp.model_description();
    assert_eq!(md.guid, default.info.guid);
    assert_eq!(
        md.co_simulation.as_ref().unwrap().model_identifier,
        "tsfmu_controller"
    );
    let de = md.default_experiment.as_ref().unwrap();
    assert_eq!(
        (de.start_time, de.stop_time, de.step_size),
        (Some(0.0), Some(10.0), Some(1e-3))
    );
    let expected: Vec<String> = default.variables.iter().map(|v| v.name.clone()).collect();
    assert_eq!(names(&imp), expected);
    assert_eq!(
        &expected[..5],
        ["y[1]", "u[1]", "x_hat[1]", "x_hat[2]", "e_y[1]"]
    );
    for n in [
        "K2[1,2]",
        "P21[1,1]",
        "alpha",
        "injection",
        "x_hat0[2]",
        "dt",
    ] {
        assert!(expected.iter().any(|e| e == n), "{n} missing: {expected:?}");
    }
    // u depends directly on y (34); x_hat does not.
    let vars = &md.model_variables.variables;
    let index = |n: &str| vars.iter().position(|v| v.name == n).unwrap() as u32 + 1;
    let outputs = &md.model_structure.outputs.unknowns;
    let deps = |n: &str| {
        outputs
            .iter()
            .find(|u| u.index == index(n))
            .unwrap_or_else(|| panic!("{n} not in Outputs"))
            .dependencies
            .clone()
    };
    assert_eq!(deps("u[1]"), [index("y[1]")]);
    assert_eq!(deps("e_y[1]"), [index("y[1]")]);
    assert!(deps("x_hat[1]").is_empty());

    let pimp = import(&p);
    let pmd = pimp.model_description();
    let plant_default = plant_model::PlantData::paper_default()
        .description()
        .unwrap();
    assert_eq!(pmd.guid, plant_default.info.guid);
    assert_eq!(
        names(&pimp),
        ["u[1]", "y[1]", "x[1]", "x[2]", "x0[1]", "x0[2]", "c", "dt"]
    );
    let inputs: Vec<&str> = pmd
        .model_variables
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Input)
        .map(|v| v.name.as_str())
        .collect();
    assert_eq!(inputs, ["u[1]"]);

    let doc = text(&entry(&c, "documentation/index.html"));
    for needle in [
        "<table",
        "K2[1,2]",
        "(19)",
        "(34)",
        "implicit",
        &default.info.guid,
    ] {
        assert!(doc.contains(needle), "documentation lacks {needle}");
    }
}

#[test]
fn three_state_exports_with_its_design_and_without() {
    let dir = temp("three-design");
    let design = dir.join("design.json").display().to_string();
    let model = example("three_state.toml");
    let o = tsfmu(&["design", &model, "--out", &design]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let (a, said) = export("three-a", &[&model, "--design", &design]);
    assert!(said.contains(&format!("gains from {design}")), "{said}");
    let (b, _) = export("three-b", &[&model, "--design", &design]);
    assert_eq!(
        std::fs::read(a.join("controller.fmu")).unwrap(),
        std::fs::read(b.join("controller.fmu")).unwrap()
    );
    let c = a.join("controller.fmu");
    assert_eq!(
        entry(&c, "resources/design.json"),
        std::fs::read(&design).unwrap()
    );
    let names_c = names(&import(&c));
    for n in [
        "y[2]", "u[2]", "x_hat[3]", "e_y[2]", "G1[3,2]", "K4[2,3]", "P21[2,2]",
    ] {
        assert!(names_c.iter().any(|e| e == n), "{n} missing");
    }
    assert!(!names_c.iter().any(|e| e == "K5[1,1]" || e == "y[3]"));
    let names_p = names(&import(&a.join("plant.fmu")));
    assert_eq!(
        &names_p[..7],
        ["u[1]", "u[2]", "y[1]", "y[2]", "x[1]", "x[2]", "x[3]"]
    );
    assert!(names_p.iter().any(|e| e == "c"));

    let (d, said) = export("three-nodesign", &[&model]);
    assert!(said.contains("designed now"), "{said}");
    let shipped: DesignFile =
        serde_json::from_slice(&entry(&d.join("controller.fmu"), "resources/design.json")).unwrap();
    assert_eq!(shipped.gains.source, GainSource::Designed);
    assert_eq!(shipped.gains.k.len(), 4);
}

#[test]
fn a_design_for_another_model_is_refused_and_nothing_is_written() {
    let dir = temp("mismatch");
    let design = dir.join("paper.json").display().to_string();
    assert!(tsfmu(&["design", "--out", &design]).status.success());
    let out = dir.join("fmus");
    let o = tsfmu(&[
        "export",
        &example("three_state.toml"),
        "--design",
        &design,
        "--out",
        &out.display().to_string(),
    ]);
    assert!(!o.status.success());
    let err = text(&o.stderr);
    assert!(
        err.contains("digest") && err.contains("\"paper\"") && err.contains("tsfmu design"),
        "{err}"
    );
    assert!(!out.exists(), "nothing may be written for a refused design");

    let bad = dir.join("bad.json");
    std::fs::write(&bad, "{\"format\": 1").unwrap();
    let o = tsfmu(&[
        "export",
        "--design",
        &bad.display().to_string(),
        "--out",
        &out.display().to_string(),
    ]);
    assert!(!o.status.success());
    assert!(
        text(&o.stderr).contains("bad.json: not a design file"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn an_unwritable_output_folder_is_a_clear_error() {
    let dir = temp("unwritable");
    let file = dir.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let out = file.join("fmus").display().to_string();
    let o = tsfmu(&["export", "--out", &out]);
    assert!(!o.status.success());
    let err = text(&o.stderr);
    assert!(
        err.contains("cannot create the output folder") && err.contains(&out),
        "{err}"
    );

    // A read-only folder (skipped when running as root, which may write anyway).
    let ro = dir.join("ro");
    std::fs::create_dir(&ro).unwrap();
    let mut perm = std::fs::metadata(&ro).unwrap().permissions();
    std::os::unix::fs::PermissionsExt::set_mode(&mut perm, 0o555);
    std::fs::set_permissions(&ro, perm).unwrap();
    if std::fs::write(ro.join("probe"), "x").is_err() {
        let o = tsfmu(&["export", "--out", &ro.display().to_string()]);
        assert!(!o.status.success());
        assert!(
            text(&o.stderr).contains("controller.fmu"),
            "{}",
            text(&o.stderr)
        );
        assert_eq!(
            std::fs::read_dir(&ro).unwrap().count(),
            0,
            "no partial or temp file"
        );
    }
}

/// Runs a binutils tool on `so`; `None` if the tool is not installed.
fn tool(name: &str, args: &[&str], so: &Path) -> Option<String> {
    let o = std::process::Command::new(name)
        .args(args)
        .arg(so)
        .output()
        .ok()?;
    assert!(
        o.status.success(),
        "{name} {}: {}",
        so.display(),
        text(&o.stderr)
    );
    Some(text(&o.stdout))
}

/// The two shared libraries of a fresh `tsfmu export`, unpacked: (path in the FMU, file).
fn shipped_binaries(tag: &str) -> [(&'static str, PathBuf); 2] {
    let (a, _) = export(tag, &[]);
    let dir = temp(&format!("{tag}-so"));
    [
        ("controller.fmu", "binaries/linux64/tsfmu_controller.so"),
        ("plant.fmu", "binaries/linux64/tsfmu_plant.so"),
    ]
    .map(|(fmu, so)| {
        let path = dir.join(so.rsplit('/').next().unwrap());
        std::fs::write(&path, entry(&a.join(fmu), so)).unwrap();
        (so, path)
    })
}

#[test]
fn shipped_binaries_export_exactly_the_fmi2_functions_and_need_only_libc() {
    for (so, path) in shipped_binaries("symbols") {
        let Some(nm) = tool("nm", &["-D", "--defined-only"], &path) else {
            panic!("nm (binutils) is needed for this test");
        };
        let defined = nm.lines().filter_map(|l| l.split_whitespace().nth(2));
        fmi2_testkit::assert_fmi2_functions(defined, so);

        let readelf = tool("readelf", &["-d"], &path).expect("readelf (binutils)");
        let needed: Vec<&str> = readelf
            .lines()
            .filter(|l| l.contains("(NEEDED)"))
            .filter_map(|l| l.split('[').nth(1)?.split(']').next())
            .collect();
        assert!(!needed.is_empty(), "{readelf}");
        for lib in &needed {
            let base = [
                "libc.so",
                "libm.so",
                "libgcc_s.so",
                "ld-linux",
                "libdl.so",
                "libpthread.so",
                "librt.so",
            ];
            assert!(
                base.iter().any(|b| lib.starts_with(b)),
                "{so} needs {lib}: {needed:?}"
            );
            for bad in ["blas", "gfortran", "clang", "python", "lapack"] {
                assert!(!lib.to_lowercase().contains(bad), "{so} needs {lib}");
            }
        }
    }
}

/// Issue #10: the shipped binaries load on every glibc >= 2.17 (RHEL/Rocky 7-9, Ubuntu 20.04,
/// Debian 11, ...): no versioned glibc symbol they import is newer than GLIBC_2.17, and their
/// symbol table is stripped (the dynamic table keeps the 34 exports).
#[test]
fn shipped_binaries_need_no_glibc_above_2_17_and_are_stripped() {
    for (so, path) in shipped_binaries("glibc") {
        let objdump = tool("objdump", &["-T"], &path).expect("objdump (binutils)");
        let mut versions: Vec<(u32, u32, String)> = objdump
            .split_whitespace()
            .filter_map(|w| {
                w.trim_matches(|c| c == '(' || c == ')')
                    .strip_prefix("GLIBC_")
            })
            .filter_map(|v| {
                let mut it = v.split('.').map(|p| p.parse::<u32>().ok());
                Some((it.next()??, it.next().flatten().unwrap_or(0), v.to_string()))
            })
            .collect();
        versions.sort();
        versions.dedup();
        assert!(
            !versions.is_empty(),
            "{so}: no GLIBC_ symbol versions in\n{objdump}"
        );
        let newest = versions.last().unwrap();
        assert!(
            (newest.0, newest.1) <= (2, 17),
            "{so} needs GLIBC_{} (all: {:?}); build with cargo-zigbuild and zig \
             (scripts/setup.sh installs them; see build.rs)",
            newest.2,
            versions.iter().map(|v| &v.2).collect::<Vec<_>>()
        );
        let sections = tool("readelf", &["-S", "-W"], &path).expect("readelf (binutils)");
        assert!(
            !sections.contains(".symtab"),
            "{so} still has a symbol table (.symtab)"
        );
    }
}

/// Issue #10: `--binaries DIR` packs prebuilt binaries of other platforms after checking them;
/// a bad one is one error line naming the file, and nothing is written.
#[test]
fn other_platform_binaries_are_checked_and_packed() {
    let dir = temp("binaries-in");
    std::fs::create_dir_all(dir.join("darwin64")).unwrap();
    // A minimal 64-bit Mach-O dylib header: magic, cpu type, subtype, filetype MH_DYLIB.
    let mut dylib = vec![0u8; 64];
    dylib[0..4].copy_from_slice(&0xfeed_facfu32.to_le_bytes());
    dylib[12..16].copy_from_slice(&6u32.to_le_bytes());
    std::fs::write(dir.join("darwin64/tsfmu_plant.dylib"), &dylib).unwrap();
    let d = dir.display().to_string();
    let (out, _) = export("binaries-ok", &["--binaries", &d]);
    let plant = entries(&out.join("plant.fmu"));
    let names: Vec<&str> = plant.iter().map(|e| e.0.as_str()).collect();
    assert!(
        names.contains(&"binaries/darwin64/tsfmu_plant.dylib"),
        "{names:?}"
    );
    assert!(
        names.contains(&"binaries/linux64/tsfmu_plant.so"),
        "{names:?}"
    );
    assert_eq!(
        entry(
            &out.join("plant.fmu"),
            "binaries/darwin64/tsfmu_plant.dylib"
        ),
        dylib
    );
    let ctrl = entries(&out.join("controller.fmu"));
    assert!(
        !ctrl.iter().any(|e| e.0.contains("darwin64")),
        "only the plant had one"
    );

    // Refused: a DLL that is not a PE file, an ELF whose exports are not the 34 functions (the
    // system's libm as a 64-bit binary in the 32-bit folder is refused for its class first), an
    // unknown platform folder, a file of no identifier.
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        (
            "win64/tsfmu_controller.dll",
            b"not a dll".to_vec(),
            "no MZ header",
        ),
        (
            "linux32/tsfmu_plant.so",
            entry(&out.join("plant.fmu"), "binaries/linux64/tsfmu_plant.so"),
            "64-bit ELF file in a 32-bit",
        ),
        (
            "beos/tsfmu_plant.so",
            vec![0],
            "beos is not an FMI 2.0 platform folder",
        ),
        ("win64/other.dll", vec![0], "is not a binary of this export"),
        (
            "linux64/tsfmu_plant.so",
            vec![0],
            "linux64 is built into tsfmu",
        ),
    ];
    for (i, (file, bytes, want)) in cases.into_iter().enumerate() {
        let bad = temp(&format!("binaries-bad{i}"));
        let path = bad.join(file);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, bytes).unwrap();
        let out = temp(&format!("binaries-bad-out{i}"));
        let o = tsfmu(&[
            "export",
            "--binaries",
            &bad.display().to_string(),
            "--out",
            &out.join("fmus").display().to_string(),
        ]);
        let err = text(&o.stderr);
        assert!(!o.status.success(), "{file}: accepted");
        assert_eq!(err.lines().count(), 1, "{file}: one error line: {err}");
        assert!(err.contains(want), "{file}: {err}");
        assert!(
            !out.join("fmus").join("plant.fmu").exists(),
            "{file}: nothing written"
        );
    }
}
