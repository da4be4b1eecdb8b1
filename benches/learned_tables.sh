#!/usr/bin/env bash
# The evaluation tables of the learned detector (docs/results.md), on the synthetic test split
# (data/test: `sfcnet data synth --count 200 --seed 3 --out data/test`), with the embedded model.
# Writes markdown to OUT (default target/tables/) and prints it. Needs the CGAL VCM harness:
#   cmake -S benches/cgal_vcm -B target/cgal_vcm && cmake --build target/cgal_vcm
# Usage: [METHODS=learned,classic,vcm] [MODEL=M.sfm] [PASSES=N] [REFINE=false] benches/learned_tables.sh [TEST_DIR] [OUT]
# METHODS=learned MODEL=candidate.sfm re-measures only a candidate model's rows (the classic and
# VCM rows do not depend on it, and every evaluation is seeded).
set -euo pipefail
test=${1:-data/test}
out=${2:-target/tables}
mkdir -p "$out"
bin=target/release/sfcnet
vcm=target/cgal_vcm/sfcnet_vcm
methods=${METHODS:-learned,classic,vcm}
model="${MODEL:+--model $MODEL} ${PASSES:+--passes $PASSES} ${REFINE:+--refine $REFINE}"

# Table 2 (noise 0.01, d_max 0.03): learned, classic, CGAL VCM and the two reference rows, with
# the primitive table (Figure 8) for the first method, learned; then robustness: noise at
# d_max 0.03, and d_max at noise 0.01 (the same model throughout). The VCM harness is
# single-threaded, so two evaluations run side by side.
ev() { # NAME NOISE DMAX [more eval options]
  local name=$1 noise=$2 dmax=$3
  shift 3
  # shellcheck disable=SC2086 # $model is empty or a few words
  $bin eval -q --data "$test" --method "$methods" $model --vcm-bin "$vcm" --noise "$noise" --dmax "$dmax" "$@" > "$out/r_$name.md"
}
export -f ev
export bin test vcm out methods model
printf '%s\n' "n1 0.01 0.03 --extract --by-distance --json $out/main.json" "n0 0 0.03" "n2 0.02 0.03" "n3 0.03 0.03" \
  "d2 0.01 0.02" "d5 0.01 0.05" | xargs -P 2 -L 1 bash -c 'ev "$@"' ev
cp "$out/r_n1.md" "$out/main.md"
: > "$out/robustness.md"
for r in "n0 noise 0, d_max 0.03" "n1 noise 0.01, d_max 0.03" "n2 noise 0.02, d_max 0.03" "n3 noise 0.03, d_max 0.03" \
         "d2 noise 0.01, d_max 0.02" "d5 noise 0.01, d_max 0.05"; do
  echo "${r#* }" >> "$out/robustness.md"
  # The label table only (the first one; main's primitive table follows a blank line).
  awk 'NF == 0 && n {exit} /^\| (learned|classic|CGAL|true)/ {print; n++}' "$out/r_${r%% *}.md" >> "$out/robustness.md"
done

# Density: the same 20 test parts at 10k and at 1M points.
# shellcheck disable=SC2086
$bin eval -q --data "$test" --max-models 20 --points 10000 --method learned $model --json "$out/d10k.json" > "$out/density_10k.md"
# shellcheck disable=SC2086
$bin eval -q --data "$test" --max-models 20 --points 1000000 --method learned $model --json "$out/d1m.json" > "$out/density_1m.md"
python3 - "$out" <<'PY'
import json, sys
o = sys.argv[1]
a = json.load(open(f"{o}/d10k.json"))["rows"][0]["shapes"]
b = json.load(open(f"{o}/d1m.json"))["rows"][0]["shapes"]
gaps = [y["labels"]["f1"] - x["labels"]["f1"] for x, y in zip(a, b)]
m10 = sum(x["labels"]["f1"] for x in a) / len(a)
m1m = sum(y["labels"]["f1"] for y in b) / len(b)
with open(f"{o}/density.md", "w") as f:
    f.write(f"mean F1 10k {m10:.4f}, 1M {m1m:.4f}, gap {m1m - m10:+.4f}; per part |gap| median "
            f"{sorted(abs(g) for g in gaps)[len(gaps)//2]:.4f}, max {max(abs(g) for g in gaps):.4f}, "
            f"{sum(abs(g) <= 0.03 for g in gaps)}/{len(gaps)} parts within 0.03\n")
PY
cat "$out"/main.md "$out"/robustness.md "$out"/density.md
