//! kNN, radius queries and farthest-point sampling checked against brute force, seeded.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sfcnet::geometry::neighbors::{NeighborError, NeighborIndex, farthest_point_sampling};

fn random_points(n: usize, seed: u64) -> Vec<[f32; 3]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n).map(|_| [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)]).collect()
}

fn d2(a: [f32; 3], b: [f32; 3]) -> f32 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)
}

/// Brute-force k smallest squared distances from q, sorted.
fn brute(points: &[[f32; 3]], q: [f32; 3], k: usize) -> Vec<f32> {
    let mut d: Vec<f32> = points.iter().map(|&p| d2(p, q)).collect();
    d.sort_by(f32::total_cmp);
    d.truncate(k);
    d
}

#[test]
fn knn_matches_brute_force_for_several_seeds_and_k() {
    for seed in 0..4 {
        let pts = random_points(2000, seed);
        let idx = NeighborIndex::new(&pts).unwrap();
        for k in [1, 2, 8, 16, 33] {
            let nb = idx.knn_all(k).unwrap();
            assert_eq!(nb.k, k);
            for i in (0..pts.len()).step_by(37) {
                let expect = brute(&pts, pts[i], k);
                // Distances agree exactly (ties may swap indices, never distances).
                assert_eq!(nb.dist2_of(i), expect.as_slice(), "seed {seed} k {k} point {i}");
                assert_eq!(nb.of(i)[0] as usize, i, "a point is its own nearest neighbour");
                for (&j, &dj) in nb.of(i).iter().zip(nb.dist2_of(i)) {
                    assert_eq!(d2(pts[j as usize], pts[i]), dj);
                }
            }
        }
        // Arbitrary queries, not in the cloud.
        let qs = random_points(50, seed + 100);
        let nb = idx.knn(&qs, 5).unwrap();
        for (i, &q) in qs.iter().enumerate() {
            assert_eq!(nb.dist2_of(i), brute(&pts, q, 5).as_slice());
        }
    }
}

#[test]
fn knn_within_a_ball_is_the_nearest_k_cut_to_the_ball() {
    // Brute force: the k smallest squared distances, then only those inside the ball; k both
    // above and below the ball's population (a ball of 0.3 holds about 21 of these points, one
    // of 0.5 about 98, one of 0.6 about 170), and a k larger than the cloud.
    let mut cut = false;
    for seed in 0..3 {
        let pts = random_points(1500, seed + 20);
        let idx = NeighborIndex::new(&pts).unwrap();
        for (k, r) in [(8, 0.1f32), (8, 0.3), (16, 0.5), (64, 0.3), (64, 0.6), (5000, 0.2)] {
            for &q in random_points(40, seed + 200).iter().chain(pts.iter().step_by(97)) {
                let mut expect = brute(&pts, q, k);
                expect.retain(|&d| d <= r * r);
                let got = idx.knn_within(&q, k, r * r);
                cut |= got.len() == k;
                let dist: Vec<f32> = got.iter().map(|&(_, d)| d).collect();
                assert_eq!(dist, expect, "seed {seed} k {k} r {r}");
                for &(j, dj) in &got {
                    assert_eq!(d2(pts[j as usize], q), dj);
                }
            }
        }
    }
    assert!(cut, "no case had more points in its ball than k");
}

#[test]
fn k_larger_than_the_cloud_returns_the_whole_cloud() {
    let pts = random_points(5, 9);
    let nb = NeighborIndex::new(&pts).unwrap().knn_all(50).unwrap();
    assert_eq!(nb.k, 5);
    for i in 0..5 {
        let mut got: Vec<u32> = nb.of(i).to_vec();
        got.sort();
        assert_eq!(got, vec![0, 1, 2, 3, 4]);
    }
}

#[test]
fn duplicates_and_degenerate_clouds() {
    // 300 copies of one point, plus a line: the tree must build and answer.
    let mut pts = vec![[0.5f32, 0.5, 0.5]; 300];
    pts.extend((0..100).map(|i| [i as f32, 0.0, 0.0]));
    let idx = NeighborIndex::new(&pts).unwrap();
    let nb = idx.knn_all(10).unwrap();
    assert!(nb.dist2_of(0).iter().all(|&d| d == 0.0));
    let mut ids: Vec<u32> = nb.of(0).to_vec();
    ids.dedup();
    assert_eq!(ids.len(), 10, "ten distinct duplicate indices");
    assert_eq!(brute(&pts, [50.0, 0.0, 0.0], 10), nb.dist2_of(350).to_vec());
    // A single point.
    let one = NeighborIndex::new(&[[1.0, 2.0, 3.0]]).unwrap().knn_all(4).unwrap();
    assert_eq!((one.k, one.indices.clone()), (1, vec![0]));
}

#[test]
fn errors_instead_of_panics() {
    assert_eq!(NeighborIndex::new(&[]).err(), Some(NeighborError::Empty));
    assert_eq!(NeighborIndex::new(&[[0.0, f32::NAN, 0.0]]).err(), Some(NeighborError::NonFinite(0)));
    let idx = NeighborIndex::new(&random_points(10, 1)).unwrap();
    assert_eq!(idx.knn_all(0).err(), Some(NeighborError::ZeroK));
    assert!(matches!(idx.radius(&[0.0; 3], -1.0), Err(NeighborError::BadRadius(_))));
}

#[test]
fn radius_matches_brute_force() {
    let pts = random_points(3000, 4);
    let idx = NeighborIndex::new(&pts).unwrap();
    for (qi, r) in [(0usize, 0.05f32), (10, 0.2), (77, 0.5)] {
        let q = pts[qi];
        let got: Vec<u32> = idx.radius(&q, r).unwrap().into_iter().map(|(i, _)| i).collect();
        let mut expect: Vec<(u32, f32)> =
            pts.iter().enumerate().map(|(i, &p)| (i as u32, d2(p, q))).filter(|&(_, d)| d <= r * r).collect();
        expect.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        assert_eq!(got, expect.into_iter().map(|(i, _)| i).collect::<Vec<_>>());
    }
}

#[test]
fn farthest_point_sampling_is_greedy_and_deterministic() {
    let pts = random_points(400, 5);
    let s = farthest_point_sampling(&pts, 30, 11);
    assert_eq!(s, farthest_point_sampling(&pts, 30, 11), "same seed, same samples");
    let mut uniq = s.clone();
    uniq.sort();
    uniq.dedup();
    assert_eq!(uniq.len(), 30);
    // Brute-force greedy check: each pick maximises the distance to the ones before it.
    for m in 1..s.len() {
        let dist_to_set = |p: [f32; 3]| s[..m].iter().map(|&j| d2(p, pts[j])).fold(f32::INFINITY, f32::min);
        let best = pts.iter().map(|&p| dist_to_set(p)).fold(0.0, f32::max);
        assert_eq!(dist_to_set(pts[s[m]]), best, "pick {m}");
    }
    // Duplicates: all distinct indices even when every point is the same.
    let same = vec![[1.0f32; 3]; 20];
    let mut t = farthest_point_sampling(&same, 20, 0);
    t.sort();
    assert_eq!(t, (0..20).collect::<Vec<_>>());
    assert_eq!(farthest_point_sampling(&pts, 1000, 1).len(), 400);
    assert!(farthest_point_sampling(&[], 3, 1).is_empty());
}
