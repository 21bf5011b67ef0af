//! `tsfmu simulate` prints one `tsfmu: warning: ...` line for each warning of the exported FMUs
//! (issue 9, 4): the plant's x or the controller's x_hat leaving the model's region, h beyond
//! design.json's report.certificate.validity.h_max; none on the paper's Fig. 1 run.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn tsfmu(args: &[&std::ffi::OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tsfmu"))
        .args(args)
        .output()
        .expect("running tsfmu")
}

/// `tsfmu export [--design design] --out <dir>` of the paper example.
fn export(tag: &str, design: Option<&Path>) -> (PathBuf, PathBuf) {
    let dir = std::env::temp_dir().join(format!("tsfmu-warn-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut args: Vec<&std::ffi::OsStr> =
        vec!["export".as_ref(), "--out".as_ref(), dir.as_os_str()];
    if let Some(d) = design {
        // The hand-made design of the h_max test has no certificate.
        args.push("--design".as_ref());
        args.push(d.as_os_str());
        args.push("--allow-uncertified".as_ref());
    }
    let out = tsfmu(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    (dir.join("controller.fmu"), dir.join("plant.fmu"))
}

/// The warning lines of a `tsfmu simulate` run (which must succeed).
fn simulate(fmus: &(PathBuf, PathBuf), extra: &[&str]) -> Vec<String> {
    let mut args: Vec<&std::ffi::OsStr> = vec![
        "simulate".as_ref(),
        fmus.0.as_os_str(),
        fmus.1.as_os_str(),
        "--quiet".as_ref(),
    ];
    args.extend(extra.iter().map(std::ffi::OsStr::new));
    fmi2_testkit::warning_lines(&tsfmu(&args))
}

#[test]
fn fig1_run_prints_no_warning_and_leaving_the_region_prints_one_per_fmu() {
    let fmus = export("paper", None);
    // Fig. 1: h = 1 ms, 10 s, x0 = [1, 0.5]: inside the region throughout (max |x_i| = 1.0,
    // 0.54; max |x_hat_i| = 0.13, 0.52), and the published design has no h_max.
    assert_eq!(simulate(&fmus, &[]), Vec::<String>::new());
    // x2(0) = 2.5 is outside region.x = [-2, 2]: x_hat2, sliding onto y, follows and the
    // controller warns once; the plant does not warn (its region is the controller's).
    let w = simulate(&fmus, &["--stop", "3", "--set-plant", "x0[2]=2.5"]);
    assert_eq!(w.len(), 1, "{w:?}");
    let plant: Vec<_> = w.iter().filter(|l| l.contains("plant FMU")).collect();
    let ctrl: Vec<_> = w.iter().filter(|l| l.contains("controller FMU")).collect();
    assert_eq!((plant.len(), ctrl.len()), (0, 1), "{w:?}");
    assert!(
        ctrl[0].contains("x_hat[2] = ") && ctrl[0].contains("region"),
        "{w:?}"
    );
}

#[test]
fn a_step_beyond_h_max_prints_one_warning() {
    // The published design with a certificate giving h_max = 0.05 s.
    let model = ts_model::TsModel::paper();
    let mut design = controller_model::published_design(&model).unwrap();
    design.report = serde_json::json!({ "certificate": { "validity": { "h_max": 0.05 } } });
    let dir = std::env::temp_dir().join(format!("tsfmu-warn-design-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("design.json");
    std::fs::write(&path, controller_model::design_json(&design)).unwrap();
    let fmus = export("h-max", Some(&path));
    assert_eq!(
        simulate(&fmus, &["--step", "0.05", "--stop", "2"]),
        Vec::<String>::new()
    );
    let w = simulate(&fmus, &["--step", "0.06", "--stop", "2"]);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].contains("controller FMU")
            && w[0].contains("h = 0.06")
            && w[0].contains("h_max = 0.05"),
        "{w:?}"
    );
}
