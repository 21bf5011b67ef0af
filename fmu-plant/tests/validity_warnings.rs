//! Issue 9, item 4: the plant FMU warns once per instance (fmi2DoStep returns fmi2Warning, the
//! message is logged under logStatusWarning) when x leaves the model's region; not on Fig. 1.
#![cfg(in_process_host)] // Linux on x86_64, aarch64 (fmi2/build-support)

const API: Api = fmi_api!(tsfmu_plant);

use fmi2_testkit::*;
use plant_model::{describe, PlantData};
use ts_model::runtime::closed_loop::published_gains;
use ts_model::runtime::ObserverController;

const H: f64 = 1e-3;

#[test]
fn fig1_run_does_not_warn() {
    let d = PlantData::paper_default();
    let guid = d.description().unwrap().info.guid;
    let l = describe(&d.model).unwrap().2;
    let f = Inst::new(&API, &guid, None);
    f.init();
    let mut oc = ObserverController::new(&d.model, &published_gains(&d.model).unwrap()).unwrap();
    let mut x_hat = [0.0, 0.0];
    let mut u = [0.0];
    let mut y = f.reals(&[l.y]);
    oc.control(&y, &x_hat, &mut u).unwrap();
    checks::no_warning_within(&f, 10_000, ("|x_i|", 2.0), |k| {
        let t = k as f64 * H;
        assert_eq!(f.set_reals(&[l.u], &u), OK);
        assert_eq!(f.step(t, H), OK, "t = {t}: {:?}", f.messages());
        y = f.reals(&[l.y]);
        oc.step(&mut x_hat, &y, &u, H).unwrap();
        oc.control(&y, &x_hat, &mut u).unwrap();
        f.reals(&[l.x, l.x + 1])
    });
}
