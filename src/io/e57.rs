//! ASTM E2807 (E57) through the `e57` crate. Reading: every scan (or one), each with its pose
//! applied, Cartesian or spherical records, intensity and colour kept as attributes, invalid
//! returns skipped and counted. Writing ([`write_e57`]): one scan of Cartesian f64
//! coordinates, the standard fields from the attributes of those names, and every other
//! attribute (the detection's `sharp`, `sharpness`, `dx`, `dy`, `dz` among them) as a point
//! field of the `sfcnet` extension namespace, normals in libE57's `nor` extension; the reader
//! reads those back by name.
//!
//! Attributes: `intensity` (the file's own values, not normalised: u16 when every value is a
//! whole number in 0..=65535, else f32), `red green blue` (u8 when every value is a whole
//! number in 0..=255, else u16 in 0..=65535, else f32),
//! `row column` (i32, when the scan is gridded), and `scan` (u16, the scan's
//! index in the file) when more than one scan is read; a field of an extension namespace
//! becomes an attribute of its name (i32, u8 or u16 for integers by their range, f32 or f64 for
//! floats, f64 for scaled integers), `nor:normalX/Y/Z` the normals.

use std::path::Path;

use e57::{CartesianCoordinate, E57Reader, E57Writer, Extension, Record, RecordDataType, RecordName, RecordValue};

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
    /// Extension fields: name, type, values of the kept points.
    extra: Vec<(String, RecordDataType, Vec<f64>)>,
    normals: Option<Vec<[f32; 3]>>,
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
        let mut kept = Vec::new();
        for (k, p) in points.enumerate() {
            let p = p.map_err(|e| malformed(path, at(k as u64), e))?;
            let CartesianCoordinate::Valid { x, y, z } = p.cartesian else {
                entry.invalid += 1;
                kept.push(false);
                continue;
            };
            if !(x.is_finite() && y.is_finite() && z.is_finite()) {
                entry.invalid += 1;
                kept.push(false);
                continue;
            }
            kept.push(true);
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
        read_extensions(path, &mut reader, pc, i, &kept, chosen.len() > 1, &mut cols)?;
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

/// Namespace and URL of the point fields sfcnet writes for attributes E57 has no field for.
pub const SFCNET_EXTENSION: (&str, &str) = ("sfcnet", "https://github.com/sfcnet/sfcnet/blob/main/docs/formats.md#e57");

/// libE57's surface-normals extension (`nor:normalX`, `normalY`, `normalZ`).
const NORMALS_EXTENSION: (&str, &str) = ("nor", "http://www.libe57.org/E57_NOR_surface_normals.txt");

/// The extension fields of scan `i` (`pc`), for the records `kept` marks, appended to `cols`.
/// The fields are read in a second, raw pass over the scan (the simple reader does not give
/// them). Only a single scan's fields are kept when several scans are read, unless every scan
/// has the same ones (they are per-scan columns of one cloud).
fn read_extensions<T: std::io::Read + std::io::Seek>(
    path: &Path,
    reader: &mut E57Reader<T>,
    pc: &e57::PointCloud,
    i: usize,
    kept: &[bool],
    several: bool,
    cols: &mut Columns,
) -> Result<(), IoError> {
    let fields: Vec<(usize, String, String, RecordDataType)> = pc
        .prototype
        .iter()
        .enumerate()
        .filter_map(|(k, r)| match &r.name {
            RecordName::Unknown { namespace, name } => Some((k, namespace.clone(), name.clone(), r.data_type.clone())),
            _ => None,
        })
        .collect();
    let normal_at = |n: &str| fields.iter().position(|f| f.1 == NORMALS_EXTENSION.0 && f.2 == n);
    let normals = match (normal_at("normalX"), normal_at("normalY"), normal_at("normalZ")) {
        (Some(a), Some(b), Some(c)) => Some([a, b, c]),
        _ => None,
    };
    let others: Vec<usize> = (0..fields.len())
        .filter(|f| normals.is_none_or(|n| !n.contains(f)) && fields[*f].1 != NORMALS_EXTENSION.0)
        .collect();
    let names: Vec<(String, RecordDataType)> =
        others.iter().map(|&f| (fields[f].2.clone(), fields[f].3.clone())).collect();
    let first = cols.world.len() == kept.iter().filter(|&&k| k).count();
    if several {
        // Columns of one cloud: every scan must bring the same fields, else none are kept.
        let same = first || names.iter().map(|n| &n.0).eq(cols.extra.iter().map(|e| &e.0));
        if !same || (first && names.is_empty() && normals.is_none()) {
            cols.extra.clear();
            cols.normals = None;
            return Ok(());
        }
    }
    if names.is_empty() && normals.is_none() {
        return Ok(());
    }
    if first {
        cols.extra = names.iter().map(|(n, t)| (n.clone(), t.clone(), Vec::new())).collect();
        cols.normals = normals.map(|_| Vec::new());
    }
    let raw = reader.pointcloud_raw(pc).map_err(|e| malformed(path, format!("scan {i}"), e))?;
    for (k, values) in raw.enumerate() {
        let values = values.map_err(|e| malformed(path, format!("scan {i}, record {k}"), e))?;
        if !kept.get(k).copied().unwrap_or(false) {
            continue;
        }
        let value = |f: usize| -> Result<f64, IoError> {
            let (at, _, name, t) = &fields[f];
            let v = values
                .get(*at)
                .ok_or_else(|| malformed(path, format!("scan {i}, record {k}"), format!("no `{name}`")))?;
            v.to_f64(t).map_err(|e| malformed(path, format!("scan {i}, record {k}, `{name}`"), e))
        };
        for (c, &f) in others.iter().enumerate() {
            let v = value(f)?;
            cols.extra[c].2.push(v);
        }
        if let (Some(n), Some(out)) = (normals, &mut cols.normals) {
            out.push([value(n[0])? as f32, value(n[1])? as f32, value(n[2])? as f32]);
        }
    }
    Ok(())
}

/// The attribute type of an extension field: integers by their range, floats by their width.
fn scalar_of(t: &RecordDataType) -> Scalar {
    match *t {
        RecordDataType::Integer { min, max } if min >= 0 && max <= 255 => Scalar::U8,
        RecordDataType::Integer { min, max } if min >= 0 && max <= 65535 => Scalar::U16,
        RecordDataType::Integer { min, max } if min >= i64::from(i32::MIN) && max <= i64::from(i32::MAX) => Scalar::I32,
        RecordDataType::Single { .. } => Scalar::F32,
        _ => Scalar::F64,
    }
}

fn into_cloud(cols: Columns, several: bool) -> Result<PointCloud, crate::geometry::cloud::CloudError> {
    let mut cloud = PointCloud::from_world(&cols.world, None)?;
    drop(cols.world);
    if let Some(n) =
        cols.normals.filter(|n| n.len() == cloud.len() && n.iter().all(|v| v.iter().all(|c| c.is_finite())))
    {
        cloud.set_normals(Some(n))?;
    }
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
    for (name, t, values) in cols.extra {
        if values.len() != cloud.len() || cloud.attribute(&name).is_some() {
            continue;
        }
        let scalar = scalar_of(&t);
        let mut data = Vec::with_capacity(values.len() * scalar.size());
        for v in values {
            scalar.encode_le(v, &mut data);
        }
        if let Some(a) = Attribute::from_le_bytes(name, scalar, data) {
            cloud.add_attribute(a)?;
        }
    }
    Ok(cloud)
}

/// The E57 field of an attribute: a standard field for `intensity`, `red`/`green`/`blue` (all
/// three), `row` and `column`, else a field of the sfcnet extension.
fn field_of(name: &str, has_rgb: bool) -> RecordName {
    match name {
        "intensity" => RecordName::Intensity,
        "red" if has_rgb => RecordName::ColorRed,
        "green" if has_rgb => RecordName::ColorGreen,
        "blue" if has_rgb => RecordName::ColorBlue,
        "row" => RecordName::RowIndex,
        "column" => RecordName::ColumnIndex,
        _ => RecordName::Unknown { namespace: SFCNET_EXTENSION.0.into(), name: name.into() },
    }
}

/// The E57 type of an attribute's values: integers with their type's range, floats as such.
fn data_type_of(s: Scalar) -> RecordDataType {
    let int = |min: i64, max: i64| RecordDataType::Integer { min, max };
    match s {
        Scalar::I8 => int(i8::MIN.into(), i8::MAX.into()),
        Scalar::U8 => int(0, u8::MAX.into()),
        Scalar::I16 => int(i16::MIN.into(), i16::MAX.into()),
        Scalar::U16 => int(0, u16::MAX.into()),
        Scalar::I32 => int(i32::MIN.into(), i32::MAX.into()),
        Scalar::U32 => int(0, u32::MAX.into()),
        Scalar::F32 => RecordDataType::F32,
        _ => RecordDataType::F64,
    }
}

/// Writes `cloud` as an E57 file of one scan: Cartesian coordinates in f64 (the cloud's own
/// coordinates, origin added, so far coordinates stay exact), the standard fields and the
/// extension fields described in the module documentation. The file's GUIDs are derived from
/// the cloud's contents, so the same cloud gives the same bytes.
///
/// # Errors
/// An OS error, or an attribute E57 cannot hold (named).
pub fn write_e57(path: &Path, cloud: &PointCloud) -> Result<(), IoError> {
    let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| write_e57_inner(path, cloud)));
    caught.unwrap_or_else(|_| {
        Err(IoError::Format { path: path.to_path_buf(), reason: "the E57 encoder failed on this cloud".into() })
    })
}

fn write_e57_inner(path: &Path, cloud: &PointCloud) -> Result<(), IoError> {
    let bad = |at: &str, e: &dyn std::fmt::Display| IoError::Format {
        path: path.to_path_buf(),
        reason: format!("{at}: {e}"),
    };
    let mut crc = crc32fast::Hasher::new();
    for p in cloud.positions() {
        for c in p {
            crc.update(&c.to_le_bytes());
        }
    }
    for o in cloud.origin() {
        crc.update(&o.to_le_bytes());
    }
    let guid = format!("sfcnet-{:08x}-{}", crc.finalize(), cloud.len());
    let has_rgb = ["red", "green", "blue"].iter().all(|n| cloud.attribute(n).is_some_and(|a| !a.scalar().is_float()));
    let mut prototype = vec![Record::CARTESIAN_X_F64, Record::CARTESIAN_Y_F64, Record::CARTESIAN_Z_F64];
    let mut columns: Vec<(&Attribute, RecordDataType)> = Vec::new();
    for a in cloud.attributes() {
        let name = field_of(a.name(), has_rgb);
        // Row and column indices are integers in E57; a float attribute of that name travels
        // as an extension field.
        let name = match (&name, a.scalar().is_float()) {
            (RecordName::RowIndex | RecordName::ColumnIndex, true) => {
                RecordName::Unknown { namespace: SFCNET_EXTENSION.0.into(), name: a.name().into() }
            }
            _ => name,
        };
        let data_type = data_type_of(a.scalar());
        prototype.push(Record { name, data_type: data_type.clone() });
        columns.push((a, data_type));
    }
    let normal_type = RecordDataType::F32;
    if cloud.normals().is_some() {
        for n in ["normalX", "normalY", "normalZ"] {
            let name = RecordName::Unknown { namespace: NORMALS_EXTENSION.0.into(), name: n.into() };
            prototype.push(Record { name, data_type: normal_type.clone() });
        }
    }
    let mut w = E57Writer::from_file(path, &guid).map_err(|e| bad("creating the file", &e))?;
    w.register_extension(Extension::new(SFCNET_EXTENSION.0, SFCNET_EXTENSION.1)).map_err(|e| bad("extension", &e))?;
    if cloud.normals().is_some() {
        w.register_extension(Extension::new(NORMALS_EXTENSION.0, NORMALS_EXTENSION.1))
            .map_err(|e| bad("extension", &e))?;
    }
    let mut pc = w.add_pointcloud(&format!("{guid}-scan0"), prototype).map_err(|e| bad("point fields", &e))?;
    for i in 0..cloud.len() {
        let p = cloud.world(i);
        let mut values: Vec<RecordValue> = p.iter().map(|&c| RecordValue::Double(c)).collect();
        for (a, t) in &columns {
            let v = a.get(i);
            values.push(match t {
                RecordDataType::Single { .. } => RecordValue::Single(v as f32),
                RecordDataType::Integer { .. } => RecordValue::Integer(v as i64),
                _ => RecordValue::Double(v),
            });
        }
        if let Some(n) = cloud.normals() {
            values.extend(n[i].iter().map(|&c| RecordValue::Single(c)));
        }
        pc.add_point(values).map_err(|e| bad(&format!("point {i}"), &e))?;
    }
    pc.finalize().map_err(|e| bad("closing the scan", &e))?;
    w.finalize().map_err(|e| bad("closing the file", &e))
}
