//! Closest points on segments and circular arcs against brute force over dense samples.

use std::f64::consts::{PI, TAU};

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sfcnet::geometry::curves::{BSpline, BSplineError, CircleArc, Curve, EllipseArc, Segment, V3};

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

fn clamped_knots(n: usize, p: usize) -> Vec<f64> {
    let inner = n - p; // number of spans
    let mut k = vec![0.0; p + 1];
    for i in 1..inner {
        k.push(i as f64 / inner as f64);
    }
    k.extend(vec![1.0; p + 1]);
    k
}

fn orthogonal_at_interior_minimum(c: &BSpline, q: &V3) {
    let p = c.closest(q);
    if c.is_closed() || (p.t > 1e-4 && p.t < 1.0 - 1e-4) {
        let h = 1e-6;
        let tangent = (c.point((p.t + h).min(1.0)) - c.point((p.t - h).max(0.0))).normalize();
        assert!((q - p.point).dot(&tangent).abs() < 1e-6, "not orthogonal: {}", (q - p.point).dot(&tangent));
    }
}

#[test]
fn clamped_bsplines_match_brute_force() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for (s, degree) in [2usize, 3, 3, 5].into_iter().enumerate() {
        let n = degree + 1 + rng.random_range(0..6);
        let poles: Vec<V3> = (0..n).map(|_| rand_v(&mut rng, 1.0)).collect();
        let weights: Vec<f64> = (0..n).map(|_| rng.random_range(0.5..2.0)).collect();
        let w = if s % 2 == 1 { Some(weights.as_slice()) } else { None };
        let c = BSpline::new(degree, &clamped_knots(n, degree), &poles, w, false).unwrap();
        // A clamped curve interpolates its end poles.
        assert!((c.point(0.0) - poles[0]).norm() < 1e-12 && (c.point(1.0) - poles[n - 1]).norm() < 1e-12);
        check(&c, 30 + s as u64);
        for _ in 0..20 {
            orthogonal_at_interior_minimum(&c, &rand_v(&mut rng, 1.5));
        }
    }
}

#[test]
fn bezier_and_rational_circle_by_hand() {
    // Quadratic Bézier: C(1/2) = (P0 + 2 P1 + P2) / 4.
    let p = [V3::new(0.0, 0.0, 0.0), V3::new(1.0, 2.0, 0.0), V3::new(2.0, 0.0, 1.0)];
    let b = BSpline::new(2, &[0.0, 0.0, 0.0, 1.0, 1.0, 1.0], &p, None, false).unwrap();
    assert!((b.point(0.5) - (p[0] + p[1] * 2.0 + p[2]) / 4.0).norm() < 1e-12);
    // Rational quadratic with weights (1, √2/2, 1) is an exact quarter circle of radius 1.
    let p = [V3::new(1.0, 0.0, 0.0), V3::new(1.0, 1.0, 0.0), V3::new(0.0, 1.0, 0.0)];
    let w = [1.0, std::f64::consts::FRAC_1_SQRT_2, 1.0];
    let c = BSpline::new(2, &[0.0, 0.0, 0.0, 1.0, 1.0, 1.0], &p, Some(&w), false).unwrap();
    for i in 0..=20 {
        assert!((c.point(i as f64 / 20.0).norm() - 1.0).abs() < 1e-12);
    }
    assert!((c.length() - PI / 2.0).abs() < 1e-8, "{}", c.length());
    // From (2, 2, 0.5) the nearest point is (√2/2, √2/2, 0), at √((2√2 − 1)² + 0.25).
    let q = V3::new(2.0, 2.0, 0.5);
    let expect = ((2.0 * 2f64.sqrt() - 1.0).powi(2) + 0.25).sqrt();
    assert!((c.closest(&q).distance - expect).abs() < 1e-9);
}

#[test]
fn periodic_bspline_is_closed_and_matches_brute_force() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let n = 7;
    let poles: Vec<V3> = (0..n)
        .map(|i| {
            let a = TAU * i as f64 / n as f64;
            V3::new(a.cos(), a.sin(), 0.0) * rng.random_range(0.6..1.2) + V3::new(0.0, 0.0, rng.random_range(-0.2..0.2))
        })
        .collect();
    let knots: Vec<f64> = (0..=n).map(|i| i as f64).collect();
    let c = BSpline::new(3, &knots, &poles, None, true).unwrap();
    assert!(c.is_closed());
    assert!((c.point(0.0) - c.point(1.0)).norm() < 1e-12);
    // C² at the seam: the curve just before and after the seam agrees to first order.
    let (a, b) = (c.point(1.0 - 1e-7), c.point(1e-7));
    assert!((a - b).norm() < 1e-5);
    check(&c, 40);
    for _ in 0..30 {
        orthogonal_at_interior_minimum(&c, &rand_v(&mut rng, 1.5));
    }
}

#[test]
fn degree_one_is_a_polyline() {
    let p = [V3::new(0.0, 0.0, 0.0), V3::new(1.0, 0.0, 0.0), V3::new(1.0, 1.0, 0.0), V3::new(1.0, 1.0, 1.0)];
    let c = BSpline::new(1, &[0.0, 0.0, 0.3, 0.5, 1.0, 1.0], &p, None, false).unwrap();
    assert!((c.length() - 3.0).abs() < 1e-9);
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    for _ in 0..100 {
        let q = rand_v(&mut rng, 2.0);
        let expect =
            (0..3).map(|i| Segment { a: p[i], b: p[i + 1] }.closest(&q).distance).fold(f64::INFINITY, f64::min);
        assert!((c.closest(&q).distance - expect).abs() < 1e-12);
    }
}

#[test]
fn invalid_bsplines_are_errors() {
    let p = [V3::zeros(), V3::x(), V3::y()];
    assert_eq!(BSpline::new(0, &[0.0, 1.0], &p, None, false).err(), Some(BSplineError::Degree));
    assert!(matches!(
        BSpline::new(2, &[0.0, 0.0, 1.0, 1.0], &p, None, false),
        Err(BSplineError::KnotCount { knots: 4, .. })
    ));
    assert_eq!(BSpline::new(2, &[0.0, 0.0, 0.0, 1.0, 0.5, 1.0], &p, None, false).err(), Some(BSplineError::Knots));
    assert_eq!(BSpline::new(2, &[0.0; 6], &p, None, false).err(), Some(BSplineError::Knots));
    assert_eq!(
        BSpline::new(2, &[0.0, 0.0, 0.0, 1.0, 1.0, 1.0], &p, Some(&[1.0, -1.0, 1.0]), false).err(),
        Some(BSplineError::Weights)
    );
    assert!(matches!(BSpline::new(3, &[0.0; 7], &p, None, false), Err(BSplineError::TooFewPoles { .. })));
    let bad = [V3::zeros(), V3::new(f64::NAN, 0.0, 0.0), V3::y()];
    assert_eq!(BSpline::new(2, &[0.0, 0.0, 0.0, 1.0, 1.0, 1.0], &bad, None, false).err(), Some(BSplineError::Pole(1)));
}
