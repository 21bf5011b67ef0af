//! Issue 9, item 4: the controller FMU warns once per instance (fmi2DoStep returns fmi2Warning,
//! the message is logged with status fmi2Warning, category logStatusWarning, when that category
//! is on) when x_hat leaves the model's region or h exceeds design.json's
//! report.certificate.validity.h_max; never on the paper's Fig. 1 run; and the steps after a
//! warning still allocate nothing.
#![cfg(in_process_host)] // Linux on x86_64, aarch64 (fmi2/build-support)

const API: Api = fmi_api!(tsfmu_controller);

use controller_model::{design_json, published_design, ControllerData, Layout};
use fmi2_testkit::alloc::{allocations, Counting};
use fmi2_testkit::*;
use std::ffi::CString;
use ts_model::TsModel;
use tsfmu_controller::*;

#[global_allocator]
static ALLOC: Counting = Counting;

/// Resources with the paper's model and its published gains, the report's
/// certificate.validity.h_max set to `h_max` (a JSON value; None: no certificate at all).
fn resources(tag: &str, h_max: Option<serde_json::Value>) -> (std::path::PathBuf, String) {
    let dir = temp_dir(tag);
    let model = TsModel::paper();
    let mut design = published_design(&model).unwrap();
    if let Some(h) = h_max {
        design.report = serde_json::json!({ "certificate": { "validity": { "h_max": h } } });
    }
    let bytes = design_json(&design);
    std::fs::write(dir.join("model.toml"), ts_model::PAPER_EXAMPLE_TOML).unwrap();
    std::fs::write(dir.join("design.json"), &bytes).unwrap();
    let d = ControllerData::from_resources(&dir).unwrap();
    (dir, d.description().unwrap().info.guid)
}

/// Exactly one warning was logged, and it names every one of `words`.
fn assert_one_warning(f: &Inst, words: &[&str]) {
    let w = f.texts(WARNING);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        words.iter().all(|x| w[0].contains(x)),
        "{} lacks {words:?}",
        w[0]
    );
}

#[test]
fn h_beyond_h_max_warns_once() {
    let (dir, guid) = resources("warn-h", Some(serde_json::json!(0.05)));
    let f = Inst::new(&API, &guid, Some(&file_uri(&dir)));
    f.init();
    // h = 0.01 <= h_max: no warning.
    assert_eq!(f.step(0.0, 0.01), OK, "{:?}", f.messages());
    // h = 0.06 > h_max = 0.05: one warning, then none.
    assert_eq!(f.step(0.01, 0.06), WARNING);
    assert_one_warning(&f, &["h = 0.06", "h_max = 0.05", "once"]);
    for k in 0..20 {
        let t = 0.07 + k as f64 * 0.06;
        assert_eq!(f.step(t, 0.06), OK, "{:?}", f.messages());
    }
    assert_eq!(f.texts(WARNING).len(), 1);
    // Not again after fmi2Reset: once per instance.
    assert_eq!(f.reset(), OK);
    f.init();
    assert_eq!(f.step(0.0, 0.06), OK, "{:?}", f.messages());
    assert_eq!(f.texts(WARNING).len(), 1);
}

#[test]
fn no_h_warning_without_h_max() {
    for (tag, h) in [
        ("warn-null", Some(serde_json::Value::Null)),
        ("warn-none", None),
        ("warn-string", Some(serde_json::json!("0.05"))),
    ] {
        let (dir, guid) = resources(tag, h);
        let f = Inst::new(&API, &guid, Some(&file_uri(&dir)));
        f.init();
        // y = 0 and x_hat = 0 stay at the origin: nothing to warn about but h.
        for k in 0..5 {
            assert_eq!(f.step(k as f64 * 0.5, 0.5), OK, "{tag}: {:?}", f.messages());
        }
        assert!(f.texts(WARNING).is_empty(), "{tag}");
    }
    // The embedded paper default (no resources) has no certificate either.
    let d = ControllerData::paper_default();
    let f = Inst::new(&API, &d.description().unwrap().info.guid, None);
    f.init();
    assert_eq!(f.step(0.0, 0.5), OK);
}

#[test]
fn x_hat_leaving_the_region_warns_once() {
    let (dir, guid) = resources("warn-region", None);
    let f = Inst::new(&API, &guid, Some(&file_uri(&dir)));
    let l = Layout::of(&TsModel::paper());
    f.init();
    // y = 1.9: x_hat2 slides onto y inside the region [-2, 2].
    assert_eq!(f.set_reals(&[l.y], &[1.9]), OK);
    let (h, mut t) = (1e-3, 0.0);
    for _ in 0..300 {
        assert_eq!(f.step(t, h), OK, "{:?}", f.messages());
        t += h;
    }
    assert!((f.reals(&[l.x_hat + 1])[0] - 1.9).abs() < 1e-9);
    // y = 2.5: x_hat2 follows it (at the rate alpha = 16) out of the region; the step after
    // which x_hat2 > 2 warns, the others do not.
    assert_eq!(f.set_reals(&[l.y], &[2.5]), OK);
    let mut statuses = Vec::new();
    for _ in 0..100 {
        statuses.push(f.step(t, h));
        t += h;
    }
    let first = statuses
        .iter()
        .position(|s| *s == WARNING)
        .expect("a warning");
    assert!(statuses
        .iter()
        .enumerate()
        .all(|(k, s)| *s == if k == first { WARNING } else { OK }));
    eprintln!("x_hat2 left [-2, 2] after {} steps of 1 ms", first + 1);
    assert_one_warning(&f, &["x_hat[2]", "[-2, 2]", "region"]);
    // Still outside (and back and out again): no second warning, and no allocation.
    let n = allocations(|| {
        for k in 0..1000 {
            let y = if k % 300 < 150 { 2.5 } else { 0.0 };
            unsafe {
                assert_eq!(fmi2SetReal(f.c, &l.y, 1, &y), OK);
                assert_eq!(fmi2DoStep(f.c, t, h, 1), OK);
            }
            t += h;
        }
    });
    assert_eq!(n, 0, "heap allocations in the steps after the warning");
    assert_eq!(f.texts(WARNING).len(), 1);
}

#[test]
fn a_disabled_warning_category_is_not_logged() {
    let (dir, guid) = resources("warn-off", Some(serde_json::json!(0.05)));
    let f = Inst::new(&API, &guid, Some(&file_uri(&dir)));
    let cat = CString::new("logStatusWarning").unwrap();
    let cats = [cat.as_ptr()];
    assert_eq!(unsafe { fmi2SetDebugLogging(f.c, 0, 1, cats.as_ptr()) }, OK);
    f.init();
    // The step still says fmi2Warning, but no warning is logged (the host instantiates with
    // logging on, so the info messages of instantiate and initialise are there).
    assert_eq!(f.step(0.0, 0.1), WARNING);
    let m = f.messages();
    assert!(m.iter().all(|m| m.status != WARNING), "{m:?}");
    assert!(!m.is_empty(), "logging is on: the info messages are logged");
}

/// Fig. 1 (published gains, x0 = [1, 0.5], x_hat0 = 0, h = 1 ms, 10 s): the estimate stays in
/// the region (measured max |x_hat_i| below) and h = 1 ms is far below h_max: no warning.
/// The plant is the runtime's, coupled Gauss-Seidel like the built-in master.
#[test]
fn fig1_run_does_not_warn() {
    let model = TsModel::paper();
    // h_max of the published gains (design/tests/sampled.rs): 0.1124 s.
    let (dir, guid) = resources("warn-fig1", Some(serde_json::json!(0.1124)));
    let f = Inst::new(&API, &guid, Some(&file_uri(&dir)));
    let l = Layout::of(&model);
    f.init();
    let mut plant = ts_model::runtime::PlantIntegrator::new(&model).unwrap();
    let mut x = vec![1.0, 0.5];
    let mut y = [0.0];
    plant.output(&x, &mut y).unwrap();
    assert_eq!(f.set_reals(&[l.y], &y), OK);
    let h = 1e-3;
    checks::no_warning_within(&f, 10_000, ("|x_hat_i|", 2.0), |k| {
        let t = k as f64 * h;
        let u = f.reals(&[l.u]);
        plant.step(&mut x, &u, h).unwrap();
        plant.output(&x, &mut y).unwrap();
        assert_eq!(f.set_reals(&[l.y], &y), OK);
        assert_eq!(f.step(t, h), OK, "t = {t}: {:?}", f.messages());
        f.reals(&[l.x_hat, l.x_hat + 1])
    });
}
