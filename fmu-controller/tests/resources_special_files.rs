//! Defect 1 of issue 12: fmi2Instantiate used to block forever in open() when
//! `resources/model.toml` or `resources/design.json` was a FIFO. Now only regular files are
//! read (non-blocking open, size cap): fmi2Instantiate returns NULL at once with a logged
//! message naming the file and what it is. Each instantiation runs under a timeout so that a
//! regression fails instead of hanging the suite.
#![cfg(all(
    target_os = "linux",
    any(target_arch = "x86_64", target_arch = "aarch64")
))]

extern crate tsfmu_controller as fmu_lib;

/// The FMU crate's functions, for the test host.
const API: Api = fmi_api!(fmu_lib);

use controller_model::ControllerData;
use fmi2_testkit::*;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

const LIMIT: Duration = Duration::from_secs(20);

fn mkfifo(p: &Path) {
    let st = std::process::Command::new("mkfifo")
        .arg(p)
        .status()
        .unwrap();
    assert!(st.success(), "mkfifo {}", p.display());
}

/// A resources folder with a valid model.toml and design.json (the paper, published gains).
fn resources(tag: &str) -> (PathBuf, String) {
    let d = ControllerData::paper_default();
    let guid = d.description().unwrap().info.guid;
    let dir = temp_dir(tag);
    std::fs::write(dir.join("model.toml"), &d.model_toml).unwrap();
    std::fs::write(dir.join("design.json"), &d.design_json).unwrap();
    (dir, guid)
}

/// fmi2Instantiate on `dir` in another thread: None when it took longer than LIMIT.
fn instantiate(guid: &str, dir: &Path) -> (Result<(), Vec<String>>, Duration) {
    let (tx, rx) = mpsc::channel();
    let (guid, uri) = (guid.to_string(), file_uri(dir));
    let t0 = Instant::now();
    std::thread::spawn(move || {
        let r = Inst::try_new(&API, &guid, Some(&uri)).map(drop);
        let _ = tx.send(r);
    });
    match rx.recv_timeout(LIMIT) {
        Ok(r) => (r, t0.elapsed()),
        Err(_) => panic!("fmi2Instantiate on {} blocked for {LIMIT:?}", dir.display()),
    }
}

fn refused(tag: &str, name: &str, make: impl Fn(&Path), words: &[&str]) {
    let (dir, guid) = resources(tag);
    // The valid folder instantiates.
    assert!(instantiate(&guid, &dir).0.is_ok());
    let p = dir.join(name);
    std::fs::remove_file(&p).unwrap();
    make(&p);
    let (r, took) = instantiate(&guid, &dir);
    let msgs = r.expect_err("fmi2Instantiate must return NULL");
    assert!(
        msgs.iter()
            .any(|m| m.contains(name) && words.iter().all(|w| m.contains(w))),
        "{msgs:?} lacks {name} and {words:?}"
    );
    assert!(took < Duration::from_secs(5), "took {took:?}");
    let _ = std::fs::remove_dir_all(dir);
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
