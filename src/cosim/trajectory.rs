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

/// Where the master puts the recorded rows: kept in memory ([`Trajectory`]) or streamed
/// ([`super::csv::CsvWriter`], [`super::decimate::Decimator`], [`LastRow`]); a pair records into
/// both.
pub trait Record {
    /// Called once before row 0 with the recorded signals (every Real output of the plant, then
    /// of the controller) and the number of rows to come.
    fn begin(&mut self, signals: &[(Source, String)], rows: usize) -> anyhow::Result<()>;
    /// One row: `values[i]` is the value of signal `i` at `t`.
    fn row(&mut self, t: f64, values: &[f64]) -> anyhow::Result<()>;
}

/// Rows reserved up front at most: a long run grows the vectors instead of reserving gigabytes.
const RESERVE_ROWS: usize = 1 << 16;

impl Record for Trajectory {
    /// Starts empty; a trajectory reused for the same signals (a sweep's runs) keeps its memory.
    fn begin(&mut self, signals: &[(Source, String)], rows: usize) -> anyhow::Result<()> {
        let rows = rows.min(RESERVE_ROWS);
        self.t.clear();
        self.t.reserve(rows);
        let same = self.signals.len() == signals.len()
            && self
                .signals
                .iter()
                .zip(signals)
                .all(|(s, (source, name))| s.source == *source && s.name == *name);
        if same {
            for s in &mut self.signals {
                s.values.clear();
                s.values.reserve(rows);
            }
        } else {
            self.signals = signals
                .iter()
                .map(|(source, name)| Signal {
                    source: *source,
                    name: name.clone(),
                    values: Vec::with_capacity(rows),
                })
                .collect();
        }
        Ok(())
    }

    fn row(&mut self, t: f64, values: &[f64]) -> anyhow::Result<()> {
        self.t.push(t);
        for (s, v) in self.signals.iter_mut().zip(values) {
            s.values.push(*v);
        }
        Ok(())
    }
}

impl<A: Record, B: Record> Record for (A, B) {
    fn begin(&mut self, signals: &[(Source, String)], rows: usize) -> anyhow::Result<()> {
        self.0.begin(signals, rows)?;
        self.1.begin(signals, rows)
    }

    fn row(&mut self, t: f64, values: &[f64]) -> anyhow::Result<()> {
        self.0.row(t, values)?;
        self.1.row(t, values)
    }
}

impl<R: Record + ?Sized> Record for &mut R {
    fn begin(&mut self, signals: &[(Source, String)], rows: usize) -> anyhow::Result<()> {
        (**self).begin(signals, rows)
    }

    fn row(&mut self, t: f64, values: &[f64]) -> anyhow::Result<()> {
        (**self).row(t, values)
    }
}

/// Keeps only the last row (and counts the rows): for the summary of a streamed run.
#[derive(Debug, Default)]
pub struct LastRow {
    /// Rows recorded so far.
    pub rows: usize,
    /// The last row as a one-row trajectory.
    pub last: Trajectory,
}

impl Record for LastRow {
    fn begin(&mut self, signals: &[(Source, String)], _rows: usize) -> anyhow::Result<()> {
        self.last.begin(signals, 1)
    }

    fn row(&mut self, t: f64, values: &[f64]) -> anyhow::Result<()> {
        self.rows += 1;
        self.last.t.clear();
        self.last.t.push(t);
        for (s, v) in self.last.signals.iter_mut().zip(values) {
            s.values.clear();
            s.values.push(*v);
        }
        Ok(())
    }
}
