//! `tsfmu export [MODEL.toml] [--design design.json] --out DIR`: one FMU per kind of build.rs's
//! list (packaged by [`crate::package::fmu`]) and the closed loop as an SSP.

use super::load_model;
use crate::package::fmu::Packaged;
use crate::package::registry::FmuKind;
use crate::package::{atomic, registry, ssp};
use anyhow::{bail, Context, Result};
use controller_model::{published_design, ControllerData};
use model_description::{ExportInputs, Exported};
use std::path::{Path, PathBuf};
use ts_model::TsModel;

#[derive(clap::Args)]
pub struct ExportArgs {
    /// The TS model file (TOML); default: the paper's example (59)-(62).
    pub model: Option<PathBuf>,
    /// The design file (from `tsfmu design`) made for this model file. Default: the model's
    /// published gains if it has them, else a design is run with the default options.
    #[arg(long)]
    pub design: Option<PathBuf>,
    /// Folder to write controller.fmu, plant.fmu and closed_loop.ssp into (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Prebuilt binaries of other platforms to pack next to the embedded linux64 one, laid out as
    /// DIR/<FMI platform>/<modelIdentifier>.<ext> (win64/tsfmu_controller.dll,
    /// darwin64/tsfmu_plant.dylib, ...); each is checked first (src/package/binaries.rs).
    #[arg(long, value_name = "DIR")]
    pub binaries: Option<PathBuf>,
    /// Export the gains of --design even when its certificate does not prove them (hand-edited
    /// gains, a failed or missing report); a `tsfmu: warning:` line says why.
    #[arg(long)]
    pub allow_uncertified: bool,
}

/// The design file bytes to ship and a sentence saying where the gains came from.
fn choose_design(model: &TsModel, design: Option<&Path>) -> Result<(Vec<u8>, String, String)> {
    if let Some(p) = design {
        let bytes = ts_model::regular_file::read_regular(p, ts_model::regular_file::MAX_FILE_BYTES)
            .with_context(|| format!("cannot read design file {}", p.display()))?;
        let origin = p.display().to_string();
        return Ok((bytes, format!("gains from {origin}"), origin));
    }
    if let Some(file) = published_design(model) {
        let how = format!(
            "gains: the published gains of model {} (no design run, not certified by tsfmu; \
             `tsfmu design --use-published-gains` verifies them)",
            model.name
        );
        return Ok((
            controller_model::design_json(&file),
            how,
            "the published gains".into(),
        ));
    }
    let d = ts_design::design(model, &ts_design::DesignOptions::default())
        .with_context(|| format!("designing the controller for model {}", model.name))?;
    if !d.passed() {
        bail!(
            "the design for model {} failed: {}",
            model.name,
            d.failures.join("; ")
        );
    }
    let how = format!(
        "gains: model {} has no published gains, designed now with the default options \
         (lambda = {})",
        model.name, d.lambda
    );
    Ok((
        controller_model::design_json(&d.file),
        how,
        "the design run by export".into(),
    ))
}

/// Write DIR/<kind>.fmu for every FMU kind the inputs make (the plant only if the model has
/// one), and with the controller and the plant DIR/closed_loop.ssp.
pub fn run(args: &ExportArgs) -> Result<()> {
    crate::interrupt::install()?;
    let model = load_model(args.model.as_ref())?;
    let model_origin = args
        .model
        .as_ref()
        .map_or("the built-in paper example".to_string(), |p| {
            p.display().to_string()
        });
    let (design_bytes, how, design_origin) = choose_design(&model, args.design.as_deref())?;
    let ctrl =
        ControllerData::from_bytes(&model.source, &model_origin, &design_bytes, &design_origin)?;
    if let Some(p) = &args.design {
        if let Err(why) = super::certified::check(&ctrl.design) {
            if !args.allow_uncertified {
                bail!(
                    "design file {}: its gains are not the certified ones: {why} \
                     (--allow-uncertified exports them anyway)",
                    p.display()
                );
            }
            eprintln!(
                "tsfmu: warning: design file {}: exporting uncertified gains: {why}",
                p.display()
            );
        }
    }
    let inputs = ExportInputs {
        model_toml: &model.source,
        model_origin: &model_origin,
        design_json: &design_bytes,
        design_origin: &design_origin,
    };
    let fmus = package_all(&inputs, args.binaries.as_deref())?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create the output folder {}", args.out.display()))?;
    println!("{how}");
    // The FMUs and the SSP are one set: renamed into place only when all are written.
    let mut set = atomic::FileSet::new();
    for (kind, fmu) in &fmus {
        match fmu {
            Exported::Ready(bytes) => {
                let path = args.out.join(format!("{}.fmu", kind.file_stem));
                set.stage(&path, bytes)?;
                println!("wrote {} ({} bytes)", path.display(), bytes.len());
            }
            Exported::Absent(why) => println!("{why}: no {}.fmu", kind.file_stem),
        }
    }
    let ready = |id: &str| {
        fmus.iter().find_map(|(k, f)| match f {
            Exported::Ready(bytes) if k.model_identifier == id => Some(bytes),
            _ => None,
        })
    };
    let loop_fmus = (
        ready(controller_model::MODEL_IDENTIFIER),
        ready(plant_model::MODEL_IDENTIFIER),
    );
    if let (Some(controller), Some(plant)) = loop_fmus {
        // Both FMUs wired as the built-in master couples them (src/package/ssp.rs).
        let ssp = ssp::closed_loop_ssp(controller, plant, &[], &[])?;
        let path = args.out.join("closed_loop.ssp");
        set.stage(&path, &ssp)?;
        println!("wrote {} ({} bytes)", path.display(), ssp.len());
    }
    set.commit()
}

/// Every kind of build.rs's list packaged, in its order, with the `--binaries` of other
/// platforms; binaries for a kind the inputs make no FMU of are an error.
fn package_all(
    inputs: &ExportInputs,
    binaries: Option<&Path>,
) -> Result<Vec<(&'static FmuKind, Packaged)>> {
    let mut extra = match binaries {
        Some(dir) => crate::package::binaries::load(dir, &registry::identifiers())?,
        None => Default::default(),
    };
    let mut fmus = Vec::new();
    for kind in &registry::FMU_KINDS {
        let extra = extra.remove(kind.model_identifier).unwrap_or_default();
        let names: Vec<String> = extra.iter().map(|(n, _)| n.clone()).collect();
        let fmu = (kind.package)(inputs, kind.binary, extra)?;
        if let Exported::Absent(why) = &fmu {
            if !names.is_empty() {
                bail!(
                    "--binaries holds {} binaries ({}), but {why}",
                    kind.file_stem,
                    names.join(", ")
                );
            }
        }
        fmus.push((kind, fmu));
    }
    Ok(fmus)
}
