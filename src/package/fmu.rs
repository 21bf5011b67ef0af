//! The .fmu archive of each FMU kind: modelDescription.xml (rendered from the same `describe`
//! table the binary builds at fmi2Instantiate), `binaries/<platform>/<modelIdentifier>.so`
//! (embedded by build.rs), `resources/` (model.toml, and design.json for the controller) and
//! `documentation/index.html`. The archives are deterministic, so the same inputs give
//! byte-identical files.

use super::zip::{zip_bytes, Entry};
use anyhow::{bail, Context, Result};
use model_description::{
    format_f64, render, ExportInputs, Exported, FmuPackage, Kind, ModelInfo, ScalarVariable,
};

/// FMI 2.0 platform folder of the embedded binaries (build.rs builds them for the host).
pub fn platform() -> Result<&'static str> {
    if cfg!(all(target_os = "linux", target_arch = "x86_64")) {
        Ok("linux64")
    } else {
        bail!("tsfmu export packages Linux x86-64 binaries only (FMI 2.0 platform linux64)")
    }
}

/// The .fmu bytes of one kind from its inputs, or why the kind has none for them
/// ([`Exported::Absent`]); `extra`: binaries of other platforms (archive name, bytes).
pub type Packaged = Exported<Vec<u8>>;

/// [`Packaged`] for the model crate's type `K` (build.rs names it for each kind).
pub fn package_kind<K: FmuPackage>(
    inputs: &ExportInputs,
    binary: &[u8],
    extra: Vec<(String, Vec<u8>)>,
) -> Result<Packaged> {
    Ok(match K::from_inputs(inputs)? {
        Exported::Ready(data) => Exported::Ready(package_data(&data, binary, extra)?),
        Exported::Absent(why) => Exported::Absent(why),
    })
}

/// The .fmu bytes for validated model data (the controller's, a plant's with its `[plant]`)
/// and its binary.
pub fn fmu_bytes<K: FmuPackage>(data: &K, binary: &[u8]) -> Result<Vec<u8>> {
    package_data(data, binary, Vec::new())
}

/// Like [`fmu_bytes`], with binaries of other platforms (archive name, bytes).
fn package_data<K: FmuPackage>(
    data: &K,
    binary: &[u8],
    extra: Vec<(String, Vec<u8>)>,
) -> Result<Vec<u8>> {
    let (info, variables) = data.table()?;
    let intro = data.intro(html);
    let doc = documentation(&info, &variables, &intro, K::READINGS);
    package(&info, &variables, binary, data.resources(), doc, extra)
}

fn package(
    info: &ModelInfo,
    vars: &[ScalarVariable],
    binary: &[u8],
    resources: Vec<(&str, Vec<u8>)>,
    doc: String,
    other_binaries: Vec<(String, Vec<u8>)>,
) -> Result<Vec<u8>> {
    let mut info = info.clone();
    info.generation_date_and_time = generation_date_and_time()?;
    let info = &info;
    let xml = render(info, vars)
        .with_context(|| format!("rendering modelDescription.xml of {}", info.model_name))?;
    let file = |name: String, bytes: Vec<u8>| Entry {
        name,
        bytes,
        executable: false,
    };
    let mut entries = vec![
        file("modelDescription.xml".into(), xml.into_bytes()),
        file("documentation/index.html".into(), doc.into_bytes()),
        Entry {
            name: format!("binaries/{}/{}.so", platform()?, info.model_identifier),
            bytes: binary.to_vec(),
            executable: true,
        },
    ];
    for (name, bytes) in other_binaries {
        entries.push(Entry {
            name,
            bytes,
            executable: true,
        });
    }
    for (name, bytes) in resources {
        entries.push(file(format!("resources/{name}"), bytes));
    }
    zip_bytes(entries)
}

/// `generationDateAndTime` from a fixed source, never the clock, so the same inputs give the same
/// bytes: SOURCE_DATE_EPOCH (reproducible-builds.org) when set, else the commit time of the
/// sources tsfmu was built from (build.rs), else none.
fn generation_date_and_time() -> Result<Option<String>> {
    let epoch = match std::env::var("SOURCE_DATE_EPOCH") {
        Ok(v) => v
            .trim()
            .parse::<i64>()
            .ok()
            .filter(|s| *s >= 0)
            .with_context(|| {
                format!("SOURCE_DATE_EPOCH = {v:?} is not a whole number of seconds since 1970")
            })?,
        Err(_) => match option_env!("TSFMU_COMMIT_EPOCH").and_then(|v| v.parse::<i64>().ok()) {
            Some(s) => s,
            None => return Ok(None),
        },
    };
    Ok(Some(utc_date_time(epoch)))
}

/// Seconds since 1970-01-01 as "YYYY-MM-DDThh:mm:ssZ" (proleptic Gregorian, UTC).
pub fn utc_date_time(epoch: i64) -> String {
    let (days, secs) = (epoch.div_euclid(86_400), epoch.rem_euclid(86_400));
    // Civil date from a day count (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        secs / 3600,
        secs / 60 % 60,
        secs % 60
    )
}

fn html(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// documentation/index.html: what the FMU is and the paper reading it implements (the model
/// crate's `docs` module), then its variables.
fn documentation(
    info: &ModelInfo,
    vars: &[ScalarVariable],
    intro: &str,
    readings: &[&str],
) -> String {
    let mut s = format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head><meta charset=\"utf-8\"><title>{0}</title></head>\n\
         <body>\n<h1>{0}</h1>\n<p>{intro}</p>\n<p>Binary <code>{1}</code>, GUID <code>{2}</code>, \
         generated by {3}. Default experiment: 0 to 10 s, step 1 ms.</p>\n",
        html(&info.model_name),
        html(&info.model_identifier),
        html(&info.guid),
        html(info.generation_tool.as_deref().unwrap_or("tsfmu")),
    );
    s += "<h2>Reading of the paper</h2>\n<ul>\n";
    for r in readings {
        s += &format!("<li>{}</li>\n", html(r));
    }
    s += "</ul>\n<h2>Variables</h2>\n<table border=\"1\">\n<tr><th>name</th><th>vr</th>\
          <th>causality</th><th>variability</th><th>type</th><th>start</th><th>unit</th>\
          <th>description</th></tr>\n";
    for v in vars {
        let (ty, unit) = match &v.kind {
            Kind::Real(a) => ("Real", a.unit.clone().unwrap_or_default()),
            Kind::Integer(_) => ("Integer", String::new()),
            Kind::Boolean { .. } => ("Boolean", String::new()),
        };
        let start = match v.start_value() {
            Some(model_description::Start::Real(x)) => format_f64(x),
            Some(model_description::Start::Integer(i)) => i.to_string(),
            Some(model_description::Start::Boolean(b)) => b.to_string(),
            None => String::new(),
        };
        s += &format!(
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{ty}</td><td>{}</td>\
             <td>{}</td><td>{}</td></tr>\n",
            html(&v.name),
            v.value_reference,
            v.causality,
            v.variability,
            html(&start),
            html(&unit),
            html(v.description.as_deref().unwrap_or("")),
        );
    }
    s += "</table>\n</body>\n</html>\n";
    s
}

#[cfg(test)]
mod tests {
    #[test]
    fn utc_date_time_of_known_epochs() {
        assert_eq!(super::utc_date_time(0), "1970-01-01T00:00:00Z");
        assert_eq!(super::utc_date_time(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(super::utc_date_time(1_700_000_000), "2023-11-14T22:13:20Z");
        assert_eq!(super::utc_date_time(4_107_542_399), "2100-02-28T23:59:59Z");
    }
}
