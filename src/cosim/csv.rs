//! The trajectory as CSV: `t, x1..xn, xh1..xhn, u1..um` (`u` alone when there is one input),
//! every number printed so that it parses back to the same f64. [`CsvWriter`] streams the rows
//! as the master records them; [`to_csv`] writes a trajectory in memory with the same code.

use super::trajectory::{index_of, Record, Source, Trajectory};
use crate::package::atomic;
use anyhow::{bail, Context, Result};
use std::fmt::Write as _;
use std::io::Write;
use std::path::Path;

/// The CSV columns of the recorded `signals`: (header, index of the signal).
pub fn columns(signals: &[(Source, String)]) -> Result<Vec<(String, usize)>> {
    // The structured-name family `base[i]` of `source`, sorted by i (as Trajectory::family).
    let family = |source: Source, base: &str| {
        let mut v: Vec<(usize, usize)> = signals
            .iter()
            .enumerate()
            .filter(|(_, (s, _))| *s == source)
            .filter_map(|(k, (_, name))| index_of(name, base).map(|i| (i, k)))
            .collect();
        v.sort_by_key(|(i, _)| *i);
        v
    };
    let states = family(Source::Plant, "x");
    if states.is_empty() {
        bail!("the trajectory has no plant outputs x[i] to write");
    }
    let mut cols: Vec<(String, usize)> =
        states.iter().map(|(i, k)| (format!("x{i}"), *k)).collect();
    cols.extend(
        family(Source::Controller, "x_hat")
            .iter()
            .map(|(i, k)| (format!("xh{i}"), *k)),
    );
    let u = family(Source::Controller, "u");
    if u.len() == 1 && u[0].0 == 1 {
        cols.push(("u".into(), u[0].1));
    } else {
        cols.extend(u.iter().map(|(i, k)| (format!("u{i}"), *k)));
    }
    Ok(cols)
}

/// Writes each recorded row to `out` as one CSV line (the header at [`Record::begin`]).
pub struct CsvWriter<W: Write> {
    out: W,
    cols: Vec<usize>,
    line: String,
}

impl<W: Write> CsvWriter<W> {
    pub fn new(out: W) -> Self {
        CsvWriter {
            out,
            cols: Vec::new(),
            line: String::new(),
        }
    }

    /// The writer, after the last row.
    pub fn into_inner(self) -> W {
        self.out
    }
}

impl<W: Write> Record for CsvWriter<W> {
    fn begin(&mut self, signals: &[(Source, String)], _rows: usize) -> Result<()> {
        let cols = columns(signals)?;
        self.line.clear();
        self.line.push('t');
        for (name, _) in &cols {
            self.line.push(',');
            self.line.push_str(name);
        }
        self.line.push('\n');
        self.cols = cols.into_iter().map(|(_, k)| k).collect();
        self.out
            .write_all(self.line.as_bytes())
            .context("writing the CSV")
    }

    fn row(&mut self, t: f64, values: &[f64]) -> Result<()> {
        self.line.clear();
        // `{:?}` is Rust's shortest round-trip representation of an f64.
        write!(self.line, "{t:?}").unwrap();
        for &k in &self.cols {
            write!(self.line, ",{:?}", values[k]).unwrap();
        }
        self.line.push('\n');
        self.out
            .write_all(self.line.as_bytes())
            .context("writing the CSV")
    }
}

/// The CSV text of `traj` (see the module doc for the columns).
pub fn to_csv(traj: &Trajectory) -> Result<String> {
    let signals: Vec<(Source, String)> = traj
        .signals
        .iter()
        .map(|s| (s.source, s.name.clone()))
        .collect();
    let mut w = CsvWriter::new(Vec::with_capacity(traj.len() * (signals.len() + 1) * 22));
    w.begin(&signals, traj.len())?;
    let mut row = vec![0.0; signals.len()];
    for (k, t) in traj.t.iter().enumerate() {
        for (v, s) in row.iter_mut().zip(&traj.signals) {
            *v = s.values[k];
        }
        w.row(*t, &row)?;
    }
    Ok(String::from_utf8(w.into_inner()).expect("the CSV is ASCII"))
}

/// Writes `traj` to `path` as CSV, whole or not at all.
pub fn write_csv(path: &Path, traj: &Trajectory) -> Result<()> {
    atomic::write(path, to_csv(traj)?.as_bytes())
}
