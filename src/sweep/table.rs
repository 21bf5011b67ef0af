//! The results table (CSV, one row per scenario) and its resume file.
//!
//! While a sweep runs, each finished row is appended to `results.partial.csv` with one write, so
//! an interruption leaves the header and whole rows, at worst a torn last line (dropped on
//! restart). On restart the rows already there are checked against the plan (same inputs) and
//! skipped; at the end the table is written sorted by scenario id to `results.csv` (temporary
//! file, then rename) and the partial file is removed.

use super::metrics;
use super::plan::Scenario;
use super::slave::fmt_f64;
use anyhow::{bail, Context, Result};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

pub const PARTIAL: &str = "results.partial.csv";
pub const FINAL: &str = "results.csv";

/// A CSV field, quoted only when it must be (`,`, `"`, newline), quotes doubled.
pub fn quote(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The table's columns: scenario, controller (only with several controllers), the varied
/// quantities, status, the metrics, message.
pub struct Layout {
    pub variants: Vec<String>,
    pub inputs: Vec<String>,
}

impl Layout {
    pub fn header(&self) -> Vec<String> {
        let mut h = vec!["scenario".to_string()];
        if self.variants.len() > 1 {
            h.push("controller".into());
        }
        h.extend(self.inputs.iter().cloned());
        h.push("status".into());
        h.extend(metrics::COLUMNS.iter().map(|c| c.to_string()));
        h.push("message".into());
        h
    }

    pub fn header_line(&self) -> String {
        let h: Vec<String> = self.header().iter().map(|c| quote(c)).collect();
        h.join(",") + "\n"
    }

    /// The leading fields that identify a scenario's inputs.
    pub fn input_fields(&self, s: &Scenario) -> Vec<String> {
        let mut f = vec![s.id.to_string()];
        if self.variants.len() > 1 {
            f.push(self.variants[s.variant].clone());
        }
        f.extend(s.values.iter().map(|v| fmt_f64(*v)));
        f
    }

    /// One row, newline-terminated: `result` is the metrics, or (status, message) of a failure.
    pub fn row(
        &self,
        s: &Scenario,
        result: &std::result::Result<metrics::Metrics, (String, String)>,
    ) -> String {
        let mut f = self.input_fields(s);
        match result {
            Ok(m) => {
                f.push("ok".into());
                f.extend(m.fields());
                f.push(String::new());
            }
            Err((status, message)) => {
                f.push(status.clone());
                f.extend(vec![String::new(); metrics::COLUMNS.len()]);
                f.push(message.replace(['\n', '\r'], " "));
            }
        }
        let f: Vec<String> = f.iter().map(|x| quote(x)).collect();
        f.join(",") + "\n"
    }
}

/// Rows already done (from an earlier, interrupted or finished run into the same folder), by
/// scenario id, each checked against the plan.
pub fn load_done(
    dir: &Path,
    layout: &Layout,
    plan: &[Scenario],
) -> Result<BTreeMap<usize, String>> {
    let mut done = BTreeMap::new();
    for name in [FINAL, PARTIAL] {
        let path = dir.join(name);
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(e) => return Err(e).with_context(|| format!("cannot read {}", path.display())),
        };
        let mut lines = text.split_inclusive('\n');
        let Some(header) = lines.next() else { continue };
        if header != layout.header_line() {
            bail!(
                "{} has other columns than this sweep's table: it is from another spec; \
                 remove it or choose another --out",
                path.display()
            );
        }
        for line in lines {
            if !line.ends_with('\n') {
                break; // a torn last write
            }
            let id: usize = line
                .split(',')
                .next()
                .and_then(|f| f.parse().ok())
                .with_context(|| format!("{}: a row without a scenario id", path.display()))?;
            let Some(s) = plan.get(id) else {
                bail!(
                    "{}: scenario {id} is not in this sweep's plan ({} scenarios): it is from \
                     another spec; remove it or choose another --out",
                    path.display(),
                    plan.len()
                );
            };
            let want = layout
                .input_fields(s)
                .iter()
                .map(|x| quote(x))
                .collect::<Vec<_>>()
                .join(",")
                + ",";
            if !line.starts_with(&want) {
                bail!(
                    "{}: scenario {id} has other inputs than this sweep's plan: it is from \
                     another spec; remove it or choose another --out",
                    path.display()
                );
            }
            done.insert(id, line.to_string());
        }
    }
    Ok(done)
}

/// The append-only partial table.
pub struct Partial {
    file: std::fs::File,
    pub path: PathBuf,
}

impl Partial {
    /// Opens the partial file for appending, rewriting it as header + `done` rows first (so a torn
    /// line never sits in the middle).
    pub fn open(dir: &Path, layout: &Layout, done: &BTreeMap<usize, String>) -> Result<Partial> {
        let path = dir.join(PARTIAL);
        let mut text = layout.header_line();
        for r in done.values() {
            text.push_str(r);
        }
        crate::package::atomic::write(&path, text.as_bytes())?;
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .with_context(|| format!("cannot open {}", path.display()))?;
        Ok(Partial { file, path })
    }

    pub fn append(&mut self, row: &str) -> Result<()> {
        self.file
            .write_all(row.as_bytes())
            .with_context(|| format!("cannot write {}", self.path.display()))
    }
}

/// The final table: header and every row, sorted by scenario id.
pub fn finish(dir: &Path, layout: &Layout, rows: &BTreeMap<usize, String>) -> Result<PathBuf> {
    let mut text = layout.header_line();
    for r in rows.values() {
        text.push_str(r);
    }
    let path = dir.join(FINAL);
    crate::package::atomic::write(&path, text.as_bytes())?;
    let partial = dir.join(PARTIAL);
    if partial.exists() {
        std::fs::remove_file(&partial)
            .with_context(|| format!("cannot remove {}", partial.display()))?;
    }
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoting_is_minimal() {
        assert_eq!(quote("x0[1]"), "x0[1]");
        assert_eq!(quote("K1[1,2]"), "\"K1[1,2]\"");
        assert_eq!(quote("a \"b\""), "\"a \"\"b\"\"\"");
    }

    #[test]
    fn resume_keeps_whole_rows_and_refuses_another_plan() {
        let dir = tempfile::tempdir().unwrap();
        let layout = Layout {
            variants: vec!["controller".into()],
            inputs: vec!["plant.c".into()],
        };
        let plan: Vec<Scenario> = (0..3)
            .map(|id| Scenario {
                id,
                variant: 0,
                values: vec![id as f64 * 0.5],
            })
            .collect();
        let r0 = layout.row(&plan[0], &Err(("error".into(), "m, with comma".into())));
        let r2 = layout.row(&plan[2], &Err(("discarded".into(), "x".into())));
        let text = format!("{}{r2}{r0}1,0.5,ok,tr", layout.header_line());
        std::fs::write(dir.path().join(PARTIAL), text).unwrap();
        let done = load_done(dir.path(), &layout, &plan).unwrap();
        assert_eq!(done.keys().copied().collect::<Vec<_>>(), [0, 2]);
        assert_eq!(done[&0], r0);
        let other: Vec<Scenario> = plan
            .iter()
            .map(|s| Scenario {
                values: vec![9.0],
                ..s.clone()
            })
            .collect();
        assert!(load_done(dir.path(), &layout, &other).is_err());
        let path = finish(dir.path(), &layout, &done).unwrap();
        let t = std::fs::read_to_string(path).unwrap();
        assert_eq!(t, format!("{}{r0}{r2}", layout.header_line()));
        assert!(!dir.path().join(PARTIAL).exists());
    }
}
