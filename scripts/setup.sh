#!/usr/bin/env bash
# Installs what sfcnet's tests need, each only when missing: Debian packages (the C/C++
# toolchain, PCL 1.13, GoogleTest, CGAL, MeshLab under Xvfb), PyPI wheels (Open3D, PyYAML,
# jsonschema, the B-rep generator's OpenCascade) and the rustfmt/clippy components.
# scripts/test.sh runs it first. Usage: bash scripts/setup.sh
set -euo pipefail
cd "$(dirname "$0")/.."

say() { printf '\n== [%4ds] setup: %s\n' "$SECONDS" "$*"; }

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
# PyYAML and jsonschema check the published pipeline schema against the YAML examples.
if ! python3 -c "import yaml, jsonschema" >/dev/null 2>&1; then
  say "installing PyYAML and jsonschema from PyPI"
  python3 -m pip install -q PyYAML==6.0.2 jsonschema==4.23.0
fi

# laspy (with lazrs for LAZ) and pye57 write and read the LAS/LAZ/E57 files that the format
# cross-check exchanges with sfcnet (scripts/crosscheck_formats.py).
if ! python3 -c "import laspy, lazrs, pye57" >/dev/null 2>&1; then
  say "installing laspy, lazrs and pye57 from PyPI"
  python3 -m pip install -q laspy==2.7.0 lazrs==0.8.2 pye57==0.4.19
fi

# The B-rep training-data generator (OpenCascade through cadquery-ocp) for its seeded CI run.
if ! python3 -c "import OCP, numpy" >/dev/null 2>&1; then
  say "installing the B-rep generator's packages (scripts/brepgen/requirements.txt)"
  python3 -m pip install -q -r scripts/brepgen/requirements.txt
fi

# The native layer (CMake, PCL, GoogleTest) and the outside peer of the evaluation (CGAL's VCM).
need_apt cmake gcc g++ make libpcl-dev libgtest-dev libcgal-dev

need_rust_component fmt rustfmt
need_rust_component clippy clippy
say "done"
