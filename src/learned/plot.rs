//! The training curves as a PNG: left panel the mean losses per epoch (each divided by its
//! first value, so the three share one axis), right panel the validation F1 (best threshold, and
//! at 0.5) and the PtF / Chamfer distances (each divided by its largest value). Lines only, no
//! text: the CSV next to it has the numbers.

use std::path::Path;

use super::train::EpochRow;
use crate::render::{RenderError, write_png};

const W: usize = 640;
const H: usize = 320;

struct Canvas {
    rgb: Vec<u8>,
}

impl Canvas {
    fn put(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if (0..W as i64).contains(&x) && (0..H as i64).contains(&y) {
            let i = (y as usize * W + x as usize) * 3;
            self.rgb[i..i + 3].copy_from_slice(&c);
        }
    }

    fn line(&mut self, a: (f64, f64), b: (f64, f64), c: [u8; 3]) {
        let steps = ((b.0 - a.0).abs().max((b.1 - a.1).abs()).ceil() as usize).max(1);
        for s in 0..=steps {
            let t = s as f64 / steps as f64;
            let x = (a.0 + t * (b.0 - a.0)).round() as i64;
            let y = (a.1 + t * (b.1 - a.1)).round() as i64;
            self.put(x, y, c);
            self.put(x, y + 1, c);
        }
    }

    /// A series in panel `p` (0 left, 1 right), values in [0, 1] bottom to top.
    fn series(&mut self, p: usize, ys: &[f64], c: [u8; 3]) {
        let x0 = 20.0 + p as f64 * (W as f64 / 2.0);
        let pw = W as f64 / 2.0 - 40.0;
        let (top, bottom) = (20.0, H as f64 - 20.0);
        let n = ys.len().max(2) - 1;
        let pt = |i: usize, y: f64| (x0 + pw * i as f64 / n as f64, bottom - (bottom - top) * y.clamp(0.0, 1.0));
        if ys.len() == 1 {
            let (x, y) = pt(0, ys[0]);
            for dx in -2..=2 {
                for dy in -2..=2 {
                    self.put(x as i64 + dx, y as i64 + dy, c);
                }
            }
        }
        for i in 1..ys.len() {
            self.line(pt(i - 1, ys[i - 1]), pt(i, ys[i]), c);
        }
    }
}

fn scaled(v: &[f64], by_first: bool) -> Vec<f64> {
    let d = if by_first { v.first().copied().unwrap_or(1.0) } else { v.iter().copied().fold(0.0, f64::max) };
    let d = if d.is_finite() && d > 0.0 { d } else { 1.0 };
    v.iter().map(|x| if x.is_finite() { x / d } else { 0.0 }).collect()
}

/// Writes the plot of `log` to `path`.
///
/// # Errors
/// The file cannot be written.
pub fn training_plot(path: &Path, log: &[EpochRow]) -> Result<(), RenderError> {
    let mut c = Canvas { rgb: vec![255; W * H * 3] };
    for p in 0..2 {
        let x0 = 20 + p * W / 2;
        for y in 20..H - 20 {
            c.put(x0 as i64, y as i64, [0, 0, 0]);
        }
        for x in x0..x0 + W / 2 - 40 {
            c.put(x as i64, (H - 20) as i64, [0, 0, 0]);
            c.put(x as i64, 20, [220, 220, 220]);
        }
    }
    let col = |f: fn(&EpochRow) -> f64| log.iter().map(f).collect::<Vec<f64>>();
    c.series(0, &scaled(&col(|r| r.loss), true), [0, 0, 0]);
    c.series(0, &scaled(&col(|r| r.bce), true), [200, 30, 30]);
    c.series(0, &scaled(&col(|r| r.mse), true), [30, 30, 200]);
    c.series(1, &col(|r| r.val_f1_best), [200, 30, 30]);
    c.series(1, &col(|r| r.val_f1), [240, 150, 150]);
    c.series(1, &scaled(&col(|r| r.val_ptf), false), [30, 30, 200]);
    c.series(1, &scaled(&col(|r| r.val_chamfer), false), [30, 160, 30]);
    write_png(path, &c.rgb, W, H)
}
