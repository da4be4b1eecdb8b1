#!/usr/bin/env python3
"""Exchanges LAS, LAZ and E57 files between sfcnet and outside implementations.

laspy (with lazrs for LAZ) writes LAS 1.2-1.4 and LAZ files with every standard field, colours,
GPS time and extra dimensions at UTM-like coordinates; sfcnet detects on each and writes LAS or
LAZ; laspy reads that back and every point's integer coordinates and every field must be
identical, with the detection's extra dimensions added. pye57 writes an E57 file with two posed
scans, invalid returns, intensity and colour; sfcnet reads it and its coordinates must match
the poses applied here (and pye57's own reading) to the resolution of the written grid.

Usage: python3 scripts/crosscheck_formats.py SFCNET_BINARY
Prints one line per check and exits non-zero on the first mismatch.
"""
import os
import subprocess
import sys
import tempfile

import laspy
import numpy as np
import pye57

SFCNET = sys.argv[1]
FIELDS_LEGACY = ["intensity", "return_number", "number_of_returns", "scan_direction_flag",
                 "edge_of_flight_line", "classification", "synthetic", "key_point", "withheld",
                 "scan_angle_rank", "user_data", "point_source_id"]
FIELDS_EXTENDED = ["intensity", "return_number", "number_of_returns", "synthetic", "key_point",
                   "withheld", "overlap", "scanner_channel", "scan_direction_flag",
                   "edge_of_flight_line", "classification", "user_data", "scan_angle",
                   "point_source_id", "gps_time"]
DETECTION = ["sharp", "sharpness", "dx", "dy", "dz"]


def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)


def sfcnet(*args):
    r = subprocess.run([SFCNET, "-q", *args], capture_output=True, text=True)
    if r.returncode != 0:
        fail(f"sfcnet {' '.join(args)}: {r.stderr.strip()}")
    return r.stdout


def part_cloud(rng, n, centre, size):
    """Points on the faces of a box: a cloud with creases for the detector to find."""
    u = rng.uniform(-1, 1, (n, 3))
    axis = rng.integers(0, 3, n)
    u[np.arange(n), axis] = np.sign(rng.uniform(-1, 1, n))
    return centre + 0.5 * size * u


def write_laspy(path, version, fmt, centre, scale, rng, n=4000, extra=False):
    h = laspy.LasHeader(point_format=fmt, version=version)
    h.scales = np.array([scale] * 3)
    h.offsets = np.floor(np.array(centre))
    if extra:
        h.add_extra_dim(laspy.ExtraBytesParams(name="temperature", type=np.float32))
        h.add_extra_dim(laspy.ExtraBytesParams(name="amplitude", type=np.uint16))
        h.add_extra_dim(laspy.ExtraBytesParams(name="range_mm", type=np.int32, scales=np.array([0.001]),
                                               offsets=np.array([0.0])))
    las = laspy.LasData(h)
    p = part_cloud(rng, n, np.array(centre), 20.0)
    las.x, las.y, las.z = p[:, 0], p[:, 1], p[:, 2]
    legacy = fmt < 6
    las.intensity = rng.integers(0, 65536, n)
    las.return_number = rng.integers(1, 6 if legacy else 16, n)
    las.number_of_returns = rng.integers(1, 8 if legacy else 16, n)
    las.classification = rng.integers(0, 32 if legacy else 256, n)
    las.user_data = rng.integers(0, 256, n)
    las.point_source_id = rng.integers(0, 65536, n)
    las.synthetic = rng.integers(0, 2, n)
    las.withheld = rng.integers(0, 2, n)
    las.edge_of_flight_line = rng.integers(0, 2, n)
    if legacy:
        las.scan_angle_rank = rng.integers(-90, 91, n)
    else:
        las.scan_angle = rng.integers(-30000, 30001, n)
        las.overlap = rng.integers(0, 2, n)
        las.scanner_channel = rng.integers(0, 4, n)
    if "gps_time" in las.point_format.dimension_names:
        las.gps_time = rng.uniform(0, 6e5, n)
    if "red" in las.point_format.dimension_names:
        for c in ("red", "green", "blue"):
            las[c] = rng.integers(0, 65536, n)
    if extra:
        las.temperature = rng.uniform(-20, 40, n).astype(np.float32)
        las.amplitude = rng.integers(0, 65536, n)
        las.range_mm = np.round(rng.uniform(0, 100, n), 3)
    las.write(path)


def check_las(src, out, extended_out):
    a, b = laspy.read(src), laspy.read(out)
    if len(a.points) != len(b.points):
        fail(f"{out}: {len(b.points)} points, {src} has {len(a.points)}")
    if not (np.allclose(a.header.scales, b.header.scales, rtol=0, atol=0)
            and np.array_equal(a.header.offsets, b.header.offsets)):
        fail(f"{out}: grid {b.header.scales} {b.header.offsets} differs from {a.header.scales} {a.header.offsets}")
    for d in ("X", "Y", "Z"):
        if not np.array_equal(np.asarray(a[d]), np.asarray(b[d])):
            bad = np.flatnonzero(np.asarray(a[d]) != np.asarray(b[d]))
            fail(f"{out}: {d} differs at {len(bad)} points, first {bad[0]}")
    fields = FIELDS_EXTENDED if a.header.point_format.id >= 6 else FIELDS_LEGACY
    for f in fields + [c for c in ("gps_time", "red", "green", "blue") if c in a.point_format.dimension_names]:
        if f == "scan_angle_rank" and extended_out:
            va, vb = np.asarray(a[f]).astype(float), np.asarray(b["scan_angle"]) * 0.006
            same = np.allclose(va, vb, rtol=0, atol=0.003 + 1e-9)  # whole degrees on the 0.006° grid
        else:
            same = np.array_equal(np.asarray(a[f]), np.asarray(b[f]))
        if not same:
            fail(f"{out}: field {f} differs")
    for f in a.point_format.extra_dimension_names:
        if not np.allclose(np.asarray(a[f], dtype=float), np.asarray(b[f], dtype=float), rtol=0, atol=1e-9):
            fail(f"{out}: extra dimension {f} differs")
    for f in DETECTION:
        if f not in b.point_format.extra_dimension_names:
            fail(f"{out}: no extra dimension {f}")
    sharp = np.asarray(b["sharp"])
    if not (0 < sharp.sum() < len(sharp)):
        fail(f"{out}: {sharp.sum()} of {len(sharp)} points sharp")
    return int(sharp.sum()), len(sharp)


def las_checks(tmp, rng):
    cases = [
        ("1.2", 1, [512345.0, 5123456.0, 300.0], 0.001, False, "las"),
        ("1.2", 3, [500000.0, 500000.0, 500000.0], 0.01, False, "laz"),
        ("1.3", 1, [5000000.0, 5000000.0, 5000000.0], 0.01, False, "las"),
        ("1.4", 6, [500000.0, 4000000.0, 10.0], 0.001, True, "las"),
        ("1.4", 7, [5000000.0, 5000000.0, 5000000.0], 0.001, True, "laz"),
        ("1.4", 8, [0.0, 0.0, 0.0], 0.0001, False, "laz"),
    ]
    for version, fmt, centre, scale, extra, ext in cases:
        src = os.path.join(tmp, f"laspy_{version}_{fmt}.{ext}")
        write_laspy(src, version, fmt, centre, scale, rng, extra=extra)
        for out_ext in ("las", "laz"):
            out = os.path.join(tmp, f"sfcnet_{version}_{fmt}.{out_ext}")
            sfcnet("detect", src, "-o", out)
            s, n = check_las(src, out, extended_out=True)
            print(f"ok  laspy LAS {version} format {fmt} .{ext} at {centre[0]:.0f} -> sfcnet .{out_ext}: "
                  f"{n} points, X/Y/Z and every field identical, {s} sharp")
    # The sharp classification, PDAL's "classify, don't drop".
    src = os.path.join(tmp, "laspy_1.4_6.las")
    out = os.path.join(tmp, "classified.las")
    sfcnet("detect", src, "-o", out, "--classify-sharp", "201")
    b, a = laspy.read(out), laspy.read(src)
    sharp = np.asarray(b["sharp"]) == 1
    cls_a, cls_b = np.asarray(a.classification), np.asarray(b.classification)
    if not (np.all(cls_b[sharp] == 201) and np.array_equal(cls_b[~sharp], cls_a[~sharp])):
        fail("--classify-sharp: sharp points not 201, or other points changed")
    print(f"ok  --classify-sharp 201: {sharp.sum()} points reclassified, the others unchanged")


def e57_checks(tmp, rng):
    path = os.path.join(tmp, "two_scans.e57")
    e = pye57.E57(path, mode="w")
    expect = []
    for s in range(2):
        n = 3000
        p = part_cloud(rng, n, np.array([0.0, 0.0, 0.0]), 6.0)
        invalid = (rng.uniform(0, 1, n) < 0.1).astype(np.int8) * 2
        data = {"intensity": rng.uniform(0, 1, n),
                "colorRed": rng.integers(0, 256, n).astype(np.uint8),
                "colorGreen": rng.integers(0, 256, n).astype(np.uint8),
                "colorBlue": rng.integers(0, 256, n).astype(np.uint8)}
        q = np.array([np.cos(0.2 * (s + 1)), 0.0, 0.0, np.sin(0.2 * (s + 1))])
        t = np.array([500000.0 + 7 * s, 4000000.0, 100.0])
        data.update({"cartesianX": p[:, 0], "cartesianY": p[:, 1], "cartesianZ": p[:, 2],
                     "cartesianInvalidState": invalid})
        e.write_scan_raw(data, name=f"scan{s}", rotation=q, translation=t)
        # The expected file coordinates, computed here: the pose's rotation (w, x, y, z) and translation.
        w, x, y, z = q
        rot = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
        keep = invalid == 0
        world = p[keep] @ rot.T + t
        expect.append(np.column_stack([world, data["colorRed"][keep].astype(float)]))
    e.close()
    expect = np.vstack(expect)
    info = sfcnet("info", path)
    skipped = sum(int(l.split(",")[1].split()[0]) for l in info.splitlines() if l.startswith("scan "))
    out = os.path.join(tmp, "e57.las")
    sfcnet("detect", path, "-o", out)
    b = laspy.read(out)
    got = np.column_stack([b.x, b.y, b.z, np.asarray(b.red) / 257.0])
    if got.shape != expect.shape:
        fail(f"E57: sfcnet kept {got.shape[0]} points, pye57 {expect.shape[0]} valid ones")
    err = np.abs(got[:, :3] - expect[:, :3]).max()
    step = max(b.header.scales)
    if err > 2 * step + 1e-6:
        fail(f"E57: coordinates differ from pye57's by {err} (grid step {step})")
    if not np.array_equal(got[:, 3], expect[:, 3]):
        fail("E57: colours differ")
    # pye57's own reading of the Cartesian scan agrees with the expected coordinates too.
    d = pye57.E57(path).read_scan(0, colors=True, transform=True, ignore_missing_fields=True)
    mine = np.column_stack([d["cartesianX"], d["cartesianY"], d["cartesianZ"]])  # invalid ones left out
    n0 = mine.shape[0]
    if np.abs(mine - expect[:n0, :3]).max() > 1e-6:
        fail("E57: pye57's transformed scan 0 disagrees with the pose computed here")
    print(f"ok  pye57 E57, 2 posed scans: {got.shape[0]} valid points, "
          f"{skipped} invalid skipped, max coordinate difference {err:.2e}, colours identical")

    # sfcnet writes E57 too: pye57 reads every point, its coordinates, intensity and colours;
    # sfcnet reads the detection's fields back from the sfcnet extension, equal to the LAS's.
    out_e57 = os.path.join(tmp, "detected.e57")
    sfcnet("detect", path, "-o", out_e57)
    r = pye57.E57(out_e57)
    if r.scan_count != 1:
        fail(f"E57 written by sfcnet: {r.scan_count} scans, not 1")
    # read_scan reads the standard fields asked for and leaves the extension's alone
    # (read_scan_raw refuses fields it does not know).
    d = r.read_scan(0, intensity=True, colors=True, transform=False, ignore_missing_fields=True)
    xyz = np.column_stack([d["cartesianX"], d["cartesianY"], d["cartesianZ"]])
    if xyz.shape[0] != expect.shape[0]:
        fail(f"E57 written by sfcnet: pye57 reads {xyz.shape[0]} points, not {expect.shape[0]}")
    err_e57 = np.abs(xyz - expect[:, :3]).max()
    # f32 local positions about an f64 origin: a few 10^-7 of the extent.
    if err_e57 > 1e-5:
        fail(f"E57 written by sfcnet: coordinates differ by {err_e57}")
    if not np.array_equal(np.asarray(d["colorRed"], dtype=float), expect[:, 3]):
        fail("E57 written by sfcnet: colours differ")
    if "intensity" not in d or len(d["intensity"]) != xyz.shape[0]:
        fail("E57 written by sfcnet: no intensity")
    info_e57 = sfcnet("info", out_e57)
    for name in ("sharp (U8)", "sharpness (F32)", "dx (F32)", "scan (U16)"):
        if name not in info_e57:
            fail(f"E57 written by sfcnet: sfcnet does not read `{name}` back:\n{info_e57}")
    print(f"ok  sfcnet E57 read by pye57: {xyz.shape[0]} points, coordinates within {err_e57:.1e}, "
          "colours identical; the detection's fields read back by name")


def main():
    rng = np.random.default_rng(20261218)
    with tempfile.TemporaryDirectory() as tmp:
        las_checks(tmp, rng)
        e57_checks(tmp, rng)


if __name__ == "__main__":
    main()
