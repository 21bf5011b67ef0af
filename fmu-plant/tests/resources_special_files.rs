//! Defect 1 of issue 12: fmi2Instantiate used to block forever in open() when
//! `resources/model.toml` was a FIFO. Now only regular files are read (non-blocking open, size
//! cap): fmi2Instantiate returns NULL at once with a logged message naming the file. Each
//! instantiation runs under a timeout so that a regression fails instead of hanging the suite.
#![cfg(in_process_host)] // Linux on x86_64, aarch64 (fmi2/build-support)

const API: Api = fmi_api!(tsfmu_plant);

use fmi2_testkit::*;
use plant_model::PlantData;
use std::path::Path;

fn refused(tag: &str, make: impl Fn(&Path), words: &[&str]) {
    let d = PlantData::paper_default();
    let guid = d.description().unwrap().info.guid;
    let dir = temp_dir(tag);
    std::fs::write(dir.join("model.toml"), &d.model_toml).unwrap();
    assert_resource_refused(&API, &guid, &dir, "model.toml", make, words);
}

#[test]
fn model_toml_fifo() {
    refused("plant-fifo-model", mkfifo, &["FIFO", "not a regular file"]);
}

#[test]
fn model_toml_endless_device() {
    let link = |p: &Path| std::os::unix::fs::symlink("/dev/zero", p).unwrap();
    refused("plant-zero-model", link, &["character device"]);
}
