#!/usr/bin/env python3
"""The paper's Figure 9 experiment: Poisson reconstruction of a raw noisy cloud versus the same
cloud consolidated, Chamfer distance of each reconstruction to the true mesh.

For each synthetic model: 10 000 area-uniform points with noise U(+-0.01) in the normalised frame
(`sfcnet data label`), then five clouds, each given PCA normals of the noisy surface oriented
over the whole cloud by `sfcnet consolidate` (the same normal pipeline for all):
  raw        the noisy points;
  classic    `sfcnet consolidate` on them (the classic detector does not move points);
  learned    `sfcnet consolidate` with the learned detector: its sharp points moved by their
             predicted displacement, replacing the originals;
  oracle     true sharp points moved by their true displacement (what a perfect displacement
             would give), replacing the originals;
  joined     the same consolidated points added to the raw ones (`consolidate --join`).
Open3D's screened Poisson (depth 8) meshes each; the Chamfer distance (mean of both one-sided
mean distances, 50 000 samples each) to the true mesh is reported in the normalised frame.

Usage: python3 benches/fig9_poisson.py SFCNET_BINARY MODELS_DIR [COUNT]
Prints a markdown table; exits non-zero if Open3D is missing or a step fails.
"""
import glob
import os
import subprocess
import sys
import tempfile

import numpy as np
import open3d as o3d


def run(*args):
    subprocess.run(list(args), check=True, stdout=subprocess.DEVNULL)


def read_ply_vertices(path):
    return o3d.t.io.read_point_cloud(path)


def chamfer(mesh, truth, n=50_000, seed=0):
    o3d.utility.random.seed(seed)
    a = np.asarray(mesh.sample_points_uniformly(n).points)
    b = np.asarray(truth.sample_points_uniformly(n).points)
    ta, tb = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(a)), o3d.geometry.PointCloud(o3d.utility.Vector3dVector(b))
    return 0.5 * (np.mean(ta.compute_point_cloud_distance(tb)) + np.mean(tb.compute_point_cloud_distance(ta)))


def poisson(ply):
    pc = o3d.io.read_point_cloud(ply)
    # One thread: Open3D's multi-threaded Poisson segfaults now and then (isl-org/Open3D#6828;
    # seen here once in CI, the process died with no output); one thread is deterministic too.
    mesh, _ = o3d.geometry.TriangleMesh.create_from_point_cloud_poisson(pc, depth=8, n_threads=1)
    return mesh


def main():
    sfcnet, models = sys.argv[1], sys.argv[2]
    count = int(sys.argv[3]) if len(sys.argv) > 3 else 10
    objs = sorted(glob.glob(os.path.join(models, "*.obj")))[:count]
    rows = {"raw": [], "classic": [], "learned": [], "oracle": [], "joined": []}
    with tempfile.TemporaryDirectory() as d:
        for i, obj in enumerate(objs):
            feats = obj[:-4] + "_features.yml"
            truth = o3d.io.read_triangle_mesh(obj)
            v = np.asarray(truth.vertices)
            lo, hi = v.min(0), v.max(0)
            center, scale = (lo + hi) / 2, (hi - lo).max() / 2
            truth.vertices = o3d.utility.Vector3dVector((v - center) / scale)
            # Clean samples in the normalised frame, then labelled with fresh noise.
            o3d.utility.random.seed(i)
            clean = np.asarray(truth.sample_points_uniformly(10_000).points)
            pts = os.path.join(d, "p.xyz")
            np.savetxt(pts, clean)
            lab = os.path.join(d, "l.ply")
            run(sfcnet, "data", "label", "-q", "--mesh", obj, "--features", feats, "--points", pts, "--noise", "0.01", "--seed", str(i), "-o", lab)
            raw = os.path.join(d, "raw.xyz")
            np.savetxt(raw, o3d.t.io.read_point_cloud(lab).point.positions.numpy())
            variants = (
                ("raw", raw, ["--method", "classic", "--threshold", "1"]),  # nothing sharp: normals only
                ("classic", raw, ["--method", "classic"]),
                ("learned", raw, ["--method", "learned"]),
                ("oracle", lab, []),  # its sharp and dx dy dz are used as they are
                ("joined", lab, ["--join"]),
            )
            for name, src, extra in variants:
                out = os.path.join(d, name + ".ply")
                run(sfcnet, "consolidate", "-q", src, "-o", out, *extra)
                rows[name].append(chamfer(poisson(out), truth))
    print(f"| cloud meshed by Open3D Poisson (depth 8) | Chamfer to the true mesh ×1e-2, mean over {len(objs)} models |")
    print("|---|---:|")
    for name, label in (("raw", "raw noisy points (noise 0.01)"), ("classic", "classic detector, consolidated (no displacement)"), ("learned", "learned detector, consolidated by its displacement"), ("oracle", "true labels and true displacement, sharp points replaced"), ("joined", "true labels and true displacement, consolidated points added")):
        print(f"| {label} | {100 * np.mean(rows[name]):.3f} |")


if __name__ == "__main__":
    main()
