//! The training curves as a PNG: left panel the mean losses per epoch (each divided by its
//! first value, so the three share one axis), right panel the validation F1 (best threshold, and
//! at 0.5) and the PtF / Chamfer distances (each divided by its largest value, which the legend
//! gives). Both panels have an epoch axis with ticks, a value axis 0–1, a title and a legend;
//! the text is drawn with `embedded-graphics`' built-in bitmap font, so no font file is needed.
//! The CSV next to the plot has the exact numbers.

use std::convert::Infallible;
use std::path::Path;

use embedded_graphics::mono_font::MonoTextStyle;
use embedded_graphics::mono_font::ascii::FONT_6X10;
use embedded_graphics::pixelcolor::Rgb888;
use embedded_graphics::prelude::{DrawTarget, Drawable, OriginDimensions, Pixel, Point, RgbColor, Size};
use embedded_graphics::text::{Alignment, Text};

use super::train::EpochRow;
use crate::output::render::{RenderError, write_png};

/// Image size.
const W: i64 = 800;
const H: i64 = 400;
/// Plot area of a panel, relative to the panel's left edge and to the image top.
const LEFT: i64 = 46;
const RIGHT: i64 = 16;
const TOP: i64 = 34;
const BOTTOM: i64 = 300;

const BLACK: [u8; 3] = [0, 0, 0];
const GREY: [u8; 3] = [215, 215, 215];

struct Canvas {
    rgb: Vec<u8>,
}

impl OriginDimensions for Canvas {
    fn size(&self) -> Size {
        Size::new(W as u32, H as u32)
    }
}

impl DrawTarget for Canvas {
    type Color = Rgb888;
    type Error = Infallible;

    fn draw_iter<I: IntoIterator<Item = Pixel<Rgb888>>>(&mut self, pixels: I) -> Result<(), Infallible> {
        for Pixel(p, c) in pixels {
            self.put(p.x as i64, p.y as i64, [c.r(), c.g(), c.b()]);
        }
        Ok(())
    }
}

/// One panel's frame: where its plot area lies and how many epochs its axis spans.
#[derive(Clone, Copy)]
struct Panel {
    x0: f64,
    width: f64,
    epochs: usize,
}

impl Panel {
    fn new(p: usize, epochs: usize) -> Panel {
        let x0 = (p as i64 * W / 2 + LEFT) as f64;
        Panel { x0, width: (W / 2 - LEFT - RIGHT) as f64, epochs }
    }

    /// Pixel of epoch index `i` (0-based) and value `y` in [0, 1].
    fn at(&self, i: usize, y: f64) -> (f64, f64) {
        let n = self.epochs.max(2) - 1;
        let x = if self.epochs == 1 { self.x0 + self.width / 2.0 } else { self.x0 + self.width * i as f64 / n as f64 };
        (x, BOTTOM as f64 - (BOTTOM - TOP) as f64 * y.clamp(0.0, 1.0))
    }
}

impl Canvas {
    fn put(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if (0..W).contains(&x) && (0..H).contains(&y) {
            let i = (y as usize * W as usize + x as usize) * 3;
            self.rgb[i..i + 3].copy_from_slice(&c);
        }
    }

    fn line(&mut self, a: (f64, f64), b: (f64, f64), c: [u8; 3], thick: bool) {
        let steps = ((b.0 - a.0).abs().max((b.1 - a.1).abs()).ceil() as usize).max(1);
        for s in 0..=steps {
            let t = s as f64 / steps as f64;
            let x = (a.0 + t * (b.0 - a.0)).round() as i64;
            let y = (a.1 + t * (b.1 - a.1)).round() as i64;
            self.put(x, y, c);
            if thick {
                self.put(x, y + 1, c);
            }
        }
    }

    fn text(&mut self, s: &str, x: i64, y: i64, align: Alignment, c: [u8; 3]) {
        let style = MonoTextStyle::new(&FONT_6X10, Rgb888::new(c[0], c[1], c[2]));
        // Drawing into the in-memory canvas cannot fail (`Infallible`).
        let _ = Text::with_alignment(s, Point::new(x as i32, y as i32), style, align).draw(self);
    }

    /// Axes, grid, ticks, the epoch label and the title of a panel.
    fn frame(&mut self, p: &Panel, title: &str) {
        let (l, r) = (p.x0, p.x0 + p.width);
        for (v, label) in [(0.0, "0"), (0.25, ""), (0.5, "0.5"), (0.75, ""), (1.0, "1")] {
            let (_, y) = p.at(0, v);
            self.line((l, y), (r, y), GREY, false);
            self.line((l - 4.0, y), (l, y), BLACK, false);
            if !label.is_empty() {
                self.text(label, l as i64 - 7, y as i64 + 3, Alignment::Right, BLACK);
            }
        }
        self.line((l, TOP as f64), (l, BOTTOM as f64), BLACK, false);
        self.line((l, BOTTOM as f64), (r, BOTTOM as f64), BLACK, false);
        // At most about ten epoch ticks, on round steps.
        let step = [1, 2, 5, 10, 20, 50, 100].into_iter().find(|s| p.epochs / s <= 10).unwrap_or(200);
        for e in (1..=p.epochs).filter(|e| *e == 1 || e % step == 0) {
            let (x, _) = p.at(e - 1, 0.0);
            self.line((x, BOTTOM as f64), (x, BOTTOM as f64 + 4.0), BLACK, false);
            self.text(&e.to_string(), x as i64, BOTTOM + 15, Alignment::Center, BLACK);
        }
        self.text("epoch", (l + p.width / 2.0) as i64, BOTTOM + 29, Alignment::Center, BLACK);
        self.text(title, (l + p.width / 2.0) as i64, TOP - 14, Alignment::Center, BLACK);
    }

    /// A series in a panel, values in [0, 1] bottom to top; a single epoch is a dot.
    fn series(&mut self, p: &Panel, ys: &[f64], c: [u8; 3]) {
        if ys.len() == 1 {
            let (x, y) = p.at(0, ys[0]);
            for dx in -2..=2 {
                for dy in -2..=2 {
                    self.put(x as i64 + dx, y as i64 + dy, c);
                }
            }
        }
        for i in 1..ys.len() {
            self.line(p.at(i - 1, ys[i - 1]), p.at(i, ys[i]), c, true);
        }
    }

    /// Legend entries under a panel, two per row: a colour swatch and a label.
    fn legend(&mut self, p: &Panel, entries: &[(String, [u8; 3])]) {
        for (n, (label, c)) in entries.iter().enumerate() {
            let x = p.x0 as i64 + (n as i64 % 2) * (p.width as i64 / 2);
            let y = BOTTOM + 50 + (n as i64 / 2) * 16;
            for dy in -1..=1 {
                self.line((x as f64, (y - 3 + dy) as f64), ((x + 16) as f64, (y - 3 + dy) as f64), *c, false);
            }
            self.text(label, x + 22, y + 1, Alignment::Left, BLACK);
        }
    }
}

/// Divides `v` by its first value (`by_first`) or by its largest; returns the scaled values
/// and the divisor. Non-finite values plot at 0.
fn scaled(v: &[f64], by_first: bool) -> (Vec<f64>, f64) {
    let d = if by_first { v.first().copied().unwrap_or(1.0) } else { v.iter().copied().fold(0.0, f64::max) };
    let d = if d.is_finite() && d > 0.0 { d } else { 1.0 };
    (v.iter().map(|x| if x.is_finite() { x / d } else { 0.0 }).collect(), d)
}

/// Writes the plot of `log` to `path`.
///
/// # Errors
/// The file cannot be written.
pub fn training_plot(path: &Path, log: &[EpochRow]) -> Result<(), RenderError> {
    write_png(path, &draw(log).rgb, W as usize, H as usize)
}

fn draw(log: &[EpochRow]) -> Canvas {
    let mut c = Canvas { rgb: vec![255; (W * H * 3) as usize] };
    let (left, right) = (Panel::new(0, log.len()), Panel::new(1, log.len()));
    c.frame(&left, "training loss / epoch-1 value");
    c.frame(&right, "validation (distances / their max)");
    let col = |f: fn(&EpochRow) -> f64| log.iter().map(f).collect::<Vec<f64>>();
    let (red, pink, blue, green) = ([200, 30, 30], [240, 150, 150], [30, 30, 200], [30, 160, 30]);
    c.series(&left, &scaled(&col(|r| r.loss), true).0, BLACK);
    c.series(&left, &scaled(&col(|r| r.bce), true).0, red);
    c.series(&left, &scaled(&col(|r| r.mse), true).0, blue);
    c.legend(&left, &[("total".into(), BLACK), ("BCE".into(), red), ("masked MSE".into(), blue)]);
    let (ptf, ptf_max) = scaled(&col(|r| r.val_ptf), false);
    let (chamfer, chamfer_max) = scaled(&col(|r| r.val_chamfer), false);
    // The best-threshold F1 on top: it often equals the F1 at 0.5.
    c.series(&right, &col(|r| r.val_f1), pink);
    c.series(&right, &col(|r| r.val_f1_best), red);
    c.series(&right, &ptf, blue);
    c.series(&right, &chamfer, green);
    c.legend(
        &right,
        &[
            ("F1, best threshold".into(), red),
            ("F1 at 0.5".into(), pink),
            (format!("PtF (max {ptf_max:.4})"), blue),
            (format!("Chamfer (max {chamfer_max:.4})"), green),
        ],
    );
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(epoch: usize, f1: f64) -> EpochRow {
        EpochRow {
            epoch,
            loss: 1.0 / epoch as f64,
            bce: 0.8 / epoch as f64,
            mse: 0.5 / epoch as f64,
            lr: 1e-3,
            val_f1: f1 - 0.02,
            val_f1_best: f1,
            threshold: 0.5,
            val_ptf: 0.02 / epoch as f64,
            val_chamfer: 0.04 / (epoch as f64).sqrt(),
            seconds: 1.0,
        }
    }

    fn count(c: &Canvas, x: std::ops::Range<i64>, y: std::ops::Range<i64>, colour: [u8; 3]) -> usize {
        y.flat_map(|y| x.clone().map(move |x| (x, y)))
            .filter(|&(x, y)| {
                let i = ((y * W + x) * 3) as usize;
                c.rgb[i..i + 3] == colour
            })
            .count()
    }

    #[test]
    fn panels_have_labels_ticks_legend_and_curves() {
        let log: Vec<EpochRow> = (1..=5).map(|e| row(e, 0.7 + 0.02 * e as f64)).collect();
        let c = draw(&log);
        // Text (black) under each panel's axis: tick numbers and "epoch".
        for p in [Panel::new(0, 5), Panel::new(1, 5)] {
            let x = p.x0 as i64..(p.x0 + p.width) as i64;
            assert!(count(&c, x.clone(), BOTTOM + 6..BOTTOM + 32, BLACK) > 60, "no axis text");
            assert!(count(&c, x, 0..TOP - 4, BLACK) > 60, "no title");
            // Value-axis labels left of the axis.
            assert!(count(&c, p.x0 as i64 - 40..p.x0 as i64 - 5, TOP - 6..BOTTOM + 6, BLACK) > 20);
        }
        // Legend swatches in the series' colours, and the curves themselves in the plot area.
        let right = Panel::new(1, 5);
        let legend = BOTTOM + 40..H;
        let plot = TOP..BOTTOM + 1;
        for colour in [[200, 30, 30], [240, 150, 150], [30, 30, 200], [30, 160, 30]] {
            let x = right.x0 as i64..(right.x0 + right.width) as i64 + 1;
            assert!(count(&c, x.clone(), legend.clone(), colour) >= 40, "{colour:?} swatch");
            assert!(count(&c, x, plot.clone(), colour) >= 40, "{colour:?} curve");
        }
    }

    #[test]
    fn one_epoch_and_empty_logs_draw() {
        let c = draw(&[row(1, 0.7)]);
        let p = Panel::new(1, 1);
        let (x, y) = p.at(0, 0.7);
        assert_eq!(count(&c, x as i64 - 2..x as i64 + 3, y as i64 - 2..y as i64 + 3, [200, 30, 30]), 25);
        let _ = draw(&[]);
    }
}
