//! Builds the two FMU binaries (fmu-controller, fmu-plant) in release mode with a nested cargo and
//! embeds them, so that one `tsfmu` executable can export FMUs anywhere (`tsfmu export`), even when
//! only `cargo run -- ...` was typed and the cdylibs were never built on their own.
//!
//! The nested cargo uses its own target directory (target/fmu-build) so it never waits on the lock
//! of the outer build. Set TSFMU_FMU_DIR to a folder holding prebuilt `libtsfmu_controller.so` and
//! `libtsfmu_plant.so` to skip the nested build.
//!
//! Portability: on x86-64 Linux the FMU binaries are linked by `cargo zigbuild` against glibc 2.17
//! (target `x86_64-unknown-linux-gnu.2.17`), so they load on every glibc >= 2.17 (RHEL/Rocky 7-9,
//! Ubuntu >= 14.04, Debian >= 8), not only on the build machine's. cargo-zigbuild and zig come from
//! the PyPI packages `cargo-zigbuild` and `ziglang` that `scripts/setup.sh` installs into `.venv`
//! (or from PATH; `TSFMU_ZIGBUILD` names the cargo-zigbuild executable). Without them, or with
//! `TSFMU_NO_ZIG=1`, a plain `cargo build` links against the build machine's glibc and says so
//! loudly (cargo warning): fine for development, not for shipping. Either way the shipped .so are
//! stripped of their symbol table (`strip = "symbols"`; the dynamic table keeps the 34 FMI exports).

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
    println!("cargo:rerun-if-env-changed=TSFMU_NO_ZIG");
    println!("cargo:rerun-if-env-changed=TSFMU_ZIGBUILD");
    let venv_zigbuild = root.join(".venv/bin/cargo-zigbuild");
    if venv_zigbuild.is_file() {
        println!("cargo:rerun-if-changed={}", venv_zigbuild.display());
    }

    // The commit time of the sources: the fixed generationDateAndTime of exported FMUs when
    // SOURCE_DATE_EPOCH is not set (src/package/fmu.rs).
    if let Ok(o) = Command::new("git")
        .args(["log", "-1", "--format=%ct"])
        .current_dir(&root)
        .output()
    {
        let t = String::from_utf8_lossy(&o.stdout).trim().to_string();
        if o.status.success() && t.parse::<i64>().is_ok() {
            println!("cargo:rustc-env=TSFMU_COMMIT_EPOCH={t}");
        }
    }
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

/// The glibc floor of the shipped FMU binaries (cargo-zigbuild's target suffix).
const GLIBC_TARGET: &str = "x86_64-unknown-linux-gnu.2.17";

/// cargo-zigbuild and a PATH on which it finds zig, or why not.
fn zig_toolchain(root: &Path) -> Result<(PathBuf, std::ffi::OsString), String> {
    if env::var_os("TSFMU_NO_ZIG").is_some_and(|v| !v.is_empty() && v != "0") {
        return Err("TSFMU_NO_ZIG is set".into());
    }
    let target = env::var("TARGET").unwrap_or_default();
    if target != "x86_64-unknown-linux-gnu" {
        return Err(format!(
            "the glibc floor applies to x86_64-unknown-linux-gnu, not {target}"
        ));
    }
    let path = env::var_os("PATH").unwrap_or_default();
    let mut dirs: Vec<PathBuf> = env::split_paths(&path).collect();
    let venv_bin = root.join(".venv").join("bin");
    let on_path =
        |name: &str, dirs: &[PathBuf]| dirs.iter().map(|d| d.join(name)).find(|p| p.is_file());
    let zigbuild = match env::var_os("TSFMU_ZIGBUILD") {
        Some(p) => PathBuf::from(p),
        None => on_path("cargo-zigbuild", &dirs)
            .or_else(|| on_path("cargo-zigbuild", std::slice::from_ref(&venv_bin)))
            .ok_or("cargo-zigbuild is neither on PATH nor in .venv/bin")?,
    };
    if on_path("zig", &dirs).is_none() {
        // zig of the PyPI package ziglang, installed in the venv.
        let python = venv_bin.join("python");
        let out = Command::new(&python)
            .args([
                "-c",
                "import ziglang, os; print(os.path.dirname(ziglang.__file__))",
            ])
            .output()
            .map_err(|e| {
                format!(
                    "zig is not on PATH and {} does not run: {e}",
                    python.display()
                )
            })?;
        let dir = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
        if !out.status.success() || !dir.join("zig").is_file() {
            return Err(format!(
                "zig is neither on PATH nor in the venv's ziglang package ({})",
                python.display()
            ));
        }
        dirs.insert(0, dir);
    }
    let path = env::join_paths(dirs).map_err(|e| e.to_string())?;
    Ok((zigbuild, path))
}

/// `-isystem` flags for clang's builtin headers (the newest /usr/lib/llvm-*/lib/clang/*/include)
/// and the system headers.
fn bindgen_include_args() -> Option<String> {
    let mut best: Option<PathBuf> = None;
    for llvm in std::fs::read_dir("/usr/lib").ok()?.flatten() {
        if !llvm.file_name().to_string_lossy().starts_with("llvm-") {
            continue;
        }
        let Ok(versions) = std::fs::read_dir(llvm.path().join("lib").join("clang")) else {
            continue;
        };
        for v in versions.flatten() {
            let inc = v.path().join("include");
            if inc.join("stddef.h").is_file() && best.as_ref().is_none_or(|b| inc > *b) {
                best = Some(inc);
            }
        }
    }
    let mut args = Vec::new();
    if let Some(b) = best {
        args.push(format!("-isystem {}", b.display()));
    }
    for d in ["/usr/include/x86_64-linux-gnu", "/usr/include"] {
        if Path::new(d).is_dir() {
            args.push(format!("-isystem {d}"));
        }
    }
    (!args.is_empty()).then(|| args.join(" "))
}

fn build_fmus(root: &Path) -> PathBuf {
    let target_dir = root.join("target").join("fmu-build");
    let cargo = env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let zig = zig_toolchain(root);
    let mut cmd = match &zig {
        Ok((zigbuild, path)) => {
            let mut c = Command::new(zigbuild);
            c.arg("zigbuild")
                .arg("--target")
                .arg(GLIBC_TARGET)
                .env("PATH", path);
            // fmi-sys runs bindgen (libclang) for the target; under cargo-zigbuild it does not
            // find clang's builtin headers nor the system's, so name them (declarations only).
            let var = "BINDGEN_EXTRA_CLANG_ARGS_x86_64-unknown-linux-gnu";
            if env::var_os(var).is_none() {
                if let Some(args) = bindgen_include_args() {
                    c.env(var, args);
                }
            }
            c
        }
        Err(why) => {
            for line in [
                format!("FMU binaries are built WITHOUT zig ({why})."),
                "They need the glibc of THIS machine and will not load on older Linux systems."
                    .to_string(),
                "For portable FMUs (glibc >= 2.17) run scripts/setup.sh (installs cargo-zigbuild and zig into .venv).".to_string(),
            ] {
                println!("cargo:warning={line}");
            }
            let mut c = Command::new(&cargo);
            c.arg("build");
            c
        }
    };
    let status = cmd
        .current_dir(root)
        .args([
            "--release",
            "-p",
            "fmu-controller",
            "-p",
            "fmu-plant",
            // No host needs the symbol table; the dynamic table keeps the 34 exports.
            "--config",
            "profile.release.strip=\"symbols\"",
        ])
        .arg("--target-dir")
        .arg(&target_dir)
        .env("CARGO", &cargo)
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
    match zig {
        // cargo-zigbuild puts the target's output under its name without the glibc suffix.
        Ok(_) => target_dir.join("x86_64-unknown-linux-gnu").join("release"),
        Err(_) => target_dir.join("release"),
    }
}
