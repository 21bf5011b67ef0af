//! The paper's example (Section IV, Fig. 1) end to end: the real controller and plant FMU binaries
//! (built and embedded by build.rs), packaged here with the published gains (63)-(64) the way
//! `tsfmu export` ships the default model, co-simulated by `simulate()`.
//!
//! With Jacobi coupling the master does what ts-model's monolithic closed loop does (u_k and y_k
//! held over [t_k, t_k + h]), so the two must agree to round-off; Gauss-Seidel must still converge.

#[allow(dead_code)]
#[path = "../src/atomic.rs"]
mod atomic;
#[allow(dead_code, unused_imports)]
#[path = "../src/simulate/mod.rs"]
mod simulate;

use simulate::{simulate, Coupling, SimOptions, Source, Trajectory};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn zip(path: &Path, entries: &[(&str, &[u8])]) {
    let mut z = zip::ZipWriter::new(std::fs::File::create(path).unwrap());
    for (name, bytes) in entries {
        z.start_file(*name, zip::write::SimpleFileOptions::default())
            .unwrap();
        z.write_all(bytes).unwrap();
    }
    z.finish().unwrap();
}

/// (controller.fmu, plant.fmu) of the paper example with the published gains.
fn paper_fmus() -> &'static (PathBuf, PathBuf) {
    static FMUS: OnceLock<(PathBuf, PathBuf)> = OnceLock::new();
    FMUS.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("tsfmu-simulate-paper-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let binary = |p: &str| {
            let b = std::fs::read(p).unwrap();
            assert!(
                b.len() > 1000,
                "{p} is not a real FMU binary (was TSFMU_FMU_DIR set to stubs?)"
            );
            b
        };

        let cd = controller_model::ControllerData::paper_default();
        let d = cd.description().unwrap();
        let xml = model_description::render(&d.info, &d.variables).unwrap();
        let so = format!("binaries/linux64/{}.so", controller_model::MODEL_IDENTIFIER);
        let c = dir.join("controller.fmu");
        zip(
            &c,
            &[
                ("modelDescription.xml", xml.as_bytes()),
                (&so, &binary(env!("TSFMU_CONTROLLER_SO"))),
                ("resources/model.toml", cd.model_toml.as_bytes()),
                ("resources/design.json", &cd.design_json),
            ],
        );

        let pd = plant_model::PlantData::paper_default();
        let d = pd.description().unwrap();
        let xml = model_description::render(&d.info, &d.variables).unwrap();
        let so = format!("binaries/linux64/{}.so", plant_model::MODEL_IDENTIFIER);
        let p = dir.join("plant.fmu");
        zip(
            &p,
            &[
                ("modelDescription.xml", xml.as_bytes()),
                (&so, &binary(env!("TSFMU_PLANT_SO"))),
                ("resources/model.toml", pd.model_toml.as_bytes()),
            ],
        );
        (c, p)
    })
}

fn family(traj: &Trajectory, src: Source, base: &str) -> Vec<Vec<f64>> {
    let f = traj.family(src, base);
    f.iter().map(|(_, s)| s.values.clone()).collect()
}

/// Largest |co-simulation - monolithic| over x, x_hat, u of a Jacobi run, after checking that
/// both have the same communication points.
fn jacobi_vs_monolithic(
    opts: &SimOptions,
    gains: &ts_model::design_file::ControllerGains,
    mono_opts: &ts_model::runtime::closed_loop::SimOptions,
) -> f64 {
    let (c, p) = paper_fmus();
    let co = simulate(c, p, opts).unwrap();
    let model = ts_model::TsModel::paper();
    let mono = ts_model::runtime::closed_loop::simulate(&model, gains, mono_opts).unwrap();
    assert_eq!(co.len(), mono.len());
    let (x, xh, u) = (
        family(&co, Source::Plant, "x"),
        family(&co, Source::Controller, "x_hat"),
        family(&co, Source::Controller, "u"),
    );
    assert_eq!((x.len(), xh.len(), u.len()), (2, 2, 1));
    let mut worst = 0.0f64;
    for k in 0..co.len() {
        assert_eq!(co.t[k], mono.t[k], "t at row {k}");
        for i in 0..2 {
            worst = worst.max((x[i][k] - mono.x_at(k)[i]).abs());
            worst = worst.max((xh[i][k] - mono.x_hat_at(k)[i]).abs());
        }
        worst = worst.max((u[0][k] - mono.u_at(k)[0]).abs());
    }
    worst
}

#[test]
fn jacobi_co_simulation_matches_the_monolithic_closed_loop() {
    let (h, stop) = (1e-3, 2.0);
    let opts = SimOptions {
        step: h,
        stop,
        coupling: Coupling::Jacobi,
        ..SimOptions::default()
    };
    let model = ts_model::TsModel::paper();
    let gains = ts_model::runtime::closed_loop::published_gains(&model).unwrap();
    let mono = ts_model::runtime::closed_loop::SimOptions {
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
    let opts = SimOptions {
        step: h,
        stop,
        coupling: Coupling::Jacobi,
        overrides_controller: vec![
            ("alpha".into(), 20.0),
            ("injection".into(), Injection::Explicit.code() as f64),
        ],
        overrides_plant: vec![("x0[1]".into(), -0.5), ("c".into(), -0.5)],
        ..SimOptions::default()
    };
    let model = ts_model::TsModel::paper();
    let mut gains = ts_model::runtime::closed_loop::published_gains(&model).unwrap();
    gains.alpha = 20.0;
    let mono = ts_model::runtime::closed_loop::SimOptions {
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
    let default_mono = ts_model::runtime::closed_loop::SimOptions {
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
    args: simulate::SimulateArgs,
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
    simulate::run_cli(&cli.args).unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().count(), 502);
    assert_eq!(text.lines().nth(1).unwrap(), "0.0,1.0,0.25,0.0,0.0,0.0");
    assert_eq!(&std::fs::read(&png).unwrap()[1..4], b"PNG");
    // A malformed override is a parse error naming it.
    let e = Cli::try_parse_from(["simulate", "a.fmu", "b.fmu", "--set-plant", "x0[1]:1"])
        .err()
        .unwrap();
    assert!(e.to_string().contains("NAME=VALUE"), "{e}");
}
