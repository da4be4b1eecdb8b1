#!/usr/bin/env bash
# The ablation of the default backbone: three runs with the same, shortened
# budget — the full method, without the oracle (labels and noise drawn once per model), and
# without the displacement head (w_d = 0) — then each evaluated on the test split.
# The budget (MODELS training models, EPOCHS epochs, the first on labels) is smaller than the
# shipped model's, so compare the three rows with each other, not with the shipped model. The
# architecture is `sfcnet train`'s default (the shipped model's); evaluations are of the network
# alone (`--refine false`).
# Each run checkpoints; rerunning this script resumes the unfinished ones.
# Usage: [SFCNET_BIN=path] benches/ablation.sh [MODELS=600] [EPOCHS=3] [OUT=data/runs/ablation]
# (SFCNET_BIN: a copy of the binary, so that rebuilding target/ during the runs changes nothing.)
set -euo pipefail
models=${1:-600}
epochs=${2:-3}
out=${3:-data/runs/ablation}
bin=${SFCNET_BIN:-target/release/sfcnet}
mkdir -p "$out"

train() { # NAME [extra train options]
  local name=$1
  shift
  if [ -f "$out/$name.done" ]; then return; fi
  local resume=()
  [ -d "$out/$name.sfm.ckpt" ] && resume=(--resume)
  $bin train -q --data data/train --val data/val --backbone dgcnn --out "$out/$name.sfm" \
    --max-models "$models" --epochs "$epochs" --phase1-epochs 1 --seed 1 "${resume[@]}" "$@"
  touch "$out/$name.done"
}

train full
train no_oracle --no-oracle
train no_displacement --no-displacement

: > "$out/table.md"
for name in full no_oracle no_displacement; do
  echo "$name" >> "$out/table.md"
  # The network alone: the band refinement votes with the displacements, which one run lacks.
  $bin eval -q --data data/test --method learned --refine false --model "$out/$name.sfm" | grep -E '^\| (learned|true)' >> "$out/table.md"
done
cat "$out/table.md"
