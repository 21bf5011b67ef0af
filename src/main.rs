//! tsfmu: design a sliding-mode-observer-based fuzzy controller for a TS model and export it as FMUs.
mod fmu_binaries {
    pub const CONTROLLER: &[u8] = include_bytes!(env!("TSFMU_CONTROLLER_SO"));
    pub const PLANT: &[u8] = include_bytes!(env!("TSFMU_PLANT_SO"));
}
fn main() {
    println!("{} {}", fmu_binaries::CONTROLLER.len(), fmu_binaries::PLANT.len());
}
