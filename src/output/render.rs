//! Pictures of results (`sfcnet render`): the cloud drawn as depth-tested dots from a chosen
//! view, sharp points red and the others grey, optional primitives or the crease graph (curves
//! coloured by instance, corners as dots) on top, written as PNG, so a result can be looked at
//! without a viewer.

use std::path::Path;

use thiserror::Error;

use crate::extract::Primitive;

/// Errors of rendering.
#[derive(Debug, Error)]
pub enum RenderError {
    /// Nothing to draw.
    #[error("nothing to render: the cloud is empty")]
    Empty,
    /// The PNG could not be written.
    #[error("{path}: {reason}")]
    Write {
        /// The file.
        path: String,
        /// Why.
        reason: String,
    },
}

/// A viewing direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum View {
    /// From (1, 1, 1) towards the centre, z up.
    Iso,
    /// From +z (x right, y up).
    Top,
    /// From −y (x right, z up).
    Front,
    /// From +x (y right, z up).
    Side,
}

impl View {
    /// The view called `name` (`iso`, `top`, `front`, `side`).
    pub fn from_name(name: &str) -> Option<View> {
        Some(match name {
            "iso" => View::Iso,
            "top" => View::Top,
            "front" => View::Front,
            "side" => View::Side,
            _ => return None,
        })
    }

    /// Screen right, screen up and the direction towards the viewer (orthonormal).
    fn basis(self) -> ([f32; 3], [f32; 3], [f32; 3]) {
        match self {
            View::Top => ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]),
            View::Front => ([1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]),
            View::Side => ([0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]),
            View::Iso => {
                let s = 1.0 / 2f32.sqrt();
                let t = 1.0 / 6f32.sqrt();
                let u = 1.0 / 3f32.sqrt();
                ([-s, s, 0.0], [-t, -t, 2.0 * t], [u, u, u])
            }
        }
    }
}

fn dot(a: &[f32; 3], b: &[f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// What is drawn over the cloud: curves as dense dots in their colour, and marks (corners) as
/// larger dots.
#[derive(Debug, Clone, Default)]
pub struct Overlay {
    /// Curves, each as a function sampled at a spacing, with its colour.
    pub curves: Vec<(Vec<[f64; 3]>, [u8; 3])>,
    /// Marked points with their colour.
    pub marks: Vec<([f64; 3], [u8; 3])>,
}

/// Colour of primitives over the cloud.
pub const PRIMITIVE_RGB: [u8; 3] = [30, 90, 220];
/// Colour of corners.
pub const CORNER_RGB: [u8; 3] = [20, 20, 20];

/// Distinct colours for curve instances (cycled); red is left to the sharp points.
pub const INSTANCE_PALETTE: [[u8; 3]; 10] = [
    [31, 119, 180],
    [44, 160, 44],
    [255, 127, 14],
    [148, 103, 189],
    [23, 190, 207],
    [140, 86, 75],
    [227, 119, 194],
    [188, 189, 34],
    [0, 80, 160],
    [90, 160, 90],
];

/// The crease graph as an overlay: curves coloured by instance, corners as dots.
pub fn graph_overlay(g: &crate::extract::graph::CreaseGraph, spacing: f64) -> Overlay {
    let curves = g
        .curves
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let pts = c.curve.curve().sample(spacing).into_iter().map(|p| [p.x, p.y, p.z]).collect();
            (pts, INSTANCE_PALETTE[i % INSTANCE_PALETTE.len()])
        })
        .collect();
    Overlay { curves, marks: g.corners.iter().map(|c| (c.position, CORNER_RGB)).collect() }
}

/// Draws `points` (with per-point sharp flags) and `primitives` into an RGB image of
/// `width`×`height` pixels, and returns its bytes (row-major, 3 per pixel).
pub fn render(
    points: &[[f32; 3]],
    sharp: &[bool],
    primitives: &[Primitive],
    view: View,
    width: usize,
    height: usize,
) -> Result<Vec<u8>, RenderError> {
    let span = bbox_diagonal(points);
    let step = span / (width.max(height).max(1) as f64) * 0.5;
    let overlay =
        Overlay { curves: primitives.iter().map(|p| (p.sample(step), PRIMITIVE_RGB)).collect(), marks: Vec::new() };
    render_overlay(points, sharp, &overlay, view, width, height)
}

fn bbox_diagonal(points: &[[f32; 3]]) -> f64 {
    crate::geometry::normalize::bbox_diagonal(points).max(1e-12)
}

/// Draws `points` (with per-point sharp flags) and an overlay into an RGB image of
/// `width`×`height` pixels, and returns its bytes (row-major, 3 per pixel).
pub fn render_overlay(
    points: &[[f32; 3]],
    sharp: &[bool],
    overlay: &Overlay,
    view: View,
    width: usize,
    height: usize,
) -> Result<Vec<u8>, RenderError> {
    if points.is_empty() {
        return Err(RenderError::Empty);
    }
    let (r, u, f) = view.basis();
    let proj: Vec<[f32; 3]> = points.iter().map(|p| [dot(p, &r), dot(p, &u), dot(p, &f)]).collect();
    let (mut lo, mut hi) = ([f32::MAX; 2], [f32::MIN; 2]);
    for q in &proj {
        for a in 0..2 {
            lo[a] = lo[a].min(q[a]);
            hi[a] = hi[a].max(q[a]);
        }
    }
    let margin = 0.05;
    let span = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-12);
    let scale = (1.0 - 2.0 * margin) * (width.min(height) as f32) / span;
    let (cx, cy) = ((lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0);
    let to_px = |q: [f32; 3]| ((q[0] - cx) * scale + width as f32 / 2.0, height as f32 / 2.0 - (q[1] - cy) * scale);
    let mut img = vec![255u8; width * height * 3];
    let mut depth = vec![f32::NEG_INFINITY; width * height];
    let radius = ((width.min(height) as f32) / 400.0).clamp(1.0, 4.0) as i64;
    let mut splat = |x: f32, y: f32, z: f32, color: [u8; 3], rad: i64| {
        for dy in -rad..=rad {
            for dx in -rad..=rad {
                if dx * dx + dy * dy > rad * rad {
                    continue;
                }
                let (px, py) = (x as i64 + dx, y as i64 + dy);
                if px < 0 || py < 0 || px >= width as i64 || py >= height as i64 {
                    continue;
                }
                let i = py as usize * width + px as usize;
                if z >= depth[i] {
                    depth[i] = z;
                    img[3 * i..3 * i + 3].copy_from_slice(&color);
                }
            }
        }
    };
    let zs: Vec<f32> = proj.iter().map(|q| q[2]).collect();
    let (zlo, zhi) = zs.iter().fold((f32::MAX, f32::MIN), |(a, b), &z| (a.min(z), b.max(z)));
    for (i, q) in proj.iter().enumerate() {
        // Depth shading: nearer points darker grey (or deeper red) so shapes read in 3D.
        let t = if zhi > zlo { (q[2] - zlo) / (zhi - zlo) } else { 1.0 };
        let shade = (120.0 + 100.0 * (1.0 - t)) as u8;
        let color = if sharp.get(i).copied().unwrap_or(false) { [220, 30, 30] } else { [shade, shade, shade] };
        let (x, y) = to_px(*q);
        splat(x, y, q[2], color, radius);
    }
    // The overlay on top: curves as dense dots along them, then the marks.
    let on_top = |s: &[f64; 3]| {
        let s = [s[0] as f32, s[1] as f32, s[2] as f32];
        to_px([dot(&s, &r), dot(&s, &u), f32::INFINITY])
    };
    for (samples, color) in &overlay.curves {
        for s in samples {
            let (x, y) = on_top(s);
            splat(x, y, f32::INFINITY, *color, (radius / 2).max(1));
        }
    }
    for (p, color) in &overlay.marks {
        let (x, y) = on_top(p);
        splat(x, y, f32::INFINITY, *color, 2 * radius + 1);
    }
    Ok(img)
}

/// Writes an RGB image as PNG.
pub fn write_png(path: &Path, rgb: &[u8], width: usize, height: usize) -> Result<(), RenderError> {
    let err = |e: String| RenderError::Write { path: path.display().to_string(), reason: e };
    let file = std::fs::File::create(path).map_err(|e| err(e.to_string()))?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), width as u32, height as u32);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut w = enc.write_header().map_err(|e| err(e.to_string()))?;
    w.write_image_data(rgb).map_err(|e| err(e.to_string()))
}
