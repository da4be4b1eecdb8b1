#!/usr/bin/env python3
"""Label metrics of one `sfcnet eval --json` run, by part family.

The B-rep generator (scripts/brepgen) writes each part's family (shaft, shell, flange, ...) in
a `# family: NAME` comment at the top of its `_features.yml`; a split's mean F1 hides which
kinds of part a model is weak on. Models without that comment (the extruded-profile generator,
real ABC models) are grouped as `-`. Means over the parts of each family, as `sfcnet eval`
averages over the parts of a split (PtF over the parts that have one, `–` where none has);
the first row of the run (its first `--method`) is used.

Usage: benches/by_family.py RUN.json [DATA_DIR]
  (DATA_DIR: where the `_features.yml` files are; default: beside each model's mesh)
"""
import collections
import json
import math
import os
import sys


def family(mesh, data_dir):
    stem = os.path.splitext(os.path.basename(mesh))[0]
    folder = data_dir if data_dir else os.path.dirname(mesh)
    # ABC's own names pair NAME_trimesh_K.obj with NAME_features_K.yml.
    name = stem.replace("_trimesh_", "_features_") + ".yml" if "_trimesh_" in stem else f"{stem}_features.yml"
    path = os.path.join(folder, name)
    try:
        with open(path) as fh:
            for line in fh:
                if not line.startswith("#"):
                    break
                if line.startswith("# family:"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        print(f"warning: {path} not found; {mesh} counted without a family", file=sys.stderr)
    return "-"


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    try:
        with open(sys.argv[1]) as fh:
            run = json.load(fh)
    except (OSError, ValueError) as e:
        sys.exit(f"{sys.argv[1]}: not an `sfcnet eval --json` file ({e})")
    data_dir = sys.argv[2] if len(sys.argv) > 2 else None
    rows = run.get("rows") or []
    if not rows:
        sys.exit(f"{sys.argv[1]}: no method rows")
    by = collections.defaultdict(list)
    for shape in rows[0]["shapes"]:
        by[family(shape["model"], data_dir)].append(shape)
    print(f"| family ({rows[0]['method']}) | parts | Rec | Pre | F1 | PtF ×1e-2 |")
    print("|---|---:|---:|---:|---:|---:|")

    def mean(xs):
        xs = [x for x in xs if x is not None]
        return sum(xs) / len(xs) if xs else float("nan")

    for name, shapes in sorted(by.items(), key=lambda kv: mean(s["labels"]["f1"] for s in kv[1])):
        rec = mean(s["labels"]["recall"] for s in shapes)
        pre = mean(s["labels"]["precision"] for s in shapes)
        f1 = mean(s["labels"]["f1"] for s in shapes)
        ptf = mean(s["ptf"] for s in shapes)
        ptf = "–" if math.isnan(ptf) else f"{100 * ptf:.2f}"
        print(f"| {name} | {len(shapes)} | {100 * rec:.1f} | {100 * pre:.1f} | {100 * f1:.1f} | {ptf} |")


if __name__ == "__main__":
    main()
