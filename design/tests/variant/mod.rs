//! The paper's example file with one piece of text replaced: the variants the proofs must refuse.

use ts_model::file::parse_model;
use ts_model::TsModel;

pub fn paper_with(from: &str, to: &str) -> TsModel {
    let text = ts_model::PAPER_EXAMPLE_TOML.replace(from, to);
    assert_ne!(
        text,
        ts_model::PAPER_EXAMPLE_TOML,
        "{from} not in the paper example"
    );
    parse_model(&text, "paper-variant.toml").unwrap()
}
