//! Before any run: the FMUs (given, or exported into DIR/fmus), every name and value of the spec
//! checked against the FMUs' modelDescription, the region, and the plan file for the Dask path.

use super::metrics::Settings;
use super::plan::Scenario;
use super::spec::{Role, Source, Spec, SpecError};
use super::table::Layout;
use crate::cosim::master;
use crate::cosim::slave::Fmu;
use crate::package::fmu::fmu_bytes;
use anyhow::{Context, Result};
use controller_model::{design_json, published_design, ControllerData};
use plant_model::PlantData;
use serde_json::{json, Value};
use std::io::Read;
use std::path::{Path, PathBuf};
use ts_model::TsModel;

pub struct Prepared {
    pub plant: PathBuf,
    /// (label, path), in the table's order.
    pub controllers: Vec<(String, PathBuf)>,
    /// Per controller: its design's `report.certificate` (for the region-of-attraction estimate
    /// in the success map), when the sweep exported it.
    pub certificates: Vec<Option<Value>>,
    pub settings: Settings,
    /// Exported FMUs not yet in place: staged (the paths above are the staged files) until the
    /// whole spec has been checked, so that a refused spec leaves no FMU behind.
    pending: Option<(crate::package::atomic::FileSet, PathBuf, Vec<PathBuf>)>,
}

impl Prepared {
    /// The plant and every controller, each opened by `open(role, path)`.
    pub fn open_fmus<F>(
        &self,
        open: impl Fn(&'static str, &Path) -> Result<F>,
    ) -> Result<(F, Vec<F>)> {
        let plant = open("plant", &self.plant)?;
        let controllers = self
            .controllers
            .iter()
            .map(|(_, path)| open("controller", path));
        Ok((plant, controllers.collect::<Result<_>>()?))
    }

    /// Moves exported FMUs into DIR/fmus (after the checks).
    pub fn commit(&mut self) -> Result<()> {
        if let Some((set, plant, ctrls)) = self.pending.take() {
            set.commit()?;
            self.plant = plant;
            for (c, p) in self.controllers.iter_mut().zip(ctrls) {
                c.1 = p;
            }
        }
        Ok(())
    }
}

fn spec_err(spec: &Spec, field: &str, msg: impl std::fmt::Display) -> anyhow::Error {
    SpecError(format!("{}: {field}: {msg}", spec.path.display())).into()
}

/// The FMUs to run, exported first if the spec says so; checked, with the region.
pub fn prepare(spec: &Spec, out: &Path) -> Result<Prepared> {
    let (plant, controllers, certificates, model, pending) = match &spec.source {
        Source::Files { plant, controllers } => (
            plant.clone(),
            controllers.clone(),
            vec![None; controllers.len()],
            None,
            None,
        ),
        Source::Export { model, gains } => {
            let e = export(spec, model.as_deref(), gains, out)?;
            (
                e.plant_staged,
                e.controllers_staged,
                e.certificates,
                Some(e.model),
                Some((e.set, e.plant, e.controllers)),
            )
        }
    };
    let plant_fmu = Fmu::open("plant", &plant).map_err(|e| spec_err(spec, "fmus.plant", e))?;
    for (label, path) in &controllers {
        let field = format!("fmus.controller.{label}");
        let c = Fmu::open("controller", path).map_err(|e| spec_err(spec, &field, e))?;
        master::check_links(
            (plant_fmu.label(), plant_fmu.variables()),
            (c.label(), c.variables()),
        )
        .map_err(|e| spec_err(spec, &field, e))?;
        for (name, v) in &spec.set_controller {
            c.check_start_values(&[(name.clone(), *v)])
                .map_err(|e| spec_err(spec, &format!("set.controller.{name}"), e))?;
        }
    }
    for (name, v) in &spec.set_plant {
        plant_fmu
            .check_start_values(&[(name.clone(), *v)])
            .map_err(|e| spec_err(spec, &format!("set.plant.{name}"), e))?;
    }
    let nx = plant_fmu
        .variables()
        .outputs
        .iter()
        .filter(|(n, _)| crate::cosim::trajectory::index_of(n, "x").is_some())
        .count();
    let region = match (&spec.metrics.region, model) {
        (Some(r), _) => Some(r.clone()),
        (None, Some(m)) => m.region.map(|r| r.x),
        (None, None) => model_in_fmu(&plant)?.and_then(|m| m.region.map(|r| r.x)),
    };
    if let Some(r) = &region {
        if r.len() != nx {
            return Err(spec_err(
                spec,
                "metrics.region",
                format!("has {} intervals, the plant has {nx} states x[i]", r.len()),
            ));
        }
    }
    Ok(Prepared {
        plant,
        controllers,
        certificates,
        settings: Settings {
            tolerance: spec.metrics.tolerance,
            settling_band: spec.metrics.settling_band,
            sliding_tolerance: spec.metrics.sliding_tolerance,
            region,
        },
        pending,
    })
}

/// The model file a tsfmu FMU carries (`resources/model.toml`), if any.
fn model_in_fmu(path: &Path) -> Result<Option<TsModel>> {
    let file =
        std::fs::File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
    let mut zip = zip::ZipArchive::new(file)
        .with_context(|| format!("{} is not a ZIP archive", path.display()))?;
    let Ok(entry) = zip.by_name("resources/model.toml") else {
        return Ok(None);
    };
    let mut text = String::new();
    entry
        .take(ts_model::regular_file::MAX_FILE_BYTES)
        .read_to_string(&mut text)
        .with_context(|| format!("{}: resources/model.toml", path.display()))?;
    let origin = format!("{}:resources/model.toml", path.display());
    Ok(Some(ts_model::file::parse_model(&text, &origin)?))
}

struct Exported {
    set: crate::package::atomic::FileSet,
    plant: PathBuf,
    plant_staged: PathBuf,
    controllers: Vec<PathBuf>,
    controllers_staged: Vec<(String, PathBuf)>,
    certificates: Vec<Option<Value>>,
    model: TsModel,
}

/// Exports the plant and one controller per gain set into `out/fmus/`.
fn export(spec: &Spec, model: Option<&Path>, gains: &[String], out: &Path) -> Result<Exported> {
    let model_path = model.map(Path::to_path_buf);
    let m =
        crate::load_model(model_path.as_ref()).map_err(|e| spec_err(spec, "export.model", e))?;
    let origin = model.map_or("the built-in paper example".to_string(), |p| {
        p.display().to_string()
    });
    if m.plant.is_none() {
        return Err(spec_err(
            spec,
            "export.model",
            format!("model {} has no [plant] section: nothing to sweep", m.name),
        ));
    }
    let dir = out.join("fmus");
    std::fs::create_dir_all(&dir)
        .with_context(|| format!("cannot create the output folder {}", dir.display()))?;
    let mut set = crate::package::atomic::FileSet::new();
    let plant = PlantData::from_text(&m.source, &origin)?;
    let plant_path = dir.join("plant.fmu");
    let plant_staged = set.stage(
        &plant_path,
        &fmu_bytes(&plant, crate::package::registry::plant())?,
    )?;
    let mut controllers = Vec::new();
    let mut finals = Vec::new();
    let mut certs = Vec::new();
    for g in gains {
        let field = format!("export.gains ({g})");
        let (label, file_bytes, cert) = gain_set(spec, &m, g, &field)?;
        if controllers
            .iter()
            .any(|(l, _): &(String, PathBuf)| *l == label)
        {
            return Err(spec_err(
                spec,
                "export.gains",
                format!("two gain sets are labelled `{label}`"),
            ));
        }
        let data = ControllerData::from_bytes(&m.source, &origin, &file_bytes, g)
            .map_err(|e| spec_err(spec, &field, e))?;
        let path = dir.join(format!("controller_{label}.fmu"));
        let staged = set.stage(
            &path,
            &fmu_bytes(&data, crate::package::registry::controller())?,
        )?;
        controllers.push((label, staged));
        finals.push(path);
        certs.push(cert);
    }
    Ok(Exported {
        set,
        plant: plant_path,
        plant_staged,
        controllers: finals,
        controllers_staged: controllers,
        certificates: certs,
        model: m,
    })
}

/// The label, design file bytes and certificate of gain set `g` (`published`, `designed` or a
/// design.json path); `field` names it in errors.
fn gain_set(
    spec: &Spec,
    m: &TsModel,
    g: &str,
    field: &str,
) -> Result<(String, Vec<u8>, Option<Value>)> {
    Ok(match g {
        "published" => {
            let file = published_design(m).ok_or_else(|| {
                spec_err(
                    spec,
                    field,
                    format!("model {} has no [published] gains", m.name),
                )
            })?;
            // The FMU holds the published gains exactly as `tsfmu export` ships them; the
            // certificate of the same G1, G2, K comes from `design --use-published-gains`.
            let opts = ts_design::DesignOptions {
                use_published_gains: true,
                ..Default::default()
            };
            let cert = ts_design::design(m, &opts)
                .ok()
                .and_then(|d| d.file.report.get("certificate").cloned());
            ("published".to_string(), design_json(&file), cert)
        }
        "designed" => {
            let d = ts_design::design(m, &ts_design::DesignOptions::default())
                .map_err(|e| spec_err(spec, field, e))?
                .require_passed()
                .map_err(|e| spec_err(spec, field, e))?;
            let cert = d.file.report.get("certificate").cloned();
            ("designed".to_string(), design_json(&d.file), cert)
        }
        path => {
            let p = Path::new(path);
            let bytes =
                ts_model::regular_file::read_regular(p, ts_model::regular_file::MAX_FILE_BYTES)
                    .map_err(|e| spec_err(spec, field, format!("cannot read {path}: {e}")))?;
            let cert = serde_json::from_slice::<Value>(&bytes)
                .ok()
                .and_then(|v| v.pointer("/report/certificate").cloned());
            let stem = p
                .file_stem()
                .map_or("design".into(), |s| s.to_string_lossy().to_string());
            (stem, bytes, cert)
        }
    })
}

/// Every value the plan sets, checked against the FMUs (exists, settable, fits its type).
pub fn validate_values(spec: &Spec, p: &Prepared, plan: &[Scenario]) -> Result<()> {
    let (plant, ctrls) = p.open_fmus(Fmu::open)?;
    for (i, v) in spec.vary.iter().enumerate() {
        let mut vals: Vec<f64> = plan.iter().map(|s| s.values[i]).collect();
        vals.sort_by(f64::total_cmp);
        vals.dedup();
        let field = format!("{} ({})", v.field, v.column());
        let fmus: Vec<&Fmu> = match v.role {
            Role::Plant => vec![&plant],
            Role::Controller => ctrls.iter().collect(),
        };
        for f in fmus {
            for x in &vals {
                f.check_start_values(&[(v.name.clone(), *x)])
                    .map_err(|e| spec_err(spec, &field, e))?;
            }
        }
    }
    Ok(())
}

fn abs(p: &Path) -> String {
    std::path::absolute(p)
        .unwrap_or_else(|_| p.to_path_buf())
        .display()
        .to_string()
}

/// DIR/plan.json: everything the Dask path needs to run the same scenarios with the same calls.
pub fn write_plan(
    spec: &Spec,
    p: &Prepared,
    layout: &Layout,
    plan: &[Scenario],
    out: &Path,
) -> Result<PathBuf> {
    let pairs =
        |v: &[(String, f64)]| -> Vec<Value> { v.iter().map(|(n, x)| json!([n, x])).collect() };
    let value = json!({
        "format": 1,
        "spec": abs(&spec.path),
        "step": spec.step,
        "stop": spec.stop,
        "coupling": match spec.coupling {
            crate::cosim::Coupling::GaussSeidel => "gauss-seidel",
            crate::cosim::Coupling::Jacobi => "jacobi",
        },
        "metrics": {
            "tolerance": p.settings.tolerance,
            "settling_band": p.settings.settling_band,
            "sliding_tolerance": p.settings.sliding_tolerance,
            "region": p.settings.region,
        },
        "plant": abs(&p.plant),
        "controllers": p.controllers.iter().map(|(l, c)| json!({"label": l, "path": abs(c)})).collect::<Vec<_>>(),
        "set": {"plant": pairs(&spec.set_plant), "controller": pairs(&spec.set_controller)},
        "vary": spec.vary.iter().map(|v| json!({"fmu": v.role.as_str(), "name": v.name, "column": v.column()})).collect::<Vec<_>>(),
        "header": layout.header(),
        "scenarios": plan.iter().map(|s| {
            let mut row = vec![json!(s.id), json!(s.variant)];
            row.extend(s.values.iter().map(|v| json!(v)));
            row
        }).collect::<Vec<_>>(),
    });
    let path = out.join("plan.json");
    crate::package::atomic::write(&path, (serde_json::to_string(&value)? + "\n").as_bytes())?;
    Ok(path)
}
