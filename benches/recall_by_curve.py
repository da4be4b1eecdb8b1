#!/usr/bin/env python3
"""Recall of the learned detector per sharp curve, by the curve's dihedral (turn) angle and
convexity: joins the CSV of `cargo run --release --example recall_by_curve DIR N` with the
angles measured on each model's mesh (the two triangles at every mesh edge along the curve).
A second table splits every crease by its separation, a third the right-angle creases
(70-100 deg): the median
distance from the curve's interior (farther than 0.06 from its ends) to the nearest other
sharp curve, in the normalised frame (the mesh's half extent is 1), because a crease close to
another one (a low step, a shallow pocket) shares its neighbourhood with it.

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


def densified(verts, indices, step):
    """The polyline through `verts[indices]`, with points at most about `step` apart."""
    pieces = []
    for a, b in zip(indices, indices[1:]):
        p, q = verts[a], verts[b]
        n = max(2, int(np.linalg.norm(q - p) / step) + 1)
        pieces.append(p + (q - p) * np.linspace(0.0, 1.0, n)[:, None])
    return np.concatenate(pieces) if pieces else verts[indices]


def curve_separations(directory, stem, end_margin=0.06):
    """Per supported sharp curve (in `curve_angles`' order): the median distance from its points
    farther than `end_margin` from its two ends to the nearest other sharp curve, normalised by
    the mesh's half extent; NaN for a curve with no such points (a short one)."""
    verts, _ = read_obj(f"{directory}/{stem}.obj")
    half = float((verts.max(0) - verts.min(0)).max()) / 2
    with open(f"{directory}/{stem}_features.yml") as fh:
        feats = yaml.safe_load(fh)
    curves = [c for c in feats.get("curves", []) if c.get("sharp") and c.get("type") in SUPPORTED]
    dense = [densified(verts, c.get("vert_indices", []), half * 0.01) for c in curves]
    out = []
    for i, p in enumerate(dense):
        others = [q for j, q in enumerate(dense) if j != i and len(q)]
        if len(p) == 0 or not others:
            out.append(float("nan"))
            continue
        ends = p[[0, -1]]
        p = p[np.sqrt(((p[:, None] - ends[None]) ** 2).sum(-1)).min(1) / half > end_margin]
        if len(p) == 0:
            out.append(float("nan"))
            continue
        others = np.concatenate(others)
        # Brute force, by blocks: a few thousand points per part at most.
        d = np.concatenate([np.sqrt(((b[:, None] - others[None]) ** 2).sum(-1)).min(1) for b in np.array_split(p, max(1, len(p) // 256))])
        out.append(float(np.median(d)) / half)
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
    angles, separations = {}, {}
    for stem in sorted({m for m, _ in hits}):
        for ci, a in enumerate(curve_angles(directory, stem)):
            angles[(stem, ci)] = a
        for ci, s in enumerate(curve_separations(directory, stem)):
            separations[(stem, ci)] = s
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
    sep_bins = [(0.0, 0.06), (0.06, 0.1), (0.1, 0.2), (0.2, math.inf)]
    by_sep = collections.defaultdict(lambda: [0, 0, 0])
    for key, (n_in, f_in, _, _) in hits.items():
        _, ang, convex = angles.get(key, ("?", float("nan"), None))
        if convex is None or not 70 <= ang < 100:
            continue
        sep = separations.get(key, float("nan"))
        b = next((f"{lo}-{hi}" for lo, hi in sep_bins if lo <= sep < hi), "short (no interior)")
        t = by_sep[("convex" if convex else "concave", b)]
        t[0] += 1
        t[1] += n_in
        t[2] += f_in
    # Every sharp crease by separation: the close-crease bins are steps, grooves, lips and
    # chamfer bands.
    close_bins = [(0.0, 0.04), (0.04, 0.1), (0.1, 0.2), (0.2, math.inf)]
    by_close = collections.defaultdict(lambda: [0, 0, 0])
    for key, (n_in, f_in, _, _) in hits.items():
        sep = separations.get(key, float("nan"))
        b = next((f"{lo}-{hi}" for lo, hi in close_bins if lo <= sep < hi), "short (no interior)")
        t = by_close[b]
        t[0] += 1
        t[1] += n_in
        t[2] += f_in
    print()
    print("| all creases: separation | count | inner points | inner recall % |")
    print("|---|---:|---:|---:|")
    for b, (n, n_in, f_in) in sorted(by_close.items()):
        print(f"| {b} | {n} | {n_in} | {100 * f_in / max(n_in, 1):.1f} |")
    print()
    print("| 70-100° creases | separation | count | inner points | inner recall % |")
    print("|---|---|---:|---:|---:|")
    for (group, b), (n, n_in, f_in) in sorted(by_sep.items()):
        print(f"| {group} | {b} | {n} | {n_in} | {100 * f_in / max(n_in, 1):.1f} |")


if __name__ == "__main__":
    main()
