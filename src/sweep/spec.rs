//! The sweep specification (SPEC.toml): which FMUs, how to run them, what varies, what is
//! measured. Parsed whole and checked before anything runs; every error is one line naming the
//! file and the field (`docs/sweeps.md` lists the fields).

mod raw;
mod vary;

use raw::{RawControllers, RawExport, RawFmus, RawMetrics, RawPlots, RawSampling, RawSet, RawSpec};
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

/// A field's error before the file name is put in front: (field, message).
type FieldError = (String, String);

fn fe(field: &str, msg: impl Into<String>) -> FieldError {
    (field.to_string(), msg.into())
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
        let base = path.parent().unwrap_or(Path::new("")).to_path_buf();
        Spec::from_raw(raw, &base, path)
            .map_err(|(field, msg)| SpecError(format!("{shown}: {field}: {msg}")))
    }

    /// The checks in the order of the file's sections, so the first error is the same as ever.
    fn from_raw(raw: RawSpec, base: &Path, path: &Path) -> Result<Spec, FieldError> {
        let source = source(raw.fmus, raw.export, base)?;
        let r = &raw.run;
        crate::cosim::master::grid(r.step, r.stop).map_err(|e| fe("run", e.to_string()))?;
        let coupling = r
            .coupling
            .parse()
            .map_err(|e: String| fe("run.coupling", e))?;
        let (method, samples) = sampling(&raw.sampling)?;
        let mut vary = Vec::new();
        for (i, v) in raw.vary.into_iter().enumerate() {
            vary.push(vary::parse_vary(i, v)?);
        }
        let cols = columns(&vary, &raw.set)?;
        if method == Method::Grid {
            check_grid_size(&source, &vary)?;
        }
        for (k, v) in raw.set.plant.iter().chain(raw.set.controller.iter()) {
            if !v.is_finite() {
                return Err(fe(&format!("set.{k}"), format!("must be finite, got {v}")));
            }
        }
        let metrics = metrics(raw.metrics)?;
        check_plots(&raw.plots, &cols)?;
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
            metrics,
            map: raw.plots.map,
            panels: raw.plots.panels,
            title: raw.plots.title,
        })
    }
}

/// `[fmus]` or `[export]`, paths relative to the spec's folder.
fn source(
    fmus: Option<RawFmus>,
    export: Option<RawExport>,
    base: &Path,
) -> Result<Source, FieldError> {
    let rel = |p: &str| -> PathBuf {
        let p = PathBuf::from(p);
        if p.is_absolute() {
            p
        } else {
            base.join(p)
        }
    };
    match (fmus, export) {
        (Some(_), Some(_)) => Err(fe(
            "fmus",
            "give either [fmus] (existing .fmu files) or [export] (export first), not both",
        )),
        (None, None) => Err(fe(
            "fmus",
            "missing: give [fmus] plant and controller, or [export]",
        )),
        (Some(f), None) => {
            let controllers = match f.controller {
                RawControllers::One(p) => vec![("controller".to_string(), rel(&p))],
                RawControllers::Many(m) => {
                    if m.is_empty() {
                        return Err(fe("fmus.controller", "is an empty table"));
                    }
                    for l in m.keys() {
                        check_label(l).map_err(|e| fe("fmus.controller", e))?;
                    }
                    m.into_iter().map(|(l, p)| (l, rel(&p))).collect()
                }
            };
            Ok(Source::Files {
                plant: rel(&f.plant),
                controllers,
            })
        }
        (None, Some(e)) => {
            let gains = e.gains.unwrap_or_else(|| vec!["published".into()]);
            if gains.is_empty() {
                return Err(fe("export.gains", "is empty"));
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
                return Err(fe("export.gains", "names a gain set twice"));
            }
            Ok(Source::Export {
                model: e.model.as_deref().map(rel),
                gains,
            })
        }
    }
}

/// `[sampling]`: the method and, for random and lhs, the number of scenarios.
fn sampling(s: &RawSampling) -> Result<(Method, usize), FieldError> {
    let method = match s.method.as_str() {
        "grid" => Method::Grid,
        "random" => Method::Random,
        "lhs" => Method::Lhs,
        m => {
            return Err(fe(
                "sampling.method",
                format!("unknown method `{m}` (expected grid, random or lhs)"),
            ))
        }
    };
    let samples = match (method, s.samples) {
        (Method::Grid, Some(_)) => {
            return Err(fe(
                "sampling.samples",
                "is for random and lhs; grid runs every combination",
            ))
        }
        (Method::Grid, None) => 0,
        (_, None) => {
            return Err(fe(
                "sampling.samples",
                "missing: random and lhs need the number of scenarios",
            ))
        }
        (_, Some(n)) if n < 1 || n as u64 > MAX_SCENARIOS as u64 => {
            return Err(fe(
                "sampling.samples",
                format!("must be in 1..={MAX_SCENARIOS}, got {n}"),
            ))
        }
        (_, Some(n)) => n as usize,
    };
    Ok((method, samples))
}

/// The varied columns: each varied once and not also fixed in `[set]`.
fn columns(vary: &[Vary], set: &RawSet) -> Result<Vec<String>, FieldError> {
    let mut cols: Vec<String> = Vec::new();
    for v in vary {
        let c = v.column();
        if cols.contains(&c) {
            return Err(fe(&v.field, format!("`{c}` is varied twice")));
        }
        let fixed = match v.role {
            Role::Plant => &set.plant,
            Role::Controller => &set.controller,
        };
        if fixed.contains_key(&v.name) {
            return Err(fe(
                &v.field,
                format!("`{c}` is also fixed in [set.{}]", v.role.as_str()),
            ));
        }
        cols.push(c);
    }
    Ok(cols)
}

fn check_grid_size(source: &Source, vary: &[Vary]) -> Result<(), FieldError> {
    let mut n: usize = match source {
        Source::Files { controllers, .. } => controllers.len(),
        Source::Export { gains, .. } => gains.len(),
    };
    for v in vary {
        if let Values::Discrete(d) = &v.values {
            n = n.saturating_mul(d.len());
        }
    }
    if n > MAX_SCENARIOS {
        return Err(fe(
            "vary",
            format!("the grid has {n} scenarios (more than {MAX_SCENARIOS})"),
        ));
    }
    Ok(())
}

fn metrics(m: RawMetrics) -> Result<Metrics, FieldError> {
    for (f, v) in [
        ("metrics.tolerance", m.tolerance),
        ("metrics.settling_band", m.settling_band),
        ("metrics.sliding_tolerance", m.sliding_tolerance),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(fe(f, format!("must be a positive number, got {v}")));
        }
    }
    if let Some(reg) = &m.region {
        for (i, [lo, hi]) in reg.iter().enumerate() {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(fe(
                    &format!("metrics.region[{}]", i + 1),
                    format!("needs finite low < high, got [{lo}, {hi}]"),
                ));
            }
        }
    }
    Ok(Metrics {
        tolerance: m.tolerance,
        settling_band: m.settling_band,
        sliding_tolerance: m.sliding_tolerance,
        region: m.region,
    })
}

/// `[plots]` names varied columns only.
fn check_plots(plots: &RawPlots, cols: &[String]) -> Result<(), FieldError> {
    let all_cols = |c: &str| cols.iter().any(|x| x == c);
    if let Some(map) = &plots.map {
        for (i, c) in map.iter().enumerate() {
            if !all_cols(c) {
                return Err(fe(
                    &format!("plots.map[{}]", i + 1),
                    format!(
                        "`{c}` is not a varied column (varied: {})",
                        list_or_none(cols)
                    ),
                ));
            }
        }
        if map[0] == map[1] {
            return Err(fe("plots.map", "names the same column twice"));
        }
    }
    if let Some(p) = &plots.panels {
        if !all_cols(p) {
            return Err(fe(
                "plots.panels",
                format!(
                    "`{p}` is not a varied column (varied: {})",
                    list_or_none(cols)
                ),
            ));
        }
    }
    Ok(())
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
