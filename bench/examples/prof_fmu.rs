//! Profiling target (perf record): `prof_fmu DIR` replays Fig. 1 through the controller FMU;
//! `prof_fmu DIR master [RUNS]` runs the built-in master (`tsfmu::cosim::master`) over
//! DIR/controller.fmu and DIR/plant.fmu, recording every row in memory as `tsfmu simulate`
//! does, and prints the time per run.
use std::path::Path;
use std::time::Instant;
use tsfmu::cosim::{master, SimOptions, Trajectory};
use tsfmu_bench::fmu_replay::{self, ControllerReplay};
use tsfmu_bench::replay::Fig1;

fn main() {
    let dir = std::env::args().nth(1).expect("folder with controller.fmu");
    let dir = Path::new(&dir);
    if std::env::args().nth(2).as_deref() == Some("master") {
        let runs: usize = std::env::args()
            .nth(3)
            .and_then(|s| s.parse().ok())
            .unwrap_or(200);
        return run_master(dir, runs);
    }
    let fig = Fig1::record();
    let mut f = ControllerReplay::open(&dir.join("controller.fmu"), &fig).unwrap();
    let mut acc = 0.0;
    for _ in 0..200 {
        f.start(1, 1e-4, 1e-3).unwrap();
        acc += f.replay(&fig, false, |_, _, _| {}).unwrap();
    }
    println!("{acc}");
}

fn run_master(dir: &Path, runs: usize) {
    let mut ctrl = fmu_replay::open(&dir.join("controller.fmu")).unwrap();
    let mut plant = fmu_replay::open(&dir.join("plant.fmu")).unwrap();
    let opts = SimOptions::default();
    let mut traj = Trajectory::default();
    let mut best = f64::INFINITY;
    let t0 = Instant::now();
    for _ in 0..runs {
        plant.reset().unwrap();
        ctrl.reset().unwrap();
        let t = Instant::now();
        master::run_into(&mut plant, &mut ctrl, &opts, &mut traj).unwrap();
        best = best.min(t.elapsed().as_secs_f64());
    }
    let mean = t0.elapsed().as_secs_f64() / runs as f64;
    let x = traj.signals.iter().find(|s| s.name == "x[1]").unwrap();
    println!(
        "built-in master, {runs} runs: mean {:.3} ms, min {:.3} ms; x1(10) = {:e}",
        mean * 1e3,
        best * 1e3,
        x.values.last().unwrap()
    );
}
