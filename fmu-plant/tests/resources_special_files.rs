//! Defect 1 of issue 12: fmi2Instantiate used to block forever in open() when
//! `resources/model.toml` was a FIFO. Now only regular files are read (non-blocking open, size
//! cap): fmi2Instantiate returns NULL at once with a logged message naming the file. Each
//! instantiation runs under a timeout so that a regression fails instead of hanging the suite.
#![cfg(all(
    target_os = "linux",
    any(target_arch = "x86_64", target_arch = "aarch64")
))]

extern crate tsfmu_plant as fmu_lib;

/// The FMU crate's functions, for the test host.
const API: Api = fmi_api!(fmu_lib);

use fmi2_testkit::*;
use plant_model::PlantData;
use std::path::Path;
use std::sync::mpsc;
use std::time::{Duration, Instant};

const LIMIT: Duration = Duration::from_secs(20);

fn instantiate(guid: &str, dir: &Path) -> (Result<(), Vec<String>>, Duration) {
    let (tx, rx) = mpsc::channel();
    let (guid, uri) = (guid.to_string(), file_uri(dir));
    let t0 = Instant::now();
    std::thread::spawn(move || {
        let _ = tx.send(Inst::try_new(&API, &guid, Some(&uri)).map(drop));
    });
    match rx.recv_timeout(LIMIT) {
        Ok(r) => (r, t0.elapsed()),
        Err(_) => panic!("fmi2Instantiate on {} blocked for {LIMIT:?}", dir.display()),
    }
}

fn refused(tag: &str, make: impl Fn(&Path), words: &[&str]) {
    let d = PlantData::paper_default();
    let guid = d.description().unwrap().info.guid;
    let dir = temp_dir(tag);
    let p = dir.join("model.toml");
    std::fs::write(&p, &d.model_toml).unwrap();
    assert!(instantiate(&guid, &dir).0.is_ok());
    std::fs::remove_file(&p).unwrap();
    make(&p);
    let (r, took) = instantiate(&guid, &dir);
    let msgs = r.expect_err("fmi2Instantiate must return NULL");
    assert!(
        msgs.iter()
            .any(|m| m.contains("model.toml") && words.iter().all(|w| m.contains(w))),
        "{msgs:?} lacks model.toml and {words:?}"
    );
    assert!(took < Duration::from_secs(5), "took {took:?}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn model_toml_fifo() {
    let fifo = |p: &Path| {
        let st = std::process::Command::new("mkfifo")
            .arg(p)
            .status()
            .unwrap();
        assert!(st.success());
    };
    refused("plant-fifo-model", fifo, &["FIFO", "not a regular file"]);
}

#[test]
fn model_toml_endless_device() {
    let link = |p: &Path| std::os::unix::fs::symlink("/dev/zero", p).unwrap();
    refused("plant-zero-model", link, &["character device"]);
}
