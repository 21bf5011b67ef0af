//! The CLI on bad input: malformed or inconsistent model files, an infeasible design, missing or
//! damaged design files and FMUs, unwritable outputs. Each run must exit non-zero with one
//! `tsfmu: error: ...` line on stderr naming the problem, and leave no file behind (no partial
//! .fmu, design.json, CSV or PNG, no temporary file); a failed export keeps the previous FMUs
//! byte for byte.

use fmi2_testkit::{assert_unchanged, one_line, snapshot, write_edited};
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

const PAPER: &str = include_str!("../examples/paper.toml");
const THREE: &str = include_str!("../examples/three_state.toml");

fn tsfmu() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tsfmu"))
}

/// A fresh folder for one test.
fn scratch(name: &str) -> PathBuf {
    fmi2_testkit::temp_dir(&format!("cli-errors-{name}"))
}

/// Runs `tsfmu args` in `dir`; asserts a failure with one error line containing every `want`
/// and no change to the files under `dir`. Returns the error line.
fn fails(dir: &Path, args: &[&str], want: &[&str]) -> String {
    let before = snapshot(dir);
    let out = tsfmu().current_dir(dir).args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let what = format!("tsfmu {args:?}");
    assert!(!out.status.success(), "{what} succeeded:\n{stderr}");
    let line = one_line(&stderr, "tsfmu: error: ", want, &what);
    assert_unchanged(dir, &before, &what);
    line
}

fn ok(dir: &Path, args: &[&str]) {
    let out = tsfmu().current_dir(dir).args(args).output().unwrap();
    assert!(
        out.status.success(),
        "tsfmu {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn malformed_model_files_name_the_file_field_and_line() {
    let d = scratch("model");
    fs::write(d.join("syntax.toml"), "name = \"x\"\nstates = [\n").unwrap();
    let size = (
        "A = [[-1.0, 2.0], [1.0, 4.0]]",
        "A = [[-1.0, 2.0, 3.0], [1.0, 4.0, 5.0]]",
    );
    write_edited(&d, "size.toml", PAPER, size);
    let unknown = ("lambda = 10.0", "lambda = 10.0\nlamda = 3.0");
    write_edited(&d, "unknown.toml", PAPER, unknown);
    write_edited(&d, "nan.toml", PAPER, ("alpha = 16.0", "alpha = nan"));
    fs::write(d.join("binary.toml"), [0xff, 0xfe, 0x00, 0x41]).unwrap();
    // `tsfmu design FILE --out design.json`: what the one error line names.
    let designs: [(&str, &[&str]); 6] = [
        ("syntax.toml", &["states", "line 2"]),
        ("size.toml", &["rules[0].A", "2x2", "2x3"]),
        ("unknown.toml", &["lamda", "unknown field"]),
        ("nan.toml", &["alpha"]),
        ("no-such-model.toml", &[]),
        ("binary.toml", &[]),
    ];
    for (file, words) in designs {
        let want: Vec<&str> = std::iter::once(file).chain(words.iter().copied()).collect();
        fails(&d, &["design", file, "--out", "design.json"], &want);
    }
    fails(
        &d,
        &["export", "size.toml", "--out", "fmus"],
        &["size.toml", "rules[0].A"],
    );
}

#[test]
fn an_infeasible_design_writes_no_design_file() {
    let d = scratch("infeasible");
    // The controller LMIs (55)-(58) are infeasible for small lambda (docs/readings.md R15).
    let out = tsfmu()
        .current_dir(&d)
        .args(["design", "--lambda", "0.001", "--out", "design.json"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("lambda = 0.001") && stderr.contains("Infeasible"),
        "{stderr}"
    );
    assert!(snapshot(&d).is_empty(), "{:?}", snapshot(&d).keys());
}

#[test]
fn unwritable_outputs_are_named_and_nothing_is_left() {
    let d = scratch("unwritable");
    fs::write(d.join("a-file"), b"not a folder").unwrap();
    fails(
        &d,
        &[
            "design",
            "--use-published-gains",
            "--out",
            "a-file/design.json",
        ],
        &["a-file/design.json"],
    );
    fails(
        &d,
        &[
            "design",
            "--use-published-gains",
            "--out",
            "no/such/dir/design.json",
        ],
        &["no/such/dir/design.json"],
    );
    fails(&d, &["export", "--out", "a-file/fmus"], &["a-file/fmus"]);
    // An FMU path taken by a folder: the rename fails, no temporary file stays.
    fs::create_dir_all(d.join("out/controller.fmu/inside")).unwrap();
    fails(&d, &["export", "--out", "out"], &["controller.fmu"]);
}

#[test]
fn missing_corrupted_or_foreign_design_files_are_refused_and_old_fmus_survive() {
    let d = scratch("design");
    ok(
        &d,
        &["design", "--use-published-gains", "--out", "design.json"],
    );
    ok(&d, &["export", "--design", "design.json", "--out", "fmus"]);
    // Each failure below must leave these FMUs byte for byte (and add nothing).
    fails(
        &d,
        &["export", "--design", "missing.json", "--out", "fmus"],
        &["missing.json"],
    );
    let good = fs::read_to_string(d.join("design.json")).unwrap();
    fs::write(d.join("truncated.json"), &good[..good.len() / 2]).unwrap();
    fails(
        &d,
        &["export", "--design", "truncated.json", "--out", "fmus"],
        &["truncated.json", "not a design file"],
    );
    fs::write(d.join("garbage.json"), [0u8, 159, 146, 150]).unwrap();
    fails(
        &d,
        &["export", "--design", "garbage.json", "--out", "fmus"],
        &["garbage.json"],
    );

    let mut v: serde_json::Value = serde_json::from_str(&good).unwrap();
    v["gains"]["k"][0][0] = serde_json::json!([1.0, 2.0, 3.0]);
    fs::write(d.join("k-size.json"), v.to_string()).unwrap();
    fails(
        &d,
        &["export", "--design", "k-size.json", "--out", "fmus"],
        &["k-size.json", "K"],
    );

    let mut v: serde_json::Value = serde_json::from_str(&good).unwrap();
    v["format"] = serde_json::json!(99);
    fs::write(d.join("format.json"), v.to_string()).unwrap();
    fails(
        &d,
        &["export", "--design", "format.json", "--out", "fmus"],
        &["format.json", "format 99"],
    );

    // A design made for the paper, exported with another model file.
    fs::write(d.join("three.toml"), THREE).unwrap();
    fails(
        &d,
        &[
            "export",
            "three.toml",
            "--design",
            "design.json",
            "--out",
            "fmus",
        ],
        &["design.json", "tsfmu design"],
    );
}

#[test]
fn simulate_refuses_damaged_fmus_and_writes_no_partial_csv_or_png() {
    let d = scratch("simulate");
    ok(&d, &["export", "--out", "fmus"]);
    let c = fs::read(d.join("fmus/controller.fmu")).unwrap();
    fs::write(d.join("half.fmu"), &c[..c.len() / 2]).unwrap();
    fs::write(d.join("empty.fmu"), b"").unwrap();
    let sim = |controller: &str, plant: &str, extra: &[&str], want: &[&str]| {
        let mut args = vec![
            "simulate", controller, plant, "--stop", "0.05", "--quiet", "--csv", "run.csv",
            "--png", "run.png",
        ];
        args.extend_from_slice(extra);
        fails(&d, &args, want)
    };
    sim("half.fmu", "fmus/plant.fmu", &[], &["half.fmu"]);
    sim("empty.fmu", "fmus/plant.fmu", &[], &["empty.fmu"]);
    sim("fmus/controller.fmu", "missing.fmu", &[], &["missing.fmu"]);
    sim(
        "fmus/controller.fmu",
        "fmus/plant.fmu",
        &["--step=0"],
        &["step"],
    );
    sim(
        "fmus/controller.fmu",
        "fmus/plant.fmu",
        &["--set-controller", "alpha=-1"],
        &["alpha"],
    );
    sim(
        "fmus/controller.fmu",
        "fmus/plant.fmu",
        &["--set-plant", "nosuch=1"],
        &["nosuch"],
    );
    let mut args = vec![
        "simulate",
        "fmus/controller.fmu",
        "fmus/plant.fmu",
        "--stop",
        "0.05",
        "--quiet",
    ];
    args.extend(["--csv", "no/dir/run.csv", "--png", "run.png"]);
    fails(&d, &args, &["no/dir/run.csv"]);
}

/// The SDP size guard (issue 12): a design estimated to need more memory than `--max-memory`
/// is refused before the solver starts, in one line with the size and the estimate.
#[test]
fn design_beyond_max_memory_is_refused_before_solving() {
    let d = scratch("max-memory");
    let line = fails(
        &d,
        &["design", "--max-memory", "1e-9", "--out", "design.json"],
        &["GB"],
    );
    assert!(line.contains("max"), "{line}");
}

#[test]
fn margin_choice_reaches_the_design_and_a_bad_one_is_refused() {
    let d = scratch("margin");
    fs::write(d.join("paper.toml"), PAPER).unwrap();
    ok(&d, &["design", "paper.toml", "--out", "auto.json"]);
    ok(
        &d,
        &[
            "design",
            "paper.toml",
            "--margin",
            "never",
            "--out",
            "never.json",
        ],
    );
    let auto = fs::read_to_string(d.join("auto.json")).unwrap();
    let never = fs::read_to_string(d.join("never.json")).unwrap();
    // The paper's controller SDP is small: auto re-solves for the margin, never says it did not.
    assert!(!auto.contains("no max-margin re-solve"), "{auto}");
    assert!(never.contains("margin: no max-margin re-solve"), "{never}");
    assert_ne!(auto, never);

    let before = snapshot(&d);
    let out = tsfmu()
        .current_dir(&d)
        .args([
            "design",
            "paper.toml",
            "--margin",
            "bogus",
            "--out",
            "bad.json",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("unknown margin \"bogus\" (auto, always, never)"),
        "{stderr}"
    );
    assert_unchanged(&d, &before, "tsfmu design --margin bogus");
}
