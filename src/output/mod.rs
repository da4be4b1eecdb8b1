//! The shape of results on disk: the input cloud annotated with the detection, as
//! `sfcnet detect` writes it and MeshLab or CloudCompare open it.
//!
//! Vertex properties, in order: `x y z` (input position, input coordinates), `nx ny nz` when
//! the input had normals, the input's own extra attributes, then `sharp` (uchar 0/1),
//! `sharpness` (float in [0,1]), `dx dy dz` (float displacement in input units, zero where not
//! sharp) and `red green blue` (uchar: sharp points red, others grey) unless the input has its
//! own colours, which are kept (a scan's RGB is data, not decoration). Other input attributes
//! with one of these names are replaced.

pub mod render;
pub mod stream;

use crate::detect::Features;
use crate::geometry::cloud::{Attribute, CloudError, PointCloud};

/// Colour of sharp points.
pub const SHARP_RGB: [u8; 3] = [220, 30, 30];
/// Colour of smooth points.
pub const SMOOTH_RGB: [u8; 3] = [170, 170, 170];

/// The names of the attributes that [`annotate`] adds.
pub const DETECTION_ATTRIBUTES: [&str; 8] = ["sharp", "sharpness", "dx", "dy", "dz", "red", "green", "blue"];

/// `input` with the detection attributes added (positions unchanged).
///
/// # Errors
/// When `features` does not have one entry per point of `input`.
pub fn annotate(input: &PointCloud, features: &Features) -> Result<PointCloud, CloudError> {
    annotate_detection(input, &features.detection)
}

/// [`annotate`] from the detection alone (labels, scores, displacements in input units).
///
/// # Errors
/// When `d` does not have one entry per point of `input`.
pub fn annotate_detection(input: &PointCloud, d: &crate::detect::Detection) -> Result<PointCloud, CloudError> {
    let mut out = input.clone();
    let coloured = ["red", "green", "blue"].iter().all(|n| input.attribute(n).is_some());
    for name in DETECTION_ATTRIBUTES {
        if !(coloured && ["red", "green", "blue"].contains(&name)) {
            out.remove_attribute(name);
        }
    }
    let col = |c: usize| -> Vec<u8> { d.sharp.iter().map(|&s| if s { SHARP_RGB[c] } else { SMOOTH_RGB[c] }).collect() };
    out.add_attribute(Attribute::from_u8("sharp", d.sharp.iter().map(|&s| s as u8).collect()))?;
    out.add_attribute(Attribute::from_f32("sharpness", &d.score))?;
    for (a, name) in ["dx", "dy", "dz"].into_iter().enumerate() {
        let v: Vec<f32> = d.displacement.iter().map(|v| v[a]).collect();
        out.add_attribute(Attribute::from_f32(name, &v))?;
    }
    if !coloured {
        for (c, name) in ["red", "green", "blue"].into_iter().enumerate() {
            out.add_attribute(Attribute::from_u8(name, col(c)))?;
        }
    }
    Ok(out)
}

/// [`annotate`], with the positions replaced by the consolidated ones.
pub fn annotate_consolidated(input: &PointCloud, features: &Features) -> Result<PointCloud, CloudError> {
    let mut out = annotate(input, features)?;
    out.set_positions(features.consolidated.clone())?;
    Ok(out)
}

/// Errors of [`detect_file`].
#[derive(Debug, thiserror::Error)]
pub enum DetectFileError {
    /// Reading or writing a file failed (the message names it).
    #[error(transparent)]
    Io(#[from] crate::io::IoError),
    /// The detector failed on the cloud.
    #[error("{path}: {reason}")]
    Detection {
        /// The input file.
        path: std::path::PathBuf,
        /// Why.
        reason: String,
    },
    /// The annotated cloud would be inconsistent.
    #[error(transparent)]
    Cloud(#[from] CloudError),
}

/// Reads `input`, detects with `detector` and writes the annotated cloud to `output` (formats
/// by extension), as `sfcnet detect` does; returns the number of sharp points. A large LAS/LAZ
/// file is streamed in chunks with the learned method, as the CLI's `--stream auto` does
/// ([`stream::streams_by_default`]).
///
/// # Errors
/// [`DetectFileError`]: the file and place of an I/O problem, or the detector's failure.
pub fn detect_file(
    input: &std::path::Path,
    output: &std::path::Path,
    detector: &dyn crate::detect::Detector,
    options: crate::io::WriteOptions,
) -> Result<usize, DetectFileError> {
    if let Some(learned) = detector.as_learned()
        && learned.thinning().is_some()
        && stream::streams_by_default(input, None, output, None)?
    {
        let las = options.las.for_path(output);
        let r = stream::detect_las_streamed(input, output, learned, &las, stream::DEFAULT_CHUNK_POINTS, true)?;
        return Ok(r.sharp as usize);
    }
    let cloud = crate::io::read_cloud(input, None)?;
    let f = crate::detect::detect_cloud(cloud.positions(), detector)
        .map_err(|e| DetectFileError::Detection { path: input.to_path_buf(), reason: e.to_string() })?;
    crate::io::write_cloud(output, &annotate(&cloud, &f)?, None, options)?;
    Ok(f.detection.sharp_count())
}
