#!/usr/bin/env bash
# Runs every sfcnet test: Rust (format, lints, unit, integration and doc tests) and the native
# C/C++ tests through CMake/ctest, after scripts/setup.sh has installed what they need.
# Usage: bash scripts/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."

# Each step prints the seconds since the start, so a slow CI run shows where its time went.
say() { printf '\n== [%4ds] %s\n' "$SECONDS" "$*"; }

# Everything the tests need, installed when missing (Debian packages, PyPI wheels, rustup
# components); a no-op on a machine that has it all.
bash scripts/setup.sh

say "cargo fmt --check"
cargo fmt --all -- --check

# Every build here has the same cargo features, so that the crate graph compiles once in
# release (burn's features change with `ndarray`, and each other set rebuilt all of burn).
features=ndarray

# The library without the default features (the CLI, the C++ API) depends on none of the
# binary's own crates and on no C++ build, and passes clippy that way too.
say "library alone (cargo tree and clippy --no-default-features)"
if cargo tree --locked --no-default-features -e normal,build --depth 1 --prefix none | grep -Eq '^(clap|mimalloc|libc|cxx|cxx-build) '; then
  echo "the library without default features depends on a binary-only or C++ crate"; exit 1
fi

say "cargo clippy"
cargo clippy --locked --all-targets --features "$features" -- -D warnings
cargo clippy --locked --lib --no-default-features --features "$features" -- -D warnings

# The native layer first: its PCL tool is needed by a Rust cross-check test.
say "native build (CMake)"
cmake -S . -B target/cpp-build -DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=ON -DSFCNET_CARGO_FEATURES="$features"
cmake --build target/cpp-build -j2
export SFCNET_PCL_RANSAC="$PWD/target/cpp-build/bin/ransac_pcl"

# The outside peer of the evaluation (CGAL's VCM), a separate program kept with the benchmarks.
say "CGAL VCM harness (benches/cgal_vcm)"
cmake -S benches/cgal_vcm -B target/cgal_vcm -DCMAKE_BUILD_TYPE=Release
cmake --build target/cgal_vcm -j2
export SFCNET_VCM_BIN="$PWD/target/cgal_vcm/sfcnet_vcm"

# --release: the artifacts of the CMake build of the static library are reused. The model
# tests run on both CPU backends (flex, the default, and ndarray) in the same binaries.
say "cargo test"
cargo test --locked --release --all-targets --features "$features"
cargo test --locked --release --doc --features "$features"

say "C/C++ tests (ctest)"
ctest --test-dir target/cpp-build --output-on-failure

# An out-of-tree project finds the installed package and gets the CLI's answer.
say "install and out-of-tree consumer (find_package(sfcnet))"
rm -rf target/sfcnet-install target/consumer-build
cmake --install target/cpp-build --prefix "$PWD/target/sfcnet-install"
cmake -S cpp/examples -B target/consumer-build -DCMAKE_PREFIX_PATH="$PWD/target/sfcnet-install" -DCMAKE_BUILD_TYPE=Release
cmake --build target/consumer-build -j2
# Every interface's defaults: the learned method with the embedded model, which consolidates.
target/release/sfcnet detect --ascii examples/data/part.ply -o target/part.pcd --consolidated target/cli_moved.xyz \
  | tee target/cli.txt
cli=$(awk '{print $2}' target/cli.txt)
pcl=$(target/consumer-build/pcl_filter target/part.pcd target/part_out.pcd target/part_mesh.ply | awk '/points sharp/ {print $1}')
grep -aq "element face" target/part_mesh.ply || { echo "the PCL example wrote no mesh"; exit 1; }
awk 'f {print $1, $2, $3} /^DATA/ {f=1}' target/part.pcd > target/part.xyz
c=$(target/consumer-build/detect_c target/part.xyz target/c_moved.xyz | awk '{print $1}')
cxx=$(target/consumer-build/detect_cxx target/part.xyz target/cxx_moved.xyz | awk '{print $1}')
echo "sharp points: CLI $cli, PCL filter $pcl, C example $c, C++ example $cxx"
if [ "$cli" != "$pcl" ] || [ "$cli" != "$c" ] || [ "$cli" != "$cxx" ]; then
  echo "the installed package disagrees with the CLI"
  exit 1
fi
# The consolidated clouds of the C, C++ and PCL programs against the CLI's, to 1e-5.
python3 - target/cli_moved.xyz target/c_moved.xyz target/cxx_moved.xyz target/part_out.pcd <<'PY'
import sys
import numpy as np
def pcd(path):
    lines = open(path, "rb").read().split(b"\n")
    head = {l.split()[0]: l.split()[1:] for l in lines[:12] if l and not l.startswith(b"#")}
    if head[b"DATA"][0] != b"binary":
        raise SystemExit(f"{path}: expected a binary PCD")
    n = int(head[b"POINTS"][0])
    start = sum(len(l) + 1 for l in lines[: [i for i, l in enumerate(lines) if l.startswith(b"DATA")][0] + 1])
    fields = [f.decode() for f in head[b"FIELDS"]]
    size = [int(s) for s in head[b"SIZE"]]
    stride = sum(size)
    raw = open(path, "rb").read()[start : start + n * stride]
    rec = np.frombuffer(raw, dtype=np.uint8).reshape(n, stride)
    off = {f: sum(size[:i]) for i, f in enumerate(fields)}
    return np.stack([rec[:, off[a] : off[a] + 4].copy().view("<f4")[:, 0] for a in "xyz"], axis=1)
cli = np.loadtxt(sys.argv[1], usecols=(0, 1, 2))
for name, got in (("C example", np.loadtxt(sys.argv[2])), ("C++ example", np.loadtxt(sys.argv[3])),
                  ("PCL filter", pcd(sys.argv[4]))):
    if got.shape != cli.shape:
        raise SystemExit(f"{name}: {got.shape} points against the CLI's {cli.shape}")
    err = np.abs(got - cli).max()
    print(f"{name}: consolidated positions within {err:.2e} of the CLI's")
    if err > 1e-5:
        raise SystemExit(f"{name} disagrees with the CLI by {err}")
PY

# benches/by_family.py against means worked out by hand: two shafts and one part without a
# family (written by the extruded-profile generator, grouped as "-").
say "benches/by_family.py"
fam=target/by_family
rm -rf "$fam" && mkdir -p "$fam"
printf '# generator: sfcnet-brepgen 1\n# family: shaft\ncurves: []\n' > "$fam/a_features.yml"
cp "$fam/a_features.yml" "$fam/b_features.yml"
printf 'curves: []\n' > "$fam/c_features.yml"
cat > "$fam/run.json" <<JSON
{"rows": [{"method": "learned", "shapes": [
 {"model": "$fam/a.obj", "labels": {"recall": 0.5, "precision": 1.0, "f1": 0.6}, "ptf": 0.01},
 {"model": "$fam/b.obj", "labels": {"recall": 0.7, "precision": 0.8, "f1": 0.8}, "ptf": 0.03},
 {"model": "$fam/c.obj", "labels": {"recall": 0.9, "precision": 0.9, "f1": 0.9}, "ptf": null}]}]}
JSON
PYTHONIOENCODING=utf-8 python3 benches/by_family.py "$fam/run.json" | tee "$fam/out.md"
grep -q '^| shaft | 2 | 60.0 | 90.0 | 70.0 | 2.00 |$' "$fam/out.md" || { echo "by_family.py: wrong shaft row"; exit 1; }
grep -q '^| - | 1 | 90.0 | 90.0 | 90.0 | – |$' "$fam/out.md" || { echo "by_family.py: wrong row without a family"; exit 1; }
# And a real run's JSON, so that a renamed field of the report is caught: the three fixture
# models carry no family.
target/release/sfcnet -q eval --data tests/data/abc --points 3000 --method classic --json "$fam/real.json" > /dev/null
PYTHONIOENCODING=utf-8 python3 benches/by_family.py "$fam/real.json" | tee "$fam/real.md"
grep -q '^| - | 3 | ' "$fam/real.md" || { echo "by_family.py: the fixture run is not three parts without a family"; exit 1; }

# The native tests again under AddressSanitizer and UndefinedBehaviorSanitizer. Poisson
# reconstruction is left out here: pcl::Poisson (uninstrumented libpcl_surface) frees memory
# that the instrumented test allocated through Eigen's aligned allocator, which ASan reports as
# a bad free in PCL's own code, not ours.
say "native tests under ASan + UBSan"
san="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
cmake -S . -B target/cpp-asan -DCMAKE_BUILD_TYPE=Debug -DBUILD_TESTING=ON -DCMAKE_C_FLAGS="$san" -DCMAKE_CXX_FLAGS="$san" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" -DSFCNET_CARGO_FEATURES="$features"
cmake --build target/cpp-asan -j2 --target test_c_abi test_cxx test_threads test_pcl_filters
ASAN_OPTIONS=detect_leaks=1 target/cpp-asan/bin/test_c_abi
ASAN_OPTIONS=detect_leaks=1 target/cpp-asan/bin/test_cxx
ASAN_OPTIONS=detect_leaks=1 target/cpp-asan/bin/test_threads
ASAN_OPTIONS=detect_leaks=1 target/cpp-asan/bin/test_pcl_filters --gtest_filter=-Reconstruction.*

say "all tests passed"
