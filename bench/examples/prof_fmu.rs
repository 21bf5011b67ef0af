//! Profiling target: replays Fig. 1 through the controller FMU (perf record).
use tsfmu_bench::fmu_replay::ControllerFmu;
use tsfmu_bench::replay::Fig1;

fn main() {
    let dir = std::env::args().nth(1).expect("folder with controller.fmu");
    let fig = Fig1::record();
    let mut f =
        ControllerFmu::open(&std::path::Path::new(&dir).join("controller.fmu"), &fig).unwrap();
    let mut acc = 0.0;
    for _ in 0..200 {
        f.start(1, 1e-4, 1e-3).unwrap();
        acc += f.replay(&fig, false, |_, _, _| {}).unwrap();
    }
    println!("{acc}");
}
