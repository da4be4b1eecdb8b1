//! Reading and writing point clouds (PLY, PCD, XYZ, LAS/LAZ, E57) and triangle meshes (OBJ).
//!
//! The PLY, PCD, XYZ and OBJ parsers are hand-written because the available crates either panic
//! on hostile input or report errors without a location; ours name the file, the element or
//! line, and the problem, and never panic. Each of them first loads the file into memory (linear
//! in its size). LAS/LAZ and E57 go through the `las` and `e57` crates, with the header checked
//! first and the points decoded in batches.
//!
//! Every reader keeps large coordinates exact through the cloud's f64 origin, and every writer
//! adds it back (see [`crate::geometry::cloud::choose_origin`]).

mod e57;
mod las;
mod obj;
mod pcd;
mod ply;
mod xyz;

use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::geometry::cloud::{CloudError, PointCloud};
use crate::geometry::mesh::TriMesh;

pub use self::e57::{E57Report, E57ScanReport, read_e57, write_e57};
pub use self::las::{
    LasChunkWriter, LasChunks, LasWriteOptions, STANDARD_FIELDS as LAS_FIELDS, las_grid, las_point_count, read_las,
    write_las,
};
pub use obj::{parse_obj, read_obj};
pub use pcd::{PcdEncoding, parse_pcd, write_pcd};
pub use ply::{PlyEncoding, parse_ply, write_ply};
pub use xyz::{parse_xyz, write_xyz};

/// Errors of the I/O stage. Each names the file and, for content errors, where in it.
#[derive(Debug, Error)]
pub enum IoError {
    /// The operating system refused to open, read or write the file.
    #[error("{path}: {source}")]
    Os {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The content is malformed at a known place.
    #[error("{path}: {at}: {reason}")]
    Malformed {
        /// The file.
        path: PathBuf,
        /// Where: `line 12`, `header line 3`, `vertex 7`, `byte 4096`.
        at: String,
        /// What is wrong.
        reason: String,
    },
    /// The format could not be told from the name or is not supported for this operation.
    #[error("{path}: {reason}")]
    Format {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// The file parsed but holds no valid point.
    #[error("{path}: the file holds no valid point")]
    Empty {
        /// The file.
        path: PathBuf,
    },
}

/// A malformed-content error before the path is known; [`located`] attaches the path.
#[derive(Debug, Clone, PartialEq)]
pub struct ParseError {
    /// Where in the file.
    pub at: String,
    /// What is wrong.
    pub reason: String,
}

impl ParseError {
    /// Builds a parse error.
    pub fn new(at: impl Into<String>, reason: impl Into<String>) -> Self {
        ParseError { at: at.into(), reason: reason.into() }
    }
}

/// Turns a cloud inconsistency found while parsing into a parse error about the data.
pub(crate) fn cloud_error(e: CloudError) -> ParseError {
    ParseError::new("point data", e.to_string())
}

/// Attaches a path to a parse error.
pub fn located(path: &Path, e: ParseError) -> IoError {
    IoError::Malformed { path: path.to_path_buf(), at: e.at, reason: e.reason }
}

/// File formats known to sfcnet.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Stanford PLY (ascii, binary little/big endian).
    Ply,
    /// PCL's PCD (ascii, binary, binary_compressed).
    Pcd,
    /// Whitespace-separated `x y z [nx ny nz]` text.
    Xyz,
    /// Wavefront OBJ triangle mesh (read only; its vertices form the cloud).
    Obj,
    /// ASPRS LAS 1.0–1.4; LASzip-compressed when the extension is `.laz`.
    Las,
    /// ASTM E57 (read only).
    E57,
}

impl Format {
    /// The format named by a path's extension (case-insensitive).
    pub fn from_path(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        Format::from_name(&ext)
    }

    /// The format called `name` (`ply`, `pcd`, `xyz`, `txt`, `pts`, `obj`, `las`, `laz`, `e57`).
    pub fn from_name(name: &str) -> Option<Format> {
        match name.to_ascii_lowercase().as_str() {
            "ply" => Some(Format::Ply),
            "pcd" => Some(Format::Pcd),
            "xyz" | "txt" | "pts" | "xyzn" => Some(Format::Xyz),
            "obj" => Some(Format::Obj),
            "las" | "laz" => Some(Format::Las),
            "e57" => Some(Format::E57),
            _ => None,
        }
    }

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Format::Ply => "ply",
            Format::Pcd => "pcd",
            Format::Xyz => "xyz",
            Format::Obj => "obj",
            Format::Las => "las",
            Format::E57 => "e57",
        }
    }
}

fn resolve_format(path: &Path, format: Option<Format>) -> Result<Format, IoError> {
    format.or_else(|| Format::from_path(path)).ok_or_else(|| IoError::Format {
        path: path.to_path_buf(),
        reason: "cannot tell the format from the extension (known: .ply .pcd .xyz .txt .pts .obj .las .laz .e57); pass it explicitly"
            .into(),
    })
}

/// Reads a whole file, attaching the path to OS errors.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>, IoError> {
    std::fs::read(path).map_err(|source| IoError::Os { path: path.to_path_buf(), source })
}

fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), IoError> {
    std::fs::write(path, bytes).map_err(|source| IoError::Os { path: path.to_path_buf(), source })
}

/// Reads a point cloud; the format comes from the extension unless `format` is given.
/// An OBJ file gives its vertices (with their normals when every vertex has exactly one).
///
/// # Errors
/// [`IoError`] naming the file and the place in it; an empty cloud is [`IoError::Empty`].
pub fn read_cloud(path: &Path, format: Option<Format>) -> Result<PointCloud, IoError> {
    let format = resolve_format(path, format)?;
    let cloud = match format {
        Format::Las => Some(read_las(path)?),
        Format::E57 => Some(read_e57(path, None)?.0),
        _ => None,
    };
    if let Some(cloud) = cloud {
        return if cloud.is_empty() { Err(IoError::Empty { path: path.to_path_buf() }) } else { Ok(cloud) };
    }
    let bytes = read_bytes(path)?;
    let cloud = match format {
        Format::Ply => parse_ply(&bytes),
        Format::Pcd => parse_pcd(&bytes),
        Format::Xyz => parse_xyz(&bytes),
        Format::Obj => parse_obj(&bytes).map(|m| m.vertex_cloud()),
        Format::Las | Format::E57 => unreachable!("read above"),
    }
    .map_err(|e| located(path, e))?;
    if cloud.is_empty() {
        return Err(IoError::Empty { path: path.to_path_buf() });
    }
    Ok(cloud)
}

/// [`read_cloud`], with the E57 scan to read (`None`: every scan) and, for E57, the per-scan
/// report.
///
/// # Errors
/// As [`read_cloud`]; a `scan` for a file that is not E57.
pub fn read_cloud_scan(
    path: &Path,
    format: Option<Format>,
    scan: Option<usize>,
) -> Result<(PointCloud, Option<E57Report>), IoError> {
    if resolve_format(path, format)? == Format::E57 {
        let (c, r) = read_e57(path, scan)?;
        return Ok((c, Some(r)));
    }
    if scan.is_some() {
        return Err(IoError::Format {
            path: path.to_path_buf(),
            reason: "a scan index applies to E57 files only".into(),
        });
    }
    Ok((read_cloud(path, format)?, None))
}

/// Options for [`write_cloud`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WriteOptions {
    /// Text instead of binary (PLY ascii, PCD ascii). XYZ is always text.
    pub ascii: bool,
    /// For PLY binary: big-endian instead of little-endian.
    pub big_endian: bool,
    /// For LAS/LAZ: version, grid and classification (compression follows the extension).
    pub las: LasWriteOptions,
}

/// Writes a point cloud; the format comes from the extension unless `format` is given.
///
/// # Errors
/// OS errors, or [`IoError::Format`] for OBJ and E57 (not written) and for values LAS cannot hold.
pub fn write_cloud(
    path: &Path,
    cloud: &PointCloud,
    format: Option<Format>,
    options: WriteOptions,
) -> Result<(), IoError> {
    let bytes = match resolve_format(path, format)? {
        Format::Las => {
            return write_las(path, cloud, &options.las.for_path(path));
        }
        Format::E57 => return write_e57(path, cloud),
        Format::Ply => {
            let enc = match (options.ascii, options.big_endian) {
                (true, _) => PlyEncoding::Ascii,
                (false, false) => PlyEncoding::BinaryLittleEndian,
                (false, true) => PlyEncoding::BinaryBigEndian,
            };
            write_ply(cloud, enc)
        }
        Format::Pcd => write_pcd(cloud, if options.ascii { PcdEncoding::Ascii } else { PcdEncoding::Binary }),
        Format::Xyz => write_xyz(cloud),
        Format::Obj => {
            return Err(IoError::Format {
                path: path.to_path_buf(),
                reason: "writing OBJ clouds is not supported; use .ply".into(),
            });
        }
    };
    write_bytes(path, &bytes)
}

/// Reads an OBJ triangle mesh.
pub fn read_mesh(path: &Path) -> Result<TriMesh, IoError> {
    read_obj(path)
}

/// Splits text into lines with 1-based numbers, tolerating `\r\n`.
pub(crate) fn numbered_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines().enumerate().map(|(i, l)| (i + 1, l.strip_suffix('\r').unwrap_or(l)))
}

/// Decodes bytes as UTF-8 text, naming the byte where decoding failed.
pub(crate) fn as_text(bytes: &[u8]) -> Result<&str, ParseError> {
    std::str::from_utf8(bytes).map_err(|e| {
        let line = bytes[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count() + 1;
        ParseError::new(format!("line {line}"), "the file is not text (invalid UTF-8)")
    })
}
