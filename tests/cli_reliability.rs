//! Issue 12, the CLI items: long runs stream in bounded memory (defect 5), FMUs that do not
//! connect are refused by name, Ctrl-C / SIGTERM leave nothing behind, an .fmu is unpacked
//! with size caps, and `export --design` refuses gains its certificate does not prove.

use std::fs;
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// A fresh folder for one test.
fn scratch(name: &str) -> PathBuf {
    fmi2_testkit::temp_dir(&format!("cli-rel-{name}"))
}

fn tsfmu(dir: &Path, args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_tsfmu"));
    c.current_dir(dir).args(args).stdin(Stdio::null());
    c
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// The paper example's controller.fmu and plant.fmu, exported once.
fn fmus() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = scratch("fmus");
        let o = tsfmu(&d, &["export", "--out", "."]).output().unwrap();
        assert!(o.status.success(), "{}", text(&o.stderr));
        d
    })
}

/// The exported paper FMUs: (controller.fmu, plant.fmu).
fn paper_fmus() -> (PathBuf, PathBuf) {
    let f = fmus();
    (f.join("controller.fmu"), f.join("plant.fmu"))
}

/// `tsfmu simulate A B` in `dir`.
fn simulate(dir: &Path, a: &Path, b: &Path) -> Command {
    let mut c = tsfmu(dir, &["simulate"]);
    c.arg(a).arg(b);
    c
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// One `tsfmu: error:` line containing every `want`.
fn one_error_line(o: &Output, want: &[&str]) -> String {
    let err = text(&o.stderr);
    assert!(!o.status.success(), "succeeded:\n{err}");
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "{err}");
    assert!(lines[0].starts_with("tsfmu: error: "), "{err}");
    for w in want {
        assert!(lines[0].contains(w), "`{w}` not in: {err}");
    }
    err
}

#[test]
fn a_short_run_streams_the_same_csv_as_the_in_memory_path() {
    let d = scratch("csv-same");
    let (c, p) = paper_fmus();
    let o = simulate(&d, &c, &p)
        .args(["--stop", "0.7", "--set-controller", "alpha=18"])
        .args(["--csv", "run.csv", "--png", "run.png", "--quiet"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    let opts = tsfmu::cosim::SimOptions {
        stop: 0.7,
        overrides_controller: vec![("alpha".into(), 18.0)],
        ..Default::default()
    };
    let traj = tsfmu::cosim::simulate(&c, &p, &opts).unwrap();
    let streamed = fs::read_to_string(d.join("run.csv")).unwrap();
    assert_eq!(streamed, tsfmu::cosim::csv::to_csv(&traj).unwrap());
    assert_eq!(streamed.lines().count(), 702);
    // A short run keeps every row for the figure: the same PNG as the in-memory path.
    let png = tsfmu::cosim::plot::render_png(
        "Closed loop: plant states x and observer estimates x_hat",
        &[tsfmu::cosim::plot::Run {
            label: "",
            traj: &traj,
        }],
    )
    .unwrap();
    assert!(fs::read(d.join("run.png")).unwrap() == png);
    let _ = fs::remove_dir_all(d);
}

/// Peak resident memory of a finished child in kB, from /usr/bin/time -f %M on its last line.
fn peak_rss_kb(stderr: &str) -> u64 {
    stderr
        .lines()
        .last()
        .and_then(|l| l.trim().parse().ok())
        .unwrap_or_else(|| panic!("no peak RSS in:\n{stderr}"))
}

#[test]
fn ten_million_steps_run_in_bounded_memory() {
    if !Path::new("/usr/bin/time").is_file() {
        panic!("/usr/bin/time (Debian package time) is needed to measure the peak RSS");
    }
    let d = scratch("long");
    let f = fmus();
    let t0 = Instant::now();
    // h = dt = 1e-4: one observer and one RK4 sub-step per communication step.
    let o = Command::new("/usr/bin/time")
        .current_dir(&d)
        .args(["-f", "%M", env!("CARGO_BIN_EXE_tsfmu"), "simulate"])
        .arg(f.join("controller.fmu"))
        .arg(f.join("plant.fmu"))
        .args(["--step", "1e-4", "--stop", "1000", "--csv", "long.csv"])
        .args(["--png", "long.png", "--quiet"])
        .output()
        .unwrap();
    let err = text(&o.stderr);
    assert!(o.status.success(), "{err}");
    let rss_mb = peak_rss_kb(&err) as f64 / 1024.0;
    eprintln!(
        "1e7 steps: peak RSS {rss_mb:.1} MB, {:.1} s",
        t0.elapsed().as_secs_f64()
    );
    assert!(err.contains("10000000 communication steps"), "{err}");
    // In memory the rows alone take 1e7 x 8 x 8 B = 640 MB.
    assert!(rss_mb < 100.0, "peak RSS {rss_mb:.1} MB for 1e7 steps");
    let csv = fs::File::open(d.join("long.csv")).unwrap();
    let (mut lines, mut last) = (0usize, String::new());
    for l in std::io::BufReader::new(csv).lines() {
        last = l.unwrap();
        lines += 1;
    }
    assert_eq!(lines, 10_000_002);
    assert!(last.starts_with("1000.0,"), "{last}");
    assert_eq!(&fs::read(d.join("long.png")).unwrap()[1..4], b"PNG");
    let _ = fs::remove_dir_all(d);
}

#[test]
fn what_cannot_be_represented_is_refused_in_one_line() {
    let d = scratch("grid");
    let (c, p) = paper_fmus();
    let run = |step: &str, stop: &str| {
        simulate(&d, &c, &p)
            .args(["--step", step, "--stop", stop, "--quiet"])
            .output()
            .unwrap()
    };
    one_error_line(&run("1e-300", "1e10"), &["more than 2^53"]);
    one_error_line(
        &run("0.2", "1e15"),
        &["resolution of f64", "t = 1000000000000000"],
    );
    assert_eq!(names(&d), Vec::<String>::new());
    let _ = fs::remove_dir_all(d);
}

#[test]
fn swapped_fmus_are_refused_with_the_names_that_do_not_connect() {
    let d = scratch("swapped");
    let (c, p) = paper_fmus();
    let o = simulate(&d, &p, &c)
        .args(["--csv", "s.csv", "--quiet"])
        .output()
        .unwrap();
    one_error_line(&o, &["swapped", "u[1]", "y[1]"]);
    assert_eq!(names(&d), Vec::<String>::new());
    let _ = fs::remove_dir_all(d);
}

/// Starts a long `simulate` with its own TMPDIR, waits until it has unpacked both FMUs and
/// opened its CSV, sends `signal`, and checks that nothing is left behind.
/// Runs `cmd` with TMPDIR = `tmp`, waits (at most 60 s) until `ready`, then `settle`, sends
/// `kill -SIGNAL` and returns what the run printed.
fn interrupt(
    cmd: &mut Command,
    tmp: &Path,
    ready: impl Fn() -> bool,
    settle: Duration,
    signal: &str,
) -> Output {
    let child = cmd
        .env("TMPDIR", tmp)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while !ready() {
        assert!(t0.elapsed() < Duration::from_secs(60), "{:?}", names(tmp));
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(settle);
    let st = Command::new("kill")
        .args([format!("-{signal}"), child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
    child.wait_with_output().unwrap()
}

fn interrupted_cleanly(signal: &str) {
    let d = scratch(&format!("signal-{signal}"));
    let tmp = d.join("tmp");
    fs::create_dir_all(&tmp).unwrap();
    let (c, p) = paper_fmus();
    let mut run = simulate(&d, &c, &p);
    run.args(["--stop", "1e5", "--csv", "run.csv", "--quiet"]);
    let ready = || names(&tmp).len() == 2 && names(&d).len() == 2;
    let o = interrupt(&mut run, &tmp, ready, Duration::from_millis(200), signal);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    assert_eq!(names(&tmp), Vec::<String>::new(), "unpacked FMUs left");
    assert_eq!(names(&d), ["tmp"], "temporary files left");
    let _ = fs::remove_dir_all(d);
}

#[test]
fn sigterm_during_simulate_removes_the_unpacked_fmus_and_temporary_files() {
    interrupted_cleanly("TERM");
}

#[test]
fn ctrl_c_during_simulate_removes_the_unpacked_fmus_and_temporary_files() {
    interrupted_cleanly("INT");
}

/// A copy of the plant FMU with extra entries of zeros (deflated: a few MB on disk).
fn with_zeros(to: &Path, entries: &[(&str, u64)]) {
    let src = fs::read(fmus().join("plant.fmu")).unwrap();
    let mut zin = zip::ZipArchive::new(std::io::Cursor::new(src)).unwrap();
    let mut z = zip::ZipWriter::new(fs::File::create(to).unwrap());
    for i in 0..zin.len() {
        z.raw_copy_file(zin.by_index(i).unwrap()).unwrap();
    }
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .large_file(true);
    let block = vec![0u8; 1 << 20];
    for (name, size) in entries {
        z.start_file(*name, opts).unwrap();
        for _ in 0..size >> 20 {
            z.write_all(&block).unwrap();
        }
    }
    z.finish().unwrap();
}

#[test]
fn an_fmu_that_inflates_past_the_caps_is_refused_before_it_fills_the_disk() {
    let d = scratch("bomb");
    let tmp = d.join("tmp");
    fs::create_dir_all(&tmp).unwrap();
    let c = fmus().join("controller.fmu");
    let cases = [
        (
            "entry.fmu",
            vec![("resources/big.bin", 600u64 << 20)],
            vec!["resources/big.bin", "declares 629145600 bytes"],
        ),
        (
            "total.fmu",
            vec![
                ("resources/a.bin", 400u64 << 20),
                ("resources/b.bin", 400 << 20),
                ("resources/c.bin", 400 << 20),
            ],
            vec!["more than 1073741824 bytes in all", "resources/c.bin"],
        ),
    ];
    for (file, entries, want) in cases {
        let bomb = d.join(file);
        with_zeros(&bomb, &entries);
        assert!(fs::metadata(&bomb).unwrap().len() < 8 << 20);
        let o = tsfmu(
            &d,
            &["simulate", c.to_str().unwrap(), bomb.to_str().unwrap()],
        )
        .arg("--quiet")
        .env("TMPDIR", &tmp)
        .output()
        .unwrap();
        let mut want = want.clone();
        want.push(file);
        one_error_line(&o, &want);
        assert_eq!(names(&tmp), Vec::<String>::new());
        fs::remove_file(bomb).unwrap();
    }
    let _ = fs::remove_dir_all(d);
}

#[test]
fn export_refuses_gains_its_certificate_does_not_prove() {
    let d = scratch("uncertified");
    let o = tsfmu(&d, &["design", "--out", "design.json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    let good = fs::read_to_string(d.join("design.json")).unwrap();
    // The certified file exports without a warning.
    let o = tsfmu(&d, &["export", "--design", "design.json", "--out", "ok"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(!text(&o.stderr).contains("warning"), "{}", text(&o.stderr));
    let mut v: serde_json::Value = serde_json::from_str(&good).unwrap();
    v["gains"]["k"][0][0][1] = serde_json::json!(1e308);
    fs::write(d.join("edited.json"), serde_json::to_string(&v).unwrap()).unwrap();
    let before = names(&d);
    let o = tsfmu(&d, &["export", "--design", "edited.json", "--out", "bad"])
        .output()
        .unwrap();
    one_error_line(
        &o,
        &["edited.json", "K1[1,2] = 1e308", "--allow-uncertified"],
    );
    assert_eq!(names(&d), before);
    // Explicitly: exported, with one warning line.
    let o = tsfmu(
        &d,
        &[
            "export",
            "--design",
            "edited.json",
            "--out",
            "bad",
            "--allow-uncertified",
        ],
    )
    .output()
    .unwrap();
    let err = text(&o.stderr);
    let w = fmi2_testkit::warning_lines(&o);
    assert_eq!(w.len(), 1, "{err}");
    assert!(
        w[0].contains("uncertified") && w[0].contains("K1[1,2]"),
        "{err}"
    );
    assert!(d.join("bad/controller.fmu").is_file());
    // G1 edited: the certificate's A_s no longer follows from it.
    let mut v: serde_json::Value = serde_json::from_str(&good).unwrap();
    v["gains"]["g1"][1][0] = serde_json::json!(11.5);
    fs::write(d.join("g1.json"), serde_json::to_string(&v).unwrap()).unwrap();
    let o = tsfmu(&d, &["export", "--design", "g1.json", "--out", "bad2"])
        .output()
        .unwrap();
    one_error_line(&o, &["g1.json", "G1 is not the certified one"]);
    let _ = fs::remove_dir_all(d);
}

#[test]
fn sigterm_during_fig1_leaves_no_file() {
    let d = scratch("signal-fig1");
    let tmp = d.join("tmp");
    fs::create_dir_all(&tmp).unwrap();
    let mut run = tsfmu(&d, &["fig1", "--out", "out", "--stop", "2000"]);
    // Wait for the four staged files (design, plant, two controllers) and the unpacked FMUs.
    let out = d.join("out");
    let ready = || out.is_dir() && names(&out).len() == 4 && names(&tmp).len() == 2;
    let o = interrupt(&mut run, &tmp, ready, Duration::ZERO, "TERM");
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert_eq!(names(&d.join("out")), Vec::<String>::new(), "{err}");
    assert_eq!(names(&tmp), Vec::<String>::new(), "{err}");
    let _ = fs::remove_dir_all(d);
}
