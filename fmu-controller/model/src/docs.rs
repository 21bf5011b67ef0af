//! The controller FMU's own text in `documentation/index.html`: what it is and the reading of
//! the paper it implements. `tsfmu export` adds the header and the variable table.

use crate::ControllerData;

/// The reading of the paper this FMU implements, one list item each (plain text).
pub const READINGS: [&str; 5] = [
    "Observer (31): x_hat' = A_z x_hat + B_z u + G1 (y - C x_hat) - G2 N with the output \
     line y_hat = C x_hat; the model error psi is unknown to the observer and dropped \
     (docs/readings.md R2).",
    "Injection (19): N = -alpha ||P21|| P21^-1 e/||e|| for e = y - C x_hat != 0, else 0, so \
     -G2 N drives y_hat toward y. The published example gives no P21; P21 = I is used \
     (for n_y = 1 the injection does not depend on P21).",
    "Gains (32): G1 = T^-1 [A_j^12; A_j^22 - A_j^s], G2 = T^-1 [0; I]. The paper's published \
     G1 = [1.5; 11.5] differs from (32)'s [1.5; 11] (docs/readings.md R7); this FMU uses the \
     gains of resources/design.json.",
    "Controller (34): u = -K_z x_hat = -sum_i h_i(z) K_i x_hat, with z the premise computed \
     from the current input y (direct feedthrough y -> u).",
    "Time discretisation: over a communication step [t, t + h] the observer holds y (the \
     input at the step) and u (the output at t, the value the plant received) and takes \
     ceil(h/dt) sub-steps. injection = 1 (implicit, Acary-Brogliato) is the default: an \
     explicit step chatters with amplitude about alpha dt and settles at an offset at 1 ms.",
];

/// The opening paragraph (HTML); the model's name and description and the gains' source go
/// through `escape`, the exporter's HTML escaping.
///
/// `#[inline]` (and `READINGS` a const): only `tsfmu export` compiles them, so the FMU binary,
/// which links this crate too, stays byte for byte what it was without this module.
#[inline]
pub fn intro(data: &ControllerData, escape: fn(&str) -> String) -> String {
    format!(
        "Sliding-mode observer and fuzzy controller for the TS model <b>{}</b> ({}), as an FMI \
         2.0 co-simulation FMU. Gains: {}.",
        escape(&data.model.name),
        escape(&data.model.description),
        escape(&format!("{:?}", data.gains().source).to_lowercase()),
    )
}
