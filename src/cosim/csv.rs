//! The trajectory as CSV: `t, x1..xn, xh1..xhn, u1..um` (`u` alone when there is one input),
//! every number printed so that it parses back to the same f64.

use super::trajectory::{Signal, Trajectory};
use crate::package::atomic;
use anyhow::{bail, Result};
use std::fmt::Write as _;
use std::path::Path;

/// The CSV text of `traj` (see the module doc for the columns).
pub fn to_csv(traj: &Trajectory) -> Result<String> {
    let mut cols: Vec<(String, &Signal)> = Vec::new();
    let states = traj.states();
    if states.is_empty() {
        bail!("the trajectory has no plant outputs x[i] to write");
    }
    cols.extend(states.iter().map(|(i, s)| (format!("x{i}"), *s)));
    cols.extend(traj.estimates().iter().map(|(i, s)| (format!("xh{i}"), *s)));
    let u = traj.commands();
    if u.len() == 1 && u[0].0 == 1 {
        cols.push(("u".into(), u[0].1));
    } else {
        cols.extend(u.iter().map(|(k, s)| (format!("u{k}"), *s)));
    }

    let mut out = String::with_capacity(traj.len() * (cols.len() + 1) * 22);
    out.push('t');
    for (name, _) in &cols {
        out.push(',');
        out.push_str(name);
    }
    out.push('\n');
    for (k, t) in traj.t.iter().enumerate() {
        // `{:?}` is Rust's shortest round-trip representation of an f64.
        write!(out, "{t:?}").unwrap();
        for (_, s) in &cols {
            write!(out, ",{:?}", s.values[k]).unwrap();
        }
        out.push('\n');
    }
    Ok(out)
}

/// Writes `traj` to `path` as CSV, whole or not at all.
pub fn write_csv(path: &Path, traj: &Trajectory) -> Result<()> {
    atomic::write(path, to_csv(traj)?.as_bytes())
}
