//! Issue 12 through the CLI: FIFOs as model or design file (defect 1: `tsfmu design FIFO` used to
//! wait for a writer forever), control characters in the model file (defect 8), and outputs
//! written as a set (defect 4: `simulate --csv A --png B` left A behind when B failed; `fig1
//! --step 0` wrote four files before it refused the step). Every run has a timeout, so that a
//! regression fails instead of hanging the suite.

use fmi2_testkit::{assert_unchanged, one_line, snapshot, write_edited};
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const PAPER: &str = include_str!("../examples/paper.toml");
const LIMIT: Duration = Duration::from_secs(60);

/// A fresh folder for one test.
fn scratch(name: &str) -> PathBuf {
    fmi2_testkit::temp_dir(&format!("cli-sets-{name}"))
}

/// `tsfmu args` in `dir`, killed after LIMIT: (success, stderr).
fn run(dir: &Path, args: &[&str]) -> (bool, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_tsfmu"))
        .current_dir(dir)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    loop {
        if let Some(st) = child.try_wait().unwrap() {
            let mut err = String::new();
            use std::io::Read;
            child
                .stderr
                .take()
                .unwrap()
                .read_to_string(&mut err)
                .unwrap();
            return (st.success(), err);
        }
        if t0.elapsed() > LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            panic!("tsfmu {args:?} still running after {LIMIT:?} (blocked?)");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Fails with one `tsfmu: error:` line containing `want`, changing nothing under `dir`.
fn fails(dir: &Path, args: &[&str], want: &[&str]) -> String {
    let before = snapshot(dir);
    let (ok, err) = run(dir, args);
    let what = format!("tsfmu {args:?}");
    assert!(!ok, "{what} succeeded:\n{err}");
    let line = one_line(&err, "tsfmu: error: ", want, &what);
    assert_unchanged(dir, &before, &what);
    line
}

fn ok(dir: &Path, args: &[&str]) {
    let (ok, err) = run(dir, args);
    assert!(ok, "tsfmu {args:?}: {err}");
}

#[cfg(unix)]
#[test]
fn fifo_model_and_design_files_are_refused_at_once() {
    let d = scratch("fifo");
    fmi2_testkit::mkfifo(&d.join("m.toml"));
    for (command, out) in [("design", "design.json"), ("export", "fmus")] {
        fails(&d, &[command, "m.toml", "--out", out], &["m.toml", "FIFO"]);
    }
    fs::write(d.join("paper.toml"), PAPER).unwrap();
    fs::rename(d.join("m.toml"), d.join("design.json")).unwrap();
    fails(
        &d,
        &[
            "export",
            "paper.toml",
            "--design",
            "design.json",
            "--out",
            "fmus",
        ],
        &["design.json", "FIFO"],
    );
    let _ = fs::remove_dir_all(d);
}

#[test]
fn control_characters_are_refused_by_design_naming_the_field() {
    let d = scratch("control");
    let bad = ("description = \"Example", "description = \"Ex\\u0001ample");
    write_edited(&d, "bad.toml", PAPER, bad);
    fails(
        &d,
        &["design", "bad.toml", "--out", "design.json"],
        &["bad.toml", "description", "U+0001", "line 4"],
    );
    let _ = fs::remove_dir_all(d);
}

#[test]
fn simulate_writes_csv_and_png_as_a_set() {
    let d = scratch("simulate");
    ok(&d, &["export", "--out", "fmus"]);
    let sim = |csv: &str, png: &str| {
        vec![
            "simulate".to_string(),
            "fmus/controller.fmu".into(),
            "fmus/plant.fmu".into(),
            "--stop".into(),
            "0.05".into(),
            "--quiet".into(),
            "--csv".into(),
            csv.into(),
            "--png".into(),
            png.into(),
        ]
    };
    let args = |v: &[String]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    // The PNG path is a directory: no CSV either.
    fs::create_dir(d.join("b.png")).unwrap();
    let v = args(&sim("a.csv", "b.png"));
    let v: Vec<&str> = v.iter().map(String::as_str).collect();
    fails(&d, &v, &["b.png"]);
    // The PNG's folder does not exist: refused before the run, nothing written.
    let v = args(&sim("a.csv", "nowhere/b.png"));
    let v: Vec<&str> = v.iter().map(String::as_str).collect();
    fails(&d, &v, &["nowhere"]);
    // Both fine: both written.
    let v = args(&sim("a.csv", "c.png"));
    let v: Vec<&str> = v.iter().map(String::as_str).collect();
    ok(&d, &v);
    assert!(fs::read_to_string(d.join("a.csv"))
        .unwrap()
        .starts_with("t,"));
    assert!(fs::read(d.join("c.png")).unwrap().starts_with(b"\x89PNG"));
    // A failing PNG keeps the previous CSV byte for byte (checked by `fails`).
    let v = args(&sim("a.csv", "b.png"));
    let v: Vec<&str> = v.iter().map(String::as_str).collect();
    fails(&d, &v, &["b.png"]);
    let _ = fs::remove_dir_all(d);
}

#[test]
fn fig1_checks_its_arguments_before_any_work() {
    let d = scratch("fig1");
    for (flag, value, said) in [
        ("--step", "0", "step"),
        ("--step", "nan", "NaN"),
        ("--stop", "-1", "-1"),
    ] {
        let arg = format!("{flag}={value}");
        fails(&d, &["fig1", "--out", "out", &arg], &[said]);
        assert!(
            !d.join("out").exists(),
            "fig1 {flag} {value} created the output folder"
        );
    }
    // The last file of the set cannot be written: none of the others is left.
    fs::create_dir_all(d.join("out").join("fig1.png")).unwrap();
    fails(
        &d,
        &["fig1", "--out", "out", "--stop", "0.05"],
        &["fig1.png"],
    );
    let _ = fs::remove_dir_all(d);
}
