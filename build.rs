//! Builds the two FMU binaries (fmu-controller, fmu-plant) in release mode with a nested cargo and
//! embeds them, so that one `tsfmu` executable can export FMUs anywhere (`tsfmu export`), even when
//! only `cargo run -- ...` was typed and the cdylibs were never built on their own.
//!
//! The nested cargo uses its own target directory (target/fmu-build) so it never waits on the lock
//! of the outer build. Set TSFMU_FMU_DIR to a folder holding prebuilt `libtsfmu_controller.so` and
//! `libtsfmu_plant.so` to skip the nested build.

use std::env;
use std::path::{Path, PathBuf};
use std::process::Command;

const FMUS: [&str; 2] = ["tsfmu_controller", "tsfmu_plant"];
const SOURCES: [&str; 8] = [
    "fmu-controller",
    "fmu-plant",
    "fmi2",
    "modelDescription",
    "ts-model/src",
    "ts-model/Cargo.toml",
    "examples",
    "Cargo.lock",
];

fn main() {
    let root = PathBuf::from(env::var("CARGO_MANIFEST_DIR").unwrap());
    for s in SOURCES {
        println!("cargo:rerun-if-changed={}", root.join(s).display());
    }
    println!("cargo:rerun-if-env-changed=TSFMU_FMU_DIR");

    let lib_dir = match env::var_os("TSFMU_FMU_DIR") {
        Some(dir) => PathBuf::from(dir),
        None => build_fmus(&root),
    };
    for name in FMUS {
        let so = lib_dir.join(format!("lib{name}.so"));
        if !so.is_file() {
            panic!("FMU binary {} was not built", so.display());
        }
        println!(
            "cargo:rustc-env={}_SO={}",
            name.to_uppercase(),
            so.display()
        );
    }
}

fn build_fmus(root: &Path) -> PathBuf {
    let target_dir = root.join("target").join("fmu-build");
    let cargo = env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let status = Command::new(cargo)
        .current_dir(root)
        .args([
            "build",
            "--release",
            "-p",
            "fmu-controller",
            "-p",
            "fmu-plant",
        ])
        .arg("--target-dir")
        .arg(&target_dir)
        // The outer build's settings for this package must not leak into the FMU binaries.
        .env_remove("CARGO_TARGET_DIR")
        .env_remove("CARGO_BUILD_TARGET")
        .env_remove("RUSTFLAGS")
        .env_remove("CARGO_ENCODED_RUSTFLAGS")
        .env_remove("CARGO_PRIMARY_PACKAGE")
        .status()
        .expect("running cargo to build the FMU binaries");
    if !status.success() {
        panic!("building the FMU binaries failed ({status})");
    }
    target_dir.join("release")
}
