//! Export exactly the 34 FMI 2.0 functions from the cdylib (`fmi2/build-support`).

fn main() {
    fmi2_build_support::main()
}
