//! Analytic solids with exact sharp creases, sampled area-uniformly: the ground truth for the
//! classic detector's tests, its threshold measurement and the bundled example cloud.
//!
//! A union of solids is sampled by drawing points on each solid's boundary (area-weighted) and
//! rejecting those inside or on another solid, which also removes faces shared by two solids.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// An axis-aligned solid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Solid {
    /// A box between two corners.
    Box {
        /// Lowest corner.
        min: [f32; 3],
        /// Highest corner.
        max: [f32; 3],
    },
    /// A cylinder along +z from `base`.
    Cylinder {
        /// Centre of the bottom disk.
        base: [f32; 3],
        /// Radius.
        radius: f32,
        /// Height along z.
        height: f32,
    },
    /// A sphere.
    Sphere {
        /// Centre.
        center: [f32; 3],
        /// Radius.
        radius: f32,
    },
}

/// A sharp crease of a single solid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Crease {
    /// A straight edge.
    Segment([f32; 3], [f32; 3]),
    /// A circle in a plane `z = const`.
    CircleZ {
        /// Centre.
        center: [f32; 3],
        /// Radius.
        radius: f32,
    },
}

impl Crease {
    /// Euclidean distance from `p` to the crease.
    pub fn distance(&self, p: [f32; 3]) -> f32 {
        match *self {
            Crease::Segment(a, b) => {
                let ab = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
                let ap = [p[0] - a[0], p[1] - a[1], p[2] - a[2]];
                let l2 = ab[0] * ab[0] + ab[1] * ab[1] + ab[2] * ab[2];
                let t =
                    if l2 > 0.0 { ((ap[0] * ab[0] + ap[1] * ab[1] + ap[2] * ab[2]) / l2).clamp(0.0, 1.0) } else { 0.0 };
                let d = [ap[0] - t * ab[0], ap[1] - t * ab[1], ap[2] - t * ab[2]];
                (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
            }
            Crease::CircleZ { center, radius } => {
                let (dx, dy, dz) = (p[0] - center[0], p[1] - center[1], p[2] - center[2]);
                let radial = (dx * dx + dy * dy).sqrt() - radius;
                (radial * radial + dz * dz).sqrt()
            }
        }
    }
}

impl Solid {
    /// Closed-set membership with tolerance `eps`.
    pub fn contains(&self, p: [f32; 3], eps: f32) -> bool {
        match *self {
            Solid::Box { min, max } => (0..3).all(|a| p[a] >= min[a] - eps && p[a] <= max[a] + eps),
            Solid::Cylinder { base, radius, height } => {
                let r = ((p[0] - base[0]).powi(2) + (p[1] - base[1]).powi(2)).sqrt();
                r <= radius + eps && p[2] >= base[2] - eps && p[2] <= base[2] + height + eps
            }
            Solid::Sphere { center, radius } => {
                let d = (0..3).map(|a| (p[a] - center[a]).powi(2)).sum::<f32>().sqrt();
                d <= radius + eps
            }
        }
    }

    /// Boundary area.
    pub fn area(&self) -> f32 {
        match *self {
            Solid::Box { min, max } => {
                let e = [max[0] - min[0], max[1] - min[1], max[2] - min[2]];
                2.0 * (e[0] * e[1] + e[1] * e[2] + e[0] * e[2])
            }
            Solid::Cylinder { radius, height, .. } => 2.0 * std::f32::consts::PI * radius * (radius + height),
            Solid::Sphere { radius, .. } => 4.0 * std::f32::consts::PI * radius * radius,
        }
    }

    /// The solid's own sharp creases (a box's 12 edges, a cylinder's 2 rims, none for a sphere).
    pub fn creases(&self) -> Vec<Crease> {
        match *self {
            Solid::Box { min, max } => {
                let c = |i: usize| {
                    [
                        if i & 1 == 0 { min[0] } else { max[0] },
                        if i & 2 == 0 { min[1] } else { max[1] },
                        if i & 4 == 0 { min[2] } else { max[2] },
                    ]
                };
                let mut out = Vec::new();
                for i in 0..8 {
                    for bit in [1, 2, 4] {
                        if i & bit == 0 {
                            out.push(Crease::Segment(c(i), c(i | bit)));
                        }
                    }
                }
                out
            }
            Solid::Cylinder { base, radius, height } => vec![
                Crease::CircleZ { center: base, radius },
                Crease::CircleZ { center: [base[0], base[1], base[2] + height], radius },
            ],
            Solid::Sphere { .. } => Vec::new(),
        }
    }

    /// One area-uniform point on the boundary.
    pub fn sample_boundary(&self, rng: &mut ChaCha8Rng) -> [f32; 3] {
        let mut u = || rng.random::<f32>();
        match *self {
            Solid::Box { min, max } => {
                let e = [max[0] - min[0], max[1] - min[1], max[2] - min[2]];
                let faces = [e[1] * e[2], e[1] * e[2], e[0] * e[2], e[0] * e[2], e[0] * e[1], e[0] * e[1]];
                let total: f32 = faces.iter().sum();
                let mut pick = u() * total;
                let mut f = 5;
                for (i, a) in faces.iter().enumerate() {
                    if pick < *a {
                        f = i;
                        break;
                    }
                    pick -= a;
                }
                let axis = f / 2;
                let mut p = [min[0] + u() * e[0], min[1] + u() * e[1], min[2] + u() * e[2]];
                p[axis] = if f % 2 == 0 { min[axis] } else { max[axis] };
                p
            }
            Solid::Cylinder { base, radius, height } => {
                let side = 2.0 * std::f32::consts::PI * radius * height;
                let disk = std::f32::consts::PI * radius * radius;
                let t = u() * (side + 2.0 * disk);
                let ang = u() * std::f32::consts::TAU;
                if t < side {
                    [base[0] + radius * ang.cos(), base[1] + radius * ang.sin(), base[2] + u() * height]
                } else {
                    let r = radius * u().sqrt();
                    let z = if t < side + disk { base[2] } else { base[2] + height };
                    [base[0] + r * ang.cos(), base[1] + r * ang.sin(), z]
                }
            }
            Solid::Sphere { center, radius } => loop {
                let v = [2.0 * u() - 1.0, 2.0 * u() - 1.0, 2.0 * u() - 1.0];
                let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                if l > 1e-3 && l <= 1.0 {
                    break [
                        center[0] + radius * v[0] / l,
                        center[1] + radius * v[1] / l,
                        center[2] + radius * v[2] / l,
                    ];
                }
            },
        }
    }
}

/// `n` points sampled area-uniformly on the boundary of the union of `solids`, each coordinate
/// then perturbed by uniform noise in `[-noise, noise]`. Deterministic for `seed`.
pub fn sample_union(solids: &[Solid], n: usize, noise: f32, seed: u64) -> Vec<[f32; 3]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let areas: Vec<f32> = solids.iter().map(Solid::area).collect();
    let total: f32 = areas.iter().sum();
    let scale = solids.iter().map(|s| s.area().sqrt()).fold(0.0, f32::max);
    let eps = 1e-5 * scale.max(1e-6);
    let mut out = Vec::with_capacity(n);
    if solids.is_empty() || total <= 0.0 {
        return out;
    }
    while out.len() < n {
        let mut pick = rng.random::<f32>() * total;
        let mut s = solids.len() - 1;
        for (i, a) in areas.iter().enumerate() {
            if pick < *a {
                s = i;
                break;
            }
            pick -= a;
        }
        let p = solids[s].sample_boundary(&mut rng);
        if solids.iter().enumerate().any(|(j, o)| j != s && o.contains(p, eps)) {
            continue;
        }
        let q = p.map(|c| c + noise * (2.0 * rng.random::<f32>() - 1.0));
        out.push(q);
    }
    out
}

/// The bundled example part: a stepped block with a cylindrical boss (units: millimetres).
pub fn example_part() -> Vec<Solid> {
    vec![
        Solid::Box { min: [0.0, 0.0, 0.0], max: [80.0, 50.0, 20.0] },
        Solid::Box { min: [0.0, 0.0, 20.0], max: [35.0, 50.0, 40.0] },
        Solid::Cylinder { base: [60.0, 25.0, 20.0], radius: 12.0, height: 15.0 },
    ]
}
