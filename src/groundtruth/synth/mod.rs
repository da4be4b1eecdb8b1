//! The synthetic CAD generator behind `sfcnet data synth`: closed triangle meshes with exact
//! sharp curves of all four types, written in ABC's format so that [`crate::groundtruth::abc`] reads them.
//!
//! A part is a 2.5D stack of extruded profiles (see [`profile`]): a base, optional steps and
//! bosses nested inside it, holes through one or several layers, a pocket in the top layer, and
//! sometimes a hemispherical dome on a round boss, itself sometimes carrying a coaxial boss (a
//! feature on a curved face, meeting the sphere along an exact circle); sometimes two such
//! stacks side by side.
//! Profiles mix rectangles, chamfered and filleted (rounded) rectangles, regular polygons
//! (few sides: sharp corners; many sides: gentle bends under the angle threshold), L-shapes,
//! slots, D-shapes, circles, ellipses and periodic cubic B-spline blobs, at very different
//! sizes. Then an optional anisotropic scale (circles become ellipses) and a random rotation.
//!
//! Sharpness follows the dihedral angle, threshold [`SynthParams::sharp_angle_deg`] (30°): rims
//! where a wall meets a horizontal face are 90° (sharp); vertical edges at profile corners have
//! the profile's turn angle (sharp only above the threshold; fillets and gentle polygon bends
//! are written with `sharp: false`); the rim under a tangent dome is smooth.
//!
//! Built by hand rather than with a CSG kernel: the stacked-extrusion construction gives exact
//! curves and a watertight mesh by design, with no boolean robustness issues; the cost is that
//! features on curved faces (bosses on cylinders) are not generated.

pub mod profile;
pub mod write;

use std::collections::HashMap;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

use nalgebra::{Rotation3, Unit};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::geometry::curves::SharpCurve;
use crate::geometry::curves::{Curve, Segment, V3};
use crate::geometry::mesh::TriMesh;
use profile::{Piece, Profile, V2, distance_to, inside};

/// Settings of the generator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SynthParams {
    /// Creases with a dihedral angle above this are sharp.
    pub sharp_angle_deg: f64,
    /// Longest mesh edge along straight profile pieces, relative to a part of size ~2.
    pub step: f64,
    /// Draw creases close together: every part has steps, which are low (0.04–0.15 instead of
    /// 0.1–0.6) and wide (bosses reach to 0.015 of the wall below, leaving narrow ledges),
    /// pockets are more frequent and shallow. Why: a concave crease beside a convex one (a low
    /// step, a shallow pocket) is where the learned detector misses most (docs/learned-detector.md, "Why concave
    /// creases are missed"), and the default parts have few of them. Off by default; with it
    /// off, every model is what it was before the option existed.
    pub crowded: bool,
}

impl Default for SynthParams {
    fn default() -> Self {
        SynthParams { sharp_angle_deg: 30.0, step: 0.1, crowded: false }
    }
}

/// A ground-truth curve of a generated model, with the mesh vertices on it.
#[derive(Debug, Clone)]
pub struct ModelCurve {
    /// The curve.
    pub curve: SharpCurve,
    /// Whether its dihedral angle exceeds the threshold.
    pub sharp: bool,
    /// Indices of the mesh vertices on it, in order (first = last for closed curves).
    pub vertices: Vec<u32>,
    /// The curve's native parameter at each of those vertices (angle for circles and
    /// ellipses, length for lines, knot parameter for B-splines).
    pub params: Vec<f64>,
}

/// A generated model.
#[derive(Debug, Clone)]
pub struct Model {
    /// The closed, consistently oriented triangle mesh.
    pub mesh: TriMesh,
    /// Its creases.
    pub curves: Vec<ModelCurve>,
}

/// A meshing vertex of a profile: position, piece index, parameter on the piece.
type PolyPoint = (V2, usize, f64);
/// A loop to triangulate: its id and polyline.
type LoopRef<'a> = (usize, &'a [PolyPoint]);

struct Layer {
    outer: usize,
    z0: f64,
    z1: f64,
}

struct Hole {
    profile: usize,
    z0: f64,
    z1: f64,
}

/// One stack: profiles (by index), layers bottom-up, holes and pockets, and a dome flag.
struct Stack {
    profiles: Vec<Profile>,
    layers: Vec<Layer>,
    holes: Vec<Hole>,
    dome: bool,
    /// A coaxial cylindrical boss on the dome: (radius as a fraction of the dome's, height).
    dome_boss: Option<(f64, f64)>,
}

fn rand_kind_profile(rng: &mut ChaCha8Rng, c: V2, r: f64, small: bool) -> Profile {
    let kinds = if small { 6 } else { 11 };
    let rot = rng.random_range(0.0..TAU);
    let aspect = rng.random_range(0.45..1.0);
    let (w, h) = (r, r * aspect);
    let polygon = |pts: Vec<V2>| polygon_profile(c, rot, pts);
    match rng.random_range(0..kinds) {
        0 => Profile { pieces: vec![Piece::circle(c, r * 0.8, rng.random_range(0.0..TAU), TAU)] },
        1 => ellipse_profile(rng, c, rot, r, aspect),
        2 => polygon(vec![V2::new(-w, -h), V2::new(w, -h), V2::new(w, h), V2::new(-w, h)]),
        3 => rounded_rectangle(rng, c, rot, w, h),
        4 => polygon(chamfered_rectangle(rng, w, h)),
        5 => polygon(regular_polygon(rng, r)),
        6 => polygon(l_shape(rng, w, h)),
        7 => slot(c, rot, w, h),
        8 => d_shape(rng, c, rot, r),
        9 => half_ellipse(c, rot, r, aspect),
        _ => spline_blob(rng, c, rot, r, aspect),
    }
}

/// Rotates `v` by `rot`.
fn rotated(v: V2, rot: f64) -> V2 {
    V2::new(v.x * rot.cos() - v.y * rot.sin(), v.x * rot.sin() + v.y * rot.cos())
}

/// The closed polygon through `pts` (about the origin), rotated by `rot` and centred at `c`.
fn polygon_profile(c: V2, rot: f64, pts: Vec<V2>) -> Profile {
    let n = pts.len();
    Profile {
        pieces: (0..n).map(|i| Piece::Line(c + rotated(pts[i], rot), c + rotated(pts[(i + 1) % n], rot))).collect(),
    }
}

/// A full ellipse of semi-axes `r` and `r · min(aspect, 0.8)`.
fn ellipse_profile(rng: &mut ChaCha8Rng, c: V2, rot: f64, r: f64, aspect: f64) -> Profile {
    let (x, y) = (rotated(V2::x(), rot), rotated(V2::y(), rot));
    Profile {
        pieces: vec![Piece::Arc {
            c,
            a: r,
            b: r * aspect.min(0.8),
            x,
            y,
            start: rng.random_range(0.0..TAU),
            sweep: TAU,
            circle: false,
        }],
    }
}

/// A rounded rectangle: tangent quarter-circle fillets (smooth vertical blends).
fn rounded_rectangle(rng: &mut ChaCha8Rng, c: V2, rot: f64, w: f64, h: f64) -> Profile {
    let f = rng.random_range(0.1..0.45) * h;
    let corners =
        [(V2::new(w, -h), -FRAC_PI_2), (V2::new(w, h), 0.0), (V2::new(-w, h), FRAC_PI_2), (V2::new(-w, -h), PI)];
    let arcs: Vec<(Piece, V2, V2)> = corners
        .iter()
        .map(|&(corner, a0)| {
            let fc = corner - V2::new(corner.x.signum(), corner.y.signum()) * f;
            let at = |a: f64| fc + V2::new(a.cos(), a.sin()) * f;
            (Piece::circle(fc, f, a0, FRAC_PI_2), at(a0), at(a0 + FRAC_PI_2))
        })
        .collect();
    let mut pieces = Vec::new();
    for k in 0..4 {
        pieces.push(arcs[k].0.clone());
        pieces.push(Piece::Line(arcs[k].2, arcs[(k + 1) % 4].1));
    }
    rotate_profile(&Profile { pieces }, c, rot, V2::zeros())
}

/// A chamfered rectangle's corners: 45° corner cuts (sharp, 45° turns).
fn chamfered_rectangle(rng: &mut ChaCha8Rng, w: f64, h: f64) -> Vec<V2> {
    let ch = rng.random_range(0.1..0.4) * h;
    vec![
        V2::new(-w + ch, -h),
        V2::new(w - ch, -h),
        V2::new(w, -h + ch),
        V2::new(w, h - ch),
        V2::new(w - ch, h),
        V2::new(-w + ch, h),
        V2::new(-w, h - ch),
        V2::new(-w, -h + ch),
    ]
}

/// A regular polygon's corners: 3–8 sides have sharp corners, 13–20 only gentle bends.
fn regular_polygon(rng: &mut ChaCha8Rng, r: f64) -> Vec<V2> {
    let n = if rng.random_bool(0.5) { rng.random_range(3..9) } else { rng.random_range(13..21) };
    (0..n).map(|i| V2::new((TAU * i as f64 / n as f64).cos(), (TAU * i as f64 / n as f64).sin()) * r).collect()
}

/// An L-shape's corners (one concave corner).
fn l_shape(rng: &mut ChaCha8Rng, w: f64, h: f64) -> Vec<V2> {
    let (a, b) = (rng.random_range(0.3..0.7), rng.random_range(0.3..0.7));
    vec![
        V2::new(-w, -h),
        V2::new(w, -h),
        V2::new(w, -h + 2.0 * h * b),
        V2::new(-w + 2.0 * w * a, -h + 2.0 * h * b),
        V2::new(-w + 2.0 * w * a, h),
        V2::new(-w, h),
    ]
}

/// A slot: two lines and two tangent semicircles.
fn slot(c: V2, rot: f64, w: f64, h: f64) -> Profile {
    let hh = h * 0.6;
    let prof = Profile {
        pieces: vec![
            Piece::Line(V2::new(-w + hh, -hh), V2::new(w - hh, -hh)),
            Piece::circle(V2::new(w - hh, 0.0), hh, -FRAC_PI_2, PI),
            Piece::Line(V2::new(w - hh, hh), V2::new(-w + hh, hh)),
            Piece::circle(V2::new(-w + hh, 0.0), hh, FRAC_PI_2, PI),
        ],
    };
    rotate_profile(&prof, c, rot, V2::zeros())
}

/// A D-shape: a circular arc closed by a chord, meeting it at sharp corners.
fn d_shape(rng: &mut ChaCha8Rng, c: V2, rot: f64, r: f64) -> Profile {
    let half = rng.random_range(-0.5f64..0.5).acos();
    let at = |a: f64| V2::new(a.cos(), a.sin()) * r;
    let prof = Profile {
        pieces: vec![Piece::circle(V2::zeros(), r, half, TAU - 2.0 * half), Piece::Line(at(-half), at(half))],
    };
    rotate_profile(&prof, c, rot, V2::zeros())
}

/// Half an ellipse with a straight side.
fn half_ellipse(c: V2, rot: f64, r: f64, aspect: f64) -> Profile {
    let b = r * aspect.min(0.8);
    let prof = Profile {
        pieces: vec![
            Piece::Arc { c: V2::zeros(), a: r, b, x: V2::x(), y: V2::y(), start: 0.0, sweep: PI, circle: false },
            Piece::Line(V2::new(-r, 0.0), V2::new(r, 0.0)),
        ],
    };
    rotate_profile(&prof, c, rot, V2::new(0.0, -b / 2.0))
}

/// A periodic cubic B-spline blob.
fn spline_blob(rng: &mut ChaCha8Rng, c: V2, rot: f64, r: f64, aspect: f64) -> Profile {
    let n = rng.random_range(6..10);
    let poles = (0..n)
        .map(|i| {
            let t = TAU * i as f64 / n as f64;
            c + rotated(V2::new(t.cos(), t.sin() * aspect.max(0.6)) * (r * rng.random_range(0.8..1.25)), rot)
        })
        .collect();
    Profile { pieces: vec![Piece::Spline { poles }] }
}

/// Rotates a profile built around the origin by `rot`, after moving it by `pre`, then centres it at `c`.
fn rotate_profile(p: &Profile, c: V2, rot: f64, pre: V2) -> Profile {
    let (cs, sn) = (rot.cos(), rot.sin());
    let r = move |v: V2| V2::new(v.x * cs - v.y * sn, v.x * sn + v.y * cs);
    p.rigid(|v| c + r(v + pre), r)
}

/// Whether polyline `inner` lies inside polygon `outer` at least `margin` from its boundary.
fn contained(inner: &[V2], outer: &[V2], margin: f64) -> bool {
    inner.iter().all(|&p| inside(p, outer) && distance_to(p, outer) >= margin)
}

/// Whether two closed polylines are apart by at least `margin` (neither inside the other).
fn apart(a: &[V2], b: &[V2], margin: f64) -> bool {
    a.iter().all(|&p| !inside(p, b) && distance_to(p, b) >= margin) && b.iter().all(|&p| !inside(p, a))
}

fn pts(p: &Profile) -> Vec<V2> {
    p.polyline(0.05).into_iter().map(|x| x.0).collect()
}

fn random_stack(rng: &mut ChaCha8Rng, center: V2, crowded: bool) -> Stack {
    let r0 = rng.random_range(0.6..1.0);
    let mut profiles = vec![rand_kind_profile(rng, center, r0, false)];
    let mut layers = vec![Layer { outer: 0, z0: 0.0, z1: rng.random_range(0.15..0.8) }];
    // Each range below is drawn once either way, so `crowded: false` keeps the stream.
    let (steps, boss_size, boss_margin, step_height) =
        if crowded { (1..4, 0.5..0.95, 0.015, 0.04..0.15) } else { (0..3, 0.25..0.7, 0.04, 0.1..0.6) };
    // Steps and bosses nested inside the layer below.
    for _ in 0..rng.random_range(steps) {
        let below = &profiles[layers.last().expect("base").outer];
        let bpts = pts(below);
        let (lo, hi) = bpts.iter().fold((V2::repeat(f64::MAX), V2::repeat(f64::MIN)), |(l, h), p| (l.inf(p), h.sup(p)));
        let size = (hi - lo).min() / 2.0;
        for _try in 0..20 {
            let c = V2::new(rng.random_range(lo.x..hi.x), rng.random_range(lo.y..hi.y));
            let r = size * rng.random_range(boss_size.clone());
            // Round bosses are favoured: they can carry a dome (and a boss on it).
            let cand = if rng.random_bool(0.3) {
                Profile { pieces: vec![Piece::circle(c, r * 0.8, rng.random_range(0.0..TAU), TAU)] }
            } else {
                rand_kind_profile(rng, c, r, false)
            };
            if contained(&pts(&cand), &bpts, boss_margin) {
                let z0 = layers.last().expect("base").z1;
                profiles.push(cand);
                layers.push(Layer { outer: profiles.len() - 1, z0, z1: z0 + rng.random_range(step_height.clone()) });
                break;
            }
        }
    }
    // Through holes of very different sizes, each through the layers that contain it.
    let outer_pts: Vec<Vec<V2>> = layers.iter().map(|l| pts(&profiles[l.outer])).collect();
    let mut holes: Vec<Hole> = Vec::new();
    let base_pts = &outer_pts[0];
    let (lo, hi) = base_pts.iter().fold((V2::repeat(f64::MAX), V2::repeat(f64::MIN)), |(l, h), p| (l.inf(p), h.sup(p)));
    for _ in 0..rng.random_range(0..5) {
        for _try in 0..20 {
            let c = V2::new(rng.random_range(lo.x..hi.x), rng.random_range(lo.y..hi.y));
            let r = (hi - lo).min() * rng.random_range(0.03..0.18);
            let cand = rand_kind_profile(rng, c, r, true);
            let cp = pts(&cand);
            if !contained(&cp, base_pts, 0.04) {
                continue;
            }
            // Inside or well outside each upper outer, never across it.
            let mut top = 0;
            let mut ok = true;
            for (i, op) in outer_pts.iter().enumerate().skip(1) {
                if contained(&cp, op, 0.04) {
                    if top == i - 1 {
                        top = i;
                    }
                } else if !apart(&cp, op, 0.04) {
                    ok = false;
                }
            }
            if ok && holes.iter().all(|h| apart(&cp, &pts(&profiles[h.profile]), 0.04)) {
                profiles.push(cand);
                holes.push(Hole { profile: profiles.len() - 1, z0: 0.0, z1: layers[top].z1 });
                break;
            }
        }
    }
    // A pocket in the top layer.
    let top = layers.len() - 1;
    let (tz0, tz1) = (layers[top].z0, layers[top].z1);
    let tp = outer_pts[top].clone();
    if rng.random_bool(if crowded { 0.7 } else { 0.4 }) {
        let (lo, hi) = tp.iter().fold((V2::repeat(f64::MAX), V2::repeat(f64::MIN)), |(l, h), p| (l.inf(p), h.sup(p)));
        for _try in 0..20 {
            let c = V2::new(rng.random_range(lo.x..hi.x), rng.random_range(lo.y..hi.y));
            let r = (hi - lo).min() * rng.random_range(0.08..0.3);
            let cand = rand_kind_profile(rng, c, r, true);
            let cp = pts(&cand);
            if contained(&cp, &tp, 0.04) && holes.iter().all(|h| apart(&cp, &pts(&profiles[h.profile]), 0.04)) {
                profiles.push(cand);
                let depth = (tz1 - tz0) * rng.random_range(if crowded { 0.1..0.35 } else { 0.3..0.7 });
                holes.push(Hole { profile: profiles.len() - 1, z0: tz1 - depth, z1: tz1 });
                break;
            }
        }
    }
    let round_top = matches!(profiles[layers[top].outer].pieces.as_slice(), [Piece::Arc { circle: true, .. }]);
    let nothing_on_top = holes.iter().all(|h| h.z1 < tz1 - 1e-12);
    let dome = round_top && nothing_on_top && rng.random_bool(0.5);
    let dome_boss = (dome && rng.random_bool(0.5)).then(|| (rng.random_range(0.2..0.6), rng.random_range(0.05..0.4)));
    Stack { profiles, layers, holes, dome, dome_boss }
}

/// Builds the indexed mesh and curves of several stacks.
struct Builder {
    vertices: Vec<[f64; 3]>,
    keys: HashMap<(usize, usize, u64), u32>,
    triangles: Vec<[u32; 3]>,
    curves: Vec<ModelCurve>,
    sharp_angle: f64,
    step: f64,
}

impl Builder {
    /// The vertex of loop `l`'s polyline point `k` at height `z`.
    fn vertex(&mut self, l: usize, k: usize, z: f64, p: V2) -> u32 {
        let key = (l, k, z.to_bits());
        if let Some(&v) = self.keys.get(&key) {
            return v;
        }
        self.vertices.push([p.x, p.y, z]);
        let v = (self.vertices.len() - 1) as u32;
        self.keys.insert(key, v);
        v
    }

    fn fresh(&mut self, p: [f64; 3]) -> u32 {
        self.vertices.push(p);
        (self.vertices.len() - 1) as u32
    }

    /// A wall along loop `l` from `z0` to `z1`; `outward` for outer loops, inward for holes.
    fn wall(&mut self, l: usize, poly: &[PolyPoint], z0: f64, z1: f64, outward: bool) {
        let n = poly.len();
        for k in 0..n {
            let k2 = (k + 1) % n;
            let a0 = self.vertex(l, k, z0, poly[k].0);
            let b0 = self.vertex(l, k2, z0, poly[k2].0);
            let a1 = self.vertex(l, k, z1, poly[k].0);
            let b1 = self.vertex(l, k2, z1, poly[k2].0);
            if outward {
                self.triangles.push([a0, b0, b1]);
                self.triangles.push([a0, b1, a1]);
            } else {
                self.triangles.push([a0, b1, b0]);
                self.triangles.push([a0, a1, b1]);
            }
        }
    }

    /// A horizontal face at `z` bounded by `outer` with `holes` (loop id, polyline), facing up or down.
    fn cap(&mut self, outer: LoopRef<'_>, holes: &[LoopRef<'_>], z: f64, up: bool) {
        let mut flat: Vec<[f64; 2]> = Vec::new();
        let mut ids: Vec<(usize, usize, V2)> = Vec::new();
        let mut starts: Vec<usize> = Vec::new();
        for (i, (l, poly)) in std::iter::once(&outer).chain(holes.iter()).enumerate() {
            if i > 0 {
                starts.push(flat.len());
            }
            for (k, (p, _, _)) in poly.iter().enumerate() {
                flat.push([p.x, p.y]);
                ids.push((*l, k, *p));
            }
        }
        let mut tris: Vec<usize> = Vec::new();
        earcut::Earcut::new().earcut(flat.iter().copied(), &starts, &mut tris);
        for t in tris.chunks_exact(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| flat[i]);
            let ccw = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]) > 0.0;
            let vs: Vec<u32> = t.iter().map(|&i| self.vertex(ids[i].0, ids[i].1, z, ids[i].2)).collect();
            if ccw == up {
                self.triangles.push([vs[0], vs[1], vs[2]]);
            } else {
                self.triangles.push([vs[0], vs[2], vs[1]]);
            }
        }
    }

    /// The rim curves of loop `l` at height `z` (one per piece).
    fn rims(&mut self, l: usize, prof: &Profile, poly: &[PolyPoint], z: f64, sharp: bool) {
        for (pi, piece) in prof.pieces.iter().enumerate() {
            let curve = piece.lift(z);
            let mut ks: Vec<usize> = (0..poly.len()).filter(|&k| poly[k].1 == pi).collect();
            // The piece ends at the next piece's first vertex (or its own first, when alone).
            ks.push((ks.last().copied().unwrap_or(0) + 1) % poly.len());
            let vertices: Vec<u32> = ks.iter().map(|&k| self.vertex(l, k, z, poly[k].0)).collect();
            let params = native_params(&curve, &vertices, &self.vertices);
            self.curves.push(ModelCurve { curve, sharp, vertices, params });
        }
    }

    /// Vertical edges of loop `l`'s wall at piece junctions with a turn.
    fn vertical_edges(&mut self, l: usize, prof: &Profile, poly: &[PolyPoint], z0: f64, z1: f64) {
        for pi in 0..prof.pieces.len() {
            let turn = prof.turn_at(pi);
            if turn < 1e-6 {
                continue; // tangent junction (fillet or seamless loop): no edge at all
            }
            let Some(k) = (0..poly.len()).find(|&k| poly[k].1 == pi) else { continue };
            let p = poly[k].0;
            let (a, b) = (self.vertex(l, k, z0, p), self.vertex(l, k, z1, p));
            let curve = SharpCurve::Segment(Segment { a: V3::new(p.x, p.y, z0), b: V3::new(p.x, p.y, z1) });
            self.curves.push(ModelCurve {
                curve,
                sharp: turn.to_degrees() > self.sharp_angle,
                vertices: vec![a, b],
                params: vec![0.0, z1 - z0],
            });
        }
    }

    fn stack(&mut self, s: &Stack, base_id: usize) {
        let polys: Vec<Vec<PolyPoint>> = s.profiles.iter().map(|p| p.polyline(self.step)).collect();
        let lid = |i: usize| base_id + i;
        let top = s.layers.len() - 1;
        let ztop = s.layers[top].z1;
        // Walls and their vertical edges.
        for l in &s.layers {
            self.wall(lid(l.outer), &polys[l.outer], l.z0, l.z1, true);
            self.vertical_edges(lid(l.outer), &s.profiles[l.outer], &polys[l.outer], l.z0, l.z1);
        }
        for h in &s.holes {
            self.wall(lid(h.profile), &polys[h.profile], h.z0, h.z1, false);
            self.vertical_edges(lid(h.profile), &s.profiles[h.profile], &polys[h.profile], h.z0, h.z1);
        }
        // Bottom face: the base outline minus holes that start at the bottom.
        let bottom_holes: Vec<LoopRef<'_>> =
            s.holes.iter().filter(|h| h.z0 == 0.0).map(|h| (lid(h.profile), polys[h.profile].as_slice())).collect();
        self.cap((lid(s.layers[0].outer), &polys[s.layers[0].outer]), &bottom_holes, 0.0, false);
        self.rims(lid(s.layers[0].outer), &s.profiles[s.layers[0].outer], &polys[s.layers[0].outer], 0.0, true);
        for h in s.holes.iter().filter(|h| h.z0 == 0.0) {
            self.rims(lid(h.profile), &s.profiles[h.profile], &polys[h.profile], 0.0, true);
        }
        // Interfaces between layers: the annulus left uncovered, minus holes that end there.
        for i in 0..top {
            let (lo, up) = (&s.layers[i], &s.layers[i + 1]);
            let mut hs: Vec<LoopRef<'_>> = vec![(lid(up.outer), polys[up.outer].as_slice())];
            hs.extend(s.holes.iter().filter(|h| h.z1 == lo.z1).map(|h| (lid(h.profile), polys[h.profile].as_slice())));
            self.cap((lid(lo.outer), &polys[lo.outer]), &hs, lo.z1, true);
            self.rims(lid(lo.outer), &s.profiles[lo.outer], &polys[lo.outer], lo.z1, true);
            self.rims(lid(up.outer), &s.profiles[up.outer], &polys[up.outer], lo.z1, true);
        }
        // Pocket floors, and the rims of every hole where it ends.
        for h in &s.holes {
            if h.z0 > 0.0 {
                self.cap((lid(h.profile), &polys[h.profile]), &[], h.z0, true);
                self.rims(lid(h.profile), &s.profiles[h.profile], &polys[h.profile], h.z0, true);
            }
            self.rims(lid(h.profile), &s.profiles[h.profile], &polys[h.profile], h.z1, true);
        }
        // Top: a flat face, or a tangent dome over a round boss.
        let to = s.layers[top].outer;
        if s.dome {
            self.dome(lid(to), &s.profiles[to], &polys[to], ztop, s.dome_boss);
            self.rims(lid(to), &s.profiles[to], &polys[to], ztop, false);
        } else {
            let hs: Vec<LoopRef<'_>> = s
                .holes
                .iter()
                .filter(|h| h.z1 == ztop)
                .map(|h| (lid(h.profile), polys[h.profile].as_slice()))
                .collect();
            self.cap((lid(to), &polys[to]), &hs, ztop, true);
            self.rims(lid(to), &s.profiles[to], &polys[to], ztop, true);
        }
    }

    /// A hemisphere on the circular loop `l` at height `z` (meets the wall tangentially), closed
    /// by its apex, or cut by a coaxial cylindrical boss of radius `f·r` and height `h` whose
    /// foot is the exact circle where the cylinder meets the sphere (dihedral acos f).
    fn dome(&mut self, l: usize, prof: &Profile, poly: &[PolyPoint], z: f64, boss: Option<(f64, f64)>) {
        let Piece::Arc { c, a: r, .. } = prof.pieces[0] else { return };
        let n = poly.len();
        let rings = 12;
        let phi_end = boss.map_or(FRAC_PI_2, |(f, _)| f.acos());
        let ring_at = |b: &mut Self, phi: f64, dz: f64| -> Vec<u32> {
            (0..n)
                .map(|k| {
                    let q = c + (poly[k].0 - c) * phi.cos();
                    b.fresh([q.x, q.y, z + r * phi.sin() + dz])
                })
                .collect()
        };
        let band = |b: &mut Self, lo: &[u32], hi: &[u32]| {
            for k in 0..n {
                let k2 = (k + 1) % n;
                b.triangles.push([lo[k], lo[k2], hi[k2]]);
                b.triangles.push([lo[k], hi[k2], hi[k]]);
            }
        };
        let mut prev: Vec<u32> = (0..n).map(|k| self.vertex(l, k, z, poly[k].0)).collect();
        for j in 1..=rings {
            if j == rings && boss.is_none() {
                break;
            }
            let ring = ring_at(self, phi_end * j as f64 / rings as f64, 0.0);
            band(self, &prev, &ring);
            prev = ring;
        }
        let Some((f, h)) = boss else {
            let apex = self.fresh([c.x, c.y, z + r]);
            for k in 0..n {
                self.triangles.push([prev[k], prev[(k + 1) % n], apex]);
            }
            return;
        };
        // The boss: wall from the foot circle up by h, then a flat top (a fan around its centre).
        let top = ring_at(self, phi_end, h);
        band(self, &prev, &top);
        let zf = z + r * phi_end.sin();
        let centre = self.fresh([c.x, c.y, zf + h]);
        for k in 0..n {
            self.triangles.push([top[k], top[(k + 1) % n], centre]);
        }
        let Piece::Arc { start, .. } = prof.pieces[0] else { return };
        let rb = r * f;
        for (ring, zz, dihedral) in [(&prev, zf, f.acos().to_degrees()), (&top, zf + h, 90.0)] {
            let curve = SharpCurve::Circle(crate::geometry::curves::CircleArc::full(
                V3::new(c.x, c.y, zz),
                rb,
                V3::new(start.cos(), start.sin(), 0.0),
                V3::new(-start.sin(), start.cos(), 0.0),
            ));
            let mut vertices = ring.to_vec();
            vertices.push(ring[0]);
            let params = native_params(&curve, &vertices, &self.vertices);
            self.curves.push(ModelCurve { curve, sharp: dihedral > self.sharp_angle, vertices, params });
        }
    }
}

/// The native parameter of each vertex on `curve`.
fn native_params(curve: &SharpCurve, vs: &[u32], verts: &[[f64; 3]]) -> Vec<f64> {
    vs.iter()
        .map(|&v| {
            let p = verts[v as usize];
            let t = curve.closest(&V3::new(p[0], p[1], p[2])).t;
            match curve {
                SharpCurve::Segment(s) => t * s.length(),
                SharpCurve::Circle(c) => c.start + t * c.sweep,
                SharpCurve::Ellipse(e) => e.start + t * e.sweep,
                SharpCurve::BSpline(b) => {
                    let (lo, hi) = b.domain();
                    lo + t * (hi - lo)
                }
            }
        })
        .collect()
}

/// The seed of model `i` of the set `set_seed` (a 64-bit mix, so sets do not overlap).
pub fn model_seed(set_seed: u64, i: usize) -> u64 {
    let mut z = set_seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (i as u64).wrapping_add(0xD1B5_4A32_D192_ED03);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Generates model number `seed`.
///
/// # Example
/// ```
/// let m = sfcnet::groundtruth::synth::generate(7, &Default::default());
/// assert!(m.mesh.triangles.len() > 10 && m.curves.iter().any(|c| c.sharp));
/// ```
///
/// Every model is checked before it is returned: its mesh must be closed and consistently
/// oriented, and every mesh edge whose dihedral angle exceeds the threshold must lie on a sharp
/// curve. A draw that fails (a degenerate triangulation: 1 in 1000 first draws, measured) is
/// redrawn from the next seed of
/// a deterministic sequence, so the result still depends on `seed` alone.
pub fn generate(seed: u64, params: &SynthParams) -> Model {
    let mut last = None;
    for attempt in 0..32u64 {
        let m = generate_once(seed.wrapping_add(attempt.wrapping_mul(0x9E37_79B9_7F4A_7C15)), params);
        if is_valid(&m, params.sharp_angle_deg) {
            return m;
        }
        last = Some(m);
    }
    last.expect("at least one attempt")
}

/// Closed, oriented, and no unlabelled sharp edge (see [`generate`]).
pub fn is_valid(m: &Model, sharp_angle_deg: f64) -> bool {
    let mut directed: HashMap<(u32, u32), u32> = HashMap::new();
    for t in &m.mesh.triangles {
        for k in 0..3 {
            *directed.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
        }
    }
    if directed.iter().any(|(&(a, b), &n)| n != 1 || directed.get(&(b, a)) != Some(&1)) {
        return false;
    }
    let v = |i: u32| {
        let p = m.mesh.vertices[i as usize];
        V3::new(p[0] as f64, p[1] as f64, p[2] as f64)
    };
    let normal = |t: &[u32; 3]| (v(t[1]) - v(t[0])).cross(&(v(t[2]) - v(t[0]))).normalize();
    let mut face_of: HashMap<(u32, u32), usize> = HashMap::new();
    for (f, t) in m.mesh.triangles.iter().enumerate() {
        for k in 0..3 {
            face_of.insert((t[k], t[(k + 1) % 3]), f);
        }
    }
    let mut on_sharp = std::collections::HashSet::new();
    for c in m.curves.iter().filter(|c| c.sharp) {
        for w in c.vertices.windows(2) {
            on_sharp.insert((w[0].min(w[1]), w[0].max(w[1])));
        }
    }
    face_of.iter().all(|(&(a, b), &f)| {
        if a > b {
            return true;
        }
        let g = face_of[&(b, a)];
        let angle =
            normal(&m.mesh.triangles[f]).dot(&normal(&m.mesh.triangles[g])).clamp(-1.0, 1.0).acos().to_degrees();
        angle <= sharp_angle_deg + 0.5 || on_sharp.contains(&(a, b))
    })
}

fn generate_once(seed: u64, params: &SynthParams) -> Model {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut stacks = vec![random_stack(&mut rng, V2::zeros(), params.crowded)];
    if rng.random_bool(0.2) {
        // A second part beside the first (a union of disjoint parts).
        let s2 = random_stack(&mut rng, V2::zeros(), params.crowded);
        let extent = |s: &Stack| {
            let p = pts(&s.profiles[s.layers[0].outer]);
            p.iter().fold((f64::MAX, f64::MIN), |(l, h), q| (l.min(q.x), h.max(q.x)))
        };
        let (e1, e2) = (extent(&stacks[0]), extent(&s2));
        let dx = e1.1 - e2.0 + rng.random_range(0.1..0.5);
        stacks.push(Stack { profiles: s2.profiles.iter().map(|p| p.translated(V2::new(dx, 0.0))).collect(), ..s2 });
    }
    // Optional anisotropic scale (circles become ellipses; domes need round bosses, so none).
    let aniso = rng.random_bool(0.35);
    let (sx, sy, sz) = if aniso {
        (rng.random_range(0.6..1.5), rng.random_range(0.6..1.5), rng.random_range(0.6..1.5))
    } else {
        (1.0, 1.0, 1.0)
    };
    for s in &mut stacks {
        s.profiles = s.profiles.iter().map(|p| p.scaled(sx, sy)).collect();
        for l in &mut s.layers {
            (l.z0, l.z1) = (l.z0 * sz, l.z1 * sz);
        }
        for h in &mut s.holes {
            (h.z0, h.z1) = (h.z0 * sz, h.z1 * sz);
        }
        s.dome &= !aniso;
    }
    let mut b = Builder {
        vertices: Vec::new(),
        keys: HashMap::new(),
        triangles: Vec::new(),
        curves: Vec::new(),
        sharp_angle: params.sharp_angle_deg,
        step: params.step,
    };
    let mut base = 0;
    for s in &stacks {
        b.stack(s, base);
        base += s.profiles.len();
    }
    // A random rotation of the whole model.
    let axis = Unit::new_normalize(V3::new(
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
    ));
    let rot = Rotation3::from_axis_angle(&axis, rng.random_range(0.0..TAU));
    let vertices: Vec<[f32; 3]> = b
        .vertices
        .iter()
        .map(|p| {
            let q = rot * V3::new(p[0], p[1], p[2]);
            [q.x as f32, q.y as f32, q.z as f32]
        })
        .collect();
    let curves = b.curves.into_iter().map(|c| ModelCurve { curve: c.curve.rotated(&rot), ..c }).collect();
    Model { mesh: TriMesh { vertices, triangles: b.triangles, normals: None }, curves }
}
