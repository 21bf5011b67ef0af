//! Helpers of the fuzz targets, all from fmi2-testkit: instances of either FMU model driven
//! through the layer's generic shims (both models live in one binary without symbol clashes),
//! a logger that only counts, and the layer's own checksum to reseal edited state bytes.

pub use controller_model::ControllerFmu as Controller;
pub use fmi2_testkit::shim_host::{guid, Inst};
pub use fmi2_testkit::state_bytes::reseal;
pub use fmi2_testkit::{ERROR, FATAL, OK};
pub use plant_model::PlantFmu as Plant;
