//! Issue 9, item 4: the plant FMU warns once per instance (fmi2DoStep returns fmi2Warning, the
//! message is logged under logStatusWarning) when x leaves the model's region; not on Fig. 1.
#![cfg(all(
    target_os = "linux",
    any(target_arch = "x86_64", target_arch = "aarch64")
))]

extern crate tsfmu_plant as fmu_lib;

#[path = "../../fmu-controller/tests/common/host.rs"]
mod host;

use host::*;
use plant_model::{describe, PlantData};
use ts_model::runtime::closed_loop::published_gains;
use ts_model::runtime::ObserverController;

const H: f64 = 1e-3;

fn warnings(f: &Inst) -> Vec<String> {
    f.messages()
        .into_iter()
        .filter(|(s, _)| *s == WARNING)
        .map(|m| m.1)
        .collect()
}

#[test]
fn x_leaving_the_region_warns_once() {
    let d = PlantData::paper_default();
    let guid = d.description().unwrap().info.guid;
    let l = describe(&d.model).unwrap().2;
    let f = Inst::new(&guid, None);
    // x0 = [1, 1.5] and a large positive u: x2 grows past 2 (region.x = [-2, 2]^2).
    assert_eq!(f.set_reals(&[l.x0 + 1], &[1.5]), OK);
    f.init();
    assert_eq!(f.set_reals(&[l.u], &[5.0]), OK);
    let mut statuses = Vec::new();
    for k in 0..300 {
        statuses.push(f.step(k as f64 * H, H));
    }
    let first = statuses
        .iter()
        .position(|s| *s == WARNING)
        .unwrap_or_else(|| panic!("no warning: {:?}", f.messages()));
    assert!(statuses
        .iter()
        .enumerate()
        .all(|(k, s)| *s == if k == first { WARNING } else { OK }));
    let w = warnings(&f);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].contains("x[2]") && w[0].contains("[-2, 2]") && w[0].contains("region"),
        "{}",
        w[0]
    );
    let x = f.reals(&[l.x + 1])[0];
    assert!(x > 2.0, "{x}");
    eprintln!("x2 left [-2, 2] after {} steps; x2(0.3) = {x}", first + 1);
}

/// Fig. 1 (published gains, x0 = [1, 0.5], x_hat0 = 0, h = 1 ms, 10 s, Gauss-Seidel like the
/// built-in master, the controller from the runtime): x stays in the region, no warning.
#[test]
fn fig1_run_does_not_warn() {
    let d = PlantData::paper_default();
    let guid = d.description().unwrap().info.guid;
    let l = describe(&d.model).unwrap().2;
    let f = Inst::new(&guid, None);
    f.init();
    let mut oc = ObserverController::new(&d.model, &published_gains(&d.model).unwrap()).unwrap();
    let mut x_hat = [0.0, 0.0];
    let mut u = [0.0];
    let mut y = f.reals(&[l.y]);
    oc.control(&y, &x_hat, &mut u).unwrap();
    let mut max_abs = [0.0f64; 2];
    for k in 0..10_000 {
        let t = k as f64 * H;
        assert_eq!(f.set_reals(&[l.u], &u), OK);
        assert_eq!(f.step(t, H), OK, "t = {t}: {:?}", f.messages());
        y = f.reals(&[l.y]);
        oc.step(&mut x_hat, &y, &u, H).unwrap();
        oc.control(&y, &x_hat, &mut u).unwrap();
        let x = f.reals(&[l.x, l.x + 1]);
        for i in 0..2 {
            max_abs[i] = max_abs[i].max(x[i].abs());
        }
    }
    eprintln!("Fig. 1: max |x_i| = {max_abs:?}");
    assert!(max_abs.iter().all(|v| *v < 2.0), "{max_abs:?}");
    assert!(warnings(&f).is_empty());
}
