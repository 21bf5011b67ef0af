//! summary.json: counts by status, the fraction that converged (overall and per controller), and
//! the range, mean and quartiles of every metric over the runs that finished.

use super::export::Prepared;
use super::metrics::COLUMNS;
use super::run::Outcome;
use super::spec::Spec;
use super::table::Layout;
use anyhow::{bail, Result};
use serde_json::{json, Map, Value};
use std::collections::BTreeMap;

/// Splits one CSV line (no newline inside fields: the table writes none).
pub fn split_csv(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut chars = line.trim_end_matches('\n').chars().peekable();
    while let Some(c) = chars.next() {
        match (quoted, c) {
            (true, '"') if chars.peek() == Some(&'"') => {
                chars.next();
                cur.push('"');
            }
            (true, '"') => quoted = false,
            (false, '"') => quoted = true,
            (false, ',') => out.push(std::mem::take(&mut cur)),
            (_, c) => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// One parsed row, for the summary and the plots.
pub struct Row {
    pub variant: String,
    pub inputs: Vec<f64>,
    pub status: String,
    /// The metrics in [`COLUMNS`] order (booleans as 0/1), None when empty.
    pub metrics: Vec<Option<f64>>,
}

pub struct Summary {
    pub rows: Vec<Row>,
    pub converged: usize,
    pub failed: usize,
}

impl Summary {
    pub fn of(layout: &Layout, rows: &BTreeMap<usize, String>) -> Result<Summary> {
        let header = layout.header();
        let col = |name: &str| header.iter().position(|h| h == name);
        let status_at = col("status").unwrap();
        let variant_at = col("controller");
        let first_input = if variant_at.is_some() { 2 } else { 1 };
        let mut parsed = Vec::with_capacity(rows.len());
        for line in rows.values() {
            let f = split_csv(line);
            if f.len() != header.len() {
                bail!(
                    "a table row has {} fields, the header {}",
                    f.len(),
                    header.len()
                );
            }
            let num = |s: &str| -> Option<f64> {
                match s {
                    "" => None,
                    "true" => Some(1.0),
                    "false" => Some(0.0),
                    s => s.parse().ok(),
                }
            };
            parsed.push(Row {
                variant: variant_at.map_or_else(|| layout.variants[0].clone(), |i| f[i].clone()),
                inputs: f[first_input..status_at]
                    .iter()
                    .map(|s| s.parse().unwrap_or(f64::NAN))
                    .collect(),
                status: f[status_at].clone(),
                metrics: f[status_at + 1..status_at + 1 + COLUMNS.len()]
                    .iter()
                    .map(|s| num(s))
                    .collect(),
            });
        }
        let converged = parsed.iter().filter(|r| r.metrics[0] == Some(1.0)).count();
        let failed = parsed.iter().filter(|r| r.status != "ok").count();
        Ok(Summary {
            rows: parsed,
            converged,
            failed,
        })
    }

    pub fn json(&self, spec: &Spec, p: &Prepared, threads: usize, o: &Outcome) -> Value {
        let mut by_status = BTreeMap::<&str, usize>::new();
        for r in &self.rows {
            *by_status.entry(r.status.as_str()).or_default() += 1;
        }
        let mut metrics = Map::new();
        for (j, name) in COLUMNS.iter().enumerate() {
            let mut v: Vec<f64> = self.rows.iter().filter_map(|r| r.metrics[j]).collect();
            v.sort_by(f64::total_cmp);
            let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
            let stats = if v.is_empty() {
                json!({"count": 0})
            } else {
                json!({
                    "count": v.len(),
                    "min": v[0],
                    "q1": q(0.25),
                    "median": q(0.5),
                    "q3": q(0.75),
                    "max": v[v.len() - 1],
                    "mean": v.iter().sum::<f64>() / v.len() as f64,
                })
            };
            metrics.insert(name.to_string(), stats);
        }
        let per_controller: Vec<Value> = p
            .controllers
            .iter()
            .map(|(label, _)| {
                let rs: Vec<&Row> = self.rows.iter().filter(|r| &r.variant == label).collect();
                let conv = rs.iter().filter(|r| r.metrics[0] == Some(1.0)).count();
                json!({
                    "label": label,
                    "runs": rs.len(),
                    "converged": conv,
                    "fraction_converged": if rs.is_empty() { 0.0 } else { conv as f64 / rs.len() as f64 },
                })
            })
            .collect();
        json!({
            "spec": spec.path.display().to_string(),
            "scenarios": self.rows.len(),
            "by_status": by_status,
            "converged": self.converged,
            "fraction_converged": self.converged as f64 / self.rows.len().max(1) as f64,
            "controllers": per_controller,
            "metrics": metrics,
            "settings": {
                "tolerance": p.settings.tolerance,
                "settling_band": p.settings.settling_band,
                "sliding_tolerance": p.settings.sliding_tolerance,
                "region": p.settings.region,
            },
            "run": {
                "threads": threads,
                "ran_now": o.ran,
                "wall_s": o.wall,
                "runs_per_s": if o.wall > 0.0 { o.ran as f64 / o.wall } else { 0.0 },
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::split_csv;

    #[test]
    fn splits_quoted_fields() {
        assert_eq!(
            split_csv("1,\"a,b\",\"x \"\"y\"\"\",\n"),
            ["1", "a,b", "x \"y\"", ""]
        );
    }
}
