//! fmpy's own validation (XML schema, variable names, ModelStructure, start values) of a rendered
//! table. Uses $TSFMU_PYTHON (set by scripts/test.sh; then fmpy must be there) or the workspace
//! .venv; without either the check is skipped with a note.

use model_description::*;
use std::path::PathBuf;
use std::process::Command;

mod common;

fn python() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("TSFMU_PYTHON") {
        return Some(PathBuf::from(p));
    }
    // Canonical crate dir, but not the python symlink itself: a venv is found from the path.
    let root = std::fs::canonicalize(env!("CARGO_MANIFEST_DIR")).ok()?;
    let venv = root.parent()?.join(".venv/bin/python");
    venv.exists().then_some(venv)
}

const CHECK: &str = r#"
import sys
from fmpy import read_model_description
from fmpy.model_description import ValidationError
try:
    md = read_model_description(sys.argv[1], validate=True, validate_variable_names=True, validate_model_structure=True)
except ValidationError as e:
    print("\n".join(e.problems)); sys.exit(1)
print(len(md.modelVariables), len(md.outputs), len(md.initialUnknowns))
"#;

#[test]
fn fmpy_accepts_the_rendered_description() {
    let Some(py) = python() else {
        eprintln!("skipped: no Python with fmpy (set TSFMU_PYTHON)");
        return;
    };
    let mut i = common::info();
    i.guid = model_guid(&i, &common::table(), &[]).unwrap();
    let xml = render(&i, &common::table()).unwrap();
    let dir = std::env::temp_dir().join(format!("md-fmpy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("modelDescription.xml"), &xml).unwrap();
    let out = Command::new(&py)
        .arg("-c")
        .arg(CHECK)
        .arg(&dir)
        .output()
        .expect("run python");
    let _ = std::fs::remove_dir_all(&dir);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "fmpy rejected the XML:\n{stdout}{}\n{xml}",
        String::from_utf8_lossy(&out.stderr)
    );
    let structure = ModelStructure::from_table(&common::table()).unwrap();
    let want = format!(
        "{} {} {}",
        common::table().len(),
        structure.outputs.len(),
        structure.initial_unknowns.len()
    );
    assert_eq!(stdout.trim(), want);
}
