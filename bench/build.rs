//! Compiles the C reference step (bench/c) with -O2; it is linked only into this bench crate.

fn main() {
    println!("cargo:rerun-if-changed=c/ref_step.c");
    println!("cargo:rerun-if-changed=c/ref_step.h");
    cc::Build::new()
        .file("c/ref_step.c")
        .opt_level(2)
        .flag_if_supported("-std=c99")
        .compile("tsfmu_ref_step");
    println!("cargo:rustc-link-lib=m");
}
