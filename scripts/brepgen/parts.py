"""The part vocabulary: each family draws one solid from a numpy Generator.

Sizes are in part units of about 2 across (the evaluation normalises every cloud into
[-1, 1]^3 anyway), so feature sizes below read directly against the oracle's d_max of 0.03:
chamfer bands, steps, grooves and lips of 0.02-0.06 put creases close to each other on purpose.
"""

import math

from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut, BRepAlgoAPI_Fuse
from OCP.BRepBuilderAPI import (
    BRepBuilderAPI_MakeEdge,
    BRepBuilderAPI_MakeFace,
    BRepBuilderAPI_MakePolygon,
    BRepBuilderAPI_MakeWire,
    BRepBuilderAPI_Transform,
)
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.BRepFilletAPI import BRepFilletAPI_MakeChamfer, BRepFilletAPI_MakeFillet
from OCP.BRepOffsetAPI import BRepOffsetAPI_MakePipe, BRepOffsetAPI_MakeThickSolid, BRepOffsetAPI_ThruSections
from OCP.BRepPrimAPI import (
    BRepPrimAPI_MakeBox,
    BRepPrimAPI_MakeCone,
    BRepPrimAPI_MakeCylinder,
    BRepPrimAPI_MakePrism,
    BRepPrimAPI_MakeRevol,
)
from OCP.BRepAdaptor import BRepAdaptor_Curve
from OCP.GC import GC_MakeArcOfCircle
from OCP.GeomAbs import GeomAbs_Circle, GeomAbs_Line
from OCP.GeomAPI import GeomAPI_PointsToBSpline
from OCP.gp import gp_Ax1, gp_Ax2, gp_Circ, gp_Dir, gp_Pnt, gp_Trsf, gp_Vec, gp_Quaternion
from OCP.ShapeUpgrade import ShapeUpgrade_UnifySameDomain
from OCP.TColgp import TColgp_Array1OfPnt
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE
from OCP.TopExp import TopExp
from OCP.TopoDS import TopoDS
from OCP.TopTools import TopTools_IndexedMapOfShape, TopTools_ListOfShape


class PartError(Exception):
    """A modelling step failed; the caller draws again."""


# ---------------------------------------------------------------- primitives and operations


def ax(p=(0, 0, 0), d=(0, 0, 1)):
    return gp_Ax2(gp_Pnt(*p), gp_Dir(*d))


def box(x0, y0, z0, x1, y1, z1):
    return BRepPrimAPI_MakeBox(gp_Pnt(x0, y0, z0), gp_Pnt(x1, y1, z1)).Shape()


def cyl(r, h, p=(0, 0, 0), d=(0, 0, 1)):
    return BRepPrimAPI_MakeCylinder(ax(p, d), r, h).Shape()


def cone(r1, r2, h, p=(0, 0, 0), d=(0, 0, 1)):
    return BRepPrimAPI_MakeCone(ax(p, d), r1, r2, h).Shape()


def _check(shape, what):
    if shape is None or shape.IsNull() or not BRepCheck_Analyzer(shape).IsValid():
        raise PartError(f"{what} gave an invalid shape")
    return shape


def unify(shape):
    u = ShapeUpgrade_UnifySameDomain(shape, True, True, True)
    u.Build()
    return u.Shape()


def fuse(a, b):
    op = BRepAlgoAPI_Fuse(a, b)
    if not op.IsDone():
        raise PartError("fuse failed")
    return _check(unify(op.Shape()), "fuse")


def cut(a, b):
    op = BRepAlgoAPI_Cut(a, b)
    if not op.IsDone():
        raise PartError("cut failed")
    return _check(unify(op.Shape()), "cut")


def polygon_face(pts):
    poly = BRepBuilderAPI_MakePolygon()
    for p in pts:
        poly.Add(gp_Pnt(*p))
    poly.Close()
    return BRepBuilderAPI_MakeFace(poly.Wire()).Face()


def prism(pts, h, d=(0, 0, 1)):
    """Extrudes a closed planar polygon by h along d."""
    return BRepPrimAPI_MakePrism(polygon_face(pts), gp_Vec(d[0] * h, d[1] * h, d[2] * h)).Shape()


def revolve(rz, angle=2 * math.pi):
    """Revolves the closed (r, z) polygon about the Z axis (r >= 0; points on the axis allowed)."""
    face = polygon_face([(r, 0.0, z) for r, z in rz])
    return _check(BRepPrimAPI_MakeRevol(face, gp_Ax1(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), angle).Shape(), "revolve")


def edges(shape):
    m = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(shape, TopAbs_EDGE, m)
    return [TopoDS.Edge_s(m.FindKey(i)) for i in range(1, m.Extent() + 1)]


def faces(shape):
    m = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(shape, TopAbs_FACE, m)
    return [TopoDS.Face_s(m.FindKey(i)) for i in range(1, m.Extent() + 1)]


def edge_info(e):
    """(type, midpoint, length-ish) of an edge, for choosing edges to round or bevel."""
    c = BRepAdaptor_Curve(e)
    t0, t1 = c.FirstParameter(), c.LastParameter()
    m = c.Value(0.5 * (t0 + t1))
    a, b = c.Value(t0), c.Value(t1)
    return c.GetType(), (m.X(), m.Y(), m.Z()), a.Distance(b), c


def _blend(maker, what, shape, chosen, size):
    if not chosen:
        return shape
    op = maker(shape)
    for e in chosen:
        op.Add(size, e)
    op.Build()
    if not op.IsDone():
        raise PartError(f"{what} failed")
    return _check(op.Shape(), what)


def fillet(shape, chosen, r):
    return _blend(BRepFilletAPI_MakeFillet, "fillet", shape, chosen, r)


def chamfer(shape, chosen, d):
    return _blend(BRepFilletAPI_MakeChamfer, "chamfer", shape, chosen, d)


def soft(rng, shape, op, chosen, size):
    """Applies a fillet or chamfer if it succeeds, else keeps the shape (a failed round is no part)."""
    try:
        return op(shape, chosen, size)
    except Exception:
        return shape


def pick(rng, items, p):
    return [x for x in items if rng.random() < p]


def circles_at(shape, z=None, tol=1e-6):
    out = []
    for e in edges(shape):
        kind, m, _, c = edge_info(e)
        if kind == GeomAbs_Circle and (z is None or abs(m[2] - z) < tol):
            out.append(e)
    return out


def lines(shape, pred=lambda m: True):
    out = []
    for e in edges(shape):
        kind, m, _, _ = edge_info(e)
        if kind == GeomAbs_Line and pred(m):
            out.append(e)
    return out


def transform(shape, trsf):
    return BRepBuilderAPI_Transform(shape, trsf, True).Shape()


def random_rotation(rng):
    q = rng.normal(size=4)
    q /= math.sqrt(float((q * q).sum()))
    t = gp_Trsf()
    t.SetRotation(gp_Quaternion(float(q[1]), float(q[2]), float(q[3]), float(q[0])))
    return t


def U(rng, a, b):
    return float(rng.uniform(a, b))


# ---------------------------------------------------------------- families


def stepped_shaft(rng):
    """A turned shaft: steps, grooves, chamfered ends and shoulders, sometimes a cross hole or a
    keyway; steps of 0.02-0.06 put a concave crease beside a convex one."""
    n = int(rng.integers(2, 6))
    length = U(rng, 1.4, 2.0)
    r = U(rng, 0.25, 0.5)
    zs = sorted(rng.uniform(-length / 2, length / 2, size=n - 1).tolist())
    bounds = [-length / 2] + zs + [length / 2]
    radii = []
    for k in range(n):
        if k > 0:
            step = U(rng, 0.02, 0.06) if rng.random() < 0.5 else U(rng, 0.06, 0.2)
            r = max(0.08, r + step * (1 if rng.random() < 0.5 else -1))
        radii.append(r)
    # Segments shorter than 0.06 are widened (their end moves up, so z stays increasing).
    profile = [(0.0, bounds[0])]
    for k in range(n):
        lo = max(bounds[k], profile[-1][1])
        hi = max(bounds[k + 1], lo + 0.06)
        profile += [(radii[k], lo), (radii[k], hi)]
    profile.append((0.0, profile[-1][1]))
    pts = []
    for p in profile:
        if not pts or abs(pts[-1][0] - p[0]) > 1e-9 or abs(pts[-1][1] - p[1]) > 1e-9:
            pts.append(p)
    shape = revolve(pts)
    zmax = pts[-1][1]
    zmin = pts[0][1]
    # Grooves: rings cut out of a segment.
    for k in range(n):
        lo, hi = bounds[k], bounds[k + 1]
        if hi - lo > 0.25 and rng.random() < 0.5:
            w = U(rng, 0.02, 0.08)
            zc = U(rng, lo + w + 0.03, hi - w - 0.03)
            depth = U(rng, 0.02, 0.06)
            ring = cut(cyl(radii[k] + 0.1, w, (0, 0, zc)), cyl(radii[k] - depth, w, (0, 0, zc)))
            try:
                shape = cut(shape, ring)
            except PartError:
                pass
    ends = circles_at(shape, zmin) + circles_at(shape, zmax)
    if rng.random() < 0.8:
        shape = soft(rng, shape, chamfer, ends, U(rng, 0.02, 0.06))
    inner = [e for e in circles_at(shape) if e not in ends]
    if inner and rng.random() < 0.6:
        if rng.random() < 0.5:
            shape = soft(rng, shape, chamfer, pick(rng, inner, 0.5), U(rng, 0.01, 0.03))
        else:
            shape = soft(rng, shape, fillet, pick(rng, inner, 0.3), U(rng, 0.02, 0.06))
    if rng.random() < 0.35:
        rr = min(radii) * U(rng, 0.2, 0.5)
        zc = U(rng, zmin + 0.2, zmax - 0.2)
        shape = cut(shape, cyl(rr, 3.0, (-1.5, 0, zc), (1, 0, 0)))
    if rng.random() < 0.3:
        k = int(rng.integers(0, n))
        lo, hi = bounds[k], bounds[k + 1]
        if hi - lo > 0.3:
            w = radii[k] * U(rng, 0.25, 0.5)
            d = U(rng, 0.03, 0.1)
            zc0, zc1 = lo + 0.08, hi - 0.08
            shape = cut(shape, box(radii[k] - d, -w / 2, zc0, radii[k] + 0.5, w / 2, zc1))
    return shape


def nut(rng):
    """Hex or square nut or bolt head: a prism with a bore, its corners turned off by a cone
    (the chamfer curves on the flats are conics), sometimes with a shank."""
    sides = 6 if rng.random() < 0.7 else 4
    R = U(rng, 0.6, 0.9)
    h = U(rng, 0.3, 0.8)
    pts = [(R * math.cos(2 * math.pi * k / sides + 0.1), R * math.sin(2 * math.pi * k / sides + 0.1), -h / 2)
           for k in range(sides)]
    shape = prism(pts, h)
    apothem = R * math.cos(math.pi / sides)
    # Chamfered corners: keep the part inside a double cone (30 degrees is a nut's chamfer).
    if rng.random() < 0.85:
        ang = math.radians(U(rng, 20, 40))
        rc = U(rng, apothem * 0.95, R * 0.98)
        hc = 2.0
        for sgn in ((1,) if rng.random() < 0.3 else (1, -1)):
            z0 = sgn * h / 2
            big = rc + hc * math.tan(math.pi / 2 - ang)
            c = cone(rc, big, hc, (0, 0, z0), (0, 0, -sgn))
            outside = cut(cyl(R * 3, hc, (0, 0, z0), (0, 0, -sgn)), c)
            try:
                shape = cut(shape, outside)
            except PartError:
                pass
    if rng.random() < 0.7:
        rb = apothem * U(rng, 0.35, 0.6)
        shape = cut(shape, cyl(rb, 4.0, (0, 0, -2.0)))
        bore = [e for e in circles_at(shape) if abs(edge_info(e)[3].Circle().Radius() - rb) < 1e-6]
        if rng.random() < 0.6:
            shape = soft(rng, shape, chamfer, bore, U(rng, 0.02, 0.05))
    elif rng.random() < 0.8:
        rs = apothem * U(rng, 0.3, 0.55)
        ls = U(rng, 0.5, 1.2)
        shank = cyl(rs, ls + 0.01, (0, 0, -h / 2 - ls))
        shape = fuse(shape, shank)
        tip = circles_at(shape, -h / 2 - ls)
        shape = soft(rng, shape, chamfer, tip, U(rng, 0.02, 0.05))
    return shape


def flange(rng):
    """A disc with a hub, a bore and a bolt-hole pattern; counterbores, chamfers and fillets."""
    R = U(rng, 0.8, 1.0)
    t = U(rng, 0.1, 0.3)
    rh = R * U(rng, 0.3, 0.55)
    hh = U(rng, 0.15, 0.6)
    shape = fuse(cyl(R, t, (0, 0, 0)), cyl(rh, t + hh, (0, 0, 0)))
    rb = rh * U(rng, 0.4, 0.75)
    shape = cut(shape, cyl(rb, 4, (0, 0, -2)))
    n = int(rng.integers(3, 9))
    rp = 0.5 * (rh + R)
    rhole = min(0.1, (R - rh) * U(rng, 0.15, 0.3))
    cb = rng.random() < 0.4
    for k in range(n):
        a = 2 * math.pi * k / n
        p = (rp * math.cos(a), rp * math.sin(a))
        shape = cut(shape, cyl(rhole, 4, (p[0], p[1], -2)))
        if cb:
            shape = cut(shape, cyl(rhole * 1.6, 1.0, (p[0], p[1], t - U(rng, 0.02, 0.05))))
    rim = circles_at(shape, t) + circles_at(shape, 0.0)
    rim = [e for e in rim if abs(edge_info(e)[3].Circle().Radius() - R) < 1e-6]
    if rng.random() < 0.7:
        shape = soft(rng, shape, chamfer, pick(rng, rim, 0.7), U(rng, 0.015, 0.05))
    root = [e for e in circles_at(shape, t) if abs(edge_info(e)[3].Circle().Radius() - rh) < 1e-6]
    if rng.random() < 0.5:
        shape = soft(rng, shape, fillet, root, U(rng, 0.02, 0.08))
    bore = [e for e in circles_at(shape) if abs(edge_info(e)[3].Circle().Radius() - rb) < 1e-6]
    if rng.random() < 0.5:
        shape = soft(rng, shape, chamfer, bore, U(rng, 0.015, 0.04))
    return shape


def bracket(rng):
    """An L or T bracket: plates with holes, a rib, filleted or chamfered edges."""
    w = U(rng, 0.6, 1.2)
    L1, L2 = U(rng, 0.8, 1.6), U(rng, 0.6, 1.4)
    t = U(rng, 0.08, 0.25)
    base = box(0, -w / 2, 0, L1, w / 2, t)
    wall = box(0, -w / 2, 0, t, w / 2, L2)
    shape = fuse(base, wall)
    if rng.random() < 0.5:
        tri = [(t, -0.03, t), (t + U(rng, 0.2, 0.6) * L1, -0.03, t), (t, -0.03, t + U(rng, 0.2, 0.6) * L2)]
        shape = fuse(shape, prism(tri, 0.06, (0, 1, 0)))
    for _ in range(int(rng.integers(0, 4))):
        r = U(rng, 0.03, 0.12)
        x, y = U(rng, t + r + 0.05, L1 - r - 0.05), U(rng, -w / 2 + r + 0.05, w / 2 - r - 0.05)
        if rng.random() < 0.5:
            shape = cut(shape, cyl(r, 2, (x, y, -1)))
        else:
            shape = cut(shape, cyl(r, 2, (-1, y, L2 * U(rng, 0.4, 0.8)), (1, 0, 0)))
    inner = lines(shape, lambda m: abs(m[0] - t) < 1e-6 and abs(m[2] - t) < 1e-6)
    if rng.random() < 0.6:
        shape = soft(rng, shape, fillet, inner, U(rng, 0.02, 0.1))
    outer = lines(shape, lambda m: (abs(m[0] - L1) < 1e-6 or abs(m[2] - L2) < 1e-6))
    if rng.random() < 0.6:
        op = chamfer if rng.random() < 0.5 else fillet
        shape = soft(rng, shape, op, pick(rng, outer, 0.6), U(rng, 0.015, 0.05))
    return shape


def curved_features(rng):
    """A cylinder or cone with holes, bosses and slots on its curved face."""
    R = U(rng, 0.4, 0.7)
    H = U(rng, 1.2, 2.0)
    if rng.random() < 0.5:
        body = cyl(R, H, (0, 0, -H / 2))
    else:
        body = cone(R, R * U(rng, 0.5, 0.9), H, (0, 0, -H / 2))
    shape = body
    for _ in range(int(rng.integers(1, 5))):
        a = U(rng, 0, 2 * math.pi)
        z = U(rng, -H / 2 + 0.25, H / 2 - 0.25)
        d = (math.cos(a), math.sin(a), 0.0)
        kind = rng.random()
        try:
            if kind < 0.4:
                r = U(rng, 0.05, 0.2)
                shape = cut(shape, cyl(r, 2 * R + 0.4, (-d[0] * (R + 0.2), -d[1] * (R + 0.2), z), d))
            elif kind < 0.75:
                r = U(rng, 0.06, 0.18)
                boss = cyl(r, R + U(rng, 0.04, 0.2), (0, 0, z), d)
                shape = fuse(shape, boss)
            else:
                w = U(rng, 0.05, 0.15)
                ln = U(rng, 0.15, 0.5)
                slot = box(-w / 2, -w / 2, -ln / 2, w / 2, w / 2, ln / 2)
                t = gp_Trsf()
                t.SetRotation(gp_Ax1(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), a)
                t2 = gp_Trsf()
                t2.SetTranslation(gp_Vec(R * math.cos(a), R * math.sin(a), z))
                shape = cut(shape, transform(transform(slot, t), t2))
        except PartError:
            pass
    if rng.random() < 0.5:
        shape = cut(shape, cyl(R * U(rng, 0.2, 0.35), H + 2, (0, 0, -H / 2 - 1)))
    ends = circles_at(shape, -H / 2) + circles_at(shape, H / 2)
    if rng.random() < 0.7:
        shape = soft(rng, shape, chamfer, pick(rng, ends, 0.7), U(rng, 0.015, 0.05))
    return shape


def revolved_profile(rng):
    """A vase- or knob-like solid of revolution with mild creases (20-70 degree turns)."""
    n = int(rng.integers(3, 7))
    H = U(rng, 1.2, 2.0)
    zs = [-H / 2] + sorted(rng.uniform(-H / 2 + 0.1, H / 2 - 0.1, size=n - 1).tolist()) + [H / 2]
    r = U(rng, 0.3, 0.6)
    pts = [(0.0, zs[0])]
    for z in zs:
        pts.append((r, z))
        r = min(0.9, max(0.15, r + U(rng, -0.35, 0.35)))
    pts.append((0.0, zs[-1]))
    clean = []
    for p in pts:
        if not clean or abs(clean[-1][1] - p[1]) > 0.03 or abs(clean[-1][0] - p[0]) > 1e-9:
            clean.append(p)
    shape = revolve(clean)
    if rng.random() < 0.4:
        shape = cut(shape, cyl(U(rng, 0.05, 0.12), H + 2, (0, 0, -H / 2 - 1)))
    return shape


def loft_or_sweep(rng):
    """A loft between a polygon and a circle, or a tube swept along a bent path."""
    if rng.random() < 0.5:
        sec = BRepOffsetAPI_ThruSections(True, rng.random() < 0.5)
        sides = int(rng.integers(3, 7))
        R = U(rng, 0.5, 0.9)
        poly = BRepBuilderAPI_MakePolygon()
        for k in range(sides):
            a = 2 * math.pi * k / sides
            poly.Add(gp_Pnt(R * math.cos(a), R * math.sin(a), -0.8))
        poly.Close()
        sec.AddWire(poly.Wire())
        H = U(rng, 1.0, 1.8)
        c = gp_Circ(ax((U(rng, -0.2, 0.2), U(rng, -0.2, 0.2), -0.8 + H)), U(rng, 0.2, 0.6))
        sec.AddWire(BRepBuilderAPI_MakeWire(BRepBuilderAPI_MakeEdge(c).Edge()).Wire())
        sec.Build()
        if not sec.IsDone():
            raise PartError("loft failed")
        return _check(sec.Shape(), "loft")
    # Swept tube: a line then an arc, a round or square section.
    L = U(rng, 0.6, 1.2)
    Rb = U(rng, 0.4, 0.9)
    ang = U(rng, 0.5, 1.6)
    p0, p1 = gp_Pnt(0, 0, 0), gp_Pnt(0, 0, L)
    def bend(a):
        return gp_Pnt(Rb - Rb * math.cos(a), 0, L + Rb * math.sin(a))

    arc = GC_MakeArcOfCircle(bend(0.0), bend(ang / 2), bend(ang))
    wire = BRepBuilderAPI_MakeWire(BRepBuilderAPI_MakeEdge(p0, p1).Edge(), BRepBuilderAPI_MakeEdge(arc.Value()).Edge()).Wire()
    r = U(rng, 0.12, 0.3)
    if rng.random() < 0.5:
        prof = BRepBuilderAPI_MakeFace(BRepBuilderAPI_MakeWire(BRepBuilderAPI_MakeEdge(gp_Circ(ax(), r)).Edge()).Wire()).Face()
    else:
        prof = polygon_face([(-r, -r, 0), (r, -r, 0), (r, r, 0), (-r, r, 0)])
    shape = _check(BRepOffsetAPI_MakePipe(wire, prof).Shape(), "sweep")
    return shape


def drafted_pocket(rng):
    """A block with pockets and bosses whose walls carry draft (1-12 degrees), chamfered rims."""
    X, Y, Z = U(rng, 1.2, 2.0), U(rng, 0.8, 1.6), U(rng, 0.3, 0.8)
    shape = box(-X / 2, -Y / 2, -Z / 2, X / 2, Y / 2, Z / 2)
    for _ in range(int(rng.integers(1, 4))):
        w, l = U(rng, 0.2, X * 0.45), U(rng, 0.2, Y * 0.45)
        cx, cy = U(rng, -X / 2 + w / 2 + 0.05, X / 2 - w / 2 - 0.05), U(rng, -Y / 2 + l / 2 + 0.05, Y / 2 - l / 2 - 0.05)
        depth = U(rng, 0.03, Z * 0.7)
        draft = math.radians(U(rng, 1, 12))
        s = depth * math.tan(draft)
        top = Z / 2 + 0.01
        bot = Z / 2 - depth
        if w / 2 - s < 0.03 or l / 2 - s < 0.03:
            continue
        sec = BRepOffsetAPI_ThruSections(True, True)
        for (hw, hl, z) in ((w / 2 + 0.01 * math.tan(draft), l / 2 + 0.01 * math.tan(draft), top), (w / 2 - s, l / 2 - s, bot)):
            poly = BRepBuilderAPI_MakePolygon()
            for px, py in ((-hw, -hl), (hw, -hl), (hw, hl), (-hw, hl)):
                poly.Add(gp_Pnt(cx + px, cy + py, z))
            poly.Close()
            sec.AddWire(poly.Wire())
        sec.Build()
        try:
            shape = cut(shape, sec.Shape())
        except PartError:
            pass
    rim = lines(shape, lambda m: abs(m[2] - Z / 2) < 1e-6)
    if rng.random() < 0.5:
        shape = soft(rng, shape, chamfer, pick(rng, rim, 0.5), U(rng, 0.01, 0.03))
    if rng.random() < 0.4:
        vertical = lines(shape, lambda m: abs(abs(m[0]) - X / 2) < 1e-6 and abs(abs(m[1]) - Y / 2) < 1e-6)
        shape = soft(rng, shape, fillet, vertical, U(rng, 0.03, 0.15))
    return shape


def shell(rng):
    """A hollowed box or cylinder open at the top: thin walls put two creases 0.02-0.08 apart."""
    if rng.random() < 0.5:
        X, Y, Z = U(rng, 1.0, 2.0), U(rng, 0.8, 1.6), U(rng, 0.5, 1.2)
        solid = box(-X / 2, -Y / 2, -Z / 2, X / 2, Y / 2, Z / 2)
        if rng.random() < 0.5:
            solid = soft(rng, solid, fillet, lines(solid, lambda m: abs(m[2]) < 1e-6), U(rng, 0.05, 0.25))
        ztop = Z / 2
    else:
        R, Z = U(rng, 0.5, 0.9), U(rng, 0.6, 1.6)
        solid = cyl(R, Z, (0, 0, -Z / 2))
        ztop = Z / 2
    top = [f for f in faces(solid) if _face_center_z(f) > ztop - 1e-6]
    lst = TopTools_ListOfShape()
    for f in top:
        lst.Append(f)
    t = U(rng, 0.02, 0.08)
    op = BRepOffsetAPI_MakeThickSolid()
    op.MakeThickSolidByJoin(solid, lst, -t, 1e-4)
    op.Build()
    if not op.IsDone():
        raise PartError("shell failed")
    shape = _check(op.Shape(), "shell")
    if rng.random() < 0.4:
        shape = cut(shape, cyl(U(rng, 0.05, 0.15), 4, (-2, 0, U(rng, -0.1, 0.2)), (1, 0, 0)))
    return shape


def _face_center_z(f):
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    g = GProp_GProps()
    BRepGProp.SurfaceProperties_s(f, g)
    return g.CentreOfMass().Z()


def plate_holes(rng):
    """A plate with patterns of plain, counterbored and countersunk holes, chamfered edges."""
    X, Y, T = U(rng, 1.4, 2.0), U(rng, 0.8, 1.6), U(rng, 0.12, 0.35)
    shape = box(-X / 2, -Y / 2, 0, X / 2, Y / 2, T)
    nx, ny = int(rng.integers(1, 4)), int(rng.integers(1, 3))
    r = U(rng, 0.04, 0.1)
    kind = rng.random()
    for i in range(nx):
        for j in range(ny):
            x = -X / 2 + (i + 1) * X / (nx + 1)
            y = -Y / 2 + (j + 1) * Y / (ny + 1)
            shape = cut(shape, cyl(r, 4, (x, y, -2)))
            if kind < 0.35:
                shape = cut(shape, cyl(r * U(rng, 1.5, 2.0), 1, (x, y, T - U(rng, 0.02, T * 0.5))))
            elif kind < 0.7:
                rc = r * U(rng, 1.5, 2.2)
                h = (rc - r) / math.tan(math.radians(45))
                shape = cut(shape, cone(r * 0.999, rc, h, (x, y, T - h + 1e-4)))
    if rng.random() < 0.6:
        shape = soft(rng, shape, chamfer, pick(rng, lines(shape), 0.5), U(rng, 0.015, 0.05))
    return shape


def csg_blocks(rng):
    """Unions and cuts of boxes, cylinders and cones: T-junctions, bosses on faces, steps."""
    shape = box(-0.8, -0.6, -0.4, 0.8, 0.6, 0.4)
    for _ in range(int(rng.integers(2, 6))):
        c = [U(rng, -0.7, 0.7), U(rng, -0.5, 0.5), U(rng, -0.3, 0.3)]
        k = rng.random()
        if k < 0.35:
            s = [U(rng, 0.1, 0.6), U(rng, 0.1, 0.5), U(rng, 0.05, 0.5)]
            tool = box(c[0] - s[0] / 2, c[1] - s[1] / 2, c[2] - s[2] / 2, c[0] + s[0] / 2, c[1] + s[1] / 2, c[2] + s[2] / 2)
        elif k < 0.7:
            d = [(1, 0, 0), (0, 1, 0), (0, 0, 1)][int(rng.integers(0, 3))]
            h = U(rng, 0.3, 1.2)
            tool = cyl(U(rng, 0.06, 0.35), h, tuple(ci - di * h / 2 for ci, di in zip(c, d)), d)
        else:
            h = U(rng, 0.2, 0.6)
            tool = cone(U(rng, 0.1, 0.35), U(rng, 0.0, 0.1), h, tuple(c), (0, 0, 1 if rng.random() < 0.5 else -1))
        try:
            shape = fuse(shape, tool) if rng.random() < 0.5 else cut(shape, tool)
        except PartError:
            pass
    if rng.random() < 0.5:
        es = edges(shape)
        shape = soft(rng, shape, chamfer if rng.random() < 0.5 else fillet, pick(rng, es, 0.2), U(rng, 0.015, 0.05))
    return shape


def profile_prism(rng):
    """A star- or comb-like polygon extruded, sometimes with V-grooves across the top: the
    vertical creases spread over 30-150 degrees, acute ones included, convex and concave."""
    n = int(rng.integers(3, 10))
    base = sorted(rng.uniform(0, 2 * math.pi, size=n).tolist())
    pts = []
    for k, a in enumerate(base):
        r = U(rng, 0.35, 1.0) if k % 2 == 0 or rng.random() < 0.5 else U(rng, 0.15, 0.5)
        pts.append((r * math.cos(a), r * math.sin(a), 0.0))
    # Reject self-touching polygons: consecutive angles too close.
    gaps = [(base[(k + 1) % n] - base[k]) % (2 * math.pi) for k in range(n)]
    if min(gaps) < 0.15:
        raise PartError("polygon vertices too close")
    H = U(rng, 0.3, 1.2)
    shape = prism(pts, H)
    for _ in range(int(rng.integers(0, 3))):
        half = math.radians(U(rng, 20, 60))
        depth = U(rng, 0.03, 0.25)
        w = depth * math.tan(half)
        a = U(rng, 0, math.pi)
        tri = [(-w, 0.0, H + 0.001), (w, 0.0, H + 0.001), (0.0, 0.0, H - depth)]
        tool = prism([(x, y - 2.0, z) for x, y, z in tri], 4.0, (0, 1, 0))
        t = gp_Trsf()
        t.SetRotation(gp_Ax1(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), a)
        try:
            shape = cut(shape, transform(tool, t))
        except PartError:
            pass
    if rng.random() < 0.4:
        top = lines(shape, lambda m: abs(m[2] - H) < 1e-6)
        shape = soft(rng, shape, chamfer, pick(rng, top, 0.4), U(rng, 0.01, 0.04))
    return shape


FAMILIES = {
    "shaft": stepped_shaft,
    "nut": nut,
    "flange": flange,
    "bracket": bracket,
    "curved": curved_features,
    "revolved": revolved_profile,
    "loft": loft_or_sweep,
    "pocket": drafted_pocket,
    "shell": shell,
    "plate": plate_holes,
    "csg": csg_blocks,
    "prism": profile_prism,
}
