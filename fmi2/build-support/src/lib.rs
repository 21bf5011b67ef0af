//! The build script of every FMU cdylib on `fmi2-export` (`fn main() { fmi2_build_support::main() }`):
//! the cdylib exports exactly the 34 FMI 2.0 functions (see fmi2/README.md). The link arguments
//! must come from the package that links the cdylib, hence a build-dependency, not a build
//! script of `fmi2-export`.
//!
//! Two version scripts on Linux: `hide.map` makes fmi-sys' `#[no_mangle] callback_log` local
//! (GNU ld merges it with rustc's own script, which lists callback_log as global), and
//! `fmi2/exports.map`, the complete list (checked against `fmi2_export::FUNCTION_NAMES` by a
//! test) with everything else local, for zig's linker (the portable glibc 2.17 build of the root
//! build.rs, `cargo zigbuild`), which keeps only the last version script given. On macOS, ld64's
//! exported-symbols list of the same names.
#![forbid(unsafe_code)]

use std::env;
use std::path::{Path, PathBuf};

/// `fmi2/exports.map`: the 34 names, one `fmi2...;` a line.
fn exports_map() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../exports.map")
}

/// The whole build script of an FMU cdylib package.
pub fn main() {
    let exports = exports_map();
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed={}", exports.display());
    let out = PathBuf::from(env::var("OUT_DIR").unwrap());
    match env::var("CARGO_CFG_TARGET_OS").as_deref() {
        Ok("linux") => {
            let hide = out.join("hide.map");
            std::fs::write(&hide, "{ local: callback_log; };\n").unwrap();
            for map in [&hide, &exports] {
                println!(
                    "cargo:rustc-cdylib-link-arg=-Wl,--version-script={}",
                    map.display()
                );
            }
        }
        Ok("macos") => {
            // ld64: C names get a leading underscore.
            let list = out.join("exports.txt");
            let text = std::fs::read_to_string(&exports).unwrap();
            let names: String = text
                .lines()
                .map(|l| l.trim().trim_end_matches(';'))
                .filter(|l| l.starts_with("fmi2"))
                .map(|n| format!("_{n}\n"))
                .collect();
            std::fs::write(&list, names).unwrap();
            println!(
                "cargo:rustc-cdylib-link-arg=-Wl,-exported_symbols_list,{}",
                list.display()
            );
        }
        _ => {}
    }
    in_process_host_cfg();
}

/// `cfg(in_process_host)` for the package's tests: the targets on which they drive the FMU's
/// rlib in-process through `fmi2-testkit` (Linux on x86_64 and aarch64).
fn in_process_host_cfg() {
    println!("cargo:rustc-check-cfg=cfg(in_process_host)");
    let os = env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    let arch = env::var("CARGO_CFG_TARGET_ARCH").unwrap_or_default();
    if os == "linux" && (arch == "x86_64" || arch == "aarch64") {
        println!("cargo:rustc-cfg=in_process_host");
    }
}
