//! Running the Python peers: each prints one JSON line (its last line of stdout).

use anyhow::{anyhow, bail, Context, Result};
use std::path::Path;
use std::process::Command;
use std::time::Instant;

/// Runs `python script args...` single-threaded (BLAS threads only spin on tiny matrices and
/// would steal the other core from the Rust peer of the same round); returns its JSON line.
pub fn json(python: &Path, script: &str, args: &[String]) -> Result<serde_json::Value> {
    let (v, _) = json_timed(python, script, args)?;
    Ok(v)
}

/// As [`json`], also returning the process wall time in seconds.
pub fn json_timed(
    python: &Path,
    script: &str,
    args: &[String],
) -> Result<(serde_json::Value, f64)> {
    let t0 = Instant::now();
    let out = command(python)
        .arg(script)
        .args(args)
        .output()
        .with_context(|| format!("running {} {script}", python.display()))?;
    let wall = t0.elapsed().as_secs_f64();
    if !out.status.success() {
        bail!(
            "{script} {args:?} failed ({}):\n{}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout
        .lines()
        .rev()
        .find(|l| l.trim_start().starts_with('{'))
        .ok_or_else(|| anyhow!("{script} printed no JSON line:\n{stdout}"))?;
    let v = serde_json::from_str(line).with_context(|| format!("{script}: bad JSON {line}"))?;
    Ok((v, wall))
}

pub fn command(python: &Path) -> Command {
    let mut c = Command::new(python);
    for var in ["OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"] {
        c.env(var, "1");
    }
    c
}

pub fn f64_of(v: &serde_json::Value, key: &str) -> Result<f64> {
    v.get(key)
        .and_then(serde_json::Value::as_f64)
        .ok_or_else(|| anyhow!("no number `{key}` in {v}"))
}
