//! A crease graph against the ground-truth curves of a shape.
//!
//! - **Curve instances**: a fitted curve matches a true curve when their symmetric Hausdorff
//!   distance is at most the curve tolerance (both sampled at a fifth of it and projected
//!   exactly onto the other); matches are one to one, greedily by distance. Precision =
//!   matched / fitted, recall = matched / true.
//! - **Fitted curves per true curve**: each fitted curve that lies on a true curve (directed
//!   Hausdorff distance to it within the tolerance) belongs to the nearest such; the count of
//!   those curves over the count of true curves that own at least one. 1 means no crease was
//!   broken into pieces.
//! - **Corners**: true corners are the end points that two or more true curves share (ends
//!   within [`SHARED_END`] of each other); fitted corners match them one to one within the
//!   corner tolerance.
//! - **Adjacencies**: a true adjacency is two true curves sharing a corner; it is recovered when
//!   the fitted corner matched to that corner joins a curve belonging to each.

use serde::Serialize;

use crate::geometry::curves::SharpCurve;
use crate::geometry::curves::{Curve, V3};

/// Curve tolerance of the tables, in the normalised frame.
pub const CURVE_TOLERANCE: f64 = 0.02;
/// Corner tolerance of the tables, in the normalised frame.
pub const CORNER_TOLERANCE: f64 = 0.03;
/// Two true curve ends this close (normalised frame) are one shared end point.
pub const SHARED_END: f64 = 1e-3;

/// Counts of one shape.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct GraphScore {
    /// True curves.
    pub curves_true: usize,
    /// Fitted curves.
    pub curves_fitted: usize,
    /// One-to-one matches.
    pub curves_matched: usize,
    /// Fitted curves lying on some true curve.
    pub pieces: usize,
    /// True curves with at least one such piece.
    pub pieces_owners: usize,
    /// True corners.
    pub corners_true: usize,
    /// Fitted corners.
    pub corners_fitted: usize,
    /// One-to-one corner matches.
    pub corners_matched: usize,
    /// True adjacencies.
    pub adjacencies_true: usize,
    /// Of those, recovered.
    pub adjacencies_found: usize,
}

impl GraphScore {
    /// Sums counts (for micro-averages over shapes).
    pub fn add(&mut self, o: &GraphScore) {
        self.curves_true += o.curves_true;
        self.curves_fitted += o.curves_fitted;
        self.curves_matched += o.curves_matched;
        self.pieces += o.pieces;
        self.pieces_owners += o.pieces_owners;
        self.corners_true += o.corners_true;
        self.corners_fitted += o.corners_fitted;
        self.corners_matched += o.corners_matched;
        self.adjacencies_true += o.adjacencies_true;
        self.adjacencies_found += o.adjacencies_found;
    }
}

fn ratio(a: usize, b: usize) -> Option<f64> {
    (b > 0).then(|| a as f64 / b as f64)
}

impl GraphScore {
    /// Matched / fitted curves.
    pub fn curve_precision(&self) -> Option<f64> {
        ratio(self.curves_matched, self.curves_fitted)
    }
    /// Matched / true curves.
    pub fn curve_recall(&self) -> Option<f64> {
        ratio(self.curves_matched, self.curves_true)
    }
    /// Fitted curves per true curve.
    pub fn pieces_per_curve(&self) -> Option<f64> {
        ratio(self.pieces, self.pieces_owners)
    }
    /// Matched / fitted corners.
    pub fn corner_precision(&self) -> Option<f64> {
        ratio(self.corners_matched, self.corners_fitted)
    }
    /// Matched / true corners.
    pub fn corner_recall(&self) -> Option<f64> {
        ratio(self.corners_matched, self.corners_true)
    }
    /// Recovered / true adjacencies.
    pub fn adjacency_recall(&self) -> Option<f64> {
        ratio(self.adjacencies_found, self.adjacencies_true)
    }
}

/// Directed Hausdorff distance from `a` to `b` (samples of `a` at `step`, exact projection
/// onto `b`), stopping early once it exceeds `stop`.
fn directed(a: &dyn Curve, b: &SharpCurve, step: f64, stop: f64) -> f64 {
    let mut worst: f64 = 0.0;
    for p in a.sample(step) {
        worst = worst.max(b.closest(&p).distance);
        if worst > stop {
            break;
        }
    }
    worst
}

/// The true corners of `curves`: positions and the curves meeting at each.
pub fn true_corners(curves: &[SharpCurve]) -> Vec<(V3, Vec<usize>)> {
    let mut ends: Vec<(V3, usize)> = Vec::new();
    for (i, c) in curves.iter().enumerate() {
        if !c.curve().is_closed() {
            ends.push((c.curve().point(0.0), i));
            ends.push((c.curve().point(1.0), i));
        }
    }
    let mut uf = super::chains::UnionFind::new(ends.len());
    for i in 0..ends.len() {
        for j in i + 1..ends.len() {
            if (ends[i].0 - ends[j].0).norm() <= SHARED_END {
                uf.union(i, j);
            }
        }
    }
    let mut groups: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    for i in 0..ends.len() {
        groups.entry(uf.find(i)).or_default().push(i);
    }
    groups
        .into_values()
        .filter_map(|g| {
            let mut cs: Vec<usize> = g.iter().map(|&i| ends[i].1).collect();
            cs.sort_unstable();
            cs.dedup();
            (cs.len() >= 2).then(|| (g.iter().map(|&i| ends[i].0).sum::<V3>() / g.len() as f64, cs))
        })
        .collect()
}

/// Scores fitted curves and corners (positions with the fitted curves meeting there; empty for
/// methods without corners) against `truth`, in one frame.
pub fn score_graph(
    fitted: &[SharpCurve],
    corners: &[(V3, Vec<usize>)],
    truth: &[SharpCurve],
    curve_tol: f64,
    corner_tol: f64,
) -> GraphScore {
    let step = curve_tol / 5.0;
    // Directed distances fitted → true (for pieces and matching) and true → fitted.
    let mut on_true: Vec<Vec<f64>> = vec![vec![f64::INFINITY; truth.len()]; fitted.len()];
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for (i, f) in fitted.iter().enumerate() {
        let first = f.curve().point(0.5);
        for (j, t) in truth.iter().enumerate() {
            if t.closest(&first).distance > curve_tol {
                continue;
            }
            let d = directed(f.curve(), t, step, curve_tol);
            on_true[i][j] = d;
            if d <= curve_tol {
                let back = directed(t.curve(), f, step, curve_tol);
                if back <= curve_tol {
                    pairs.push((d.max(back), i, j));
                }
            }
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let (mut used_f, mut used_t) = (vec![false; fitted.len()], vec![false; truth.len()]);
    let mut matched = 0;
    for (_, i, j) in pairs {
        if !used_f[i] && !used_t[j] {
            used_f[i] = true;
            used_t[j] = true;
            matched += 1;
        }
    }
    let owner: Vec<Option<usize>> = on_true
        .iter()
        .map(|row| {
            let (j, d) = row.iter().enumerate().fold((0, f64::INFINITY), |a, (j, &d)| if d < a.1 { (j, d) } else { a });
            (d <= curve_tol).then_some(j)
        })
        .collect();
    let mut owners: Vec<usize> = owner.iter().flatten().copied().collect();
    let pieces = owners.len();
    owners.sort_unstable();
    owners.dedup();
    // Corners.
    let tc = true_corners(truth);
    let mut cpairs: Vec<(f64, usize, usize)> = Vec::new();
    for (i, (p, _)) in corners.iter().enumerate() {
        for (j, (q, _)) in tc.iter().enumerate() {
            let d = (p - q).norm();
            if d <= corner_tol {
                cpairs.push((d, i, j));
            }
        }
    }
    cpairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let mut match_of_true: Vec<Option<usize>> = vec![None; tc.len()];
    let mut used_c = vec![false; corners.len()];
    for (_, i, j) in cpairs {
        if !used_c[i] && match_of_true[j].is_none() {
            used_c[i] = true;
            match_of_true[j] = Some(i);
        }
    }
    let (mut adj_true, mut adj_found) = (0, 0);
    for (j, (_, cs)) in tc.iter().enumerate() {
        for a in 0..cs.len() {
            for b in a + 1..cs.len() {
                adj_true += 1;
                let Some(k) = match_of_true[j] else { continue };
                let owns = |t: usize| corners[k].1.iter().any(|&f| owner.get(f).copied().flatten() == Some(t));
                if owns(cs[a]) && owns(cs[b]) {
                    adj_found += 1;
                }
            }
        }
    }
    GraphScore {
        curves_true: truth.len(),
        curves_fitted: fitted.len(),
        curves_matched: matched,
        pieces,
        pieces_owners: owners.len(),
        corners_true: tc.len(),
        corners_fitted: corners.len(),
        corners_matched: match_of_true.iter().flatten().count(),
        adjacencies_true: adj_true,
        adjacencies_found: adj_found,
    }
}

/// The fitted curves and corners of a graph, for [`score_graph`].
pub fn graph_parts(g: &super::CreaseGraph) -> (Vec<SharpCurve>, Vec<(V3, Vec<usize>)>) {
    let curves = g.curves.iter().map(|c| c.curve.clone()).collect();
    let corners =
        g.corners.iter().map(|c| (V3::new(c.position[0], c.position[1], c.position[2]), c.curves.clone())).collect();
    (curves, corners)
}

/// An extracted primitive as a curve (for scoring `extract` on the same terms).
pub fn primitive_curve(p: &crate::extract::Primitive) -> SharpCurve {
    use crate::extract::Primitive;
    use crate::geometry::curves::{CircleArc, Segment};
    let v = |a: &[f64; 3]| V3::new(a[0], a[1], a[2]);
    match p {
        Primitive::Segment { start, end } => SharpCurve::Segment(Segment { a: v(start), b: v(end) }),
        Primitive::Circle { center, normal, x_axis, radius, start_angle, end_angle, closed } => {
            let x = v(x_axis);
            let y = v(normal).cross(&x);
            let sweep = if *closed { std::f64::consts::TAU } else { (end_angle - start_angle).max(1e-9) };
            SharpCurve::Circle(CircleArc {
                center: v(center),
                radius: *radius,
                x_axis: x,
                y_axis: y,
                start: *start_angle,
                sweep,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::curves::Segment;

    fn seg(a: [f64; 3], b: [f64; 3]) -> SharpCurve {
        SharpCurve::Segment(Segment { a: V3::from(a), b: V3::from(b) })
    }

    #[test]
    fn counts_by_hand_on_an_l_of_two_edges() {
        // Truth: two edges meeting at the origin (one corner, one adjacency).
        let truth = [seg([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]), seg([0.0, 0.0, 0.0], [0.0, 1.0, 0.0])];
        // Fitted: the first edge whole, the second broken in two, and a stray segment.
        let fitted = [
            seg([0.005, 0.0, 0.0], [1.0, 0.005, 0.0]),
            seg([0.0, 0.0, 0.0], [0.0, 0.5, 0.0]),
            seg([0.0, 0.5, 0.0], [0.0, 1.0, 0.0]),
            seg([0.5, 0.5, 0.5], [0.6, 0.5, 0.5]),
        ];
        let corners = [(V3::new(0.01, 0.0, 0.0), vec![0, 1]), (V3::new(0.5, 0.5, 0.5), vec![3])];
        let s = score_graph(&fitted, &corners, &truth, 0.02, 0.03);
        assert_eq!((s.curves_true, s.curves_fitted, s.curves_matched), (2, 4, 1));
        // Three fitted curves lie on true curves, owned by two.
        assert_eq!((s.pieces, s.pieces_owners), (3, 2));
        assert_eq!((s.corners_true, s.corners_fitted, s.corners_matched), (1, 2, 1));
        assert_eq!((s.adjacencies_true, s.adjacencies_found), (1, 1));
    }
}
