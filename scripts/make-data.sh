#!/usr/bin/env bash
# Regenerates every data split under data/ (seeded, so the same files every time) and the mixed
# folders the shipped model trains and validates on:
#   data/train, data/val, data/test          extruded-profile parts (sfcnet data synth)
#   data/brep-train, -val, -test             B-rep parts (scripts/brepgen, OpenCascade)
#   data/mix-train                           both training splits (symbolic links)
#   data/mix-val                             validation for model selection: B-rep, extruded and
#                                            the real ABC models of ../shared/data/abc-real,
#                                            interleaved so that the first 40 hold all three
# Usage: bash scripts/make-data.sh [JOBS]    (needs a release build and the generator's Python
# packages: pip install -r scripts/brepgen/requirements.txt)
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=${1:-2}
sfcnet=target/release/sfcnet
[ -x "$sfcnet" ] || cargo build --release --locked
gen_synth() { [ -f "data/$3/part_$(printf %05d $(($1 - 1))).obj" ] || "$sfcnet" -q data synth --count "$1" --seed "$2" --out "data/$3"; }
gen_brep() {
  [ -f "data/$3/brep_summary.json" ] && [ "$(python3 -c "import json;print(json.load(open('data/$3/brep_summary.json'))['models'])")" = "$1" ] && return
  python3 scripts/brepgen/brepgen.py --count "$1" --seed "$2" --out "data/$3" --jobs "$jobs"
}
gen_synth 2000 1 train
gen_synth 200 2 val
gen_synth 200 3 test
gen_brep 200 1002 brep-val
gen_brep 200 1003 brep-test
gen_brep 2000 1001 brep-train

link() { # link SRC_OBJ DEST_DIR NAME
  local src=$1 dir=$2 name=$3 yml
  yml=$(ls "${src%.obj}"_features.yml 2>/dev/null || ls "$(dirname "$src")/$(basename "$src" .obj | sed 's/_trimesh_/_features_/').yml")
  ln -sf "$(realpath "$src")" "$dir/$name.obj"
  ln -sf "$(realpath "$yml")" "$dir/${name}_features.yml"
}
rm -rf data/mix-train data/mix-val
mkdir -p data/mix-train data/mix-val
for f in data/train/*.obj data/brep-train/*.obj; do link "$f" data/mix-train "$(basename "$f" .obj)"; done
# Validation order: B-rep, extruded, B-rep, extruded, ..., with an ABC model every fifth place.
mapfile -t B < <(ls data/brep-val/*.obj)
mapfile -t S < <(ls data/val/*.obj)
mapfile -t A < <(ls ../shared/data/abc-real/*_trimesh_*.obj 2>/dev/null || true)
k=0 a=0
for i in $(seq 0 199); do
  for src in "${B[$i]}" "${S[$i]}"; do
    link "$src" data/mix-val "$(printf 'v%04d' $k)"; k=$((k + 1))
    if [ $((k % 5)) -eq 4 ] && [ $a -lt ${#A[@]} ]; then
      link "${A[$a]}" data/mix-val "$(printf 'v%04d' $k)"; k=$((k + 1)); a=$((a + 1))
    fi
  done
done
echo "data/mix-train: $(ls data/mix-train/*.obj | wc -l) models; data/mix-val: $(ls data/mix-val/*.obj | wc -l)"
