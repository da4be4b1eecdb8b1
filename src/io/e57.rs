//! ASTM E2807 (E57) reading through the `e57` crate: every scan (or one), each with its pose
//! applied, Cartesian or spherical records, intensity and colour kept as attributes, invalid
//! returns skipped and counted.
//!
//! Attributes: `intensity` (the file's own values, not normalised: u16 when every value is a
//! whole number in 0..=65535, else f32), `red green blue` (u8 when every value is a whole
//! number in 0..=255, else u16 in 0..=65535, else f32),
//! `row column` (i32, when the scan is gridded), and `scan` (u16, the scan's
//! index in the file) when more than one scan is read.

use std::path::Path;

use e57::{CartesianCoordinate, E57Reader};

use super::IoError;
use crate::geometry::cloud::{Attribute, PointCloud, Scalar};

/// What reading an E57 file found, per scan.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct E57Report {
    /// One entry per scan read, in file order.
    pub scans: Vec<E57ScanReport>,
}

/// One scan of an E57 file.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct E57ScanReport {
    /// Index of the scan in the file.
    pub index: usize,
    /// The scan's name, when the file gives one.
    pub name: Option<String>,
    /// Records the file declares.
    pub records: u64,
    /// Valid points kept.
    pub points: usize,
    /// Records skipped: invalid returns, direction-only records, or non-finite coordinates.
    pub invalid: usize,
}

impl E57Report {
    /// Records skipped over all scans.
    pub fn invalid(&self) -> usize {
        self.scans.iter().map(|s| s.invalid).sum()
    }
}

fn malformed(path: &Path, at: impl Into<String>, reason: impl ToString) -> IoError {
    IoError::Malformed { path: path.to_path_buf(), at: at.into(), reason: reason.to_string() }
}

/// Reads every scan of an E57 file (or only scan `scan`) into one cloud in the file's
/// coordinates, each scan's pose applied.
///
/// # Errors
/// [`IoError`] naming the file and the place (the header, the XML section, or the scan and
/// record where decoding failed); a scan index beyond the file's scans.
pub fn read_e57(path: &Path, scan: Option<usize>) -> Result<(PointCloud, E57Report), IoError> {
    let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| read_e57_inner(path, scan)));
    caught.unwrap_or_else(|_| Err(malformed(path, "point data", "the E57 decoder failed on malformed data")))
}

#[derive(Default)]
struct Columns {
    world: Vec<[f64; 3]>,
    intensity: Option<Vec<f32>>,
    rgb: Option<[Vec<f32>; 3]>,
    row_col: Option<[Vec<i32>; 2]>,
    scan: Vec<u16>,
}

fn read_e57_inner(path: &Path, scan: Option<usize>) -> Result<(PointCloud, E57Report), IoError> {
    let mut reader = E57Reader::from_file(path).map_err(|e| malformed(path, "header or XML section", e))?;
    let clouds = reader.pointclouds();
    if clouds.is_empty() {
        return Err(IoError::Empty { path: path.to_path_buf() });
    }
    let chosen: Vec<usize> = match scan {
        Some(i) if i >= clouds.len() => {
            return Err(IoError::Format {
                path: path.to_path_buf(),
                reason: format!(
                    "scan {i} asked for, but the file holds {} scans (0..{})",
                    clouds.len(),
                    clouds.len() - 1
                ),
            });
        }
        Some(i) => vec![i],
        None => (0..clouds.len()).collect(),
    };
    let any = |f: fn(&e57::PointCloud) -> bool| chosen.iter().any(|&i| f(&clouds[i]));
    let mut cols = Columns {
        intensity: any(e57::PointCloud::has_intensity).then(Vec::new),
        rgb: any(e57::PointCloud::has_color).then(Default::default),
        row_col: any(e57::PointCloud::has_row_column).then(Default::default),
        ..Default::default()
    };
    let mut report = E57Report::default();
    for &i in &chosen {
        let pc = &clouds[i];
        let at = |k: u64| format!("scan {i}, record {k}");
        let mut points = reader.pointcloud_simple(pc).map_err(|e| malformed(path, format!("scan {i}"), e))?;
        points.apply_pose(true);
        points.spherical_to_cartesian(true);
        points.intensity_to_color(false);
        points.normalize_intensity(false);
        points.normalize_color(false);
        let mut entry = E57ScanReport { index: i, name: pc.name.clone(), records: pc.records, ..Default::default() };
        for (k, p) in points.enumerate() {
            let p = p.map_err(|e| malformed(path, at(k as u64), e))?;
            let CartesianCoordinate::Valid { x, y, z } = p.cartesian else {
                entry.invalid += 1;
                continue;
            };
            if !(x.is_finite() && y.is_finite() && z.is_finite()) {
                entry.invalid += 1;
                continue;
            }
            cols.world.push([x, y, z]);
            if let Some(v) = &mut cols.intensity {
                v.push(p.intensity.unwrap_or(0.0));
            }
            if let Some(rgb) = &mut cols.rgb {
                let c = p.color.unwrap_or(e57::Color { red: 0.0, green: 0.0, blue: 0.0 });
                rgb[0].push(c.red);
                rgb[1].push(c.green);
                rgb[2].push(c.blue);
            }
            if let Some([r, c]) = &mut cols.row_col {
                r.push(i32::try_from(p.row).unwrap_or(-1));
                c.push(i32::try_from(p.column).unwrap_or(-1));
            }
            cols.scan.push(u16::try_from(i).unwrap_or(u16::MAX));
            entry.points += 1;
        }
        report.scans.push(entry);
    }
    if cols.world.is_empty() {
        return Err(IoError::Empty { path: path.to_path_buf() });
    }
    let cloud = into_cloud(cols, chosen.len() > 1).map_err(|e| malformed(path, "point data", e))?;
    Ok((cloud, report))
}

/// The smallest type that holds every value exactly: u8 (when `allow_u8`), u16, else f32.
fn narrowest(cols: &[&Vec<f32>], allow_u8: bool) -> Scalar {
    let whole = |lim: f32| cols.iter().copied().flatten().all(|&v| v.fract() == 0.0 && (0.0..=lim).contains(&v));
    if allow_u8 && whole(255.0) {
        Scalar::U8
    } else if whole(65535.0) {
        Scalar::U16
    } else {
        Scalar::F32
    }
}

fn encode(name: &str, scalar: Scalar, col: &[f32]) -> Attribute {
    let mut data = Vec::with_capacity(col.len() * scalar.size());
    for &v in col {
        scalar.encode_le(f64::from(v), &mut data);
    }
    Attribute::from_le_bytes(name, scalar, data).unwrap_or_else(|| Attribute::from_f32(name, col))
}

fn into_cloud(cols: Columns, several: bool) -> Result<PointCloud, crate::geometry::cloud::CloudError> {
    let mut cloud = PointCloud::from_world(&cols.world, None)?;
    drop(cols.world);
    if let Some(v) = cols.intensity {
        let scalar = narrowest(&[&v], false);
        cloud.add_attribute(encode("intensity", scalar, &v))?;
    }
    if let Some(rgb) = cols.rgb {
        let scalar = narrowest(&[&rgb[0], &rgb[1], &rgb[2]], true);
        for (name, col) in ["red", "green", "blue"].into_iter().zip(&rgb) {
            cloud.add_attribute(encode(name, scalar, col))?;
        }
    }
    if let Some([r, c]) = cols.row_col {
        for (name, col) in [("row", r), ("column", c)] {
            let data = col.into_iter().flat_map(i32::to_le_bytes).collect();
            if let Some(a) = Attribute::from_le_bytes(name, Scalar::I32, data) {
                cloud.add_attribute(a)?;
            }
        }
    }
    if several {
        let data = cols.scan.into_iter().flat_map(u16::to_le_bytes).collect();
        if let Some(a) = Attribute::from_le_bytes("scan", Scalar::U16, data) {
            cloud.add_attribute(a)?;
        }
    }
    Ok(cloud)
}
