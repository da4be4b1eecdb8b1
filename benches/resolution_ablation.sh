#!/usr/bin/env bash
# Resolution for close creases: which design separates two creases 0.02-0.04 apart (a step, a
# groove, a lip, a chamfer band). Each variant is a warm start from BASE (its layer shapes kept;
# new query planes start at zero weight; the voxel shapes no parameter) for EPOCHS epochs on the
# first MODELS B-rep training parts, then scored on the first VAL B-rep validation parts:
# F1 at the default call (`sfcnet eval`), recall by crease separation and angle
# (benches/recall_by_curve.py), and seconds per cloud. The control is the same warm start at
# the base architecture, so that every row differs from it by one option only.
# Each run checkpoints; rerunning the script resumes the unfinished ones.
# Usage: benches/resolution_ablation.sh [BASE=models/sfcnet-dgcnn.sfm] [MODELS=300] [EPOCHS=1]
#        [VAL=60] [OUT=data/runs/resolution]
set -euo pipefail
base=${1:-models/sfcnet-dgcnn.sfm}
models=${2:-300}
epochs=${3:-1}
val=${4:-60}
out=${5:-data/runs/resolution}
bin=${SFCNET_BIN:-target/release/sfcnet}
mkdir -p "$out"

train() { # NAME [architecture options]
  local name=$1
  shift
  [ -f "$out/$name.done" ] && return
  local resume=()
  [ -d "$out/$name.sfm.ckpt" ] && resume=(--resume)
  $bin -q --threads 1 train --data data/brep-train --val data/brep-val --init "$base" --lr 2e-4 \
    --phase1-epochs 0 --epochs "$epochs" --max-models "$models" --val-models 20 --seed 71 \
    --noise-max 0.035 --out "$out/$name.sfm" "${resume[@]}" "$@"
  touch "$out/$name.done"
}

train control
train voxel035 --voxel 0.035
train voxel030 --voxel 0.03
train planes8 --query-planes 8

mkdir -p "$out/val"
for f in $(ls data/brep-val/*.obj | head -n "$val"); do
  ln -sf "$(realpath "$f")" "$out/val/"
  ln -sf "$(realpath "${f%.obj}_features.yml")" "$out/val/"
done
: > "$out/table.md"
for name in control voxel035 voxel030 planes8; do
  {
    echo "## $name"
    $bin -q --threads 1 eval --data "$out/val" --model "$out/$name.sfm" | grep -E '^\| learned'
    cargo run -q --release --example recall_by_curve "$out/val" "$val" 3 "$out/$name.sfm" > "$out/$name.points.csv"
    python3 benches/recall_by_curve.py "$out/val" "$out/$name.points.csv" | sed -n '/all creases: separation/,/^$/p'
  } >> "$out/table.md"
done
cat "$out/table.md"
