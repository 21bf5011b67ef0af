use std::time::Instant;
use tsfmu_bench::fmu::ControllerFmu;
use tsfmu_bench::replay::Fig1;
fn main() {
    let fig = Fig1::record();
    let p = std::env::args().nth(1).unwrap_or("target/bench/fmus/controller.fmu".into());
    let mut f = ControllerFmu::open(std::path::Path::new(&p), &fig).unwrap();
    let t = |f: &mut ControllerFmu, rec: bool, inj: i32| {
        f.start(inj, 1e-4, 1e-3).unwrap();
        let t0 = Instant::now();
        f.replay(&fig, rec, |_, _, _| {}).unwrap();
        t0.elapsed().as_secs_f64() / 1e4 * 1e9
    };
    println!("plain {:.0}", t(&mut f, false, 1));
    println!("plain {:.0}", t(&mut f, false, 1));
    println!("record {:.0}", t(&mut f, true, 1));
    println!("plain {:.0}", t(&mut f, false, 1));
    println!("plain explicit {:.0}", t(&mut f, false, 0));
    println!("plain {:.0}", t(&mut f, false, 1));
}
