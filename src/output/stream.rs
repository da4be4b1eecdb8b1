//! `sfcnet detect` on a LAS/LAZ file too large to hold: the file is read three times in chunks
//! (its bounds and schema, the detector's subsample, then detection and writing), so memory is
//! bounded by the chunk and the subsample whatever the number of points, and the output is the
//! file [`super::detect_file`] writes with the learned detector (the streamed detection's
//! exactness: [`crate::detect::learned::stream`]).

use std::path::Path;

use super::{DetectFileError, annotate_detection};
use crate::detect::learned::LearnedDetector;
use crate::geometry::normalize::Normalization;
use crate::io::{Format, LasChunkWriter, LasChunks, LasWriteOptions, las_grid, las_point_count};

/// Points per chunk of [`detect_las_streamed`] by default: about 100 MiB of working memory
/// with a scan's usual attributes.
pub const DEFAULT_CHUNK_POINTS: usize = 1 << 20;

/// Points above which `sfcnet detect --stream auto` streams a LAS/LAZ file: the in-memory
/// path holds about 130 bytes per point (1.3 GiB at 10 million, docs/results.md), the
/// streamed one a bounded amount at the cost of two more reads of the file.
pub const STREAM_AUTO_POINTS: u64 = 10_000_000;

/// Whether a detection from `input` to `output` streams by default: both LAS/LAZ (by
/// extension, or by the formats given) and the input's header declares more than
/// [`STREAM_AUTO_POINTS`] points. Every entry point that detects file to file (the CLI's
/// `--stream auto`, [`super::detect_file`] and through it the C ABI and the C++ API) decides
/// with this, for the learned method.
///
/// # Errors
/// An unreadable input or one that is not LAS.
pub fn streams_by_default(
    input: &Path,
    input_format: Option<Format>,
    output: &Path,
    output_format: Option<Format>,
) -> Result<bool, crate::io::IoError> {
    let las = |p: &Path, f: Option<Format>| f.or_else(|| Format::from_path(p)) == Some(Format::Las);
    if !(las(input, input_format) && las(output, output_format)) {
        return Ok(false);
    }
    Ok(las_point_count(input)? > STREAM_AUTO_POINTS)
}

/// What [`detect_las_streamed`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StreamReport {
    /// Points read and written.
    pub points: u64,
    /// Points found sharp.
    pub sharp: u64,
    /// Size of the first pass's subsample.
    pub subsample: usize,
}

/// Detects the sharp points of the LAS/LAZ file `input` with `detector`, chunk by chunk
/// (`chunk_points` per chunk), and writes the annotated points to the LAS/LAZ file `output`
/// (`options` as for [`crate::io::write_las`]; the input's grid unless they name another).
/// Progress bars unless `quiet`.
///
/// # Errors
/// As [`super::detect_file`]; also an empty input.
pub fn detect_las_streamed(
    input: &Path,
    output: &Path,
    detector: &LearnedDetector,
    options: &LasWriteOptions,
    chunk_points: usize,
    quiet: bool,
) -> Result<StreamReport, DetectFileError> {
    let failed = |reason: String| DetectFileError::Detection { path: input.to_path_buf(), reason };
    let mut source = LasChunks::open(input, quiet)?;
    let (lo, hi) = source.bounds().ok_or_else(|| failed("the file holds no point".into()))?;
    let total = source.len();
    let n = usize::try_from(total).map_err(|_| failed(format!("{total} points do not fit this machine's memory")))?;
    let norm = Normalization::from_bounds(lo, hi);
    let chunk_points = chunk_points.max(1);

    let mut sampler = detector.stream_sampler(n).map_err(|e| failed(e.to_string()))?;
    let bar = crate::progress::bar(total, "sampling", quiet);
    while let Some(chunk) = source.next_chunk(chunk_points)? {
        sampler.push(&norm.apply_all(chunk.positions())).map_err(|e| failed(e.to_string()))?;
        bar.inc(chunk.len() as u64);
    }
    bar.finish_and_clear();
    let spin = crate::progress::spinner("building the detector's subsample", quiet);
    let streamed = sampler.finish().map_err(|e| failed(e.to_string()))?;
    spin.finish_and_clear();

    source.rewind()?;
    let grid = las_grid(options, Some(source.quantization()), [0.0; 3], [0.0; 3]);
    // The points go to a file beside the output, which replaces it only when every point is
    // written: a failure leaves no partial output, and an output that is the input itself is
    // not truncated while it is still being read.
    let os = |e: std::io::Error| crate::io::IoError::Os { path: output.to_path_buf(), source: e };
    let dir = output.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let suffix = output.extension().map(|e| format!(".{}", e.to_string_lossy())).unwrap_or_default();
    let staged =
        tempfile::Builder::new().prefix(".sfcnet-").suffix(&suffix).tempfile_in(dir).map_err(os)?.into_temp_path();
    let mut writer: Option<LasChunkWriter> = None;
    let mut sharp = 0u64;
    let bar = crate::progress::bar(total, "detecting", quiet);
    while let Some(chunk) = source.next_chunk(chunk_points)? {
        let mut d = streamed.detect_chunk(&norm.apply_all(chunk.positions())).map_err(|e| failed(e.to_string()))?;
        for (v, &s) in d.displacement.iter_mut().zip(&d.sharp) {
            *v = if s { norm.invert_vector(*v) } else { [0.0; 3] };
        }
        sharp += d.sharp_count() as u64;
        let annotated = annotate_detection(&chunk, &d)?;
        let w = match &mut writer {
            Some(w) => w,
            None => writer.insert(LasChunkWriter::create(&staged, &annotated, grid, options)?),
        };
        w.write(&annotated)?;
        bar.inc(chunk.len() as u64);
    }
    bar.finish_and_clear();
    if let Some(w) = writer {
        w.close()?;
    }
    staged.persist(output).map_err(|e| os(e.error))?;
    Ok(StreamReport { points: total, sharp, subsample: streamed.subsample() })
}
