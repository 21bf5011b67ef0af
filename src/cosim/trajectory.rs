//! The recorded closed loop: every Real output of both FMUs at every communication point.

/// Which FMU a signal was read from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    Plant,
    Controller,
}

impl std::fmt::Display for Source {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Source::Plant => "plant",
            Source::Controller => "controller",
        })
    }
}

/// One output variable over time (`values[k]` is its value at `Trajectory::t[k]`).
#[derive(Clone, Debug, PartialEq)]
pub struct Signal {
    pub source: Source,
    /// The FMI name, e.g. `x[1]`.
    pub name: String,
    pub values: Vec<f64>,
}

/// One row per communication point, t = 0 included.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trajectory {
    pub t: Vec<f64>,
    pub signals: Vec<Signal>,
}

impl Trajectory {
    /// Number of rows (communication points).
    pub fn len(&self) -> usize {
        self.t.len()
    }

    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// The values of output `name` of `source`, if it was recorded.
    pub fn get(&self, source: Source, name: &str) -> Option<&[f64]> {
        self.signals
            .iter()
            .find(|s| s.source == source && s.name == name)
            .map(|s| s.values.as_slice())
    }

    /// The structured-name family `base[i]` of `source`, sorted by the 1-based index `i`.
    pub fn family(&self, source: Source, base: &str) -> Vec<(usize, &Signal)> {
        let mut v: Vec<(usize, &Signal)> = self
            .signals
            .iter()
            .filter(|s| s.source == source)
            .filter_map(|s| index_of(&s.name, base).map(|i| (i, s)))
            .collect();
        v.sort_by_key(|(i, _)| *i);
        v
    }

    /// The plant states `x[i]`.
    pub fn states(&self) -> Vec<(usize, &Signal)> {
        self.family(Source::Plant, "x")
    }

    /// The controller's estimates `x_hat[i]`.
    pub fn estimates(&self) -> Vec<(usize, &Signal)> {
        self.family(Source::Controller, "x_hat")
    }

    /// The controller's commands `u[k]`.
    pub fn commands(&self) -> Vec<(usize, &Signal)> {
        self.family(Source::Controller, "u")
    }
}

/// `Some(i)` if `name` is `base[i]` with a decimal index `i >= 1`.
pub fn index_of(name: &str, base: &str) -> Option<usize> {
    let inner = name
        .strip_prefix(base)?
        .strip_prefix('[')?
        .strip_suffix(']')?;
    if inner.is_empty() || !inner.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    inner.parse().ok().filter(|&i| i >= 1)
}
