//! Defect 1 of issue 12: fmi2Instantiate used to block forever in open() when
//! `resources/model.toml` or `resources/design.json` was a FIFO. Now only regular files are
//! read (non-blocking open, size cap): fmi2Instantiate returns NULL at once with a logged
//! message naming the file and what it is. Each instantiation runs under a timeout so that a
//! regression fails instead of hanging the suite.
#![cfg(in_process_host)] // Linux on x86_64, aarch64 (fmi2/build-support)

const API: Api = fmi_api!(tsfmu_controller);

use controller_model::ControllerData;
use fmi2_testkit::*;
use std::path::{Path, PathBuf};

/// A resources folder with a valid model.toml and design.json (the paper, published gains).
fn resources(tag: &str) -> (PathBuf, String) {
    let d = ControllerData::paper_default();
    let guid = d.description().unwrap().info.guid;
    let dir = temp_dir(tag);
    std::fs::write(dir.join("model.toml"), &d.model_toml).unwrap();
    std::fs::write(dir.join("design.json"), &d.design_json).unwrap();
    (dir, guid)
}

fn refused(tag: &str, name: &str, make: impl Fn(&Path), words: &[&str]) {
    let (dir, guid) = resources(tag);
    assert_resource_refused(&API, &guid, &dir, name, make, words);
}

#[test]
fn model_toml_fifo() {
    refused(
        "ctrl-fifo-model",
        "model.toml",
        mkfifo,
        &["FIFO", "not a regular file"],
    );
}

#[test]
fn design_json_fifo() {
    refused(
        "ctrl-fifo-design",
        "design.json",
        mkfifo,
        &["FIFO", "not a regular file"],
    );
}

#[test]
fn design_json_endless_device() {
    // /dev/zero would be read until memory runs out.
    let link = |p: &Path| std::os::unix::fs::symlink("/dev/zero", p).unwrap();
    refused(
        "ctrl-zero-design",
        "design.json",
        link,
        &["character device"],
    );
}

#[test]
fn model_toml_directory() {
    let dir = |p: &Path| std::fs::create_dir(p).unwrap();
    refused("ctrl-dir-model", "model.toml", dir, &["directory"]);
}
