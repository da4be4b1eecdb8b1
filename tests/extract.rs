//! RANSAC primitive extraction on synthetic points with known noise.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sfcnet::extract::{ExtractParams, Primitive, extract};

fn jitter(rng: &mut ChaCha8Rng, p: [f64; 3], n: f64) -> [f32; 3] {
    p.map(|c| (c + rng.random_range(-n..n)) as f32)
}

fn segment_points(rng: &mut ChaCha8Rng, a: [f64; 3], b: [f64; 3], spacing: f64, noise: f64) -> Vec<[f32; 3]> {
    let len = ((0..3).map(|k| (b[k] - a[k]).powi(2)).sum::<f64>()).sqrt();
    let m = (len / spacing) as usize;
    (0..=m)
        .map(|i| {
            let t = i as f64 / m as f64;
            jitter(rng, [0, 1, 2].map(|k| a[k] + t * (b[k] - a[k])), noise)
        })
        .collect()
}

fn arc_points(rng: &mut ChaCha8Rng, r: f64, a0: f64, a1: f64, z: f64, spacing: f64, noise: f64) -> Vec<[f32; 3]> {
    let m = ((a1 - a0) * r / spacing) as usize;
    (0..m)
        .map(|i| {
            let a = a0 + (a1 - a0) * i as f64 / m as f64;
            jitter(rng, [r * a.cos(), r * a.sin(), z], noise)
        })
        .collect()
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>()).sqrt()
}

#[test]
fn a_noisy_segment_is_recovered_within_the_noise() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let noise = 0.003;
    let pts = segment_points(&mut rng, [-0.5, 0.2, 0.1], [0.6, -0.3, 0.4], 0.005, noise);
    let ex = extract(&pts, 1.0, &ExtractParams::default());
    assert_eq!(ex.primitives.len(), 1, "{:?}", ex.primitives.iter().map(|p| &p.primitive).collect::<Vec<_>>());
    let Primitive::Segment { start, end } = ex.primitives[0].primitive else { panic!("not a segment") };
    let (s, e) = if start[0] < end[0] { (start, end) } else { (end, start) };
    // End points within noise·√3 plus one spacing; RMS below the noise's own RMS bound (n·√(2/3)).
    assert!(dist(s, [-0.5, 0.2, 0.1]) < noise * 3f64.sqrt() + 0.005, "{s:?}");
    assert!(dist(e, [0.6, -0.3, 0.4]) < noise * 3f64.sqrt() + 0.005, "{e:?}");
    assert!(ex.primitives[0].rms < noise * (2.0f64 / 3.0).sqrt() * 1.1, "{}", ex.primitives[0].rms);
    assert!(ex.assignment.iter().filter(|a| a.is_some()).count() as f64 > 0.95 * pts.len() as f64);
}

#[test]
fn full_circle_and_arc() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let noise = 0.002;
    let pts = arc_points(&mut rng, 0.5, 0.0, std::f64::consts::TAU, 0.3, 0.005, noise);
    let ex = extract(&pts, 1.0, &ExtractParams::default());
    assert_eq!(ex.primitives.len(), 1);
    let Primitive::Circle { center, normal, radius, closed, .. } = ex.primitives[0].primitive else {
        panic!("not a circle")
    };
    assert!(closed);
    assert!(dist(center, [0.0, 0.0, 0.3]) < 2.0 * noise, "{center:?}");
    assert!((radius - 0.5).abs() < 2.0 * noise, "{radius}");
    assert!(normal[2].abs() > (1.0f64).to_radians().cos(), "{normal:?}");
    // A 120° arc: open, its end points at the arc's ends.
    let pts = arc_points(&mut rng, 0.4, 0.2, 0.2 + 2.0 * std::f64::consts::PI / 3.0, 0.0, 0.004, noise);
    let ex = extract(&pts, 1.0, &ExtractParams::default());
    assert_eq!(ex.primitives.len(), 1);
    let Primitive::Circle { center, normal, x_axis, radius, start_angle, end_angle, closed } =
        ex.primitives[0].primitive
    else {
        panic!("not a circle")
    };
    assert!(!closed);
    assert!((end_angle - start_angle - 2.0 * std::f64::consts::PI / 3.0).abs() < 0.05, "{start_angle} {end_angle}");
    let y = [
        normal[1] * x_axis[2] - normal[2] * x_axis[1],
        normal[2] * x_axis[0] - normal[0] * x_axis[2],
        normal[0] * x_axis[1] - normal[1] * x_axis[0],
    ];
    let at = |a: f64| [0, 1, 2].map(|k| center[k] + radius * (a.cos() * x_axis[k] + a.sin() * y[k]));
    let ends = [at(start_angle), at(end_angle)];
    let truth = [
        [0.4 * 0.2f64.cos(), 0.4 * 0.2f64.sin(), 0.0],
        [0.4 * (0.2 + 2.0944f64).cos(), 0.4 * (0.2 + 2.0944f64).sin(), 0.0],
    ];
    for t in truth {
        assert!(ends.iter().any(|e| dist(*e, t) < 0.02), "{ends:?} vs {t:?}");
    }
}

#[test]
fn two_collinear_segments_with_a_gap_stay_two() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut pts = segment_points(&mut rng, [0.0, 0.0, 0.0], [0.4, 0.0, 0.0], 0.005, 0.002);
    pts.extend(segment_points(&mut rng, [0.6, 0.0, 0.0], [1.0, 0.0, 0.0], 0.005, 0.002));
    let ex = extract(&pts, 1.0, &ExtractParams::default());
    assert_eq!(ex.primitives.len(), 2);
    let mut xs: Vec<(f64, f64)> = ex
        .primitives
        .iter()
        .map(|p| match p.primitive {
            Primitive::Segment { start, end } => (start[0].min(end[0]), start[0].max(end[0])),
            _ => panic!("not a segment"),
        })
        .collect();
    xs.sort_by(|a, b| a.0.total_cmp(&b.0));
    assert!(
        (xs[0].0 - 0.0).abs() < 0.01
            && (xs[0].1 - 0.4).abs() < 0.01
            && (xs[1].0 - 0.6).abs() < 0.01
            && (xs[1].1 - 1.0).abs() < 0.01,
        "{xs:?}"
    );
}

#[test]
fn a_line_crossing_a_circle() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let mut pts = arc_points(&mut rng, 0.5, 0.0, std::f64::consts::TAU, 0.0, 0.005, 0.002);
    pts.extend(segment_points(&mut rng, [-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.005, 0.002));
    let ex = extract(&pts, 1.0, &ExtractParams::default());
    let lines = ex.primitives.iter().filter(|p| matches!(p.primitive, Primitive::Segment { .. })).count();
    let circles: Vec<_> = ex
        .primitives
        .iter()
        .filter_map(|p| match p.primitive {
            Primitive::Circle { radius, closed, .. } => Some((radius, closed)),
            _ => None,
        })
        .collect();
    assert_eq!(lines, 1, "{:?}", ex.primitives.iter().map(|p| &p.primitive).collect::<Vec<_>>());
    assert_eq!(circles.len(), 1);
    assert!((circles[0].0 - 0.5).abs() < 0.005 && circles[0].1);
}

#[test]
fn pure_noise_gives_no_primitive_and_runs_are_deterministic() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let pts: Vec<[f32; 3]> = (0..2000).map(|_| jitter(&mut rng, [0.0; 3], 1.0)).collect();
    let ex = extract(&pts, 1.0, &ExtractParams::default());
    assert!(ex.primitives.is_empty(), "{} primitives from noise", ex.primitives.len());
    let line = segment_points(&mut rng, [0.0; 3], [1.0, 1.0, 0.0], 0.005, 0.002);
    let p = ExtractParams { seed: 7, ..Default::default() };
    assert_eq!(extract(&line, 1.0, &p), extract(&line, 1.0, &p));
    assert!(extract(&[], 1.0, &p).primitives.is_empty());
}
