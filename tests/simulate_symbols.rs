//! Defect 7 of issue 12: `tsfmu simulate` with an FMU whose shared library lacks FMI 2.0
//! functions panicked (exit 101, a 12-line backtrace from the fmi-sys bindings, which panic on
//! the first call of a missing function). The binary's dynamic symbol table is now checked
//! before anything is bound: one `tsfmu: error:` line naming the FMU, the binary and the
//! missing functions, exit 1.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::Command;

fn tsfmu() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tsfmu"))
}

/// A fresh folder for one test.
fn scratch(name: &str) -> PathBuf {
    fmi2_testkit::temp_dir(&format!("symbols-{name}"))
}

/// `tsfmu export --out dir` (the paper example).
fn export(dir: &Path) -> (PathBuf, PathBuf) {
    let out = tsfmu()
        .arg("export")
        .arg("--out")
        .arg(dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    (dir.join("controller.fmu"), dir.join("plant.fmu"))
}

/// A copy of `fmu` at `to` whose binary went through `edit`.
fn with_binary(fmu: &Path, to: &Path, edit: impl Fn(&mut Vec<u8>)) {
    let mut a = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    let mut z = zip::ZipWriter::new(std::fs::File::create(to).unwrap());
    let o = zip::write::SimpleFileOptions::default();
    let mut edited = 0;
    for k in 0..a.len() {
        let mut e = a.by_index(k).unwrap();
        let name = e.name().unwrap().to_string();
        let mut bytes = Vec::new();
        e.read_to_end(&mut bytes).unwrap();
        if name.starts_with("binaries/") && name.ends_with(".so") {
            edit(&mut bytes);
            edited += 1;
        }
        if name.ends_with('/') {
            z.add_directory(name, o).unwrap();
        } else {
            z.start_file(name, o).unwrap();
            z.write_all(&bytes).unwrap();
        }
    }
    assert_eq!(edited, 1);
    z.finish().unwrap();
}

/// Replaces every occurrence of `from` by `to` (same length).
fn rename(bytes: &mut [u8], from: &[u8], to: &[u8]) -> usize {
    assert_eq!(from.len(), to.len());
    let mut n = 0;
    let mut i = 0;
    while i + from.len() <= bytes.len() {
        if &bytes[i..i + from.len()] == from {
            bytes[i..i + from.len()].copy_from_slice(to);
            n += 1;
            i += from.len();
        } else {
            i += 1;
        }
    }
    n
}

/// `tsfmu simulate` on the pair: exit code and stderr.
fn simulate(c: &Path, p: &Path) -> (Option<i32>, String) {
    let out = tsfmu()
        .args(["simulate", "--stop", "0.01", "--controller"])
        .arg(c)
        .arg("--plant")
        .arg(p)
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn one_error_line(code: Option<i32>, err: &str, words: &[&str]) {
    assert_eq!(code, Some(1), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "not one line: {err}");
    assert!(lines[0].starts_with("tsfmu: error: "), "{err}");
    for w in words {
        assert!(lines[0].contains(w), "{err} lacks {w:?}");
    }
}

#[cfg(all(
    target_os = "linux",
    any(target_arch = "x86_64", target_arch = "aarch64")
))]
#[test]
fn a_binary_without_fmi2_functions_is_one_error_line() {
    let d = scratch("missing");
    let (c, p) = export(&d);
    // The untouched pair runs.
    let (code, err) = simulate(&c, &p);
    assert_eq!(code, Some(0), "{err}");

    // fmi2DoStep renamed in the dynamic string table: the library still loads, the function
    // is gone.
    let one = d.join("no_dostep_plant.fmu");
    with_binary(&p, &one, |b| {
        assert!(rename(b, b"fmi2DoStep\0", b"fmi2DoStap\0") >= 1)
    });
    let (code, err) = simulate(&c, &one);
    one_error_line(
        code,
        &err,
        &[
            "plant FMU",
            "no_dostep_plant.fmu",
            "tsfmu_plant.so",
            "1 of the 34",
            "fmi2DoStep",
        ],
    );

    // Every fmi2 name renamed.
    let none = d.join("no_fmi2_controller.fmu");
    with_binary(&c, &none, |b| assert!(rename(b, b"fmi2", b"fmiX") >= 34));
    let (code, err) = simulate(&none, &p);
    one_error_line(
        code,
        &err,
        &[
            "controller FMU",
            "no_fmi2_controller.fmu",
            "34 of the 34",
            "fmi2Instantiate",
        ],
    );

    // Not a 64-bit ELF / truncated section table.
    let bad = d.join("truncated_plant.fmu");
    with_binary(&p, &bad, |b| b.truncate(4096));
    let (code, err) = simulate(&c, &bad);
    one_error_line(code, &err, &["plant FMU", "cannot load its binary"]);
    let _ = std::fs::remove_dir_all(d);
}
