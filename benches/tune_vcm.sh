#!/usr/bin/env bash
# Tunes CGAL VCM's (R, r, threshold) once on the validation split (the first 20 models, noise
# 0.01, d_max 0.03) by F1, as the evaluation in docs/results.md uses it. Needs the harness:
#   cmake -S benches/cgal_vcm -B target/cgal_vcm && cmake --build target/cgal_vcm
# Usage: benches/tune_vcm.sh [VAL_DIR] [MODELS]
set -euo pipefail
val=${1:-data/val}
n=${2:-20}
bin=target/cgal_vcm/sfcnet_vcm
echo "| R | r | threshold | F1 | PtF ×1e-2 |"
echo "|---:|---:|---:|---:|---:|"
for R in 0.1 0.15 0.2; do
  for r in 0.03 0.05; do
    for t in 0.05 0.09 0.16; do
      row=$(target/release/sfcnet eval -q --data "$val" --max-models "$n" --method vcm --vcm-bin "$bin" \
        --vcm-params "$R,$r,$t" | grep '^| CGAL VCM')
      f1=$(echo "$row" | awk -F'|' '{gsub(/ /,"",$6); print $6}')
      ptf=$(echo "$row" | awk -F'|' '{gsub(/ /,"",$9); print $9}')
      echo "| $R | $r | $t | $f1 | $ptf |"
    done
  done
done
