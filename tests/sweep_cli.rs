//! `tsfmu sweep`: a bad spec is refused before any run (exit 2, one line naming the field); a small
//! sweep gives the same table at 1 and 2 threads and after an interruption; a run the plant
//! discards is a row with its status and reason.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn tsfmu() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tsfmu"))
}

/// A fresh folder for one test.
fn scratch(name: &str) -> PathBuf {
    fmi2_testkit::temp_dir(&format!("sweep-{name}"))
}

/// The files under `dir` (none if it does not exist).
fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let Ok(rd) = fs::read_dir(dir) else {
        return out;
    };
    for e in rd {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}

fn sweep(spec: &Path, out: &Path, extra: &[&str]) -> Output {
    tsfmu()
        .arg("sweep")
        .arg(spec)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .args(extra)
        .output()
        .unwrap()
}

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "tsfmu sweep failed: {}\n{}",
        String::from_utf8_lossy(&o.stderr),
        String::from_utf8_lossy(&o.stdout)
    );
}

/// A 1.5 s sweep of 8 runs with the published gains; `extra` is appended to the spec.
fn small_spec(dir: &Path, extra: &str) -> PathBuf {
    let text = format!(
        "[export]\ngains = [\"published\"]\n[run]\nstep = 1e-3\nstop = 1.5\n\
         [[vary]]\nfmu = \"plant\"\nname = \"x0[1]\"\nvalues = [0.5, 1.5]\n\
         [[vary]]\nfmu = \"controller\"\nname = \"alpha\"\nvalues = [8.0, 16.0]\n\
         [[vary]]\nfmu = \"plant\"\nname = \"c\"\ndistribution = \"uniform\"\nlow = 0.0\nhigh = 1.0\n\
         [sampling]\nmethod = \"grid\"\nseed = 5\n{extra}"
    );
    let p = dir.join("spec.toml");
    fs::write(&p, text).unwrap();
    p
}

/// [`small_spec`] with the plant's x0[2] varied over `values` too.
fn spec_with_x0_2(dir: &Path, values: &str) -> PathBuf {
    let vary = format!("[[vary]]\nfmu = \"plant\"\nname = \"x0[2]\"\nvalues = [{values}]\n");
    small_spec(dir, &vary)
}

/// The file `name` that a successful sweep of `spec` into `out` with `extra` wrote.
fn written(spec: &Path, out: &Path, extra: &[&str], name: &str) -> String {
    ok(&sweep(spec, out, extra));
    fs::read_to_string(out.join(name)).unwrap()
}

/// The results.csv of a successful sweep of `spec` into `out` on `threads` threads.
fn table(spec: &Path, out: &Path, threads: &str) -> String {
    written(spec, out, &["--threads", threads], "results.csv")
}

#[test]
fn same_table_at_one_and_two_threads_and_after_resume() {
    let d = scratch("threads");
    let spec = spec_with_x0_2(&d, "-1.0, 0.5");
    let (a, b, c) = (d.join("a"), d.join("b"), d.join("c"));
    let ta = table(&spec, &a, "1");
    assert_eq!(ta, table(&spec, &b, "2"));
    let lines: Vec<&str> = ta.lines().collect();
    assert_eq!(lines.len(), 9, "{ta}");
    assert!(lines[0]
        .starts_with("scenario,plant.x0[1],controller.alpha,plant.c,plant.x0[2],status,converged"));
    assert!(lines[1..].iter().all(|l| l.contains(",ok,")), "{ta}");
    // The draws of c differ between scenarios.
    let c_of = |l: &str| l.split(',').nth(3).unwrap().to_string();
    assert_ne!(c_of(lines[1]), c_of(lines[2]));
    for f in ["summary.json", "success_map.png", "histograms.png"] {
        assert!(a.join(f).is_file(), "{f}");
    }

    // Interrupted after 5 runs (and a torn last line), then resumed: the same table.
    let o = sweep(&spec, &c, &["--threads", "2", "--limit", "5"]);
    ok(&o);
    assert!(!c.join("results.csv").exists());
    let partial = c.join("results.partial.csv");
    let mut text = fs::read_to_string(&partial).unwrap();
    assert_eq!(text.lines().count(), 6);
    text.push_str("7,1.5,16.0,0.1");
    fs::write(&partial, text).unwrap();
    let o = sweep(&spec, &c, &["--threads", "1"]);
    ok(&o);
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(said.contains("3 run now"), "{said}");
    assert_eq!(ta, fs::read_to_string(c.join("results.csv")).unwrap());
    assert!(!partial.exists());
    // A finished sweep run again runs nothing and keeps the table.
    let o = sweep(&spec, &c, &[]);
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stdout).contains("0 run now"));
    assert_eq!(ta, fs::read_to_string(c.join("results.csv")).unwrap());
    let _ = fs::remove_dir_all(&d);
}

#[test]
fn a_discarded_run_is_a_row_with_its_reason() {
    let d = scratch("discard");
    // x0[2] = 1e308: the plant's first RK4 step leaves the finite range (fmi2Discard).
    let spec = spec_with_x0_2(&d, "0.5, 1e308");
    let t = table(&spec, &d.join("out"), "2");
    // Failed runs drop their instances: another thread count reuses them differently, and the
    // rows (messages included) stay the same.
    assert_eq!(t, table(&spec, &d.join("one"), "1"));
    let rows: Vec<&str> = t.lines().skip(1).collect();
    assert_eq!(rows.len(), 8);
    for r in &rows {
        let big = r.contains(",1e308,");
        if big {
            assert!(
                r.contains(",discarded,") || r.contains(",error,"),
                "a run from x0[2] = 1e308 must fail: {r}"
            );
            assert!(
                r.contains("fmi2"),
                "the row names the call that failed: {r}"
            );
        } else {
            assert!(r.contains(",ok,"), "{r}");
        }
    }
    let summary = fs::read_to_string(d.join("out/summary.json")).unwrap();
    assert!(summary.contains("\"ok\": 4"), "{summary}");
    let _ = fs::remove_dir_all(&d);
}

/// Each bad spec: exit 2, one stderr line naming the field, no table.
#[test]
fn bad_specs_are_refused_before_any_run() {
    let d = scratch("bad");
    let base = "[export]\ngains = [\"published\"]\n[run]\nstop = 0.1\n";
    let cases: &[(&str, &str, &str)] = &[
        (
            "unknown variable",
            "[[vary]]\nfmu = \"plant\"\nname = \"x0[3]\"\nvalues = [1.0]\n",
            "vary[1] (plant.x0[3])",
        ),
        (
            "not settable",
            "[[vary]]\nfmu = \"controller\"\nname = \"u[1]\"\nvalues = [1.0]\n",
            "cannot set start value of `u[1]`",
        ),
        (
            "empty range",
            "[[vary]]\nfmu = \"plant\"\nname = \"c\"\nrange = [1.0, 0.0]\npoints = 3\n",
            "vary[1].range: is empty",
        ),
        (
            "normal with negative std",
            "[[vary]]\nfmu = \"plant\"\nname = \"c\"\ndistribution = \"normal\"\nmean = 0.5\nstd = -1.0\n",
            "vary[1].std: must be positive",
        ),
        (
            "log-uniform through zero",
            "[[vary]]\nfmu = \"plant\"\nname = \"c\"\ndistribution = \"log-uniform\"\nlow = 0.0\nhigh = 1.0\n",
            "vary[1].low: must be positive",
        ),
        (
            "unknown distribution",
            "[[vary]]\nfmu = \"plant\"\nname = \"c\"\ndistribution = \"cauchy\"\nlow = 0.0\nhigh = 1.0\n",
            "vary[1].distribution: unknown distribution `cauchy`",
        ),
        (
            "unknown FMU",
            "[[vary]]\nfmu = \"observer\"\nname = \"c\"\nvalues = [1.0]\n",
            "vary[1].fmu: unknown FMU `observer`",
        ),
        (
            "integer not whole",
            "[[vary]]\nfmu = \"controller\"\nname = \"injection\"\nvalues = [1.5]\n",
            "vary[1] (controller.injection)",
        ),
        (
            "fixed value unknown",
            "[set.plant]\nfoo = 1.0\n",
            "set.plant.foo",
        ),
        (
            "unknown field",
            "[sampling]\nmethod = \"grid\"\nseeds = 3\n",
            "unknown field `seeds`",
        ),
        (
            "random without samples",
            "[sampling]\nmethod = \"random\"\n",
            "sampling.samples: missing",
        ),
    ];
    for (what, extra, field) in cases {
        let spec = d.join("bad.toml");
        fs::write(&spec, format!("{base}{extra}")).unwrap();
        let out = d.join("out");
        let o = sweep(&spec, &out, &[]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{what}: {err}");
        assert_eq!(err.lines().count(), 1, "{what}: one line, got {err}");
        assert!(err.contains(field), "{what}: `{field}` not in {err}");
        assert!(err.contains("bad.toml"), "{what}: the file is named: {err}");
        let left: Vec<_> = walk(&out);
        assert!(
            left.is_empty(),
            "{what}: a refused spec leaves no file: {left:?}"
        );
    }
    let _ = fs::remove_dir_all(&d);
}

#[test]
fn plan_only_writes_the_plan_and_runs_nothing() {
    let d = scratch("plan");
    let spec = small_spec(&d, "");
    let out = d.join("out");
    let plan = written(&spec, &out, &["--plan-only"], "plan.json");
    let plan: serde_json::Value = serde_json::from_str(&plan).unwrap();
    assert_eq!(plan["scenarios"].as_array().unwrap().len(), 4);
    assert_eq!(plan["header"][0], "scenario");
    assert!(Path::new(plan["plant"].as_str().unwrap()).is_file());
    assert!(!out.join("results.csv").exists());
    let _ = fs::remove_dir_all(&d);
}
