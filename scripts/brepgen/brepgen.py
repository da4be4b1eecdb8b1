#!/usr/bin/env python3
"""sfcnet's B-rep training-data generator: CAD parts modelled on OpenCascade (through the
`cadquery-ocp` wheel), written in the ABC dataset's format that `sfcnet train`, `sfcnet eval`
and `sfcnet data check` read.

Model i depends only on (seed, i): its family is drawn from a generator seeded with (seed, i),
its dimensions from one seeded with (seed, i, attempt), and a draw that a modelling step
refuses (a boolean or a round that fails, an invalid solid) is drawn again with the next
attempt.

Usage:
    python3 scripts/brepgen/brepgen.py --out DIR --count N [--seed S] [--start I] [--jobs J]
        [--families shaft,nut,...] [--prefix brep]
"""

import argparse
import json
import math
import multiprocessing
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import export  # noqa: E402
import parts  # noqa: E402

from OCP.Bnd import Bnd_Box  # noqa: E402
from OCP.BRepBndLib import BRepBndLib  # noqa: E402

MAX_ATTEMPTS = 20
VERSION = 1
# OpenCascade's booleans and meshing can run away on a rare draw (seen: 12 GB for one part). An
# address-space limit per process makes that draw fail with an allocation error, which is caught
# like any other refused draw, and deterministic, unlike a timeout.
MEMORY_LIMIT = 4 << 30


def limit_memory():
    import resource

    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    cap = MEMORY_LIMIT if hard == resource.RLIM_INFINITY else min(MEMORY_LIMIT, hard)
    resource.setrlimit(resource.RLIMIT_AS, (cap, hard))


def bbox_size(shape):
    b = Bnd_Box()
    BRepBndLib.Add_s(shape, b)
    x0, y0, z0, x1, y1, z1 = b.Get()
    return max(x1 - x0, y1 - y0, z1 - z0)


def make(seed, i, families):
    """(family, attempt, vertices, triangles, curves) of model i."""
    last = None
    # The family is drawn once, so that a family whose draws fail more often is not thinned out.
    name = families[int(np.random.default_rng([seed, i]).integers(0, len(families)))]
    for attempt in range(MAX_ATTEMPTS):
        rng = np.random.default_rng([seed, i, attempt])
        try:
            shape = parts.FAMILIES[name](rng)
            shape = parts.transform(shape, parts.random_rotation(rng))
            size = bbox_size(shape)
            v, t, c = export.analyse(shape, size)
            if len(t) < 4 or not any(x["sharp"] for x in c):
                raise parts.PartError("no triangles or no sharp curve")
            return name, attempt, v, t, c
        except (parts.PartError, export.ExportError, RuntimeError, Exception) as e:  # noqa: BLE001
            last = f"{name}: {e}"
    raise RuntimeError(f"model {i}: no valid part in {MAX_ATTEMPTS} attempts (last: {last})")


def job(args):
    out, prefix, seed, i, families = args
    t0 = time.time()
    name, attempt, v, t, c = make(seed, i, families)
    stem = os.path.join(out, f"{prefix}_{i:05d}")
    meta = {"generator": f"sfcnet-brepgen {VERSION}", "seed": seed, "index": i, "family": name, "attempt": attempt}
    export.write_model(stem + ".obj", stem + "_features.yml", v, t, c, meta)
    sharp = [x for x in c if x["sharp"]]
    return {
        "index": i,
        "family": name,
        "attempt": attempt,
        "vertices": len(v),
        "triangles": len(t),
        "curves": len(c),
        "sharp": len(sharp),
        "concave": sum(1 for x in sharp if not x["convex"]),
        "angles": [x["angle"] for x in sharp],
        "seconds": round(time.time() - t0, 3),
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", required=True, help="output folder")
    ap.add_argument("--count", type=int, required=True, help="number of models")
    ap.add_argument("--start", type=int, default=0, help="index of the first model")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--prefix", default="brep")
    ap.add_argument("--families", default=",".join(parts.FAMILIES), help="comma-separated subset of: "
                    + ", ".join(parts.FAMILIES))
    a = ap.parse_args()
    families = [f for f in a.families.split(",") if f]
    unknown = [f for f in families if f not in parts.FAMILIES]
    if unknown:
        ap.error(f"unknown families: {', '.join(unknown)}")
    if not a.prefix.replace("-", "").replace("_", "").isalnum():
        ap.error("--prefix: letters, digits, '-' and '_' only")
    os.makedirs(a.out, exist_ok=True)
    tasks = [(a.out, a.prefix, a.seed, i, families) for i in range(a.start, a.start + a.count)]
    t0 = time.time()
    stats = []
    if a.jobs > 1:
        with multiprocessing.Pool(a.jobs, initializer=limit_memory) as pool:
            for k, s in enumerate(pool.imap(job, tasks)):
                stats.append(s)
                print(f"[{k + 1}/{len(tasks)}] {a.prefix}_{s['index']:05d} {s['family']} sharp {s['sharp']} "
                      f"({s['seconds']} s)", file=sys.stderr, flush=True)
    else:
        limit_memory()
        for k, t in enumerate(tasks):
            s = job(t)
            stats.append(s)
            print(f"[{k + 1}/{len(tasks)}] {a.prefix}_{s['index']:05d} {s['family']} sharp {s['sharp']} "
                  f"({s['seconds']} s)", file=sys.stderr, flush=True)
    angles = [x for s in stats for x in s["angles"]]
    hist = np.histogram(angles, bins=[30, 45, 60, 75, 90, 105, 120, 150, 180])[0].tolist() if angles else []
    summary = {
        "generator": f"sfcnet-brepgen {VERSION}",
        "seed": a.seed,
        "models": len(stats),
        "seconds": round(time.time() - t0, 1),
        "families": {f: sum(1 for s in stats if s["family"] == f) for f in families},
        "sharp_curves": len(angles),
        "concave_sharp_curves": sum(s["concave"] for s in stats),
        "sharp_angle_histogram": {"bins": [30, 45, 60, 75, 90, 105, 120, 150, 180], "counts": hist},
    }
    with open(os.path.join(a.out, f"{a.prefix}_summary.json"), "w") as f:
        json.dump(summary, f, indent=1)
    print(json.dumps(summary), file=sys.stderr)


if __name__ == "__main__":
    main()
