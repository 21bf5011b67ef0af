//! (b) The model-file parser: any text is a model or an error naming a field, never a panic or
//! a hang; an accepted model is consistent and its runtime (plant, observer/controller with the
//! file's published gains) builds and steps without panicking.
#![no_main]

use libfuzzer_sys::fuzz_target;
use ts_model::file::parse_model;
use ts_model::runtime::closed_loop::published_gains;
use ts_model::runtime::{ObserverController, PlantIntegrator};

fuzz_target!(|data: &[u8]| {
    // Model files are small; a huge input only slows the run down.
    if data.len() > 8192 {
        return;
    }
    let text = String::from_utf8_lossy(data);
    let model = match parse_model(&text, "fuzz.toml") {
        Ok(m) => m,
        Err(e) => {
            assert!(!e.field.is_empty() && !e.message.is_empty(), "{e}");
            return;
        }
    };
    let (nx, nu, ny) = (model.nx(), model.nu(), model.ny());
    assert_eq!(model.state_names.len(), nx);
    assert_eq!(model.input_names.len(), nu);
    assert_eq!(model.output_names.len(), ny);
    for r in &model.rules {
        assert_eq!((r.a.nrows(), r.a.ncols()), (nx, nx));
        assert_eq!((r.b.nrows(), r.b.ncols()), (nx, nu));
    }
    let (x, u) = (vec![0.1; nx], vec![0.2; nu]);
    if let Ok(mut plant) = PlantIntegrator::new(&model) {
        let mut xs = x.clone();
        let _ = plant.step(&mut xs, &u, 1e-3);
        assert!(
            xs.iter().all(|v| v.is_finite()),
            "a plant step left a non-finite state"
        );
    }
    if let Some(gains) = published_gains(&model) {
        if let Ok(mut oc) = ObserverController::new(&model, &gains) {
            let (y, mut uo, mut xh) = (vec![0.3; ny], vec![0.0; nu], x.clone());
            let _ = oc.control(&y, &xh, &mut uo);
            let _ = oc.step(&mut xh, &y, &uo, 1e-3);
            assert!(
                xh.iter().all(|v| v.is_finite()),
                "an observer step left a non-finite state"
            );
        }
    }
});
