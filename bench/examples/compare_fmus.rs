//! Before/after in one process (ratios that mean something on a loaded machine):
//! `compare_fmus DIR_A DIR_B [ROUNDS]` loads controller.fmu and plant.fmu of both folders and
//! alternates, round by round, (1) the built-in master's Fig. 1 run (`tsfmu::cosim::master`,
//! every row recorded in memory) and (2) 10^5 fmi2GetReal(y) and fmi2SetReal(u) calls on each
//! plant, the FMI path alone; and (3) the runtime loop without FMI (`ts_model` closed loop, the
//! same Fig. 1 run), so that (1) - (3) is what the FMI path and the master add. Prints the
//! minimum and median of each per folder, and B / A.
//! Times are the thread's CPU time (a loaded machine's waiting for a core is not in them).
use std::path::Path;
use tsfmu::cosim::slave::FmuSlave;
use tsfmu::cosim::{master, SimOptions, Slave, Trajectory};
use tsfmu_bench::fmu_replay;

/// The plant as a slave that does not tell the master its outputs depend on no input, so the
/// master reads them again after setting u (7 calls per step instead of 6).
struct Reread<'a>(&'a mut FmuSlave);

impl Slave for Reread<'_> {
    fn label(&self) -> &str {
        self.0.label()
    }
    fn variables(&self) -> &tsfmu::cosim::master::Variables {
        self.0.variables()
    }
    fn init(&mut self, start: f64, stop: f64) -> anyhow::Result<()> {
        self.0.init(start, stop)
    }
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> anyhow::Result<()> {
        self.0.set_real(vrs, values)
    }
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> anyhow::Result<()> {
        self.0.get_real(vrs, values)
    }
    fn do_step(&mut self, t: f64, h: f64) -> anyhow::Result<()> {
        self.0.do_step(t, h)
    }
    fn terminate(&mut self) -> anyhow::Result<()> {
        self.0.terminate()
    }
}

struct Side {
    ctrl: FmuSlave,
    plant: FmuSlave,
    run_s: Vec<f64>,
    reread_s: Vec<f64>,
    call_s: Vec<f64>,
}

const CALLS: usize = 100_000;

#[repr(C)]
struct Timespec {
    sec: i64,
    nsec: i64,
}

extern "C" {
    fn clock_gettime(clock: i32, t: *mut Timespec) -> i32;
}

/// CPU time of this thread in seconds (Linux: CLOCK_THREAD_CPUTIME_ID = 3).
fn cpu_now() -> f64 {
    let mut t = Timespec { sec: 0, nsec: 0 };
    // SAFETY: a valid out-pointer; clock 3 exists on Linux.
    assert_eq!(unsafe { clock_gettime(3, &mut t) }, 0);
    t.sec as f64 + t.nsec as f64 * 1e-9
}

fn open(dir: &Path) -> Side {
    let ctrl = fmu_replay::open(&dir.join("controller.fmu")).unwrap();
    let plant = fmu_replay::open(&dir.join("plant.fmu")).unwrap();
    Side {
        ctrl,
        plant,
        run_s: Vec::new(),
        reread_s: Vec::new(),
        call_s: Vec::new(),
    }
}

fn round(s: &mut Side, traj: &mut Trajectory) -> f64 {
    s.plant.reset().unwrap();
    s.ctrl.reset().unwrap();
    let t = cpu_now();
    master::run_into(&mut s.plant, &mut s.ctrl, &SimOptions::default(), traj).unwrap();
    s.run_s.push(cpu_now() - t);
    s.plant.reset().unwrap();
    s.ctrl.reset().unwrap();
    let t = cpu_now();
    let opts = SimOptions::default();
    master::run_into(&mut Reread(&mut s.plant), &mut s.ctrl, &opts, traj).unwrap();
    s.reread_s.push(cpu_now() - t);
    let (y, u) = (
        s.plant.value_reference("y[1]").unwrap(),
        s.plant.value_reference("u[1]").unwrap(),
    );
    s.plant.reset().unwrap();
    fmu_replay::init(&mut s.plant, 10.0).unwrap();
    let mut v = [0.0];
    let t = cpu_now();
    for k in 0..CALLS {
        s.plant.get_real(&[y], &mut v).unwrap();
        s.plant.set_real(&[u], &[k as f64 * 1e-9]).unwrap();
    }
    s.call_s.push(cpu_now() - t);
    traj.signals
        .iter()
        .find(|s| s.name == "x[1]")
        .unwrap()
        .values[10_000]
}

fn stats(v: &[f64]) -> (f64, f64) {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    (s[0], s[s.len() / 2])
}

fn main() {
    let model = ts_model::TsModel::paper();
    let gains = ts_model::runtime::closed_loop::published_gains(&model)
        .expect("paper.toml publishes (63)-(64)");
    let opts = ts_model::runtime::closed_loop::MonolithicOptions::default();
    let mut runtime_s = Vec::new();
    let arg = |i: usize| std::env::args().nth(i);
    let (a, b) = (arg(1).expect("DIR_A"), arg(2).expect("DIR_B"));
    let rounds: usize = arg(3).and_then(|s| s.parse().ok()).unwrap_or(20);
    let mut sides = [open(Path::new(&a)), open(Path::new(&b))];
    for (dir, s) in [&a, &b].iter().zip(&sides) {
        let once = s.plant.outputs_independent_of_inputs();
        println!("{dir}: the master reads the plant's outputs once per step: {once}");
    }
    let mut traj = Trajectory::default();
    for r in 0..rounds {
        // Alternate which side goes first, so that neither always follows the other.
        let order = if r % 2 == 0 { [0, 1] } else { [1, 0] };
        let x = order.map(|i| round(&mut sides[i], &mut traj));
        let t = cpu_now();
        let tr = ts_model::runtime::closed_loop::simulate(&model, &gains, &opts).unwrap();
        runtime_s.push(cpu_now() - t);
        std::hint::black_box(tr);
        assert_eq!(
            x[0].to_bits(),
            x[1].to_bits(),
            "the two sides end on different x1(10)"
        );
    }
    let (_, rt) = stats(&runtime_s);
    println!("runtime loop, no FMI: median {:.3} ms", rt * 1e3);
    let mut med = [[0.0; 2]; 2];
    for (i, (dir, s)) in [&a, &b].iter().zip(&sides).enumerate() {
        let (rmin, rmed) = stats(&s.run_s);
        let (cmin, cmed) = stats(&s.call_s);
        let (_, reread) = stats(&s.reread_s);
        println!(
            "{dir}: the same run with the plant's outputs read again after u (7 calls per step): median {:.3} ms, {:.3} of it",
            reread * 1e3,
            rmed / reread
        );
        med[i] = [rmed, cmed];
        let over = (rmed - rt) / 1e4 * 1e9;
        let per_call = |x: f64| x / (2 * CALLS) as f64 * 1e9;
        println!(
            "{dir}: Fig. 1 run min {:.3} ms, median {:.3} ms ({over:.0} ns per step over the runtime loop); get+set: min {:.1} ns, median {:.1} ns per call",
            rmin * 1e3,
            rmed * 1e3,
            per_call(cmin),
            per_call(cmed)
        );
    }
    println!(
        "B / A (medians of {rounds} rounds): run {:.3}, per call {:.3}",
        med[1][0] / med[0][0],
        med[1][1] / med[0][1]
    );
}
