//! Warnings about where the certificate holds: the state leaving the model's region, the
//! communication step exceeding the design's h_max (docs/certificate.md, section 5).

/// What an FMU checks after each step (issue 9, 4): the state (plant: x; controller: the
/// estimate x_hat) inside the model's region (`region.x` of model.toml) and the communication
/// step within `h_max` (controller: `report.certificate.validity.h_max` of design.json). Each
/// is warned about once per instance (not again after fmi2Reset or an FMU state restore: a
/// repeated warning would say nothing new); the FMUs return the text as an fmi2Warning step,
/// which the layer logs under logStatusWarning. Allocation-free unless it warns.
#[derive(Debug, Clone, Default)]
pub struct Validity {
    /// [lo, hi] per state; empty: the model file has no region.
    pub region: Vec<[f64; 2]>,
    /// None: the design file gives none (absent or null), so there is no h warning.
    pub h_max: Option<f64>,
    warned_region: bool,
    warned_h: bool,
}

impl Validity {
    /// The check of `region` (one [lo, hi] per state) and, if known, the sampled loop's h_max.
    pub fn new(region: Vec<[f64; 2]>, h_max: Option<f64>) -> Validity {
        Validity {
            region,
            h_max: h_max.filter(|h| h.is_finite() && *h > 0.0),
            ..Validity::default()
        }
    }

    /// The first index i with x[i] outside [lo_i, hi_i] (NaN counts as outside).
    pub fn outside(region: &[[f64; 2]], x: &[f64]) -> Option<usize> {
        region
            .iter()
            .zip(x)
            .position(|([lo, hi], v)| !(*lo <= *v && *v <= *hi))
    }

    /// The warning for a step of `h` ending at `t` with `state` (named `what`), at most once
    /// per kind; None when there is nothing new to say (the usual case, without allocating).
    pub fn check(&mut self, what: &str, state: &[f64], t: f64, h: f64) -> Option<String> {
        let mut out: Option<String> = None;
        let mut add = |msg: String| match &mut out {
            Some(o) => {
                o.push('\n');
                o.push_str(&msg);
            }
            None => out = Some(msg),
        };
        if let (false, Some(h_max)) = (self.warned_h, self.h_max) {
            // A master's grid t_k = k h gives steps t_{k+1} - t_k a few ulps off h: tolerated.
            if h > h_max * (1.0 + 1e-9) {
                self.warned_h = true;
                add(format!(
                    "communication step h = {h} exceeds h_max = {h_max} of design.json \
                     (report.certificate.validity.h_max: beyond it the sampled closed loop is \
                     not stable at every vertex); warned once"
                ));
            }
        }
        if !self.warned_region {
            if let Some(i) = Self::outside(&self.region, state) {
                self.warned_region = true;
                let [lo, hi] = self.region[i];
                add(format!(
                    "{what}[{}] = {} left the model's region [{lo}, {hi}] (region.x of \
                     model.toml, where the certificate holds) at t = {t}; warned once",
                    i + 1,
                    state[i]
                ));
            }
        }
        out
    }
}
