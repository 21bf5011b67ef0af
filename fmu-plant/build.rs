//! fmi-sys brings a `#[no_mangle] callback_log`; a linker version script keeps it out of the
//! cdylib's dynamic symbols, so the .so exports exactly the 34 fmi2 functions (see fmi2/README.md).

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux") {
        let out = std::path::PathBuf::from(std::env::var("OUT_DIR").unwrap());
        let map = out.join("hide.map");
        std::fs::write(&map, "{ local: callback_log; };\n").unwrap();
        println!(
            "cargo:rustc-cdylib-link-arg=-Wl,--version-script={}",
            map.display()
        );
    }
}
