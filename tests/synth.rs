//! The synthetic generator: closed oriented meshes, curves through their vertices, sharp flags
//! that agree with the mesh's own dihedral angles, and files that the ABC loader reads back.

use std::collections::{HashMap, HashSet};

use sfcnet::geometry::curves::V3;
use sfcnet::groundtruth::abc::load;
use sfcnet::groundtruth::synth::{Model, SynthParams, generate, model_seed, write::write_model};

const MODELS: usize = 60;

fn models() -> Vec<Model> {
    (0..MODELS).map(|i| generate(model_seed(5, i), &SynthParams::default())).collect()
}

fn vtx(m: &Model, i: u32) -> V3 {
    let p = m.mesh.vertices[i as usize];
    V3::new(p[0] as f64, p[1] as f64, p[2] as f64)
}

fn normal(m: &Model, t: &[u32; 3]) -> V3 {
    let [a, b, c] = t.map(|i| vtx(m, i));
    (b - a).cross(&(c - a)).normalize()
}

#[test]
fn meshes_are_closed_oriented_and_have_positive_volume() {
    for (i, m) in models().iter().enumerate() {
        let mut directed: HashMap<(u32, u32), usize> = HashMap::new();
        for t in &m.mesh.triangles {
            for k in 0..3 {
                *directed.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
            }
        }
        for (&(a, b), &n) in &directed {
            assert_eq!(n, 1, "model {i}: edge {a}->{b} used {n} times");
            assert_eq!(directed.get(&(b, a)), Some(&1), "model {i}: edge {a}->{b} has no opposite (hole in the mesh)");
        }
        let vol: f64 = m
            .mesh
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|j| vtx(m, j));
                a.dot(&b.cross(&c)) / 6.0
            })
            .sum();
        assert!(vol > 1e-3, "model {i}: volume {vol}");
    }
}

#[test]
fn curves_pass_through_their_vertices_and_all_types_appear() {
    let mut kinds = HashSet::new();
    let mut non_sharp = 0;
    for (i, m) in models().iter().enumerate() {
        for c in &m.curves {
            for &v in &c.vertices {
                let d = c.curve.closest(&vtx(m, v)).distance;
                assert!(d < 2e-5, "model {i}: vertex {v} is {d} from its {}", c.curve.kind());
            }
            if c.sharp {
                kinds.insert(c.curve.kind());
            } else {
                non_sharp += 1;
            }
        }
    }
    assert_eq!(kinds.len(), 4, "{kinds:?}");
    assert!(non_sharp > 0, "some creases are below the angle threshold");
}

/// Dihedral angle (degrees) between the two triangles of every mesh edge.
fn dihedrals(m: &Model) -> HashMap<(u32, u32), f64> {
    let mut faces: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
    for (f, t) in m.mesh.triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            faces.entry((a.min(b), a.max(b))).or_default().push(f);
        }
    }
    faces
        .into_iter()
        .filter(|(_, f)| f.len() == 2)
        .map(|(e, f)| {
            let (n0, n1) = (normal(m, &m.mesh.triangles[f[0]]), normal(m, &m.mesh.triangles[f[1]]));
            (e, n0.dot(&n1).clamp(-1.0, 1.0).acos().to_degrees())
        })
        .collect()
}

#[test]
fn sharp_flags_agree_with_the_mesh_dihedral_angles() {
    for (i, m) in models().iter().enumerate() {
        let dih = dihedrals(m);
        let mut on_sharp: HashSet<(u32, u32)> = HashSet::new();
        for c in &m.curves {
            for w in c.vertices.windows(2) {
                let e = (w[0].min(w[1]), w[0].max(w[1]));
                let Some(&a) = dih.get(&e) else { continue };
                if c.sharp {
                    assert!(a > 30.0, "model {i}: sharp {} edge {e:?} has dihedral {a}", c.curve.kind());
                    on_sharp.insert(e);
                } else {
                    assert!(a <= 30.0 + 1e-6, "model {i}: non-sharp {} edge {e:?} has dihedral {a}", c.curve.kind());
                }
            }
        }
        // Completeness: every mesh edge sharper than the threshold lies on a sharp curve.
        for (e, &a) in &dih {
            if a > 30.5 {
                assert!(on_sharp.contains(e), "model {i}: edge {e:?} with dihedral {a} is on no sharp curve");
            }
        }
    }
}

#[test]
fn written_files_load_back_with_the_same_sharp_curves() {
    let d = tempfile::tempdir().unwrap();
    for (i, m) in models().iter().enumerate().take(15) {
        let name = format!("m{i}");
        write_model(m, d.path(), &name).unwrap();
        let gt = load(&d.path().join(format!("{name}.obj")), &d.path().join(format!("{name}_features.yml"))).unwrap();
        let sharp: Vec<_> = m.curves.iter().filter(|c| c.sharp).collect();
        assert_eq!(gt.curves.len(), sharp.len(), "model {i}");
        assert!(gt.unsupported.is_empty());
        for (g, c) in gt.curves.iter().zip(&sharp) {
            assert_eq!(g.kind(), c.curve.kind());
            for p in c.curve.curve().sample(0.05) {
                let dist = g.closest(&p).distance;
                assert!(dist < 1e-5, "model {i}: generated {} is {dist} off the loaded one", g.kind());
            }
            for p in g.curve().sample(0.05) {
                assert!(
                    c.curve.closest(&p).distance < 1e-5,
                    "model {i}: loaded {} extends beyond the generated one",
                    g.kind()
                );
            }
        }
    }
}

#[test]
fn generation_is_deterministic_per_seed() {
    let a = generate(model_seed(9, 3), &SynthParams::default());
    let b = generate(model_seed(9, 3), &SynthParams::default());
    assert_eq!(a.mesh, b.mesh);
    assert_ne!(generate(model_seed(9, 4), &SynthParams::default()).mesh, a.mesh);
    assert_ne!(model_seed(1, 0), model_seed(0, 1));
}

/// Per sharp curve of `m` with an interior: the median, over its mesh vertices farther than
/// 0.06 from its two ends, of the distance to the nearest other sharp curve, relative to the
/// model's half extent (as in the normalised frame; the measure of `benches/recall_by_curve.py`).
fn separations(m: &Model) -> Vec<f64> {
    let sharp: Vec<_> = m.curves.iter().filter(|c| c.sharp).collect();
    let (lo, hi) = m.mesh.vertices.iter().fold(([f32::MAX; 3], [f32::MIN; 3]), |(l, h), p| {
        (std::array::from_fn(|k| l[k].min(p[k])), std::array::from_fn(|k| h[k].max(p[k])))
    });
    let half = (0..3).map(|k| (hi[k] - lo[k]) as f64).fold(0.0, f64::max) / 2.0;
    let mut out = Vec::new();
    for (i, c) in sharp.iter().enumerate() {
        let (Some(&first), Some(&last)) = (c.vertices.first(), c.vertices.last()) else { continue };
        let ends = [vtx(m, first), vtx(m, last)];
        let mut d: Vec<f64> = c
            .vertices
            .iter()
            .filter(|&&v| ends.iter().all(|e| (vtx(m, v) - e).norm() > 0.06 * half))
            .map(|&v| {
                let p = vtx(m, v);
                sharp
                    .iter()
                    .enumerate()
                    .filter(|(j, _)| *j != i)
                    .map(|(_, o)| o.curve.closest(&p).distance)
                    .fold(f64::MAX, f64::min)
            })
            .filter(|&d| d > 1e-6 && d < f64::MAX)
            .collect();
        if d.is_empty() {
            continue;
        }
        d.sort_by(f64::total_cmp);
        out.push(d[d.len() / 2] / half);
    }
    out
}

#[test]
fn crowded_parts_are_valid_and_put_creases_closer_together() {
    let crowded = SynthParams { crowded: true, ..SynthParams::default() };
    let close = |params: &SynthParams| {
        let (mut near, mut all) = (0usize, 0usize);
        for i in 0..40 {
            let m = generate(model_seed(13, i), params);
            assert!(
                sfcnet::groundtruth::synth::is_valid(&m, params.sharp_angle_deg),
                "model {i} (crowded: {}) is not valid",
                params.crowded
            );
            let s = separations(&m);
            near += s.iter().filter(|&&d| d < 0.1).count();
            all += s.len();
        }
        near as f64 / all as f64
    };
    let (default_share, crowded_share) = (close(&SynthParams::default()), close(&crowded));
    // Steps of 0.04–0.15 instead of 0.1–0.6 and ledges down to 0.015: many more creases within
    // 0.1 of another one.
    assert!(
        crowded_share > 1.5 * default_share,
        "creases within 0.1: default {default_share:.3}, crowded {crowded_share:.3}"
    );
    // Off by default, and the option does not disturb the default stream.
    assert!(!SynthParams::default().crowded);
    assert_eq!(
        generate(model_seed(13, 0), &SynthParams { crowded: false, ..SynthParams::default() }).mesh,
        generate(model_seed(13, 0), &SynthParams::default()).mesh
    );
}
