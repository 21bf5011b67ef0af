//! The plant FMU's own text in `documentation/index.html`: what it is and how it integrates.
//! `tsfmu export` adds the header and the variable table.

use crate::PlantData;

/// The reading of the paper this FMU implements, one list item each (plain text).
pub const READINGS: [&str; 2] = [
    "Plant (1): x' = f(x, u) + R xi(x, u), y = C x, with f, xi and the parameters of the \
     model file's [plant]; for the paper this is (59) with xi = c x2, c = 0.5 \
     (docs/readings.md R17: the loop also stabilises with c = -0.5 and c = 0).",
    "Integration: u is held over each communication step, which is split into ceil(h/dt) \
     equal classic RK4 sub-steps. Measured on the paper's plant under a 10 ms held state \
     feedback over 1 s: error 5.5e-8 at dt = 1e-2, 3.5e-9 at 5e-3, 2.3e-10 at 2.5e-3 \
     (ratio 15-16 per halving, 4th order); at the default dt = 5e-4 the open loop's relative \
     error is 1.5e-10 and the Fig. 1 loop moves by 2.8e-13 against dt = 1e-5.",
];

/// The opening paragraph (HTML); the model's name and description go through `escape`, the
/// exporter's HTML escaping.
///
/// `#[inline]` (and `READINGS` a const): only `tsfmu export` compiles them, so the FMU binary,
/// which links this crate too, stays byte for byte what it was without this module.
#[inline]
pub fn intro(data: &PlantData, escape: fn(&str) -> String) -> String {
    format!(
        "The nonlinear plant of the model <b>{}</b> ({}), as an FMI 2.0 co-simulation FMU.",
        escape(&data.model.name),
        escape(&data.model.description)
    )
}
