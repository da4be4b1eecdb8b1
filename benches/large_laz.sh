#!/usr/bin/env bash
# Time and peak memory of `sfcnet info` (read) and `sfcnet detect` (read, detect with the
# default call, write LAZ), in memory (`--stream off`) and streamed in chunks (`--stream on`),
# on LAZ files of N points written by laspy/lazrs: points on the faces of a 100 m box at
# UTM-like coordinates (scale 1 mm), intensity, classification, GPS time. The two detections'
# outputs are compared byte for byte.
# Usage: bash benches/large_laz.sh [N ...]   (default: 1000000 10000000); above MEMORY_MAX
# points (default 20000000) only the streamed detection runs.
# Prints a Markdown table; needs laspy and lazrs (scripts/setup.sh) and /usr/bin/time.
# SFCNET_BIN names another sfcnet binary (default: target/release/sfcnet).
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${SFCNET_BIN:-target/release/sfcnet}
[ -x "$bin" ] || cargo build --release --locked
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
sizes=("$@")
[ ${#sizes[@]} -gt 0 ] || sizes=(1000000 10000000)
echo "| points | file MB | step | wall s | peak RSS MiB |"
echo "|---:|---:|---|---:|---:|"
for n in "${sizes[@]}"; do
  python3 - "$n" "$dir/in.laz" <<'PY'
import sys
import laspy
import numpy as np
n, out = int(sys.argv[1]), sys.argv[2]
h = laspy.LasHeader(point_format=6, version="1.4")
h.scales = np.array([0.001] * 3)
h.offsets = np.array([500000.0, 4000000.0, 0.0])
rng = np.random.default_rng(0)
with laspy.open(out, mode="w", header=h) as w:
    for s in range(0, n, 1_000_000):
        m = min(1_000_000, n - s)
        u = rng.uniform(-1, 1, (m, 3))
        u[np.arange(m), rng.integers(0, 3, m)] = np.sign(rng.uniform(-1, 1, m))
        p = laspy.ScaleAwarePointRecord.zeros(m, header=h)
        p.x, p.y, p.z = 500000 + 50 * u[:, 0], 4000000 + 50 * u[:, 1], 50 + 50 * u[:, 2]
        p.intensity = rng.integers(0, 65535, m)
        p.classification = rng.integers(0, 20, m)
        p.gps_time = rng.uniform(0, 1e5, m)
        w.write_points(p)
PY
  mb=$(du -m "$dir/in.laz" | cut -f1)
  steps=(read "detect, in memory" "detect, streamed")
  [ "$n" -le "${MEMORY_MAX:-20000000}" ] || steps=(read "detect, streamed")
  for step in "${steps[@]}"; do
    case "$step" in
      read) cmd=("$bin" -q info "$dir/in.laz") ;;
      "detect, in memory") cmd=("$bin" -q detect "$dir/in.laz" -o "$dir/memory.laz" --stream off) ;;
      *) cmd=("$bin" -q detect "$dir/in.laz" -o "$dir/streamed.laz" --stream on) ;;
    esac
    /usr/bin/time -f "%e %M" -o "$dir/t" "${cmd[@]}" > /dev/null
    read -r wall kb < "$dir/t"
    echo "| $n | $mb | $step | $wall | $((kb / 1024)) |"
  done
  [ ! -e "$dir/memory.laz" ] || cmp -s "$dir/memory.laz" "$dir/streamed.laz" || echo "| $n | | the streamed output differs from the in-memory one | | |"
  rm -f "$dir/memory.laz" "$dir/streamed.laz"
done
