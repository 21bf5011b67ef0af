//! The sweep specification (SPEC.toml): which FMUs, how to run them, what varies, what is
//! measured. Parsed whole and checked before anything runs; every error is one line naming the
//! file and the field (`docs/sweeps.md` lists the fields).

use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A bad spec: refused before any run (exit 2).
#[derive(Debug)]
pub struct SpecError(pub String);

impl std::fmt::Display for SpecError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for SpecError {}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct RawSpec {
    fmus: Option<RawFmus>,
    export: Option<RawExport>,
    #[serde(default)]
    run: RawRun,
    #[serde(default)]
    set: RawSet,
    #[serde(default)]
    vary: Vec<RawVary>,
    #[serde(default)]
    sampling: RawSampling,
    #[serde(default)]
    metrics: RawMetrics,
    #[serde(default)]
    plots: RawPlots,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct RawFmus {
    plant: String,
    controller: RawControllers,
}

#[derive(Deserialize, Debug)]
#[serde(untagged)]
enum RawControllers {
    One(String),
    /// label -> path, in the file's order of labels sorted (BTreeMap): labels are the column.
    Many(BTreeMap<String, String>),
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct RawExport {
    model: Option<String>,
    gains: Option<Vec<String>>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct RawRun {
    #[serde(default = "default_step")]
    step: f64,
    #[serde(default = "default_stop")]
    stop: f64,
    #[serde(default = "default_coupling")]
    coupling: String,
}

fn default_step() -> f64 {
    1e-3
}
fn default_stop() -> f64 {
    10.0
}
fn default_coupling() -> String {
    "gauss-seidel".into()
}

impl Default for RawRun {
    fn default() -> Self {
        RawRun {
            step: default_step(),
            stop: default_stop(),
            coupling: default_coupling(),
        }
    }
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct RawSet {
    #[serde(default)]
    plant: BTreeMap<String, f64>,
    #[serde(default)]
    controller: BTreeMap<String, f64>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct RawVary {
    fmu: String,
    name: String,
    values: Option<Vec<f64>>,
    range: Option<Vec<f64>>,
    points: Option<i64>,
    distribution: Option<String>,
    low: Option<f64>,
    high: Option<f64>,
    mean: Option<f64>,
    std: Option<f64>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct RawSampling {
    #[serde(default = "default_method")]
    method: String,
    samples: Option<i64>,
    #[serde(default)]
    seed: u64,
}

fn default_method() -> String {
    "grid".into()
}

impl Default for RawSampling {
    fn default() -> Self {
        RawSampling {
            method: default_method(),
            samples: None,
            seed: 0,
        }
    }
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct RawMetrics {
    #[serde(default = "default_tolerance")]
    tolerance: f64,
    #[serde(default = "default_band")]
    settling_band: f64,
    #[serde(default = "default_sliding")]
    sliding_tolerance: f64,
    region: Option<Vec<[f64; 2]>>,
}

fn default_tolerance() -> f64 {
    1e-3
}
fn default_band() -> f64 {
    0.02
}
fn default_sliding() -> f64 {
    1e-6
}

impl Default for RawMetrics {
    fn default() -> Self {
        RawMetrics {
            tolerance: default_tolerance(),
            settling_band: default_band(),
            sliding_tolerance: default_sliding(),
            region: None,
        }
    }
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct RawPlots {
    map: Option<[String; 2]>,
    panels: Option<String>,
    title: Option<String>,
}

/// Which FMU a variable belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    Plant,
    Controller,
}

impl Role {
    pub fn as_str(self) -> &'static str {
        match self {
            Role::Plant => "plant",
            Role::Controller => "controller",
        }
    }
}

/// Where the FMUs come from.
#[derive(Clone, Debug)]
pub enum Source {
    /// Existing .fmu files: the plant and one or more labelled controllers.
    Files {
        plant: PathBuf,
        controllers: Vec<(String, PathBuf)>,
    },
    /// Exported first, in-process: the model (None = the embedded paper example) and the gain
    /// sets (`published`, `designed`, or a design.json path).
    Export {
        model: Option<PathBuf>,
        gains: Vec<String>,
    },
}

/// How a varied quantity takes its values.
#[derive(Clone, Debug, PartialEq)]
pub enum Values {
    /// A finite list (`values`, or `range` with `points`): crossed by `grid`, chosen by the others.
    Discrete(Vec<f64>),
    Uniform {
        low: f64,
        high: f64,
    },
    Normal {
        mean: f64,
        std: f64,
    },
    LogUniform {
        low: f64,
        high: f64,
    },
}

#[derive(Clone, Debug)]
pub struct Vary {
    /// `vary[i]` in messages.
    pub field: String,
    pub role: Role,
    pub name: String,
    pub values: Values,
}

impl Vary {
    /// The table column: `plant.x0[1]`.
    pub fn column(&self) -> String {
        format!("{}.{}", self.role.as_str(), self.name)
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    Grid,
    Random,
    Lhs,
}

#[derive(Clone, Debug)]
pub struct Metrics {
    pub tolerance: f64,
    pub settling_band: f64,
    pub sliding_tolerance: f64,
    pub region: Option<Vec<[f64; 2]>>,
}

#[derive(Clone, Debug)]
pub struct Spec {
    pub path: PathBuf,
    pub source: Source,
    pub step: f64,
    pub stop: f64,
    pub coupling: crate::cosim::Coupling,
    pub set_plant: Vec<(String, f64)>,
    pub set_controller: Vec<(String, f64)>,
    pub vary: Vec<Vary>,
    pub method: Method,
    pub samples: usize,
    pub seed: u64,
    pub metrics: Metrics,
    pub map: Option<[String; 2]>,
    pub panels: Option<String>,
    pub title: Option<String>,
}

/// Scenarios above this are refused (a typo in `points` should not plan a billion runs).
pub const MAX_SCENARIOS: usize = 10_000_000;

fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

impl Spec {
    pub fn load(path: &Path) -> Result<Spec, SpecError> {
        let shown = path.display().to_string();
        let text = ts_model::regular_file::read_regular_to_string(
            path,
            ts_model::regular_file::MAX_FILE_BYTES,
        )
        .map_err(|e| SpecError(format!("cannot read sweep spec {shown}: {e}")))?;
        Spec::parse(&text, path)
    }

    pub fn parse(text: &str, path: &Path) -> Result<Spec, SpecError> {
        let shown = path.display().to_string();
        let raw: RawSpec = toml::from_str(text).map_err(|e| {
            let at = e
                .span()
                .map(|s| format!(" (line {})", line_of(text, s.start)))
                .unwrap_or_default();
            SpecError(format!(
                "{shown}{at}: {}",
                e.message().lines().next().unwrap_or("invalid TOML")
            ))
        })?;
        let err = |field: &str, msg: String| SpecError(format!("{shown}: {field}: {msg}"));
        let base = path.parent().unwrap_or(Path::new("")).to_path_buf();
        let rel = |p: &str| -> PathBuf {
            let p = PathBuf::from(p);
            if p.is_absolute() {
                p
            } else {
                base.join(p)
            }
        };

        let source =
            match (raw.fmus, raw.export) {
                (Some(_), Some(_)) => return Err(err(
                    "fmus",
                    "give either [fmus] (existing .fmu files) or [export] (export first), not both"
                        .into(),
                )),
                (None, None) => {
                    return Err(err(
                        "fmus",
                        "missing: give [fmus] plant and controller, or [export]".into(),
                    ))
                }
                (Some(f), None) => {
                    let controllers = match f.controller {
                        RawControllers::One(p) => vec![("controller".to_string(), rel(&p))],
                        RawControllers::Many(m) => {
                            if m.is_empty() {
                                return Err(err("fmus.controller", "is an empty table".into()));
                            }
                            for l in m.keys() {
                                check_label(l).map_err(|e| err("fmus.controller", e))?;
                            }
                            m.into_iter().map(|(l, p)| (l, rel(&p))).collect()
                        }
                    };
                    Source::Files {
                        plant: rel(&f.plant),
                        controllers,
                    }
                }
                (None, Some(e)) => {
                    let gains = e.gains.unwrap_or_else(|| vec!["published".into()]);
                    if gains.is_empty() {
                        return Err(err("export.gains", "is empty".into()));
                    }
                    let gains: Vec<String> = gains
                        .into_iter()
                        .map(|g: String| {
                            if g == "published" || g == "designed" {
                                g
                            } else {
                                rel(&g).display().to_string()
                            }
                        })
                        .collect();
                    let mut seen = gains.clone();
                    seen.sort();
                    seen.dedup();
                    if seen.len() != gains.len() {
                        return Err(err("export.gains", "names a gain set twice".into()));
                    }
                    Source::Export {
                        model: e.model.as_deref().map(rel),
                        gains,
                    }
                }
            };

        let r = &raw.run;
        crate::cosim::master::grid(r.step, r.stop).map_err(|e| err("run", e.to_string()))?;
        let coupling = r
            .coupling
            .parse()
            .map_err(|e: String| err("run.coupling", e))?;

        let method = match raw.sampling.method.as_str() {
            "grid" => Method::Grid,
            "random" => Method::Random,
            "lhs" => Method::Lhs,
            m => {
                return Err(err(
                    "sampling.method",
                    format!("unknown method `{m}` (expected grid, random or lhs)"),
                ))
            }
        };
        let samples = match (method, raw.sampling.samples) {
            (Method::Grid, Some(_)) => {
                return Err(err(
                    "sampling.samples",
                    "is for random and lhs; grid runs every combination".into(),
                ))
            }
            (Method::Grid, None) => 0,
            (_, None) => {
                return Err(err(
                    "sampling.samples",
                    "missing: random and lhs need the number of scenarios".into(),
                ))
            }
            (_, Some(n)) if n < 1 || n as u64 > MAX_SCENARIOS as u64 => {
                return Err(err(
                    "sampling.samples",
                    format!("must be in 1..={MAX_SCENARIOS}, got {n}"),
                ))
            }
            (_, Some(n)) => n as usize,
        };

        let mut vary = Vec::new();
        for (i, v) in raw.vary.into_iter().enumerate() {
            vary.push(parse_vary(i, v).map_err(|(f, m)| err(&f, m))?);
        }
        let mut cols: Vec<String> = Vec::new();
        for v in &vary {
            let c = v.column();
            if cols.contains(&c) {
                return Err(err(&v.field, format!("`{c}` is varied twice")));
            }
            let set = match v.role {
                Role::Plant => &raw.set.plant,
                Role::Controller => &raw.set.controller,
            };
            if set.contains_key(&v.name) {
                return Err(err(
                    &v.field,
                    format!("`{c}` is also fixed in [set.{}]", v.role.as_str()),
                ));
            }
            cols.push(c);
        }
        if method == Method::Grid {
            let mut n: usize = match &source {
                Source::Files { controllers, .. } => controllers.len(),
                Source::Export { gains, .. } => gains.len(),
            };
            for v in &vary {
                if let Values::Discrete(d) = &v.values {
                    n = n.saturating_mul(d.len());
                }
            }
            if n > MAX_SCENARIOS {
                return Err(err(
                    "vary",
                    format!("the grid has {n} scenarios (more than {MAX_SCENARIOS})"),
                ));
            }
        }
        for (k, v) in raw.set.plant.iter().chain(raw.set.controller.iter()) {
            if !v.is_finite() {
                return Err(err(&format!("set.{k}"), format!("must be finite, got {v}")));
            }
        }

        let m = raw.metrics;
        for (f, v) in [
            ("metrics.tolerance", m.tolerance),
            ("metrics.settling_band", m.settling_band),
            ("metrics.sliding_tolerance", m.sliding_tolerance),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(err(f, format!("must be a positive number, got {v}")));
            }
        }
        if let Some(reg) = &m.region {
            for (i, [lo, hi]) in reg.iter().enumerate() {
                if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                    return Err(err(
                        &format!("metrics.region[{}]", i + 1),
                        format!("needs finite low < high, got [{lo}, {hi}]"),
                    ));
                }
            }
        }
        let plots = raw.plots;
        let all_cols = |c: &str| cols.iter().any(|x| x == c);
        if let Some(map) = &plots.map {
            for (i, c) in map.iter().enumerate() {
                if !all_cols(c) {
                    return Err(err(
                        &format!("plots.map[{}]", i + 1),
                        format!(
                            "`{c}` is not a varied column (varied: {})",
                            list_or_none(&cols)
                        ),
                    ));
                }
            }
            if map[0] == map[1] {
                return Err(err("plots.map", "names the same column twice".into()));
            }
        }
        if let Some(p) = &plots.panels {
            if !all_cols(p) {
                return Err(err(
                    "plots.panels",
                    format!(
                        "`{p}` is not a varied column (varied: {})",
                        list_or_none(&cols)
                    ),
                ));
            }
        }
        Ok(Spec {
            path: path.to_path_buf(),
            source,
            step: r.step,
            stop: r.stop,
            coupling,
            set_plant: raw.set.plant.into_iter().collect(),
            set_controller: raw.set.controller.into_iter().collect(),
            vary,
            method,
            samples,
            seed: raw.sampling.seed,
            metrics: Metrics {
                tolerance: m.tolerance,
                settling_band: m.settling_band,
                sliding_tolerance: m.sliding_tolerance,
                region: m.region,
            },
            map: plots.map,
            panels: plots.panels,
            title: plots.title,
        })
    }
}

fn list_or_none(v: &[String]) -> String {
    if v.is_empty() {
        "none".into()
    } else {
        v.join(", ")
    }
}

fn check_label(l: &str) -> Result<(), String> {
    if l.is_empty()
        || !l
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        return Err(format!(
            "label `{l}` must be letters, digits, `_` or `-` (it is a table value)"
        ));
    }
    Ok(())
}

fn parse_vary(i: usize, v: RawVary) -> Result<Vary, (String, String)> {
    let field = format!("vary[{}]", i + 1);
    let e = |f: &str, m: String| (format!("{field}.{f}"), m);
    let role = match v.fmu.as_str() {
        "plant" => Role::Plant,
        "controller" => Role::Controller,
        f => {
            return Err(e(
                "fmu",
                format!("unknown FMU `{f}` (expected plant or controller)"),
            ))
        }
    };
    if v.name.trim().is_empty() {
        return Err(e("name", "is empty".into()));
    }
    let given: Vec<&str> = [
        ("values", v.values.is_some()),
        ("range", v.range.is_some()),
        ("distribution", v.distribution.is_some()),
    ]
    .into_iter()
    .filter(|(_, g)| *g)
    .map(|(n, _)| n)
    .collect();
    if given.len() != 1 {
        return Err((
            field.clone(),
            format!(
                "give exactly one of values, range (with points) or distribution (got {})",
                if given.is_empty() {
                    "none".to_string()
                } else {
                    given.join(", ")
                }
            ),
        ));
    }
    let finite = |f: &str, x: f64| {
        if x.is_finite() {
            Ok(x)
        } else {
            Err(e(f, format!("must be finite, got {x}")))
        }
    };
    let need = |f: &str, x: Option<f64>, dist: &str| {
        x.ok_or_else(|| e(f, format!("missing: distribution `{dist}` needs it")))
            .and_then(|x| finite(f, x))
    };
    let unused = |names: &[(&str, bool)]| -> Result<(), (String, String)> {
        for (n, present) in names {
            if *present {
                return Err(e(n, "does not apply here".into()));
            }
        }
        Ok(())
    };
    let values = if let Some(list) = v.values {
        unused(&[
            ("points", v.points.is_some()),
            ("low", v.low.is_some()),
            ("high", v.high.is_some()),
            ("mean", v.mean.is_some()),
            ("std", v.std.is_some()),
        ])?;
        if list.is_empty() {
            return Err(e("values", "is empty".into()));
        }
        for x in &list {
            finite("values", *x)?;
        }
        Values::Discrete(list)
    } else if let Some(r) = v.range {
        unused(&[
            ("low", v.low.is_some()),
            ("high", v.high.is_some()),
            ("mean", v.mean.is_some()),
            ("std", v.std.is_some()),
        ])?;
        let [lo, hi] = r[..] else {
            return Err(e(
                "range",
                format!("needs two numbers [low, high], got {}", r.len()),
            ));
        };
        finite("range", lo)?;
        finite("range", hi)?;
        if lo > hi {
            return Err(e("range", format!("is empty: low {lo} > high {hi}")));
        }
        let n = v.points.ok_or_else(|| {
            e(
                "points",
                "missing: a range needs its number of points".into(),
            )
        })?;
        if n < 1 || (n == 1 && lo != hi) || n > 1_000_000 {
            return Err(e(
                "points",
                format!("must be in 2..=1000000 (or 1 when low = high), got {n}"),
            ));
        }
        if lo == hi && n != 1 {
            return Err(e(
                "range",
                format!("is a single point {lo}: use points = 1"),
            ));
        }
        let n = n as usize;
        // Endpoints exact; interior points lo + k (hi - lo) / (n - 1).
        Values::Discrete(
            (0..n)
                .map(|k| {
                    if k == 0 {
                        lo
                    } else if k + 1 == n {
                        hi
                    } else {
                        lo + k as f64 * (hi - lo) / (n - 1) as f64
                    }
                })
                .collect(),
        )
    } else {
        let dist = v.distribution.unwrap();
        unused(&[("points", v.points.is_some())])?;
        match dist.as_str() {
            "uniform" | "log-uniform" => {
                unused(&[("mean", v.mean.is_some()), ("std", v.std.is_some())])?;
                let low = need("low", v.low, &dist)?;
                let high = need("high", v.high, &dist)?;
                if low >= high {
                    return Err(e("high", format!("must be above low ({low}), got {high}")));
                }
                if dist == "uniform" {
                    Values::Uniform { low, high }
                } else {
                    if low <= 0.0 {
                        return Err(e(
                            "low",
                            format!("must be positive for log-uniform, got {low}"),
                        ));
                    }
                    Values::LogUniform { low, high }
                }
            }
            "normal" => {
                unused(&[("low", v.low.is_some()), ("high", v.high.is_some())])?;
                let mean = need("mean", v.mean, &dist)?;
                let std = need("std", v.std, &dist)?;
                if std <= 0.0 {
                    return Err(e("std", format!("must be positive, got {std}")));
                }
                Values::Normal { mean, std }
            }
            d => {
                return Err(e(
                    "distribution",
                    format!("unknown distribution `{d}` (expected uniform, normal or log-uniform)"),
                ))
            }
        }
    };
    Ok(Vary {
        field,
        role,
        name: v.name.trim().to_string(),
        values,
    })
}
