//! TODO: build the FMU cdylibs and embed them with the example model.
fn main() {}
