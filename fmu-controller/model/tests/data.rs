//! Model data checks: what a design file must satisfy to be paired with a model file, and the
//! built-in default's determinism.

use controller_model::{design_json, published_design, ControllerData, DataError, Layout};
use ts_model::design_file::DesignFile;
use ts_model::TsModel;

const THREE: &str = include_str!("../../../examples/three_state.toml");

fn paper_design() -> DesignFile {
    published_design(&TsModel::paper()).unwrap()
}

fn pair(design: &DesignFile) -> Result<ControllerData, DataError> {
    ControllerData::from_bytes(
        ts_model::PAPER_EXAMPLE_TOML,
        "paper.toml",
        &design_json(design),
        "d.json",
    )
}

#[test]
fn the_default_is_deterministic_and_uses_the_published_gains() {
    let a = ControllerData::paper_default();
    let b = ControllerData::paper_default();
    assert_eq!(a.design_json, b.design_json);
    assert_eq!(a.design_json, design_json(&paper_design()));
    assert_eq!(a.gains().g1, [[1.5], [11.5]]);
    assert_eq!(a.gains().p21, [[1.0]]);
    assert_eq!(
        a.description().unwrap().info.guid,
        b.description().unwrap().info.guid
    );
    assert!(published_design(&ts_model::file::parse_model(THREE, "three").unwrap()).is_none());
}

#[test]
fn format_digest_and_shapes_are_checked_with_the_file_named() {
    let mut d = paper_design();
    d.format = 2;
    let e = pair(&d).unwrap_err().to_string();
    assert!(e.contains("d.json") && e.contains("format 2"), "{e}");

    let mut d = paper_design();
    d.model_digest = "feedfeedfeedfeed".into();
    let e = pair(&d).unwrap_err().to_string();
    assert!(
        e.contains("feedfeedfeedfeed") && e.contains("paper.toml"),
        "{e}"
    );

    let mut d = paper_design();
    d.gains.k[1] = vec![vec![1.0, 2.0, 3.0]];
    let e = pair(&d).unwrap_err().to_string();
    assert!(
        e.contains("d.json") && e.contains("1 x 2") && e.contains("3"),
        "{e}"
    );

    let mut d = paper_design();
    d.gains.k.pop();
    let e = pair(&d).unwrap_err().to_string();
    assert!(e.contains("2 rules") && e.contains("1 matrices"), "{e}");

    let mut d = paper_design();
    d.gains.p21 = vec![vec![-1.0]];
    let e = pair(&d).unwrap_err().to_string();
    assert!(e.contains("positive definite"), "{e}");
}

#[test]
fn a_changed_gain_or_model_text_changes_the_guid() {
    let base = ControllerData::paper_default()
        .description()
        .unwrap()
        .info
        .guid;
    let mut d = paper_design();
    d.gains.k[0][0][1] = 9.21;
    assert_ne!(pair(&d).unwrap().description().unwrap().info.guid, base);
    let text = format!("{}\n# a comment\n", ts_model::PAPER_EXAMPLE_TOML);
    let model = ts_model::file::parse_model(&text, "p").unwrap();
    let d = published_design(&model).unwrap();
    let data = ControllerData::from_bytes(&text, "p", &design_json(&d), "d").unwrap();
    assert_ne!(data.description().unwrap().info.guid, base);
}

#[test]
fn value_references_are_dense_and_match_the_table() {
    let d = ControllerData::paper_default();
    let desc = d.description().unwrap();
    let l = Layout::of(&d.model);
    let find = |n: &str| {
        desc.variables
            .iter()
            .find(|v| v.name == n)
            .unwrap_or_else(|| panic!("{n}"))
            .value_reference
    };
    assert_eq!(find("K2[1,2]"), l.k_at(1, 0, 1));
    assert_eq!(find("P21[1,1]"), l.p21);
    assert_eq!(find("injection"), l.injection);
    let mut vrs: Vec<u32> = desc.variables.iter().map(|v| v.value_reference).collect();
    vrs.sort_unstable();
    assert_eq!(vrs, (0..desc.variables.len() as u32).collect::<Vec<_>>());
}
