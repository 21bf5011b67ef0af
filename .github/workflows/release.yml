# Release recipe: the FMU binaries of every FMI 2.0 platform, then one tsfmu export that packs
# them all (`tsfmu export --binaries DIR`, DIR/<platform>/<modelIdentifier>.<ext>).
#
# Written for hosted runners that have these toolchains; the development machine of this project
# has only x86_64-unknown-linux-gnu (no Rust standard library of another target can be installed
# there), so only the linux64 job has been run as such (build.rs + scripts/test.sh).
#
# What `tsfmu export --binaries` checks before packing (src/package/binaries.rs): ELF (linux32/64) class,
# machine and exactly the 34 FMI 2.0 exports; PE (win32/64) machine, DLL flag and exactly the 34
# names of the export directory; Mach-O (darwin64) 64-bit MH_DYLIB (thin or universal) only: the
# exports are checked in the darwin job below with `nm -gU`.
# Open point: on Windows the cdylib also exports fmi-sys' `callback_log` (the version script that
# hides it is ELF only), so the export check refuses those DLLs until it is hidden there too.
name: release

on:
  push:
    tags: ["v*"]
  workflow_dispatch:

jobs:
  linux64:
    runs-on: ubuntu-22.04
    steps:
      - uses: actions/checkout@v4
      - run: scripts/setup.sh            # apt packages, .venv with cargo-zigbuild and ziglang
      - run: cargo build --release -p tsfmu   # build.rs links the FMUs against glibc 2.17
      - run: |
          for so in target/fmu-build/x86_64-unknown-linux-gnu/release/libtsfmu_{controller,plant}.so; do
            objdump -T "$so" | grep -o 'GLIBC_[0-9.]*' | sort -uV | tail -1
            test "$(nm -D --defined-only "$so" | wc -l)" -eq 34
          done
      - uses: actions/upload-artifact@v4
        with:
          name: tsfmu-linux64
          path: target/release/tsfmu

  win64:
    runs-on: windows-2022
    steps:
      - uses: actions/checkout@v4
      - run: rustup target add x86_64-pc-windows-msvc
      # fmi-sys runs bindgen: LLVM (libclang) is preinstalled on the Windows runners.
      - run: cargo build --release --target x86_64-pc-windows-msvc -p fmu-controller -p fmu-plant
      - shell: bash
        run: |
          mkdir -p bin/win64
          cp target/x86_64-pc-windows-msvc/release/tsfmu_controller.dll bin/win64/
          cp target/x86_64-pc-windows-msvc/release/tsfmu_plant.dll bin/win64/
      - uses: actions/upload-artifact@v4
        with:
          name: bin-win64
          path: bin

  darwin64:
    # FMI 2.0 has one darwin64 folder for both architectures: a universal (lipo) dylib.
    runs-on: macos-14
    steps:
      - uses: actions/checkout@v4
      - run: rustup target add x86_64-apple-darwin aarch64-apple-darwin
      - run: brew install llvm
      - run: |
          for t in x86_64-apple-darwin aarch64-apple-darwin; do
            cargo build --release --target $t -p fmu-controller -p fmu-plant
          done
          mkdir -p bin/darwin64
          for id in tsfmu_controller tsfmu_plant; do
            lipo -create -output bin/darwin64/$id.dylib \
              target/x86_64-apple-darwin/release/lib$id.dylib \
              target/aarch64-apple-darwin/release/lib$id.dylib
            # Exactly the 34 FMI 2.0 functions (Mach-O prefixes C names with "_").
            for a in x86_64 arm64; do
              n=$(nm -gU -arch $a bin/darwin64/$id.dylib | grep -c ' T _fmi2')
              all=$(nm -gU -arch $a bin/darwin64/$id.dylib | wc -l)
              echo "$id $a: $n fmi2 exports of $all"
              test "$n" -eq 34 && test "$all" -eq 34
            done
          done
      - uses: actions/upload-artifact@v4
        with:
          name: bin-darwin64
          path: bin

  package:
    needs: [linux64, win64, darwin64]
    runs-on: ubuntu-22.04
    steps:
      - uses: actions/checkout@v4
      - uses: actions/download-artifact@v4
        with: { name: tsfmu-linux64, path: tool }
      - uses: actions/download-artifact@v4
        with: { pattern: bin-*, path: binaries, merge-multiple: true }
      - run: |
          chmod +x tool/tsfmu
          export SOURCE_DATE_EPOCH=$(git log -1 --format=%ct)   # generationDateAndTime
          tool/tsfmu export --binaries binaries --out dist
          tool/tsfmu export examples/three_state.toml --binaries binaries --out dist/three_state
      - uses: actions/upload-artifact@v4
        with:
          name: fmus
          path: dist
