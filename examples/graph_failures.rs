//! Why the crease graph's curves miss the true curves: each true curve of the first models of an
//! ABC-format folder, prepared as `sfcnet eval` prepares it (10 000 points, noise 0.01), is put
//! in one class by the fitted curves around it at the table's tolerance (0.02):
//! matched (symmetric Hausdorff within it), few points (under 3 sharp points within 0.01),
//! broken (two or more fitted pieces on it), fitted longer (a fitted curve covers it and runs
//! past it), fitted shorter (one piece on it that stops short), or nothing on it (the fitted
//! curves near it neither lie on it nor cover it: a cut at the wrong place, a wrong type).
//! Two more tables: the share matched by true-curve length (and of closed curves), and the
//! ends of missed lines whose nearest fitted curve is within 0.1: each end more than the
//! tolerance off, short of the true end or past it, open or at a corner, and for ends past the
//! true end at a corner, what meets the true end there (a line continued tangentially, a
//! neighbour under 0.1 long, or only longer ones).
//!
//! ```sh
//! cargo run --release --example graph_failures -- data/test 0 20            # true labels and displacement
//! cargo run --release --example graph_failures -- data/test 0 20 learned    # the embedded model
//! cargo run --release --example graph_failures -- data/test 4 1 learned -v  # every missed curve
//! ```
use std::collections::BTreeMap;

use sfcnet::eval::{EvalParams, prepare};
use sfcnet::extract::graph::score::{CURVE_TOLERANCE, graph_parts};
use sfcnet::extract::graph::{CreaseGraph, GraphParams, crease_graph, point_spacing};
use sfcnet::geometry::curves::{Curve, SharpCurve, V3};
use sfcnet::groundtruth::abc::{find_models, load};

/// Directed Hausdorff distance from `a` to `b`, `a` sampled every `step`.
fn directed(a: &dyn Curve, b: &SharpCurve, step: f64) -> f64 {
    a.sample(step).iter().map(|p| b.closest(p).distance).fold(0.0, f64::max)
}

fn ends(c: &SharpCurve) -> String {
    let (a, b) = (c.curve().point(0.0), c.curve().point(1.0));
    format!("[{:.3},{:.3},{:.3}]-[{:.3},{:.3},{:.3}]", a.x, a.y, a.z, b.x, b.y, b.z)
}

/// A true curve's length bucket.
fn length_bucket(l: f64) -> &'static str {
    match l {
        l if l < 0.1 => "under 0.1",
        l if l < 0.2 => "0.1-0.2",
        l if l < 0.4 => "0.2-0.4",
        l if l < 1.0 => "0.4-1",
        _ => "1 and over",
    }
}

/// The ends of a missed true line `t` against its nearest fitted curve `g.curves[f]`: for
/// each end off by more than `tol`, its state (open or at a corner), its signed offset along
/// the line (positive past the true end) in steps of 0.02, and for an end past the true end at
/// a corner, what meets the true end there.
fn line_ends(
    t: &SharpCurve,
    truth: &[SharpCurve],
    g: &CreaseGraph,
    f: usize,
    tol: f64,
) -> Vec<((&'static str, i64), Option<&'static str>)> {
    let c = &g.curves[f].curve;
    let (te, fe) = ([t.curve().point(0.0), t.curve().point(1.0)], [c.curve().point(0.0), c.curve().point(1.0)]);
    let swapped = (te[0] - fe[0]).norm() + (te[1] - fe[1]).norm() > (te[0] - fe[1]).norm() + (te[1] - fe[0]).norm();
    let mut out = Vec::new();
    for k in 0..2 {
        let fk = if swapped { 1 - k } else { k };
        if (te[k] - fe[fk]).norm() <= tol {
            continue;
        }
        let inward = (te[1 - k] - te[k]).normalize();
        let past = -(fe[fk] - te[k]).dot(&inward);
        let state = if g.curves[f].ends[fk].is_some() { "corner" } else { "open" };
        let step = ((past / 0.02).round() as i64).clamp(-5, 5) * 2;
        let why = (state == "corner" && past > tol).then(|| {
            let (mut shortest, mut tangent) = (f64::INFINITY, false);
            for o in truth.iter().filter(|o| !std::ptr::eq(*o, t)) {
                for (s, inner) in [(0.0, 0.01), (1.0, 0.99)] {
                    if (o.curve().point(s) - te[k]).norm() < 1e-4 {
                        shortest = shortest.min(o.curve().length());
                        tangent |= (o.curve().point(inner) - o.curve().point(s)).normalize().dot(&-inward) > 0.98;
                    }
                }
            }
            match () {
                _ if tangent => "a curve continuing it tangentially",
                _ if shortest < 0.1 => "a neighbour under 0.1 long",
                _ if shortest.is_finite() => "only neighbours 0.1 or longer",
                _ => "no other curve",
            }
        });
        out.push(((state, step), why));
    }
    out
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [dir, first, count, ..] = args.as_slice() else {
        return Err("usage: graph_failures DIR FIRST COUNT [learned] [-v]".into());
    };
    let (first, count): (usize, usize) = (first.parse()?, count.parse()?);
    let verbose = args.iter().any(|a| a == "-v");
    let detector = if args.iter().any(|a| a == "learned") {
        Some(sfcnet::detect::DetectorConfig::default().build()?)
    } else {
        None
    };
    let models = find_models(dir.as_ref())?;
    let params = EvalParams::default();
    let tol = CURVE_TOLERANCE;
    let mut classes = BTreeMap::<&str, (usize, f64)>::new();
    let mut by_length = BTreeMap::<&str, (usize, usize)>::new();
    let mut ends_off = BTreeMap::<(&str, i64), usize>::new();
    let mut past_why = BTreeMap::<&str, usize>::new();
    for (i, (obj, yml)) in models.iter().enumerate().skip(first).take(count) {
        let p = prepare(obj, &load(obj, yml)?, i, &params)?;
        let pts: Vec<[f32; 3]> = match &detector {
            Some(d) => {
                let f = sfcnet::detect::detect_cloud(&p.points, d.as_ref())?;
                f.consolidated.iter().zip(&f.detection.sharp).filter(|(_, s)| **s).map(|(q, _)| *q).collect()
            }
            None => p.true_consolidated_sharp(),
        };
        let g = crease_graph(&pts, point_spacing(&p.points), &GraphParams::default());
        let (fitted, _) = graph_parts(&g);
        let truth = p.index.curves();
        println!(
            "model {i} ({}): {} sharp points, {} true curves, {} fitted",
            obj.display(),
            pts.len(),
            truth.len(),
            fitted.len()
        );
        for (j, t) in truth.iter().enumerate() {
            let near = pts
                .iter()
                .filter(|q| t.closest(&V3::new(q[0] as f64, q[1] as f64, q[2] as f64)).distance < 0.01)
                .count();
            let (mut on, mut covers, mut best) = (0, 0, (f64::INFINITY, None));
            let mut nearest = 0;
            for (k, f) in fitted.iter().enumerate() {
                if t.closest(&f.curve().point(0.5)).distance > 0.1 && f.closest(&t.curve().point(0.5)).distance > 0.1 {
                    continue;
                }
                let (ft, tf) = (directed(f.curve(), t, tol / 5.0), directed(t.curve(), f, tol / 5.0));
                on += usize::from(ft <= tol);
                covers += usize::from(tf <= tol);
                if ft.max(tf) < best.0 {
                    best = (ft.max(tf), Some(f));
                    nearest = k;
                }
            }
            let class = if best.0 <= tol {
                "matched"
            } else if near < 3 {
                "few points"
            } else if on >= 2 {
                "broken"
            } else if covers > 0 {
                "fitted longer"
            } else if on == 1 {
                "fitted shorter"
            } else {
                "nothing on it"
            };
            let e = classes.entry(class).or_default();
            e.0 += 1;
            e.1 += t.curve().length();
            for key in [length_bucket(t.curve().length()), if t.curve().is_closed() { "closed" } else { "" }] {
                if !key.is_empty() {
                    let e = by_length.entry(key).or_default();
                    e.0 += 1;
                    e.1 += usize::from(class == "matched");
                }
            }
            if class != "matched" && best.0 <= 0.1 && matches!(t, SharpCurve::Segment(_)) {
                for (state, why) in line_ends(t, truth, &g, nearest, tol) {
                    *ends_off.entry(state).or_default() += 1;
                    if let Some(w) = why {
                        *past_why.entry(w).or_default() += 1;
                    }
                }
            }
            if verbose && class != "matched" {
                let nearest = best.1.map_or("-".into(), |f| format!("{} {} at {:.3}", f.kind(), ends(f), best.0));
                println!(
                    "  true {j}: {} {} ({near} points near): {class}; nearest fitted: {nearest}",
                    t.kind(),
                    ends(t)
                );
            }
        }
    }
    println!("| class | true curves | their length |");
    println!("|---|---:|---:|");
    for (k, (n, len)) in classes {
        println!("| {k} | {n} | {len:.1} |");
    }
    println!("\n| true curves | count | matched |");
    println!("|---|---:|---:|");
    for (k, (n, m)) in by_length {
        println!("| {k} | {n} | {m} |");
    }
    println!("\n| missed lines' ends off by over {tol} (nearest fitted within 0.1) | count |");
    println!("|---|---:|");
    for ((state, step), n) in ends_off {
        println!("| {state}, {step:+} hundredths | {n} |");
    }
    println!("\n| ends past the true end at a corner: what meets the true end | count |");
    println!("|---|---:|");
    for (k, n) in past_why {
        println!("| {k} | {n} |");
    }
    Ok(())
}
