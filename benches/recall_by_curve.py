#!/usr/bin/env python3
"""Recall of the learned detector per sharp curve, by the curve's dihedral (turn) angle and
convexity: joins the CSV of `cargo run --release --example recall_by_curve DIR N` with the
angles measured on each model's mesh (the two triangles at every mesh edge along the curve).

Usage: benches/recall_by_curve.py DIR points.csv [D_MAX]
"""
import collections
import csv
import math
import sys

import numpy as np
import yaml

SUPPORTED = {"Line", "Circle", "Ellipse", "BSpline"}


def read_obj(path):
    v, f = [], []
    with open(path) as fh:
        for line in fh:
            if line.startswith("v "):
                v.append([float(x) for x in line.split()[1:4]])
            elif line.startswith("f "):
                f.append([int(x.split("/")[0]) - 1 for x in line.split()[1:4]])
    return np.array(v), np.array(f)


def curve_angles(directory, stem):
    verts, faces = read_obj(f"{directory}/{stem}.obj")
    edge_faces = collections.defaultdict(list)
    for fi, (a, b, c) in enumerate(faces):
        for e in ((a, b), (b, c), (c, a)):
            edge_faces[frozenset(e)].append(fi)
    normals = np.cross(verts[faces[:, 1]] - verts[faces[:, 0]], verts[faces[:, 2]] - verts[faces[:, 0]])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True) + 1e-30
    with open(f"{directory}/{stem}_features.yml") as fh:
        feats = yaml.safe_load(fh)
    out = []
    for c in feats.get("curves", []):
        if not c.get("sharp") or c.get("type") not in SUPPORTED:
            continue
        vi = c.get("vert_indices", [])
        angles, convex = [], []
        for a, b in zip(vi, vi[1:]):
            fs = edge_faces.get(frozenset((a, b)), [])
            if len(fs) != 2:
                continue
            n1, n2 = normals[fs[0]], normals[fs[1]]
            angles.append(math.degrees(math.acos(max(-1.0, min(1.0, float(n1 @ n2))))))
            opposite = [x for x in faces[fs[1]] if x not in (a, b)][0]
            convex.append(float((verts[opposite] - verts[a]) @ n1) < 0)
        out.append((c["type"], np.mean(angles) if angles else float("nan"), np.mean(convex) > 0.5 if convex else None))
    return out


def main():
    directory, points = sys.argv[1], sys.argv[2]
    d_max = float(sys.argv[3]) if len(sys.argv) > 3 else 0.03
    hits = collections.defaultdict(lambda: [0, 0, 0, 0])  # inner n, inner found, band n, band found
    with open(points) as fh:
        for row in csv.DictReader(fh):
            h = hits[(row["model"], int(row["curve"]))]
            inner = float(row["distance"]) <= d_max / 2
            h[2] += 1
            h[3] += int(row["predicted"])
            if inner:
                h[0] += 1
                h[1] += int(row["predicted"])
    angles = {}
    for stem in sorted({m for m, _ in hits}):
        for ci, a in enumerate(curve_angles(directory, stem)):
            angles[(stem, ci)] = a
    bins = [(0, 40), (40, 50), (50, 70), (70, 100), (100, 180)]
    table = collections.defaultdict(lambda: [0, 0, 0, 0, 0])
    for key, (n_in, f_in, n_b, f_b) in hits.items():
        kind, ang, convex = angles.get(key, ("?", float("nan"), None))
        b = next((f"{lo}-{hi}°" for lo, hi in bins if lo <= ang < hi), "unknown")
        for k in (("all", b), (("convex" if convex else "concave" if convex is not None else "?"), b), (kind, "any")):
            t = table[k]
            t[0] += 1
            t[1] += n_in
            t[2] += f_in
            t[3] += n_b
            t[4] += f_b
    print("| curves | turn angle | count | inner points | inner recall % | band recall % |")
    print("|---|---|---:|---:|---:|---:|")
    for (group, b), (n, n_in, f_in, n_b, f_b) in sorted(table.items()):
        print(f"| {group} | {b} | {n} | {n_in} | {100 * f_in / max(n_in, 1):.1f} | {100 * f_b / max(n_b, 1):.1f} |")


if __name__ == "__main__":
    main()
