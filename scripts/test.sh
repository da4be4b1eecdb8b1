#!/usr/bin/env bash
# Runs every sfcnet test: Rust (format, lints, unit, integration and doc tests) and the native
# C tests through CMake/ctest. Installs what the tests need when it is missing.
# Usage: bash scripts/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."

say() { printf '\n== %s\n' "$*"; }

need_rust_component() {
  if ! cargo "$1" --version >/dev/null 2>&1; then
    say "installing rustup component $2"
    rustup component add "$2"
  fi
}

need_apt() {
  local missing=()
  for p in "$@"; do dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p"); done
  if [ ${#missing[@]} -gt 0 ]; then
    say "installing Debian packages: ${missing[*]}"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends "${missing[@]}"
  fi
}

# MeshLab (headless under Xvfb) checks the reconstruction scripts that sfcnet writes; Open3D
# (PyPI, with the shared libraries its wheel needs) runs the Figure-9 Poisson experiment.
need_apt meshlab xvfb xauth libusb-1.0-0 libgomp1
if ! python3 -c "import open3d" >/dev/null 2>&1; then
  say "installing open3d-cpu from PyPI"
  python3 -m pip install -q open3d-cpu==0.20.0
fi

need_rust_component fmt rustfmt
need_rust_component clippy clippy

say "cargo fmt --check"
cargo fmt --all -- --check

say "cargo clippy"
cargo clippy --locked --all-targets -- -D warnings

# The native layer first: its PCL tool is needed by a Rust cross-check test.
need_apt cmake gcc g++ make libpcl-dev libgtest-dev
say "native build (CMake)"
cmake -S cpp -B target/cpp-build -DCMAKE_BUILD_TYPE=Release
cmake --build target/cpp-build -j2
export SFCNET_PCL_RANSAC="$PWD/target/cpp-build/ransac_pcl"

# --release: the artifacts of the CMake build of the static library are reused.
say "cargo test"
cargo test --locked --release --all-targets
cargo test --locked --release --doc

say "C/C++ tests (ctest)"
ctest --test-dir target/cpp-build --output-on-failure

say "all tests passed"
