//! `sfcnet data …`: ground-truth labelling (and, later, the synthetic generator).

use std::path::PathBuf;

use clap::{Subcommand, ValueEnum};
use sfcnet::geometry::cloud::Attribute;
use sfcnet::groundtruth::oracle::{CurveIndex, DEFAULT_DMAX, INDEX_SPACING, add_noise, label};
use sfcnet::io::{WriteOptions, read_cloud, write_cloud};

#[derive(Clone, Copy, ValueEnum, PartialEq)]
pub enum Frame {
    /// Points (and results) are in the mesh's normalised frame: the mesh centred on its
    /// bounding-box centre and scaled by half its longest side.
    Normalised,
    /// Points (and results) are in the mesh's own coordinates.
    Mesh,
}

#[derive(Subcommand)]
pub enum DataCommand {
    /// Generate synthetic CAD models with exact sharp curves, in ABC's format.
    ///
    /// Writes DIR/part_NNNNN.obj and DIR/part_NNNNN_features.yml for N models; model i depends
    /// only on (--seed, i), so a larger --count extends a set without changing it.
    Synth {
        /// Number of models.
        #[arg(long)]
        count: usize,
        /// Seed of the set.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Output folder (created when missing).
        #[arg(long)]
        out: PathBuf,
        /// Dihedral angle (degrees) above which a crease is sharp.
        #[arg(long, default_value_t = 30.0)]
        sharp_angle: f64,
        /// Creases close together: low, wide steps and shallow pockets (training data for the
        /// creases the default parts have few of; see `SynthParams::crowded`).
        #[arg(long)]
        crowded: bool,
        /// File-name prefix of the models (PREFIX_NNNNN.obj), so that sets can share a folder.
        #[arg(long, default_value = "part")]
        prefix: String,
    },
    /// Check models' ground truth against their meshes: closed, consistently oriented meshes,
    /// `sharp` flags that agree with the dihedral angles measured along each curve, and every
    /// mesh edge sharper than the threshold on a sharp curve (`sfcnet::groundtruth::abc::audit`).
    ///
    /// Prints one line per model and a summary; fails when any model fails a check.
    Check {
        /// Folder of models (ABC format), or one `.obj` with its features file beside it.
        dir: PathBuf,
        /// Dihedral angle (degrees between face normals) above which a crease is sharp.
        #[arg(long, default_value_t = 30.0)]
        sharp_angle: f64,
        /// Allowance for tessellation, in degrees.
        #[arg(long, default_value_t = 10.0)]
        slack: f64,
        /// Report only: exit 0 even when a model fails (for measuring a dataset's flags).
        #[arg(long)]
        report: bool,
    },
    /// Label given points against a model's sharp curves (the point-to-feature oracle).
    ///
    /// Writes the points (noised when --noise > 0) with vertex properties sharp (uchar: distance
    /// to the nearest sharp curve ≤ --dmax), dx dy dz (projection onto that curve minus the
    /// point) and distance. --noise and --dmax are in normalised units whatever the frame.
    Label {
        /// The model's OBJ mesh.
        #[arg(long)]
        mesh: PathBuf,
        /// The model's features YAML (ABC format).
        #[arg(long)]
        features: PathBuf,
        /// The points to label (.xyz, .ply, .pcd).
        #[arg(long)]
        points: PathBuf,
        /// Uniform noise half-width added before labelling (normalised units).
        #[arg(long, default_value_t = 0.0)]
        noise: f32,
        /// Label threshold (normalised units).
        #[arg(long, default_value_t = DEFAULT_DMAX)]
        dmax: f32,
        /// Coordinate frame of the points and of the results.
        #[arg(long, value_enum, default_value = "normalised")]
        frame: Frame,
        /// Seed of the noise.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Output cloud.
        #[arg(short, long)]
        output: PathBuf,
    },
}

pub fn run(cmd: DataCommand, quiet: bool) -> Result<(), String> {
    match cmd {
        DataCommand::Synth { count, seed, out, sharp_angle, crowded, prefix } => {
            if prefix.is_empty() || prefix.contains(['/', '\\']) || prefix == "." || prefix == ".." {
                return Err(format!(
                    "--prefix {prefix:?}: a file-name prefix must be a non-empty name without path separators"
                ));
            }
            std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
            let params =
                sfcnet::groundtruth::synth::SynthParams { sharp_angle_deg: sharp_angle, crowded, ..Default::default() };
            let pb = sfcnet::progress::bar(count as u64, "generating", quiet);
            for i in 0..count {
                let m = sfcnet::groundtruth::synth::generate(sfcnet::groundtruth::synth::model_seed(seed, i), &params);
                sfcnet::groundtruth::synth::write::write_model(&m, &out, &format!("{prefix}_{i:05}"))
                    .map_err(|e| format!("{}: {e}", out.display()))?;
                pb.inc(1);
            }
            pb.finish_and_clear();
            if !quiet {
                println!("wrote {count} models to {}", out.display());
            }
            Ok(())
        }
        DataCommand::Check { dir, sharp_angle, slack, report } => check(&dir, sharp_angle, slack, report),
        DataCommand::Label { mesh, features, points, noise, dmax, frame, seed, output } => {
            let gt = sfcnet::groundtruth::abc::load(&mesh, &features).map_err(|e| e.to_string())?;
            let (ngt, norm) = gt.normalized().map_err(|e| format!("{}: {e}", mesh.display()))?;
            let mut cloud = read_cloud(&points, None).map_err(|e| e.to_string())?;
            let local: Vec<[f32; 3]> = match frame {
                Frame::Normalised => cloud.positions().to_vec(),
                Frame::Mesh => norm.apply_all(cloud.positions()),
            };
            let noisy = add_noise(&local, noise, seed);
            let index = CurveIndex::new(ngt.curves, INDEX_SPACING);
            let l = label(&noisy, &index, dmax);
            let (positions, disp, dist): (Vec<[f32; 3]>, Vec<[f32; 3]>, Vec<f32>) = match frame {
                Frame::Normalised => (noisy, l.displacement.clone(), l.distance.clone()),
                Frame::Mesh => (
                    noisy.iter().map(|&p| norm.invert(p)).collect(),
                    l.displacement.iter().map(|&d| norm.invert_vector(d)).collect(),
                    l.distance.iter().map(|&d| norm.invert_length(d)).collect(),
                ),
            };
            cloud.set_positions(positions).map_err(|e| e.to_string())?;
            let set = |c: &mut sfcnet::PointCloud, a: Attribute| c.set_attribute(a).map_err(|e| e.to_string());
            set(&mut cloud, Attribute::from_u8("sharp", l.sharp.iter().map(|&s| s as u8).collect()))?;
            for (k, name) in ["dx", "dy", "dz"].into_iter().enumerate() {
                set(&mut cloud, Attribute::from_f32(name, &disp.iter().map(|d| d[k]).collect::<Vec<_>>()))?;
            }
            set(&mut cloud, Attribute::from_f32("distance", &dist))?;
            write_cloud(&output, &cloud, None, WriteOptions::default()).map_err(|e| e.to_string())?;
            if !quiet {
                let s = l.sharp.iter().filter(|&&s| s).count();
                println!(
                    "{}: {s} of {} points sharp, written to {}",
                    points.display(),
                    l.sharp.len(),
                    output.display()
                );
                if !gt.unsupported.is_empty() {
                    println!("note: {} sharp curve(s) of unsupported type were skipped", gt.unsupported.len());
                }
            }
            Ok(())
        }
    }
}

fn check(dir: &std::path::Path, sharp_angle: f64, slack: f64, report: bool) -> Result<(), String> {
    use sfcnet::groundtruth::abc::audit::{AuditConfig, audit_files};
    if !(sharp_angle.is_finite() && (0.0..180.0).contains(&sharp_angle) && slack.is_finite() && slack >= 0.0) {
        return Err(format!("--sharp-angle {sharp_angle} / --slack {slack}: need 0 <= angle < 180 and slack >= 0"));
    }
    let models = if dir.is_file() {
        let d = dir.parent().unwrap_or(std::path::Path::new("."));
        sfcnet::groundtruth::abc::find_models(d)
            .map_err(|e| format!("{}: {e}", d.display()))?
            .into_iter()
            .filter(|(o, _)| o == dir)
            .collect::<Vec<_>>()
    } else {
        sfcnet::groundtruth::abc::find_models(dir).map_err(|e| format!("{}: {e}", dir.display()))?
    };
    if models.is_empty() {
        return Err(format!("{}: no models (NAME.obj with NAME_features.yml)", dir.display()));
    }
    let cfg = AuditConfig { sharp_deg: sharp_angle, slack_deg: slack };
    let (mut failed, mut sharp, mut wrong, mut off, mut sharp_edges) = (0, 0, 0, 0, 0);
    for (obj, yml) in &models {
        let a = audit_files(obj, yml, &cfg).map_err(|e| e.to_string())?;
        let name = obj.file_stem().and_then(|s| s.to_str()).unwrap_or("?");
        let verdict = if a.passed() { "ok" } else { "FAILED" };
        println!(
            "{name}: {verdict}: {} triangles, {} boundary / {} non-manifold / {} misoriented edges; {} of {} curves \
             sharp, {} flags disagree; {} of {} sharp mesh edges on no sharp curve ({} beside slivers unmeasured)",
            a.triangles,
            a.boundary_edges,
            a.nonmanifold_edges,
            a.misoriented_edges,
            a.sharp_curves,
            a.curves,
            a.disagreements.len(),
            a.sharp_mesh_edges_off_curve,
            a.sharp_mesh_edges,
            a.sliver_edges
        );
        for d in &a.disagreements {
            println!(
                "  curve {} ({}): flagged {}, measures {:.1} degrees",
                d.index,
                d.kind,
                if d.flagged_sharp { "sharp" } else { "smooth" },
                d.measured_deg
            );
        }
        failed += usize::from(!a.passed());
        sharp += a.sharp_curves;
        wrong += a.disagreements.len();
        off += a.sharp_mesh_edges_off_curve;
        sharp_edges += a.sharp_mesh_edges;
    }
    println!(
        "{} models, {failed} failed; {sharp} sharp curves, {wrong} flags disagree with the mesh; {off} of \
         {sharp_edges} sharp mesh edges on no sharp curve",
        models.len()
    );
    if failed > 0 && !report {
        return Err(format!("{failed} of {} models failed the check", models.len()));
    }
    Ok(())
}
