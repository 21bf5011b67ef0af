//! The cdylib exports exactly the 34 FMI 2.0 functions (see fmi2/README.md). Two version scripts:
//! `hide.map` makes fmi-sys' `#[no_mangle] callback_log` local (GNU ld merges it with rustc's own
//! script, which lists callback_log as global), and `fmi2/exports.map`, the complete list (checked
//! against `fmi2_export::FUNCTION_NAMES` by a test) with everything else local, for zig's linker
//! (the portable glibc 2.17 build of build.rs, `cargo zigbuild`), which keeps only the last
//! version script given.

fn main() {
    let exports = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../fmi2/exports.map");
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed={}", exports.display());
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux") {
        let out = std::path::PathBuf::from(std::env::var("OUT_DIR").unwrap());
        let hide = out.join("hide.map");
        std::fs::write(&hide, "{ local: callback_log; };\n").unwrap();
        for map in [&hide, &exports] {
            println!(
                "cargo:rustc-cdylib-link-arg=-Wl,--version-script={}",
                map.display()
            );
        }
    }
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("macos") {
        // ld64: export only the 34 FMI functions (C names get a leading underscore).
        let out = std::path::PathBuf::from(std::env::var("OUT_DIR").unwrap());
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
}
