//! Closest points on segments and circular arcs against brute force over dense samples.

use std::f64::consts::{PI, TAU};

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sfcnet::curves::{CircleArc, Curve, EllipseArc, Segment, V3};

fn rand_v(rng: &mut ChaCha8Rng, s: f64) -> V3 {
    V3::new(rng.random_range(-s..s), rng.random_range(-s..s), rng.random_range(-s..s))
}

/// Brute-force distance from q to a curve sampled at 200 000 parameters.
fn brute(c: &dyn Curve, q: &V3) -> f64 {
    (0..=200_000).map(|i| (c.point(i as f64 / 200_000.0) - q).norm()).fold(f64::INFINITY, f64::min)
}

fn check(c: &dyn Curve, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let step = c.length() / 200_000.0;
    for _ in 0..60 {
        let q = rand_v(&mut rng, 2.0);
        let p = c.closest(&q);
        let b = brute(c, &q);
        // The exact answer is never worse than the samples, and at most half a step better.
        assert!(p.distance <= b + 1e-12, "exact {} > brute {b}", p.distance);
        assert!(b - p.distance <= step, "brute {b} exact {}", p.distance);
        assert!((p.point - c.point(p.t)).norm() < 1e-12);
        assert!((p.distance - (q - p.point).norm()).abs() < 1e-12);
    }
}

#[test]
fn segment_projection_matches_brute_force() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for s in 0..5 {
        let seg = Segment { a: rand_v(&mut rng, 1.0), b: rand_v(&mut rng, 1.0) };
        check(&seg, s);
        // Orthogonality at interior minima.
        let q = rand_v(&mut rng, 2.0);
        let p = seg.closest(&q);
        if p.t > 1e-9 && p.t < 1.0 - 1e-9 {
            assert!((q - p.point).dot(&(seg.b - seg.a)).abs() < 1e-9);
        }
    }
    // A degenerate segment is a point.
    let dot = Segment { a: V3::new(1.0, 2.0, 3.0), b: V3::new(1.0, 2.0, 3.0) };
    assert_eq!(dot.closest(&V3::new(1.0, 2.0, 4.0)).distance, 1.0);
}

fn frame(rng: &mut ChaCha8Rng) -> (V3, V3) {
    let x = rand_v(rng, 1.0).normalize();
    let y = x.cross(&rand_v(rng, 1.0)).normalize();
    (x, y)
}

#[test]
fn circle_and_arc_projection_match_brute_force() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for s in 0..6 {
        let (x, y) = frame(&mut rng);
        let c = rand_v(&mut rng, 0.5);
        let r = rng.random_range(0.2..1.2);
        let sweep = if s % 2 == 0 { TAU } else { rng.random_range(0.3..6.0) };
        let arc = CircleArc { center: c, radius: r, x_axis: x, y_axis: y, start: rng.random_range(-PI..PI), sweep };
        check(&arc, 10 + s);
        // Orthogonality: the offset to the closest interior point is normal to the tangent.
        let q = rand_v(&mut rng, 2.0);
        let p = arc.closest(&q);
        if arc.is_closed() || (p.t > 1e-9 && p.t < 1.0 - 1e-9) {
            let a = arc.start + p.t * arc.sweep.min(TAU);
            let tangent = -x * a.sin() + y * a.cos();
            assert!((q - p.point).dot(&tangent).abs() < 1e-9);
        }
    }
}

#[test]
fn circle_by_hand() {
    let c = CircleArc::full(V3::zeros(), 2.0, V3::x(), V3::y());
    // A point above the centre is sqrt(r² + h²) from every circle point.
    assert!((c.closest(&V3::new(0.0, 0.0, 1.5)).distance - 2.5).abs() < 1e-12);
    assert!((c.closest(&V3::new(3.0, 0.0, 0.0)).distance - 1.0).abs() < 1e-12);
    assert!((c.length() - 4.0 * PI).abs() < 1e-12);
    // Quarter arc from angle 0 to π/2: (−3, 0, 0) is 5 from the start (2, 0, 0) and √13 from
    // the end (0, 2, 0), so the end wins.
    let q = CircleArc { sweep: PI / 2.0, ..c };
    let p = q.closest(&V3::new(-3.0, 0.0, 0.0));
    assert_eq!(p.t, 1.0);
    assert!((p.distance - 13f64.sqrt()).abs() < 1e-12);
}

#[test]
fn sampling_is_uniform_by_arc_length() {
    let seg = Segment { a: V3::zeros(), b: V3::new(1.0, 0.0, 0.0) };
    let s = seg.sample(0.3);
    assert_eq!(s.len(), 5, "ceil(1/0.3) = 4 intervals, both ends included");
    let c = CircleArc::full(V3::zeros(), 1.0, V3::x(), V3::y());
    let s = c.sample(0.01);
    let n = (TAU / 0.01).ceil() as usize;
    assert_eq!(s.len(), n, "closed: the end repeats the start and is left out");
    let gaps: Vec<f64> = (0..n).map(|i| (s[(i + 1) % n] - s[i]).norm()).collect();
    let (lo, hi) = gaps.iter().fold((f64::MAX, 0.0f64), |(l, h), &g| (l.min(g), h.max(g)));
    assert!(hi - lo < 1e-9 && hi <= 0.01);
}

#[test]
fn ellipse_and_elliptic_arc_projection_match_brute_force() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for s in 0..6 {
        let (x, y) = frame(&mut rng);
        let a = rng.random_range(0.3..1.2);
        let b = a * rng.random_range(0.1..1.0);
        let sweep = if s % 2 == 0 { TAU } else { rng.random_range(0.3..6.0) };
        let e = EllipseArc {
            center: rand_v(&mut rng, 0.5),
            a,
            b,
            x_axis: x,
            y_axis: y,
            start: rng.random_range(-PI..PI),
            sweep,
        };
        check(&e, 20 + s);
        // Orthogonality at interior minima, to the Newton tolerance.
        for _ in 0..20 {
            let q = rand_v(&mut rng, 2.0);
            let p = e.closest(&q);
            if e.is_closed() || (p.t > 1e-6 && p.t < 1.0 - 1e-6) {
                let th = e.start + p.t * e.sweep.min(TAU);
                let tangent = -x * (a * th.sin()) + y * (b * th.cos());
                assert!((q - p.point).dot(&tangent.normalize()).abs() < 1e-7);
            }
        }
    }
}

#[test]
fn ellipse_by_hand() {
    let e =
        EllipseArc { center: V3::zeros(), a: 2.0, b: 1.0, x_axis: V3::x(), y_axis: V3::y(), start: 0.0, sweep: TAU };
    // Points on the axes project to the vertices.
    assert!((e.closest(&V3::new(3.0, 0.0, 0.0)).distance - 1.0).abs() < 1e-9);
    assert!((e.closest(&V3::new(0.0, -1.5, 0.0)).distance - 0.5).abs() < 1e-9);
    // Perimeter of the 2:1 ellipse, Ramanujan's second approximation (error < 1e-9 here).
    let h: f64 = (2.0f64 - 1.0).powi(2) / (2.0f64 + 1.0).powi(2);
    let ramanujan = PI * 3.0 * (1.0 + 3.0 * h / (10.0 + (4.0 - 3.0 * h).sqrt()));
    assert!((e.length() - ramanujan).abs() < 1e-6, "{} vs {ramanujan}", e.length());
    // a = b is a circle.
    let c = CircleArc::full(V3::zeros(), 1.0, V3::x(), V3::y());
    let ec = EllipseArc { a: 1.0, b: 1.0, ..e };
    let q = V3::new(0.3, -2.0, 0.7);
    assert!((ec.closest(&q).distance - c.closest(&q).distance).abs() < 1e-9);
    // Uniform arc-length sampling: equal chords on a closed ellipse.
    let s = e.sample(0.01);
    let n = s.len();
    let gaps: Vec<f64> = (0..n).map(|i| (s[(i + 1) % n] - s[i]).norm()).collect();
    let (lo, hi) = gaps.iter().fold((f64::MAX, 0.0f64), |(l, h), &g| (l.min(g), h.max(g)));
    assert!(hi <= 0.01 + 1e-9 && hi - lo < 1e-4, "chords {lo}..{hi}");
}
