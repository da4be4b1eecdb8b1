#!/usr/bin/env bash
# Resolution for close creases: which design separates two creases 0.02-0.04 apart (a step, a
# groove, a lip, a chamfer band). Each variant is a warm start from BASE (its layer shapes kept;
# new query planes start at zero weight; the voxel shapes no parameter) for one epoch on a mixed
# training folder (the first MODELS B-rep training parts and the first MODELS extruded ones,
# interleaved; noise up to 0.035, 30 % of the clouds scanned, as the shipped model was trained),
# then scored on validation parts, never on a test split: F1 at the default call (`sfcnet
# eval`) on the first VAL B-rep and VAL extruded validation parts and on the real ABC models,
# recall by crease separation and angle on the B-rep ones (benches/recall_by_curve.py), and
# seconds per cloud. The control is the same warm start at the base architecture, so that every
# row differs from it by one option only. Two runs train side by side, one core each; each
# checkpoints, and rerunning the script resumes the unfinished ones.
# Usage: benches/resolution_ablation.sh [BASE=models/sfcnet-dgcnn.sfm] [MODELS=1200] [VAL=100]
#        [OUT=data/runs/resolution]     (needs the splits of scripts/make-data.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
base=${1:-models/sfcnet-dgcnn.sfm}
models=${2:-1200}
val=${3:-100}
out=${4:-data/runs/resolution}
bin=${SFCNET_BIN:-target/release/sfcnet}
mkdir -p "$out"

link() { # SRC_OBJ DIR NAME
  ln -sf "$(realpath "$1")" "$2/$3.obj"
  ln -sf "$(realpath "${1%.obj}_features.yml")" "$2/$3_features.yml"
}
if [ ! -f "$out/train/.done" ]; then
  rm -rf "$out/train" && mkdir -p "$out/train"
  k=0
  for i in $(seq 0 $((models - 1))); do
    for src in "data/brep-train/brep_$(printf %05d "$i").obj" "data/train/part_$(printf %05d "$i").obj"; do
      link "$src" "$out/train" "$(printf 't%05d' $k)"
      k=$((k + 1))
    done
  done
  touch "$out/train/.done"
fi

train() { # NAME [architecture options]
  local name=$1
  shift
  [ -f "$out/$name.done" ] && return
  local resume=()
  [ -d "$out/$name.sfm.ckpt" ] && resume=(--resume)
  $bin -q --threads 1 train --data "$out/train" --val data/mix-val --init "$base" --lr 3e-4 \
    --phase1-epochs 0 --epochs 1 --seed 71 --noise-max 0.035 --scan-share 0.3 \
    --out "$out/$name.sfm" "${resume[@]}" "$@" > "$out/$name.log" 2>&1
  touch "$out/$name.done"
}

variants=(control voxel030 voxel035 voxel025 planes8)
options() {
  case $1 in
    control) ;;
    voxel035) echo --voxel 0.035 ;;
    voxel030) echo --voxel 0.03 ;;
    voxel025) echo --voxel 0.025 ;;
    planes8) echo --query-planes 8 ;;
  esac
}
for ((v = 0; v < ${#variants[@]}; v += 2)); do
  a=${variants[$v]} b=${variants[$((v + 1))]:-}
  # shellcheck disable=SC2046
  train "$a" $(options "$a") &
  # shellcheck disable=SC2046
  [ -z "$b" ] || train "$b" $(options "$b") &
  wait
done

for split in brep-val val; do
  mkdir -p "$out/$split"
  for f in $(ls data/$split/*.obj | head -n "$val"); do link "$f" "$out/$split" "$(basename "$f" .obj)"; done
done

score() { # NAME
  local name=$1 model=$out/$1.sfm
  [ -f "$out/$name.md" ] && return
  {
    echo "## $name"
    echo "split: | method | Rec | Pre | IoU | F1 | Acc | Chamfer ×1e-2 | PtF ×1e-2 | s/cloud | shapes w/o prediction |"
    for split in brep-val val; do
      echo "$split: $($bin -q --threads 1 eval --data "$out/$split" --model "$model" | grep -E '^\| learned')"
    done
    echo "abc-real: $($bin -q --threads 1 eval --data ../shared/data/abc-real --model "$model" | grep -E '^\| learned')"
    local t0 t1
    t0=$(date +%s.%N)
    target/release/examples/recall_by_curve "$out/brep-val" "$val" 3 "$model" > "$out/$name.points.csv"
    t1=$(date +%s.%N)
    echo "recall_by_curve over $val B-rep parts: $(echo "$t1 - $t0" | bc) s"
    python3 benches/recall_by_curve.py "$out/brep-val" "$out/$name.points.csv"
  } > "$out/$name.md.part"
  mv "$out/$name.md.part" "$out/$name.md"
}
[ -x target/release/examples/recall_by_curve ] || cargo build -q --release --locked --example recall_by_curve
for ((v = 0; v < ${#variants[@]}; v += 2)); do
  score "${variants[$v]}" &
  [ -z "${variants[$((v + 1))]:-}" ] || score "${variants[$((v + 1))]}" &
  wait
done
for n in "${variants[@]}"; do cat "$out/$n.md"; done
