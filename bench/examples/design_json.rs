//! design.json of a model file as `tsfmu design` writes it (default options), to stdout: for
//! checking that a change of the solver or formulation leaves the examples' designs unchanged.
fn main() {
    let path = std::env::args()
        .nth(1)
        .expect("usage: design_json MODEL.toml");
    let m = ts_model::file::load_model(std::path::Path::new(&path)).expect("model");
    let d = ts_design::design(&m, &ts_design::DesignOptions::default()).expect("design");
    assert!(d.passed(), "{:?}", d.failures);
    println!("{}", serde_json::to_string_pretty(&d.file).expect("json"));
}
