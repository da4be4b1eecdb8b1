//! ASPRS LAS 1.0–1.4 and LAZ through the `las` crate (its `laz` feature decodes LASzip).
//!
//! Reading keeps the header's integer grid ([`Quantization`]) and places the cloud in a local
//! frame about the centre of its points, snapped to that grid, so that writing it back with the
//! same grid gives the file's integers again for every point whose distance from that centre is
//! under 2²³ grid steps (8 km at 1 mm). The standard fields become attributes named
//! [`STANDARD_FIELDS`]; extra bytes described by the Extra Bytes VLR become attributes named as
//! in the file (`NormalX/Y/Z` become the normals).
//!
//! Writing maps those names back to the standard fields and writes every other attribute (the
//! detection's `sharp`, `sharpness`, `dx`, `dy`, `dz` among them) as LAS 1.4 extra bytes with
//! their descriptors, so laspy, PDAL and CloudCompare show them by name.

use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Seek};
use std::path::Path;

use las::point::Format as LasFormat;
use las::{Builder, PointDataBuilder, Reader, Transform, Vector, Version, Vlr, Writer};

use super::IoError;
use crate::geometry::cloud::{Attribute, PointCloud, Quantization, Scalar};

/// The attribute names that a LAS reader gives the standard fields, and that the writer maps
/// back: `intensity` (u16), `return_number`, `number_of_returns`, `classification` (u8),
/// `scan_angle` (f32, degrees), `user_data` (u8), `point_source_id` (u16), `gps_time` (f64),
/// `red`, `green`, `blue`, `nir` (u16), and the flags `synthetic`, `key_point`, `withheld`,
/// `overlap`, `scan_direction`, `edge_of_flight_line` (u8 0/1) and `scanner_channel` (u8),
/// which are read only when some point sets them.
pub const STANDARD_FIELDS: [&str; 19] = [
    "intensity",
    "return_number",
    "number_of_returns",
    "classification",
    "scan_angle",
    "user_data",
    "point_source_id",
    "gps_time",
    "red",
    "green",
    "blue",
    "nir",
    "synthetic",
    "key_point",
    "withheld",
    "overlap",
    "scan_direction",
    "edge_of_flight_line",
    "scanner_channel",
];

/// Names under which normals travel as extra bytes (PDAL's dimension names).
const NORMAL_NAMES: [&str; 3] = ["NormalX", "NormalY", "NormalZ"];

/// Points decoded per batch: bounds the reader's working memory whatever the header claims.
const BATCH: u64 = 1 << 18;

/// Options of [`write_las`]; `Default` gives LAS 1.4, the cloud's own grid (or one chosen from
/// its extent), and no classification change.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LasWriteOptions {
    /// LASzip compression (chosen from the `.laz` extension by [`super::write_cloud`]).
    pub compress: bool,
    /// LAS minor version, 2, 3 or 4 (`None`: 4).
    pub minor_version: Option<u8>,
    /// Grid step per axis (PDAL's `scale_x/y/z`); `None`: the cloud's, else 10⁻⁷ of its extent
    /// rounded down to a power of ten.
    pub scale: Option<[f64; 3]>,
    /// Grid offset per axis (PDAL's `offset_x/y/z`); `None`: the cloud's, else its rounded centre.
    pub offset: Option<[f64; 3]>,
    /// Classification code given to points whose `sharp` attribute is 1 (PDAL's "classify,
    /// don't drop"); the others keep theirs.
    pub classify_sharp: Option<u8>,
}

impl LasWriteOptions {
    /// These options for a write to `path`: compressed when the extension is `.laz`.
    pub fn for_path(self, path: &Path) -> LasWriteOptions {
        let laz = path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("laz"));
        LasWriteOptions { compress: self.compress || laz, ..self }
    }
}

fn malformed(path: &Path, at: impl Into<String>, reason: impl ToString) -> IoError {
    IoError::Malformed { path: path.to_path_buf(), at: at.into(), reason: reason.to_string() }
}

fn os(path: &Path, source: std::io::Error) -> IoError {
    IoError::Os { path: path.to_path_buf(), source }
}

/// The raw header fields that say where the points are, read directly so that a lying point
/// count or offset is caught before the `las` crate sizes anything from it.
struct Layout {
    offset_to_points: u64,
    record_len: u64,
    count: u64,
    compressed: bool,
}

fn read_layout(path: &Path, file: &mut File) -> Result<Layout, IoError> {
    let mut head = vec![0u8; 375];
    let got = read_up_to(file, &mut head).map_err(|e| os(path, e))?;
    head.truncate(got);
    file.rewind().map_err(|e| os(path, e))?;
    if got < 227 || &head[..4] != b"LASF" {
        return Err(malformed(path, "header", "not a LAS file (no `LASF` signature, or shorter than a LAS header)"));
    }
    let u16_at = |o: usize| u16::from_le_bytes([head[o], head[o + 1]]) as u64;
    let u32_at = |o: usize| u32::from_le_bytes(head[o..o + 4].try_into().unwrap_or([0; 4])) as u64;
    let minor = head[25];
    let format = head[104];
    let mut count = u32_at(107);
    if minor >= 4 && got >= 255 {
        let wide = u64::from_le_bytes(head[247..255].try_into().unwrap_or([0; 8]));
        if wide != 0 {
            count = wide;
        }
    }
    Ok(Layout {
        offset_to_points: u32_at(96),
        record_len: u16_at(105),
        count,
        compressed: format & 0x80 != 0 || format & 0x40 != 0,
    })
}

fn read_up_to(file: &mut File, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match file.read(&mut buf[n..])? {
            0 => break,
            k => n += k,
        }
    }
    Ok(n)
}

/// One Extra Bytes descriptor (LAS 1.4 R15, table 24), reduced to what decoding needs.
#[derive(Debug, Clone)]
struct ExtraDim {
    name: String,
    /// Byte offset inside the point's extra bytes.
    start: usize,
    /// `None` for undocumented bytes (data type 0): skipped.
    kind: Option<ExtraKind>,
    size: usize,
    scale: Option<f64>,
    offset: Option<f64>,
}

impl ExtraDim {
    /// The value of this dimension in a point's extra bytes, scaled and offset (NaN for
    /// undocumented bytes).
    fn value(&self, bytes: &[u8]) -> f64 {
        self.kind.map_or(f64::NAN, |k| {
            k.decode(&bytes[self.start..self.start + self.size]) * self.scale.unwrap_or(1.0)
                + self.offset.unwrap_or(0.0)
        })
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum ExtraKind {
    U8,
    I8,
    U16,
    I16,
    U32,
    I32,
    U64,
    I64,
    F32,
    F64,
}

impl ExtraKind {
    fn from_code(code: u8) -> Option<ExtraKind> {
        use ExtraKind::*;
        [
            None,
            Some(U8),
            Some(I8),
            Some(U16),
            Some(I16),
            Some(U32),
            Some(I32),
            Some(U64),
            Some(I64),
            Some(F32),
            Some(F64),
        ]
        .get(code as usize)
        .copied()
        .flatten()
    }

    fn size(self) -> usize {
        use ExtraKind::*;
        match self {
            U8 | I8 => 1,
            U16 | I16 => 2,
            U32 | I32 | F32 => 4,
            U64 | I64 | F64 => 8,
        }
    }

    fn code(self) -> u8 {
        use ExtraKind::*;
        match self {
            U8 => 1,
            I8 => 2,
            U16 => 3,
            I16 => 4,
            U32 => 5,
            I32 => 6,
            U64 => 7,
            I64 => 8,
            F32 => 9,
            F64 => 10,
        }
    }

    /// The cloud scalar the values keep (64-bit integers become f64: exact below 2⁵³).
    fn scalar(self) -> Scalar {
        use ExtraKind::*;
        match self {
            U8 => Scalar::U8,
            I8 => Scalar::I8,
            U16 => Scalar::U16,
            I16 => Scalar::I16,
            U32 => Scalar::U32,
            I32 => Scalar::I32,
            F32 => Scalar::F32,
            U64 | I64 | F64 => Scalar::F64,
        }
    }

    fn of_scalar(s: Scalar) -> ExtraKind {
        match s {
            Scalar::U8 => ExtraKind::U8,
            Scalar::I8 => ExtraKind::I8,
            Scalar::U16 => ExtraKind::U16,
            Scalar::I16 => ExtraKind::I16,
            Scalar::U32 => ExtraKind::U32,
            Scalar::I32 => ExtraKind::I32,
            Scalar::F32 => ExtraKind::F32,
            Scalar::F64 => ExtraKind::F64,
        }
    }

    fn decode(self, b: &[u8]) -> f64 {
        use ExtraKind::*;
        match self {
            U64 => u64::from_le_bytes(b.try_into().unwrap_or([0; 8])) as f64,
            I64 => i64::from_le_bytes(b.try_into().unwrap_or([0; 8])) as f64,
            _ => self.scalar().decode_le(b),
        }
    }
}

const DESCRIPTOR_LEN: usize = 192;

fn parse_extra_dims(path: &Path, vlr: &Vlr, available: usize) -> Result<Vec<ExtraDim>, IoError> {
    let at = "Extra Bytes VLR";
    if !vlr.data.len().is_multiple_of(DESCRIPTOR_LEN) {
        return Err(malformed(
            path,
            at,
            format!("{} bytes is not a whole number of 192-byte descriptors", vlr.data.len()),
        ));
    }
    let mut dims = Vec::new();
    let mut start = 0usize;
    for (k, d) in vlr.data.chunks_exact(DESCRIPTOR_LEN).enumerate() {
        let code = d[2];
        let options = d[3];
        let raw_name = &d[4..36];
        let name_len = raw_name.iter().position(|&b| b == 0).unwrap_or(32);
        let name = String::from_utf8_lossy(&raw_name[..name_len]).trim().to_string();
        let (kind, size) = match code {
            0 => (None, options as usize),
            1..=10 => {
                let kind = ExtraKind::from_code(code);
                (kind, kind.map_or(0, ExtraKind::size))
            }
            _ => {
                return Err(malformed(
                    path,
                    format!("{at}, descriptor {k} (`{name}`)"),
                    format!("data type {code} is not supported (deprecated array types 11-30 or reserved)"),
                ));
            }
        };
        let f64_at = |o: usize| f64::from_le_bytes(d[o..o + 8].try_into().unwrap_or([0; 8]));
        let scale = (options & 0x08 != 0).then(|| f64_at(112));
        let offset = (options & 0x10 != 0).then(|| f64_at(136));
        if start + size > available {
            return Err(malformed(
                path,
                format!("{at}, descriptor {k} (`{name}`)"),
                format!("describes bytes {start}..{} but each point has {available} extra bytes", start + size),
            ));
        }
        if name.is_empty() && kind.is_some() {
            return Err(malformed(path, format!("{at}, descriptor {k}"), "a typed extra dimension has no name"));
        }
        dims.push(ExtraDim { name, start, kind, size, scale, offset });
        start += size;
    }
    Ok(dims)
}

/// Reads a LAS or LAZ file, every point and attribute, in batches of 2¹⁸ points.
///
/// # Errors
/// [`IoError`] naming the file and the place: the header, a VLR, or the point where the data end
/// or stop decoding.
pub fn read_las(path: &Path) -> Result<PointCloud, IoError> {
    let mut las = open_las(path)?;
    let total = las.total;
    let progress = crate::progress::bar(total, "reading LAS", total < 1_000_000);
    let mut ints: Vec<[i32; 3]> = Vec::new();
    let mut cols = Columns::new(&las.format, &las.extra);
    let layout = layout_of(&las.format);
    while las.done < total {
        las.next_batch(path, total - las.done, |rec, extra| {
            ints.push([i32_at(rec, 0), i32_at(rec, 4), i32_at(rec, 8)]);
            cols.push(rec, &layout, extra);
        })?;
        progress.set_position(las.done);
    }
    progress.finish_and_clear();
    if ints.is_empty() {
        return Ok(PointCloud::default());
    }
    let origin = grid_origin(&ints, las.grid);
    let cloud = cloud_at_origin(&ints, las.grid, origin).map_err(|e| malformed(path, "point data", e))?;
    drop(ints);
    let schema = cols.schema();
    cols.into_cloud(cloud, &las.extra, &schema).map_err(|e| malformed(path, "point data", e))
}

/// The number of points the header of LAS/LAZ file `path` declares (read from the header
/// alone).
///
/// # Errors
/// An unreadable file, or one that is not LAS.
pub fn las_point_count(path: &Path) -> Result<u64, IoError> {
    let mut file = File::open(path).map_err(|e| os(path, e))?;
    Ok(read_layout(path, &mut file)?.count)
}

/// An opened LAS/LAZ file: its decoder, what the header says about the points, and how many
/// have been decoded.
struct OpenLas {
    reader: Reader,
    batch: las::PointData,
    format: LasFormat,
    grid: Quantization,
    extra: Vec<ExtraDim>,
    total: u64,
    done: u64,
    /// Points per decoded batch: its bytes stay under 64 MiB whatever the record length.
    batch_points: u64,
}

/// Opens `path` and checks its header (signature, where the points start, that an
/// uncompressed file holds as many records as it declares, the grid, the Extra Bytes VLR).
fn open_las(path: &Path) -> Result<OpenLas, IoError> {
    let mut file = File::open(path).map_err(|e| os(path, e))?;
    let layout = read_layout(path, &mut file)?;
    let file_len = file.metadata().map_err(|e| os(path, e))?.len();
    if layout.offset_to_points > file_len {
        return Err(malformed(
            path,
            "header",
            format!("the point data start at byte {} but the file has {file_len} bytes", layout.offset_to_points),
        ));
    }
    if !layout.compressed {
        let need = layout.count.saturating_mul(layout.record_len);
        if need > file_len - layout.offset_to_points {
            return Err(malformed(
                path,
                "header",
                format!(
                    "the header declares {} points of {} bytes but only {} bytes follow the header (truncated or wrong count)",
                    layout.count,
                    layout.record_len,
                    file_len - layout.offset_to_points
                ),
            ));
        }
    }
    let reader = guard(path, "header", || Reader::new(BufReader::new(file)))?;
    let header = reader.header().clone();
    let format = *header.point_format();
    let t = header.transforms();
    let grid = Quantization { scale: [t.x.scale, t.y.scale, t.z.scale], offset: [t.x.offset, t.y.offset, t.z.offset] };
    if !grid.scale.iter().all(|s| s.is_finite() && *s > 0.0) || !grid.offset.iter().all(|o| o.is_finite()) {
        return Err(malformed(
            path,
            "header",
            format!("scale {:?} and offset {:?} must be finite, scale > 0", grid.scale, grid.offset),
        ));
    }
    let extra = match header.all_vlrs().find(|v| v.user_id.trim_end_matches('\0') == "LASF_Spec" && v.record_id == 4) {
        Some(v) => parse_extra_dims(path, v, format.extra_bytes as usize)?,
        None => Vec::new(),
    };
    let total = header.number_of_points();
    let batch = PointDataBuilder::new().for_header(&header).build();
    let batch_points = BATCH.min((64 << 20) / u64::from(format.len().max(1))).max(1);
    Ok(OpenLas { reader, batch, format, grid, extra, total, done: 0, batch_points })
}

impl OpenLas {
    /// Decodes the next batch of at most `max` points and hands `f` each raw record.
    fn next_batch(&mut self, path: &Path, max: u64, mut f: impl FnMut(&[u8], &[ExtraDim])) -> Result<u64, IoError> {
        let (done, total) = (self.done, self.total);
        let want = self.batch_points.min(max).min(total - done);
        let batch = &mut self.batch;
        let reader = &mut self.reader;
        let n = guard(path, &format!("point {done}"), || reader.fill_points(want, batch))?;
        if n == 0 && want > 0 {
            return Err(malformed(
                path,
                format!("point {done}"),
                format!("the data end after {done} of {total} points"),
            ));
        }
        let len = batch.record_len();
        for rec in batch.raw_bytes().chunks_exact(len) {
            f(rec, &self.extra);
        }
        self.done += n;
        Ok(n)
    }
}

/// What every chunk of a streamed file must agree on, decided from the whole file: which flag
/// attributes exist (those some point sets) and whether the normals are kept (all finite).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Schema {
    flags: [bool; 7],
    normals: bool,
}

/// A LAS or LAZ file read in chunks, for clouds too large to hold ([`read_las`] reads the
/// whole file at once). Opening reads the file once for what the chunks must agree on (the
/// integer bounding box, which places the local frame's origin, which flags are set, whether
/// normals are finite), so that every chunk has the origin, grid and attributes that
/// [`read_las`] gives the whole file, and its points are those points exactly.
pub struct LasChunks {
    path: std::path::PathBuf,
    las: OpenLas,
    layout: RecordLayout,
    origin: [f64; 3],
    int_bounds: Option<([i32; 3], [i32; 3])>,
    schema: Schema,
}

impl LasChunks {
    /// Opens `path` and reads it once through (with a progress bar unless `quiet`).
    ///
    /// # Errors
    /// As [`read_las`].
    pub fn open(path: &Path, quiet: bool) -> Result<LasChunks, IoError> {
        let mut las = open_las(path)?;
        let layout = layout_of(&las.format);
        let total = las.total;
        // The dimension that becomes each normal component is the last of that name, as in
        // `Columns::into_cloud`.
        let last =
            |n: &str| (0..las.extra.len()).rev().find(|&k| las.extra[k].kind.is_some() && las.extra[k].name == n);
        let normal_dims: Vec<usize> = NORMAL_NAMES.iter().filter_map(|n| last(n)).collect();
        let has_normals = normal_dims.len() == NORMAL_NAMES.len();
        let mut schema = Schema { flags: [false; 7], normals: has_normals };
        let mut bounds: Option<([i32; 3], [i32; 3])> = None;
        let progress = crate::progress::bar(total, "scanning LAS", quiet);
        while las.done < total {
            las.next_batch(path, total - las.done, |rec, extra| {
                let p = [i32_at(rec, 0), i32_at(rec, 4), i32_at(rec, 8)];
                let (lo, hi) = bounds.get_or_insert((p, p));
                for a in 0..3 {
                    lo[a] = lo[a].min(p[a]);
                    hi[a] = hi[a].max(p[a]);
                }
                for (set, v) in schema.flags.iter_mut().zip(record_flags(rec, &layout)) {
                    *set |= v != 0;
                }
                if schema.normals {
                    let bytes = &rec[layout.extra..];
                    schema.normals = normal_dims.iter().all(|&k| (extra[k].value(bytes) as f32).is_finite());
                }
            })?;
            progress.set_position(las.done);
        }
        progress.finish_and_clear();
        let origin = match bounds {
            Some((lo, hi)) => origin_of_int_bounds(lo, hi, las.grid),
            None => [0.0; 3],
        };
        let las = open_las(path)?;
        Ok(LasChunks { path: path.to_path_buf(), las, layout, origin, int_bounds: bounds, schema })
    }

    /// Number of points the file holds.
    pub fn len(&self) -> u64 {
        self.las.total
    }

    /// Whether the file holds no point.
    pub fn is_empty(&self) -> bool {
        self.las.total == 0
    }

    /// The file's integer grid.
    pub fn quantization(&self) -> Quantization {
        self.las.grid
    }

    /// The local frame's origin that every chunk's positions are relative to.
    pub fn origin(&self) -> [f64; 3] {
        self.origin
    }

    /// The bounding box of every point's local f32 position (the same as the whole cloud's
    /// [`PointCloud::bounds`]), or `None` for an empty file.
    pub fn bounds(&self) -> Option<([f32; 3], [f32; 3])> {
        // The local position is monotone in the integer coordinate, so the extremes map to the
        // extremes.
        let (lo, hi) = self.int_bounds?;
        let local = |p: [i32; 3]| local_position(&p, self.las.grid, self.origin);
        Some((local(lo), local(hi)))
    }

    /// Starts again at the first point.
    ///
    /// # Errors
    /// As [`read_las`].
    pub fn rewind(&mut self) -> Result<(), IoError> {
        self.las = open_las(&self.path)?;
        Ok(())
    }

    /// The next chunk of at most `max` points (`None` after the last), as a cloud with the
    /// whole file's origin, grid and attributes.
    ///
    /// # Errors
    /// As [`read_las`].
    pub fn next_chunk(&mut self, max: usize) -> Result<Option<PointCloud>, IoError> {
        let left = self.las.total - self.las.done;
        if left == 0 {
            return Ok(None);
        }
        let want = (max.max(1) as u64).min(left);
        let mut ints: Vec<[i32; 3]> = Vec::with_capacity(want as usize);
        let mut cols = Columns::new(&self.las.format, &self.las.extra);
        let end = self.las.done + want;
        while self.las.done < end {
            let layout = &self.layout;
            self.las.next_batch(&self.path, end - self.las.done, |rec, extra| {
                ints.push([i32_at(rec, 0), i32_at(rec, 4), i32_at(rec, 8)]);
                cols.push(rec, layout, extra);
            })?;
        }
        let path = &self.path;
        let at = format!("points {}..{end}", end - want);
        let cloud = cloud_at_origin(&ints, self.las.grid, self.origin).map_err(|e| malformed(path, at.clone(), e))?;
        cols.into_cloud(cloud, &self.las.extra, &self.schema).map_err(|e| malformed(path, at, e)).map(Some)
    }
}

fn i32_at(b: &[u8], o: usize) -> i32 {
    i32::from_le_bytes([b[o], b[o + 1], b[o + 2], b[o + 3]])
}

fn i16_at(b: &[u8], o: usize) -> i16 {
    i16::from_le_bytes([b[o], b[o + 1]])
}

fn u16_at(b: &[u8], o: usize) -> u16 {
    u16::from_le_bytes([b[o], b[o + 1]])
}

/// Where the optional fields of a point record sit (LAS 1.4 R15, tables 7-17).
struct RecordLayout {
    extended: bool,
    gps: Option<usize>,
    rgb: Option<usize>,
    nir: Option<usize>,
    /// Start of the extra bytes.
    extra: usize,
    /// Length without the extra bytes.
    base: usize,
}

fn layout_of(f: &LasFormat) -> RecordLayout {
    let mut o = if f.is_extended { 22 } else { 20 };
    let gps = f.has_gps_time.then(|| {
        o += 8;
        o - 8
    });
    let rgb = f.has_color.then(|| {
        o += 6;
        o - 6
    });
    let nir = f.has_nir.then(|| {
        o += 2;
        o - 2
    });
    if f.has_waveform {
        o += 29;
    }
    RecordLayout { extended: f.is_extended, gps, rgb, nir, extra: o, base: o }
}

/// Runs a `las` call, turning its errors and (defensively) its panics into located errors.
fn guard<T>(path: &Path, at: &str, f: impl FnOnce() -> las::Result<T>) -> Result<T, IoError> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(malformed(path, at, e)),
        Err(_) => Err(malformed(path, at, "the LAS decoder failed on malformed data")),
    }
}

/// The local frame's origin for integer coordinates `ints` on `grid`: the grid-snapped centre
/// of their bounding box.
fn grid_origin(ints: &[[i32; 3]], grid: Quantization) -> [f64; 3] {
    let (mut lo, mut hi) = (ints[0], ints[0]);
    for p in ints {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    origin_of_int_bounds(lo, hi, grid)
}

/// [`grid_origin`] from the integer bounding box.
fn origin_of_int_bounds(lo: [i32; 3], hi: [i32; 3], grid: Quantization) -> [f64; 3] {
    let world = |a: usize, n: i32| grid.offset[a] + grid.scale[a] * n as f64;
    let lo_w: [f64; 3] = std::array::from_fn(|a| world(a, lo[a]));
    let hi_w: [f64; 3] = std::array::from_fn(|a| world(a, hi[a]));
    crate::geometry::cloud::origin_for_bounds(lo_w, hi_w, Some(&grid))
}

/// The local f32 position of integer coordinates `p` on `grid` about `origin`.
fn local_position(p: &[i32; 3], grid: Quantization, origin: [f64; 3]) -> [f32; 3] {
    std::array::from_fn(|a| (grid.offset[a] + grid.scale[a] * p[a] as f64 - origin[a]) as f32)
}

/// A cloud of integer coordinates `ints` on `grid`, held about `origin`.
fn cloud_at_origin(
    ints: &[[i32; 3]],
    grid: Quantization,
    origin: [f64; 3],
) -> Result<PointCloud, crate::geometry::cloud::CloudError> {
    let local = ints.iter().map(|p| local_position(p, grid, origin)).collect();
    let mut cloud = PointCloud::try_new(local)?;
    cloud.set_origin(origin)?;
    cloud.set_quantization(Some(grid));
    Ok(cloud)
}

/// Per-point attribute columns gathered while reading.
struct Columns {
    intensity: Vec<u16>,
    return_number: Vec<u8>,
    number_of_returns: Vec<u8>,
    classification: Vec<u8>,
    scan_angle: Vec<f32>,
    user_data: Vec<u8>,
    point_source_id: Vec<u16>,
    gps_time: Option<Vec<f64>>,
    rgb: Option<[Vec<u16>; 3]>,
    nir: Option<Vec<u16>>,
    flags: [Vec<u8>; 7],
    extra: Vec<Vec<u8>>,
}

const FLAG_NAMES: [&str; 7] =
    ["synthetic", "key_point", "withheld", "overlap", "scan_direction", "edge_of_flight_line", "scanner_channel"];

impl Columns {
    fn new(format: &LasFormat, extra: &[ExtraDim]) -> Self {
        Columns {
            intensity: Vec::new(),
            return_number: Vec::new(),
            number_of_returns: Vec::new(),
            classification: Vec::new(),
            scan_angle: Vec::new(),
            user_data: Vec::new(),
            point_source_id: Vec::new(),
            gps_time: format.has_gps_time.then(Vec::new),
            rgb: format.has_color.then(Default::default),
            nir: format.has_nir.then(Vec::new),
            flags: Default::default(),
            extra: vec![Vec::new(); extra.len()],
        }
    }

    /// Decodes one raw record (LAS 1.4 R15, tables 7-17) into the columns.
    fn push(&mut self, rec: &[u8], at: &RecordLayout, extra: &[ExtraDim]) {
        self.intensity.push(u16_at(rec, 12));
        if at.extended {
            self.return_number.push(rec[14] & 0x0f);
            self.number_of_returns.push(rec[14] >> 4);
            self.classification.push(rec[16]);
            self.scan_angle.push((f64::from(i16_at(rec, 18)) * 0.006) as f32);
            self.user_data.push(rec[17]);
            self.point_source_id.push(u16_at(rec, 20));
        } else {
            self.return_number.push(rec[14] & 7);
            self.number_of_returns.push((rec[14] >> 3) & 7);
            self.classification.push(rec[15] & 0x1f);
            self.scan_angle.push(f32::from(rec[16] as i8));
            self.user_data.push(rec[17]);
            self.point_source_id.push(u16_at(rec, 18));
        }
        let flags = record_flags(rec, at);
        if let (Some(g), Some(o)) = (&mut self.gps_time, at.gps) {
            g.push(f64::from_le_bytes(rec[o..o + 8].try_into().unwrap_or([0; 8])));
        }
        if let (Some(rgb), Some(o)) = (&mut self.rgb, at.rgb) {
            for (c, col) in rgb.iter_mut().enumerate() {
                col.push(u16_at(rec, o + 2 * c));
            }
        }
        if let (Some(n), Some(o)) = (&mut self.nir, at.nir) {
            n.push(u16_at(rec, o));
        }
        for (col, v) in self.flags.iter_mut().zip(flags) {
            col.push(v);
        }
        let bytes = &rec[at.extra..];
        for (col, d) in self.extra.iter_mut().zip(extra) {
            let Some(kind) = d.kind else { continue };
            let raw = &bytes[d.start..d.start + d.size];
            if d.scale.is_none() && d.offset.is_none() && kind.scalar() != Scalar::F64 {
                col.extend_from_slice(raw);
            } else {
                col.extend_from_slice(&d.value(bytes).to_le_bytes());
            }
        }
    }

    /// The schema of these columns alone: the flags some point sets (normals are kept when
    /// [`Columns::into_cloud`] finds them all finite).
    fn schema(&self) -> Schema {
        Schema { flags: std::array::from_fn(|k| self.flags[k].iter().any(|&v| v != 0)), normals: true }
    }

    fn into_cloud(
        self,
        mut cloud: PointCloud,
        extra: &[ExtraDim],
        schema: &Schema,
    ) -> Result<PointCloud, crate::geometry::cloud::CloudError> {
        let u16s = |v: Vec<u16>| v.into_iter().flat_map(u16::to_le_bytes).collect::<Vec<u8>>();
        fn add(
            cloud: &mut PointCloud,
            name: &str,
            scalar: Scalar,
            data: Vec<u8>,
        ) -> Result<(), crate::geometry::cloud::CloudError> {
            match Attribute::from_le_bytes(name, scalar, data) {
                Some(a) => cloud.add_attribute(a),
                None => Ok(()),
            }
        }
        add(&mut cloud, "intensity", Scalar::U16, u16s(self.intensity))?;
        add(&mut cloud, "return_number", Scalar::U8, self.return_number)?;
        add(&mut cloud, "number_of_returns", Scalar::U8, self.number_of_returns)?;
        add(&mut cloud, "classification", Scalar::U8, self.classification)?;
        add(&mut cloud, "scan_angle", Scalar::F32, self.scan_angle.into_iter().flat_map(f32::to_le_bytes).collect())?;
        add(&mut cloud, "user_data", Scalar::U8, self.user_data)?;
        add(&mut cloud, "point_source_id", Scalar::U16, u16s(self.point_source_id))?;
        if let Some(g) = self.gps_time {
            add(&mut cloud, "gps_time", Scalar::F64, g.into_iter().flat_map(f64::to_le_bytes).collect())?;
        }
        if let Some([r, g, b]) = self.rgb {
            add(&mut cloud, "red", Scalar::U16, u16s(r))?;
            add(&mut cloud, "green", Scalar::U16, u16s(g))?;
            add(&mut cloud, "blue", Scalar::U16, u16s(b))?;
        }
        if let Some(n) = self.nir {
            add(&mut cloud, "nir", Scalar::U16, u16s(n))?;
        }
        for ((name, col), set) in FLAG_NAMES.iter().zip(self.flags).zip(schema.flags) {
            if set {
                add(&mut cloud, name, Scalar::U8, col)?;
            }
        }
        let mut normals: [Option<Vec<u8>>; 3] = Default::default();
        for (d, col) in extra.iter().zip(self.extra) {
            let Some(kind) = d.kind else { continue };
            let scalar = if d.scale.is_none() && d.offset.is_none() { kind.scalar() } else { Scalar::F64 };
            if let Some(axis) = NORMAL_NAMES.iter().position(|n| *n == d.name) {
                let Some(a) = Attribute::from_le_bytes(d.name.clone(), scalar, col) else { continue };
                normals[axis] = Some(a.to_f64().into_iter().flat_map(|v| (v as f32).to_le_bytes()).collect());
                continue;
            }
            if cloud.attribute(&d.name).is_some() {
                continue;
            }
            add(&mut cloud, &d.name, scalar, col)?;
        }
        if let ([Some(x), Some(y), Some(z)], true) = (&normals, schema.normals) {
            let f = |b: &[u8], i: usize| f32::from_le_bytes(b[4 * i..4 * i + 4].try_into().unwrap_or([0; 4]));
            let n: Vec<[f32; 3]> = (0..cloud.len()).map(|i| [f(x, i), f(y, i), f(z, i)]).collect();
            if n.iter().all(|v| v.iter().all(|c| c.is_finite())) {
                cloud.set_normals(Some(n))?;
            }
        }
        Ok(cloud)
    }
}

/// The flags of one raw record, in [`FLAG_NAMES`] order.
fn record_flags(rec: &[u8], at: &RecordLayout) -> [u8; 7] {
    if at.extended {
        let b = rec[15];
        [b & 1, (b >> 1) & 1, (b >> 2) & 1, (b >> 3) & 1, (b >> 6) & 1, b >> 7, (b >> 4) & 3]
    } else {
        let (a, b) = (rec[14], rec[15]);
        [(b >> 5) & 1, (b >> 6) & 1, b >> 7, 0, (a >> 6) & 1, a >> 7, 0]
    }
}

/// How each attribute of a cloud is written.
enum Slot<'a> {
    Standard(&'a str, &'a Attribute),
    Extra(&'a Attribute, ExtraKind),
}

fn is_standard(name: &str) -> bool {
    STANDARD_FIELDS.contains(&name)
}

/// The grid a writer uses: explicit options, else the cloud's own, else one from the extent.
fn write_grid(cloud: &PointCloud, options: &LasWriteOptions) -> Quantization {
    let (lo, hi) = world_bounds(cloud);
    las_grid(options, cloud.quantization(), lo, hi)
}

fn world_bounds(cloud: &PointCloud) -> ([f64; 3], [f64; 3]) {
    let (lo, hi) = cloud.bounds().unwrap_or(([0.0; 3], [0.0; 3]));
    let o = cloud.origin();
    (std::array::from_fn(|a| o[a] + lo[a] as f64), std::array::from_fn(|a| o[a] + hi[a] as f64))
}

/// Writes a cloud as LAS (or LAZ with `options.compress`): LAS 1.4 point format 6, 7 with
/// colour, 8 with near infrared (formats 0-3 for LAS 1.2/1.3), standard fields from the
/// attributes named in [`STANDARD_FIELDS`] (integer fields from integer attributes only; u8
/// colours widened ×257), normals and every other attribute as extra bytes (named `NAME_extra`
/// when NAME is a standard field's, e.g. an E57 scan's float intensity).
///
/// # Errors
/// An attribute value out of its LAS field's range, a coordinate off the grid's i32 range, an
/// attribute name over 32 bytes, or an OS error; each names the attribute or point.
pub fn write_las(path: &Path, cloud: &PointCloud, options: &LasWriteOptions) -> Result<(), IoError> {
    let mut w = LasChunkWriter::create(path, cloud, write_grid(cloud, options), options)?;
    w.write(cloud)?;
    w.close()
}

/// A LAS or LAZ file written chunk by chunk ([`write_las`] writes a whole cloud): the header
/// from the first chunk's attributes and the grid given, then any number of chunks with the same
/// attributes, then [`LasChunkWriter::close`], which writes the bounds and counts.
pub struct LasChunkWriter {
    path: std::path::PathBuf,
    /// `None` once closed.
    writer: Option<Writer<BufWriter<File>>>,
    format: LasFormat,
    layout: RecordLayout,
    record_len: usize,
    grid: Quantization,
    extended: bool,
    classify_sharp: Option<u8>,
    /// The extra dimensions' descriptors, which every chunk's attributes must give again.
    descriptors: Vec<u8>,
    format_id: u8,
    written: u64,
}

impl LasChunkWriter {
    /// Creates `path` for clouds with the attributes of `schema` (its points are not written),
    /// on `grid`.
    ///
    /// # Errors
    /// As [`write_las`].
    pub fn create(
        path: &Path,
        schema: &PointCloud,
        grid: Quantization,
        options: &LasWriteOptions,
    ) -> Result<LasChunkWriter, IoError> {
        let bad = |at: String, reason: String| IoError::Format {
            path: path.to_path_buf(),
            reason: format!("{at}: {reason}"),
        };
        let minor = options.minor_version.unwrap_or(4);
        if !(2..=4).contains(&minor) {
            return Err(bad("minor_version".into(), format!("{minor} is not 2, 3 or 4")));
        }
        let extended = minor == 4;
        let plan = plan_las(schema, extended).map_err(|(at, reason)| bad(at, reason))?;
        if !grid.scale.iter().all(|s| s.is_finite() && *s > 0.0) || !grid.offset.iter().all(|o| o.is_finite()) {
            return Err(bad(
                "scale/offset".into(),
                format!("scale {:?} must be positive, offset {:?} finite", grid.scale, grid.offset),
            ));
        }
        let LasPlan { format_id, descriptors, extra_len, .. } = plan;
        let mut format = LasFormat::new(format_id).map_err(|e| bad("point format".into(), e.to_string()))?;
        format.extra_bytes = u16::try_from(extra_len)
            .map_err(|_| bad("extra bytes".into(), format!("{extra_len} bytes per point is over 65535")))?;
        format.is_compressed = options.compress;
        let max_class = if extended { 255.0 } else { 31.0 };
        if let Some(c) = options.classify_sharp
            && f64::from(c) > max_class
        {
            return Err(bad("classify_sharp".into(), format!("code {c} is over {max_class} for LAS 1.{minor}")));
        }
        let mut builder = Builder::from((1, minor));
        builder.point_format = format;
        builder.transforms = Vector {
            x: Transform { scale: grid.scale[0], offset: grid.offset[0] },
            y: Transform { scale: grid.scale[1], offset: grid.offset[1] },
            z: Transform { scale: grid.scale[2], offset: grid.offset[2] },
        };
        builder.generating_software = format!("sfcnet {}", env!("CARGO_PKG_VERSION"));
        builder.system_identifier = "sfcnet".into();
        if !descriptors.is_empty() {
            builder.vlrs.push(Vlr {
                user_id: "LASF_Spec".into(),
                record_id: 4,
                description: "Extra Bytes".into(),
                data: descriptors.clone(),
            });
        }
        builder.version = Version::new(1, minor);
        let header = builder.into_header().map_err(|e| bad("header".into(), e.to_string()))?;
        let file = File::create(path).map_err(|e| os(path, e))?;
        let writer = Writer::new(BufWriter::new(file), header).map_err(|e| bad("header".into(), e.to_string()))?;
        let layout = layout_of(&format);
        let record_len = layout.base + extra_len;
        Ok(LasChunkWriter {
            path: path.to_path_buf(),
            writer: Some(writer),
            format,
            layout,
            record_len,
            grid,
            extended,
            classify_sharp: options.classify_sharp,
            descriptors,
            format_id,
            written: 0,
        })
    }

    /// Appends the points of `cloud`, whose attributes must be those the writer was created
    /// for.
    ///
    /// # Errors
    /// Other attributes than the first chunk's, or as [`write_las`] (a point is named by its
    /// index in the file).
    pub fn write(&mut self, cloud: &PointCloud) -> Result<(), IoError> {
        let path = self.path.clone();
        let bad =
            |at: String, reason: String| IoError::Format { path: path.clone(), reason: format!("{at}: {reason}") };
        let plan = plan_las(cloud, self.extended).map_err(|(at, reason)| bad(at, reason))?;
        if plan.format_id != self.format_id || plan.descriptors != self.descriptors {
            return Err(bad(
                format!("point {}", self.written),
                "this chunk's attributes differ from the first chunk's".into(),
            ));
        }
        let (grid, layout, record_len) = (self.grid, &self.layout, self.record_len);
        let sharp = cloud.attribute("sharp");
        let max_class = if self.extended { 255.0 } else { 31.0 };
        let origin = cloud.origin();
        let written = self.written;
        let writer =
            self.writer.as_mut().ok_or_else(|| bad(format!("point {written}"), "the file is closed".into()))?;
        let transforms = *writer.header().transforms();
        let mut bytes = Vec::with_capacity(record_len * (BATCH as usize).min(cloud.len()));
        for i in 0..cloud.len() {
            let at = |what: &str| format!("point {}, {what}", written + i as u64);
            let p = cloud.positions()[i];
            let start = bytes.len();
            bytes.resize(start + record_len, 0);
            let rec = &mut bytes[start..];
            for a in 0..3 {
                let world = origin[a] + f64::from(p[a]);
                let n = ((world - grid.offset[a]) / grid.scale[a]).round();
                if !(f64::from(i32::MIN)..=f64::from(i32::MAX)).contains(&n) {
                    return Err(bad(
                        at("xyz"),
                        format!(
                            "{world} is off the i32 grid of scale {} and offset {}; pass a larger scale",
                            grid.scale[a], grid.offset[a]
                        ),
                    ));
                }
                rec[4 * a..4 * a + 4].copy_from_slice(&(n as i32).to_le_bytes());
            }
            let mut fields = Fields::default();
            for s in &plan.slots {
                if let Slot::Standard(name, a) = s {
                    fields.set(name, a, i, max_class).map_err(|r| bad(at(&format!("`{name}`")), r))?;
                }
            }
            if let (Some(code), Some(s)) = (self.classify_sharp, sharp)
                && s.get(i) != 0.0
            {
                fields.classification = code;
            }
            fields.encode(rec, layout);
            let mut o = layout.extra;
            if let Some(n) = cloud.normals() {
                for c in n[i] {
                    rec[o..o + 4].copy_from_slice(&c.to_le_bytes());
                    o += 4;
                }
            }
            for s in &plan.slots {
                if let Slot::Extra(a, _) = s {
                    let b = a.bytes(i);
                    rec[o..o + b.len()].copy_from_slice(b);
                    o += b.len();
                }
            }
            if bytes.len() >= record_len * BATCH as usize || i + 1 == cloud.len() {
                let slab = PointDataBuilder::new()
                    .with_format(self.format)
                    .with_transforms(transforms)
                    .build_from_bytes(std::mem::take(&mut bytes))
                    .map_err(|e| bad(at("record"), e.to_string()))?;
                writer.write_points(&slab).map_err(|e| bad(at("record"), e.to_string()))?;
            }
        }
        self.written += cloud.len() as u64;
        Ok(())
    }

    /// Finishes the file (bounds and point counts in the header, LAZ chunk table).
    ///
    /// # Errors
    /// An OS error.
    pub fn close(mut self) -> Result<(), IoError> {
        let path = self.path.clone();
        let Some(mut w) = self.writer.take() else { return Ok(()) };
        w.close().map_err(|e| {
            // The `las` writer closes itself again when dropped and panics if that fails too.
            std::mem::forget(w);
            IoError::Format { path, reason: format!("closing: {e}") }
        })
    }
}

impl Drop for LasChunkWriter {
    /// A writer dropped unclosed (a failed detection or write) finishes the file as far as it
    /// got, without the `las` writer's panic when that fails.
    fn drop(&mut self) {
        if let Some(mut w) = self.writer.take()
            && w.close().is_err()
        {
            std::mem::forget(w);
        }
    }
}

/// The grid a writer uses for a cloud whose own grid is `own` and whose world bounds are `lo`,
/// `hi`: explicit options, else `own`, else one from the extent.
pub fn las_grid(options: &LasWriteOptions, own: Option<Quantization>, lo: [f64; 3], hi: [f64; 3]) -> Quantization {
    let extent = (0..3).map(|a| hi[a] - lo[a]).fold(0.0f64, f64::max);
    let auto_scale = 10f64.powf((extent.max(1e-30) * 1e-7).log10().floor());
    let scale = options.scale.or(own.map(|g| g.scale)).unwrap_or([auto_scale; 3]);
    let offset = options.offset.or(own.map(|g| g.offset)).unwrap_or_else(|| {
        let step = 10f64.powf(extent.max(1e-30).log10().floor());
        std::array::from_fn(|a| (0.5 * (lo[a] + hi[a]) / step).round() * step)
    });
    Quantization { scale, offset }
}

/// What a cloud becomes in LAS: the point format, each attribute's slot (a standard field or an
/// extra dimension), the Extra Bytes VLR's descriptors and the extra bytes per point.
struct LasPlan<'a> {
    format_id: u8,
    slots: Vec<Slot<'a>>,
    descriptors: Vec<u8>,
    extra_len: usize,
}

/// The [`LasPlan`] of a cloud; an error names the attribute and what is wrong.
fn plan_las(cloud: &PointCloud, extended: bool) -> Result<LasPlan<'_>, (String, String)> {
    let attr = |n: &str| cloud.attribute(n);
    let int_attr = |n: &str| attr(n).is_some_and(|a| !a.scalar().is_float());
    let has_rgb = ["red", "green", "blue"].iter().all(|n| int_attr(n));
    let has_nir = int_attr("nir");
    let has_gps = attr("gps_time").is_some();
    let format_id = match (extended, has_rgb, has_nir, has_gps) {
        (true, true, true, _) => 8,
        (true, true, false, _) => 7,
        (true, false, _, _) => 6,
        (false, true, _, true) => 3,
        (false, true, _, false) => 2,
        (false, false, _, true) => 1,
        (false, false, _, false) => 0,
    };

    let mut slots = Vec::new();
    for a in cloud.attributes() {
        let n = a.name();
        // An integer field comes from an integer attribute; an E57 scan's float intensity
        // travels as an extra dimension instead of being rounded.
        let typed = !a.scalar().is_float() || ["gps_time", "scan_angle"].contains(&n);
        // A field the chosen point format lacks travels as an extra dimension too.
        let in_format = match n {
            "red" | "green" | "blue" => has_rgb,
            "nir" => extended && has_rgb,
            "scanner_channel" => extended,
            _ => true,
        };
        let standard = is_standard(n) && typed && in_format;
        if standard {
            slots.push(Slot::Standard(n, a));
        } else {
            slots.push(Slot::Extra(a, ExtraKind::of_scalar(a.scalar())));
        }
    }
    // Extra dimensions may not shadow a standard one (laspy and PDAL refuse the file).
    let extra_name = |a: &Attribute| -> String {
        if is_standard(a.name()) { format!("{}_extra", a.name()) } else { a.name().to_string() }
    };
    for s in &slots {
        if let Slot::Extra(a, _) = s
            && extra_name(a).len() > 32
        {
            return Err((
                format!("attribute `{}`", a.name()),
                "LAS extra dimension names have at most 32 bytes".into(),
            ));
        }
    }
    let normals = cloud.normals();
    let mut descriptors = Vec::new();
    let mut extra_len = 0usize;
    let mut push_descriptor = |name: &str, kind: ExtraKind| {
        let mut d = vec![0u8; DESCRIPTOR_LEN];
        d[2] = kind.code();
        d[4..4 + name.len()].copy_from_slice(name.as_bytes());
        let desc = b"written by sfcnet";
        d[160..160 + desc.len()].copy_from_slice(desc);
        descriptors.extend_from_slice(&d);
        extra_len += kind.size();
    };
    if normals.is_some() {
        for n in NORMAL_NAMES {
            push_descriptor(n, ExtraKind::F32);
        }
    }
    for s in &slots {
        if let Slot::Extra(a, kind) = s {
            push_descriptor(&extra_name(a), *kind);
        }
    }
    Ok(LasPlan { format_id, slots, descriptors, extra_len })
}

/// The standard fields of one point record, before encoding.
#[derive(Default)]
struct Fields {
    intensity: u16,
    return_number: u8,
    number_of_returns: u8,
    classification: u8,
    scan_angle: f64,
    user_data: u8,
    point_source_id: u16,
    gps_time: f64,
    rgb: [u16; 3],
    nir: u16,
    /// synthetic, key point, withheld, overlap, scan direction, edge of flight line.
    flags: [bool; 6],
    scanner_channel: u8,
}

impl Fields {
    /// Sets one field from attribute `a` at point `i`, refusing a value out of range.
    fn set(&mut self, name: &str, a: &Attribute, i: usize, max_class: f64) -> Result<(), String> {
        let v = a.get(i);
        let int = |lo: f64, hi: f64| -> Result<f64, String> {
            if v.fract() != 0.0 || !(lo..=hi).contains(&v) {
                Err(format!("{v} is not an integer in {lo}..={hi}"))
            } else {
                Ok(v)
            }
        };
        // Colours held as u8 (PLY's convention) widen to LAS's u16 by ×257 (255 → 65535).
        let colour = || -> Result<u16, String> {
            if a.scalar() == Scalar::U8 { Ok((v as u16) * 257) } else { int(0.0, 65535.0).map(|v| v as u16) }
        };
        match name {
            "intensity" => self.intensity = int(0.0, 65535.0)? as u16,
            "return_number" => self.return_number = int(0.0, 15.0)? as u8,
            "number_of_returns" => self.number_of_returns = int(0.0, 15.0)? as u8,
            "classification" => self.classification = int(0.0, max_class)? as u8,
            "scan_angle" => self.scan_angle = v,
            "user_data" => self.user_data = int(0.0, 255.0)? as u8,
            "point_source_id" => self.point_source_id = int(0.0, 65535.0)? as u16,
            "gps_time" => self.gps_time = v,
            "red" => self.rgb[0] = colour()?,
            "green" => self.rgb[1] = colour()?,
            "blue" => self.rgb[2] = colour()?,
            "nir" => self.nir = int(0.0, 65535.0)? as u16,
            "synthetic" => self.flags[0] = v != 0.0,
            "key_point" => self.flags[1] = v != 0.0,
            "withheld" => self.flags[2] = v != 0.0,
            "overlap" => self.flags[3] = v != 0.0,
            "scan_direction" => self.flags[4] = v != 0.0,
            "edge_of_flight_line" => self.flags[5] = v != 0.0,
            "scanner_channel" => self.scanner_channel = int(0.0, 3.0)? as u8,
            _ => {}
        }
        Ok(())
    }

    /// Writes the fields after x, y, z (LAS 1.4 R15, tables 7-17); extra bytes are not touched.
    fn encode(&self, rec: &mut [u8], at: &RecordLayout) {
        let f = self.flags.map(u8::from);
        rec[12..14].copy_from_slice(&self.intensity.to_le_bytes());
        if at.extended {
            rec[14] = (self.return_number & 0x0f) | (self.number_of_returns << 4);
            rec[15] =
                f[0] | f[1] << 1 | f[2] << 2 | f[3] << 3 | (self.scanner_channel & 3) << 4 | f[4] << 6 | f[5] << 7;
            rec[16] = self.classification;
            rec[17] = self.user_data;
            let angle = (self.scan_angle / 0.006).round().clamp(-30000.0, 30000.0) as i16;
            rec[18..20].copy_from_slice(&angle.to_le_bytes());
            rec[20..22].copy_from_slice(&self.point_source_id.to_le_bytes());
        } else {
            rec[14] = (self.return_number & 7) | (self.number_of_returns & 7) << 3 | f[4] << 6 | f[5] << 7;
            rec[15] = (self.classification & 0x1f) | f[0] << 5 | f[1] << 6 | f[2] << 7;
            rec[16] = self.scan_angle.round().clamp(-90.0, 90.0) as i8 as u8;
            rec[17] = self.user_data;
            rec[18..20].copy_from_slice(&self.point_source_id.to_le_bytes());
        }
        if let Some(o) = at.gps {
            rec[o..o + 8].copy_from_slice(&self.gps_time.to_le_bytes());
        }
        if let Some(o) = at.rgb {
            for (c, v) in self.rgb.iter().enumerate() {
                rec[o + 2 * c..o + 2 * c + 2].copy_from_slice(&v.to_le_bytes());
            }
        }
        if let Some(o) = at.nir {
            rec[o..o + 2].copy_from_slice(&self.nir.to_le_bytes());
        }
    }
}
