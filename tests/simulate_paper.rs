//! End to end: the FMUs written by `tsfmu export` (the paper's example of Section IV with the
//! published gains (63)-(64), and examples/three_state.toml), co-simulated by `simulate()`.
//!
//! With Jacobi coupling the master does what ts-model's monolithic closed loop does (u_k and y_k
//! held over [t_k, t_k + h]), so the two must agree to round-off; Gauss-Seidel must still converge.

use tsfmu::cosim as simulate;

use simulate::{simulate, Coupling, SimOptions, Source, Trajectory};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// `tsfmu export [model] --out <dir>`: the FMUs exactly as users get them.
fn export(model: Option<&str>, name: &str) -> (PathBuf, PathBuf) {
    let dir = std::env::temp_dir().join(format!("tsfmu-simulate-{name}-{}", std::process::id()));
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_tsfmu"));
    cmd.arg("export").arg("--out").arg(&dir);
    if let Some(m) = model {
        cmd.arg(Path::new(env!("CARGO_MANIFEST_DIR")).join(m));
    }
    let out = cmd.output().expect("running tsfmu export");
    assert!(
        out.status.success(),
        "tsfmu export failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    (dir.join("controller.fmu"), dir.join("plant.fmu"))
}

/// (controller.fmu, plant.fmu) of the paper example with the published gains (63)-(64).
fn paper_fmus() -> &'static (PathBuf, PathBuf) {
    static FMUS: OnceLock<(PathBuf, PathBuf)> = OnceLock::new();
    FMUS.get_or_init(|| export(None, "paper"))
}

fn family(traj: &Trajectory, src: Source, base: &str) -> Vec<Vec<f64>> {
    let f = traj.family(src, base);
    f.iter().map(|(_, s)| s.values.clone()).collect()
}

/// Largest |co-simulation - monolithic| over x, x_hat, u of a Jacobi run of `fmus` (made for
/// `model`), after checking that both have the same communication points and sizes.
fn jacobi_vs(
    fmus: &(PathBuf, PathBuf),
    model: &ts_model::TsModel,
    opts: &SimOptions,
    gains: &ts_model::design_file::ControllerGains,
    mono_opts: &ts_model::runtime::closed_loop::MonolithicOptions,
) -> f64 {
    assert_eq!(opts.coupling, Coupling::Jacobi);
    let co = simulate(&fmus.0, &fmus.1, opts).unwrap();
    let mono = ts_model::runtime::closed_loop::simulate(model, gains, mono_opts).unwrap();
    assert_eq!(co.len(), mono.len());
    let (x, xh, u) = (
        family(&co, Source::Plant, "x"),
        family(&co, Source::Controller, "x_hat"),
        family(&co, Source::Controller, "u"),
    );
    let (nx, nu) = (model.nx(), model.nu());
    assert_eq!((x.len(), xh.len(), u.len()), (nx, nx, nu));
    let mut worst = 0.0f64;
    for k in 0..co.len() {
        assert_eq!(co.t[k], mono.t[k], "t at row {k}");
        for i in 0..nx {
            worst = worst.max((x[i][k] - mono.x_at(k)[i]).abs());
            worst = worst.max((xh[i][k] - mono.x_hat_at(k)[i]).abs());
        }
        for (j, uj) in u.iter().enumerate() {
            worst = worst.max((uj[k] - mono.u_at(k)[j]).abs());
        }
    }
    worst
}

fn jacobi_vs_monolithic(
    opts: &SimOptions,
    gains: &ts_model::design_file::ControllerGains,
    mono_opts: &ts_model::runtime::closed_loop::MonolithicOptions,
) -> f64 {
    jacobi_vs(
        paper_fmus(),
        &ts_model::TsModel::paper(),
        opts,
        gains,
        mono_opts,
    )
}

/// A Jacobi run on the grid (h, stop) with start values for the controller and the plant.
fn jacobi((h, stop): (f64, f64), controller: &[(&str, f64)], plant: &[(&str, f64)]) -> SimOptions {
    let named = |v: &[(&str, f64)]| v.iter().map(|(n, x)| (n.to_string(), *x)).collect();
    SimOptions {
        step: h,
        stop,
        coupling: Coupling::Jacobi,
        overrides_controller: named(controller),
        overrides_plant: named(plant),
        ..SimOptions::default()
    }
}

#[test]
fn jacobi_co_simulation_matches_the_monolithic_closed_loop() {
    let (h, stop) = (1e-3, 2.0);
    let opts = jacobi((h, stop), &[], &[]);
    let model = ts_model::TsModel::paper();
    let gains = ts_model::runtime::closed_loop::published_gains(&model).unwrap();
    let mono = ts_model::runtime::closed_loop::MonolithicOptions {
        h,
        t_end: stop,
        ..Default::default()
    };
    let worst = jacobi_vs_monolithic(&opts, &gains, &mono);
    eprintln!("largest |co-simulation - monolithic| over x, x_hat, u: {worst:e}");
    assert!(
        worst < 1e-12,
        "co-simulation and monolithic loop differ by {worst:e}"
    );
}

#[test]
fn start_values_of_every_type_reach_the_paper_fmus() {
    use ts_model::runtime::Injection;
    // A Real (alpha, x0[1], the plant's c) and an Integer (injection) start value.
    let (h, stop) = (2e-3, 1.0);
    let controller = [
        ("alpha", 20.0),
        ("injection", Injection::Explicit.code() as f64),
    ];
    let opts = jacobi((h, stop), &controller, &[("x0[1]", -0.5), ("c", -0.5)]);
    let model = ts_model::TsModel::paper();
    let mut gains = ts_model::runtime::closed_loop::published_gains(&model).unwrap();
    gains.alpha = 20.0;
    let mono = ts_model::runtime::closed_loop::MonolithicOptions {
        h,
        t_end: stop,
        x0: Some(vec![-0.5, 0.5]),
        injection: Injection::Explicit,
        parameters: vec![("c".into(), -0.5)],
        ..Default::default()
    };
    let worst = jacobi_vs_monolithic(&opts, &gains, &mono);
    assert!(worst < 1e-12, "differ by {worst:e}");
    // Not the default run: the overrides changed the trajectory.
    let default_mono = ts_model::runtime::closed_loop::MonolithicOptions {
        h,
        t_end: stop,
        ..Default::default()
    };
    let plain = ts_model::runtime::closed_loop::published_gains(&model).unwrap();
    assert!(jacobi_vs_monolithic(&opts, &plain, &default_mono) > 1e-3);

    let (c, p) = paper_fmus();
    let bad = SimOptions {
        overrides_controller: vec![("injection".into(), 1.5)],
        ..SimOptions::default()
    };
    let e = format!("{:#}", simulate(c, p, &bad).unwrap_err());
    assert!(
        e.contains("`injection` is an Integer") && e.contains("1.5"),
        "{e}"
    );
}

#[test]
fn gauss_seidel_run_of_fig1_starts_where_the_paper_says_and_converges() {
    let (c, p) = paper_fmus();
    let traj = simulate(c, p, &SimOptions::default()).unwrap();
    assert_eq!(traj.len(), 10_001);
    let x = family(&traj, Source::Plant, "x");
    let xh = family(&traj, Source::Controller, "x_hat");
    // Section IV: x(0) = [1, 0.5], x_hat(0) = 0, hence u(0) = -K_z x_hat(0) = 0.
    assert_eq!((x[0][0], x[1][0], xh[0][0], xh[1][0]), (1.0, 0.5, 0.0, 0.0));
    assert_eq!(traj.get(Source::Controller, "u[1]").unwrap()[0], 0.0);
    let last = traj.len() - 1;
    let (xn, en) = (
        x[0][last].hypot(x[1][last]),
        (x[0][last] - xh[0][last]).hypot(x[1][last] - xh[1][last]),
    );
    eprintln!("at t = 10: |x| = {xn:e}, |x - x_hat| = {en:e}");
    assert!(xn < 1e-2, "|x(10)| = {xn}");
    assert!(en < 1e-2, "|x(10) - x_hat(10)| = {en}");
    // x2 = y is measured: its estimate reaches it in the reaching phase (first 0.1 s).
    let k01 = 100;
    assert!(
        (x[1][k01] - xh[1][k01]).abs() < 0.05,
        "e_y(0.1) = {}",
        x[1][k01] - xh[1][k01]
    );

    // Set TSFMU_PLOT_DIR to look at the figure and the CSV of this run.
    if let Ok(d) = std::env::var("TSFMU_PLOT_DIR") {
        let d = PathBuf::from(d);
        let title = "Fig. 1: published gains (63)-(64), Gauss-Seidel, h = 1 ms";
        simulate::plot::write_png(&d.join("paper_gs.png"), title, &traj).unwrap();
        simulate::csv::write_csv(&d.join("paper_gs.csv"), &traj).unwrap();
    }
}

#[derive(clap::Parser)]
struct Cli {
    #[command(flatten)]
    args: tsfmu::commands::simulate::SimulateArgs,
}

#[test]
fn the_simulate_command_writes_csv_and_png() {
    use clap::Parser;
    let (c, p) = paper_fmus();
    let dir = c.parent().unwrap().join("cli");
    std::fs::create_dir_all(&dir).unwrap();
    let (csv, png) = (dir.join("run.csv"), dir.join("run.png"));
    let cli = Cli::try_parse_from([
        "simulate".as_ref(),
        c.as_os_str(),
        p.as_os_str(),
        "--stop".as_ref(),
        "0.5".as_ref(),
        "--coupling".as_ref(),
        "jacobi".as_ref(),
        "--set-controller".as_ref(),
        "alpha=18".as_ref(),
        "--set-plant".as_ref(),
        "x0[2]=0.25".as_ref(),
        "--csv".as_ref(),
        csv.as_os_str(),
        "--png".as_ref(),
        png.as_os_str(),
        "--quiet".as_ref(),
    ])
    .unwrap();
    assert_eq!(cli.args.coupling, Coupling::Jacobi);
    assert_eq!(cli.args.set_controller, [("alpha".to_string(), 18.0)]);
    tsfmu::commands::simulate::run(&cli.args).unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().count(), 502);
    assert_eq!(text.lines().nth(1).unwrap(), "0.0,1.0,0.25,0.0,0.0,0.0");
    assert_eq!(&std::fs::read(&png).unwrap()[1..4], b"PNG");
    // A malformed override is a parse error naming it.
    let e = Cli::try_parse_from(["simulate", "a.fmu", "b.fmu", "--set-plant", "x0[1]:1"])
        .err()
        .unwrap();
    assert!(e.to_string().contains("NAME=VALUE"), "{e}");
    // The FMUs may also be named with --controller/--plant (the form), not both ways.
    let flags =
        Cli::try_parse_from(["simulate", "--controller", "a.fmu", "--plant", "b.fmu"]).unwrap();
    assert_eq!(
        flags.args.controller_flag.as_deref(),
        Some(Path::new("a.fmu"))
    );
    assert_eq!(flags.args.plant_flag.as_deref(), Some(Path::new("b.fmu")));
    assert!(Cli::try_parse_from(["simulate", "a.fmu", "--controller", "c.fmu", "b.fmu"]).is_err());
    assert!(Cli::try_parse_from(["simulate", "--plant", "b.fmu"]).is_err());
}

#[test]
fn a_three_state_two_input_model_runs_and_matches_the_monolithic_loop() {
    let fmus = export(Some("examples/three_state.toml"), "three");
    // The gains `tsfmu export` designed, as shipped in the controller FMU.
    let mut archive = zip::ZipArchive::new(std::fs::File::open(&fmus.0).unwrap()).unwrap();
    let mut json = String::new();
    std::io::Read::read_to_string(
        &mut archive.by_name("resources/design.json").unwrap(),
        &mut json,
    )
    .unwrap();
    let design: ts_model::design_file::DesignFile = serde_json::from_str(&json).unwrap();
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/three_state.toml"),
    )
    .unwrap();
    let model = ts_model::file::parse_model(&text, "examples/three_state.toml").unwrap();
    assert_eq!((model.nx(), model.nu(), model.ny()), (3, 2, 2));

    let (h, stop) = (1e-3, 1.0);
    let opts = SimOptions {
        step: h,
        stop,
        coupling: Coupling::Jacobi,
        ..SimOptions::default()
    };
    let mono = ts_model::runtime::closed_loop::MonolithicOptions {
        h,
        t_end: stop,
        ..Default::default()
    };
    let worst = jacobi_vs(&fmus, &model, &opts, &design.gains, &mono);
    assert!(worst < 1e-12, "differ by {worst:e}");

    let traj = simulate(
        &fmus.0,
        &fmus.1,
        &SimOptions {
            stop,
            ..SimOptions::default()
        },
    )
    .unwrap();
    let csv = simulate::csv::to_csv(&traj).unwrap();
    assert_eq!(csv.lines().next().unwrap(), "t,x1,x2,x3,xh1,xh2,xh3,u1,u2");
    assert_eq!(csv.lines().count(), 1002);
}
