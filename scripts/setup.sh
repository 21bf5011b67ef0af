#!/usr/bin/env bash
# Installs what tsfmu needs on a fresh Debian bookworm machine, and only what is missing:
# apt packages (BLAS/LAPACK for clarabel's SDP, libclang for fmi-sys' bindgen, a font for the plots)
# and the Python venv (.venv) with fmpy and the other test tools pinned in tests/requirements.txt,
# among them cargo-zigbuild and zig (PyPI ziglang), which build.rs uses to link the FMU binaries
# against glibc 2.17.
set -euo pipefail
cd "$(dirname "$0")/.."

apt_packages=(libopenblas-dev libgfortran-12-dev libclang-dev fonts-dejavu-core)
missing=()
for p in "${apt_packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing apt packages: ${missing[*]}"
  sudo_cmd=""
  [ "$(id -u)" -eq 0 ] || sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq "${missing[@]}" >/dev/null
fi

python=${PYTHON:-python3}
req=tests/requirements.txt
stamp=.venv/.requirements.sha
want=$(sha256sum "$req" | cut -d' ' -f1)
if [ ! -x .venv/bin/python ] || [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  echo "setup: creating the Python venv .venv from $req"
  [ -x .venv/bin/python ] || "$python" -m venv .venv
  .venv/bin/python -m pip install -q --upgrade pip
  .venv/bin/python -m pip install -q -r "$req"
  echo "$want" > "$stamp"
fi

# build.rs links the FMU binaries with cargo-zigbuild against glibc 2.17; without it the FMUs
# only load on this machine's glibc or newer.
if ! { command -v cargo-zigbuild >/dev/null || [ -x .venv/bin/cargo-zigbuild ]; }; then
  echo "setup: WARNING: cargo-zigbuild is missing: the FMU binaries will need this machine's glibc" >&2
fi
