"""Turns an OpenCascade solid into the ABC dataset's pair of files: a closed triangle mesh
(`NAME.obj`) and its curves with exact parameters and a sharp flag (`NAME_features.yml`).

Ground truth comes from the B-rep, never from the mesh:
- every edge that bounds two faces is a curve, typed as OpenCascade types it (Line, Circle,
  Ellipse; anything else is converted to a non-periodic BSpline trimmed to the edge);
- an edge is sharp when the angle between its two faces' outward normals, sampled at nine
  points along it, has a median above `SHARP_DEG` (30 degrees); seam edges (one face on both
  sides) and degenerate edges (a cone's apex) are never sharp; tangent fillet boundaries and
  bends under 30 degrees are written `sharp: false`;
- `angle` (the median normal angle, degrees) and `convex` are written beside ABC's fields for
  the evaluation's tables; the loader ignores fields it does not know.
"""

import math

from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Curve2d, BRepAdaptor_Surface
from OCP.BRepLProp import BRepLProp_SLProps
from OCP.BRepMesh import BRepMesh_IncrementalMesh
from OCP.BRepTopAdaptor import BRepTopAdaptor_FClass2d
from OCP.Geom import Geom_TrimmedCurve
from OCP.GeomAbs import GeomAbs_Circle, GeomAbs_Ellipse, GeomAbs_Line
from OCP.GeomConvert import GeomConvert
from OCP.gp import gp_Pnt2d, gp_Vec2d
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_IN, TopAbs_REVERSED
from OCP.TopExp import TopExp
from OCP.TopLoc import TopLoc_Location
from OCP.TopoDS import TopoDS
from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape, TopTools_IndexedMapOfShape

SHARP_DEG = 30.0
SAMPLES = 9


class ExportError(Exception):
    """The shape could not be meshed or analysed into a valid model."""


def _xyz(p):
    return [p.X(), p.Y(), p.Z()]


def _faces(shape):
    m = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(shape, TopAbs_FACE, m)
    return [TopoDS.Face_s(m.FindKey(i)) for i in range(1, m.Extent() + 1)]


def mesh_shape(shape, size):
    """Triangulates `shape` and welds the faces' triangulations into one indexed mesh.

    Returns (vertices, triangles, face_nodes), where face_nodes[f] maps face f's own node
    numbers (1-based) to welded vertex indices. Faces share the nodes of their common edges
    exactly (OpenCascade discretises each edge once), so welding by exact position closes the
    mesh; a grid of 1e-9 of the part's size absorbs the last bit of a transformed node.
    """
    BRepMesh_IncrementalMesh(shape, 0.002 * size, False, 0.25, True)
    vertices, index, triangles, face_nodes = [], {}, [], []
    q = 1e-9 * size
    for face in _faces(shape):
        loc = TopLoc_Location()
        tri = BRep_Tool.Triangulation_s(face, loc)
        if tri is None:
            raise ExportError("a face has no triangulation")
        trsf = loc.Transformation()
        local = {}
        for n in range(1, tri.NbNodes() + 1):
            p = tri.Node(n).Transformed(trsf)
            key = (round(p.X() / q), round(p.Y() / q), round(p.Z() / q))
            if key not in index:
                index[key] = len(vertices)
                vertices.append(_xyz(p))
            local[n] = index[key]
        reverse = face.Orientation() == TopAbs_REVERSED
        for t in range(1, tri.NbTriangles() + 1):
            a, b, c = tri.Triangle(t).Get()
            a, b, c = local[a], local[b], local[c]
            if a == b or b == c or a == c:
                continue
            triangles.append((a, c, b) if reverse else (a, b, c))
        face_nodes.append((face, tri, loc, local))
    return vertices, triangles, face_nodes


def _normal(surf, face, uv):
    props = BRepLProp_SLProps(surf, uv.X(), uv.Y(), 1, 1e-9)
    if not props.IsNormalDefined():
        return None
    n = props.Normal()
    v = [n.X(), n.Y(), n.Z()]
    return [-x for x in v] if face.Orientation() == TopAbs_REVERSED else v


def _inside_point(face, curve2d, t, surf, classifier):
    """A point of `face` just off the edge at parameter t, or None."""
    uv = curve2d.Value(t)
    d = gp_Pnt2d()  # the point, an output of D1
    tan = gp_Vec2d()
    curve2d.D1(t, d, tan)
    if tan.Magnitude() < 1e-12:
        return None
    perp = gp_Vec2d(-tan.Y(), tan.X())
    perp.Normalize()
    umin, umax, vmin, vmax = surf.FirstUParameter(), surf.LastUParameter(), surf.FirstVParameter(), surf.LastVParameter()
    span = min(abs(umax - umin), abs(vmax - vmin), 1e3)
    for step in (1e-3, 1e-4):
        for sgn in (1.0, -1.0):
            q = gp_Pnt2d(uv.X() + sgn * step * span * perp.X(), uv.Y() + sgn * step * span * perp.Y())
            if classifier.Perform(q) == TopAbs_IN:
                return surf.Value(q.X(), q.Y())
    return None


def _dihedral(edge, f1, f2, s1, s2, c1, c2):
    """(median normal angle in degrees, convex) of an edge between faces f1 and f2."""
    a1, a2 = BRepAdaptor_Curve2d(edge, f1), BRepAdaptor_Curve2d(edge, f2)
    curve = BRepAdaptor_Curve(edge)
    t0, t1 = curve.FirstParameter(), curve.LastParameter()
    angles, votes = [], 0
    for k in range(SAMPLES):
        t = t0 + (t1 - t0) * (k + 1) / (SAMPLES + 1)
        n1, n2 = _normal(s1, f1, a1.Value(t)), _normal(s2, f2, a2.Value(t))
        if n1 is None or n2 is None:
            continue
        dot = max(-1.0, min(1.0, sum(x * y for x, y in zip(n1, n2))))
        angles.append(math.degrees(math.acos(dot)))
        p = curve.Value(t)
        q = _inside_point(f1, a1, t, s1, c1)
        if q is not None:
            # Face 1 falls below face 2's tangent plane at a convex crease.
            side = sum((a - b) * n for a, b, n in zip(_xyz(q), _xyz(p), n2))
            votes += 1 if side < 0 else -1
    if not angles:
        return 0.0, True
    angles.sort()
    return angles[len(angles) // 2], votes >= 0


def _bspline(curve):
    """The edge's curve as a trimmed, non-periodic B-spline: (degree, knots, poles, weights)."""
    t0, t1 = curve.FirstParameter(), curve.LastParameter()
    # BRep_Tool gives the 3D curve with the edge's location applied (a copy when located).
    c3d = BRep_Tool.Curve_s(curve.Edge(), 0.0, 0.0)
    bs = GeomConvert.CurveToBSplineCurve_s(Geom_TrimmedCurve(c3d, t0, t1))
    if bs.IsPeriodic():
        bs.SetNotPeriodic()
    if t0 > bs.FirstParameter() + 1e-12 or t1 < bs.LastParameter() - 1e-12:
        bs.Segment(max(t0, bs.FirstParameter()), min(t1, bs.LastParameter()))
    knots = [bs.Knot(i) for i in range(1, bs.NbKnots() + 1)]
    mults = [bs.Multiplicity(i) for i in range(1, bs.NbKnots() + 1)]
    flat = [k for k, m in zip(knots, mults) for _ in range(m)]
    poles = [_xyz(bs.Pole(i)) for i in range(1, bs.NbPoles() + 1)]
    weights = [bs.Weight(i) for i in range(1, bs.NbPoles() + 1)] if bs.IsRational() else None
    return bs.Degree(), flat, poles, weights


def _curve_record(curve, verts, params):
    kind = curve.GetType()
    rec = {}
    if kind == GeomAbs_Line:
        lin = curve.Line()
        rec.update(type="Line", location=_xyz(lin.Location()), direction=_xyz(lin.Direction()))
    elif kind == GeomAbs_Circle:
        c = curve.Circle()
        ax = c.Position()
        rec.update(
            type="Circle",
            location=_xyz(c.Location()),
            radius=c.Radius(),
            x_axis=_xyz(ax.XDirection()),
            y_axis=_xyz(ax.YDirection()),
            z_axis=_xyz(ax.Direction()),
        )
    elif kind == GeomAbs_Ellipse:
        e = curve.Ellipse()
        ax = e.Position()
        rec.update(
            type="Ellipse",
            focus1=_xyz(e.Focus1()),
            focus2=_xyz(e.Focus2()),
            maj_radius=e.MajorRadius(),
            min_radius=e.MinorRadius(),
            x_axis=_xyz(ax.XDirection()),
            y_axis=_xyz(ax.YDirection()),
            z_axis=_xyz(ax.Direction()),
        )
    else:
        degree, knots, poles, weights = _bspline(curve)
        rec.update(type="BSpline", degree=degree, knots=knots, poles=poles, rational=weights is not None,
                   closed=False, periodic=False)
        if weights is not None:
            rec["weights"] = weights
        params = None  # the B-spline was re-parameterised by the conversion
    rec["vert_indices"] = verts
    if params is not None:
        rec["vert_parameters"] = params
    return rec


def analyse(shape, size):
    """Meshes `shape` and describes its edges: (vertices, triangles, curves)."""
    vertices, triangles, face_nodes = mesh_shape(shape, size)
    face_map = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(shape, TopAbs_FACE, face_map)
    ancestors = TopTools_IndexedDataMapOfShapeListOfShape()
    TopExp.MapShapesAndAncestors_s(shape, TopAbs_EDGE, TopAbs_FACE, ancestors)
    surfaces, classifiers = {}, {}
    curves = []
    for i in range(1, ancestors.Extent() + 1):
        edge = TopoDS.Edge_s(ancestors.FindKey(i))
        if BRep_Tool.Degenerated_s(edge):
            continue
        faces = []
        for f in ancestors.FindFromIndex(i):
            f = TopoDS.Face_s(f)
            if not any(f.IsSame(g) for g in faces):
                faces.append(f)
        # The edge's nodes, from the first face's triangulation.
        verts, params = None, None
        for face, tri, loc, local in face_nodes:
            if face.IsSame(faces[0]):
                poly = BRep_Tool.PolygonOnTriangulation_s(edge, tri, loc)
                if poly is None:
                    continue
                verts = [local[poly.Node(k)] for k in range(1, poly.NbNodes() + 1)]
                if poly.HasParameters():
                    params = [poly.Parameter(k) for k in range(1, poly.NbNodes() + 1)]
                break
        if verts is None:
            raise ExportError("an edge has no polygon on its face's triangulation")
        curve = BRepAdaptor_Curve(edge)
        seam = len(faces) == 1 and BRep_Tool.IsClosed_s(edge, faces[0])
        angle, convex = 0.0, True
        if len(faces) == 2 and not seam:
            for f in faces:
                k = face_map.FindIndex(f)
                if k not in surfaces:
                    surfaces[k] = BRepAdaptor_Surface(f)
                    classifiers[k] = BRepTopAdaptor_FClass2d(f, 1e-9)
            k1, k2 = face_map.FindIndex(faces[0]), face_map.FindIndex(faces[1])
            angle, convex = _dihedral(edge, faces[0], faces[1], surfaces[k1], surfaces[k2], classifiers[k1],
                                      classifiers[k2])
        elif len(faces) != 1:
            raise ExportError(f"an edge bounds {len(faces)} faces: the shape is not a closed manifold solid")
        rec = _curve_record(curve, verts, params)
        rec["sharp"] = bool(angle > SHARP_DEG)
        rec["angle"] = round(angle, 3)
        rec["convex"] = bool(convex)
        if seam:
            rec["seam"] = True
        curves.append(rec)
    return vertices, triangles, curves


def _num(x):
    return repr(float(x))


def _yaml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return _num(v)
    if isinstance(v, str):
        return v
    if isinstance(v, list):
        return "[" + ", ".join(_yaml_value(x) for x in v) + "]"
    raise TypeError(type(v))


def write_model(path_obj, path_yml, vertices, triangles, curves, meta):
    """Writes the OBJ and the features YAML (flow lists, as ABC's files look)."""
    with open(path_obj, "w") as f:
        for v in vertices:
            f.write(f"v {v[0]!r} {v[1]!r} {v[2]!r}\n")
        for a, b, c in triangles:
            f.write(f"f {a + 1} {b + 1} {c + 1}\n")
    with open(path_yml, "w") as f:
        for k, v in meta.items():
            f.write(f"# {k}: {v}\n")
        f.write("curves:\n")
        for c in curves:
            first = True
            for k, v in c.items():
                f.write(("- " if first else "  ") + f"{k}: {_yaml_value(v)}\n")
                first = False
