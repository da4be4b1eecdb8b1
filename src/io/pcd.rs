//! PCL's PCD format (v0.5–0.7): ascii, binary and binary_compressed readers; ascii and binary
//! writers.
//!
//! As PCL users expect from depth sensors, points whose x, y or z is NaN are skipped (and
//! counted in the cloud's [`Grid`]); the others keep their order. Writing a cloud that has a
//! grid restores the organisation, with NaN in the skipped cells. Normals that are NaN on a valid
//! point (PCL's mark for "could not estimate") become zero vectors. Fields named `_` are padding.
//! Fields with `COUNT` > 1 become attributes `name_0`, `name_1`, ….

use super::{ParseError, cloud_error};
use crate::geometry::cloud::{Attribute, Grid, PointCloud, Scalar};

/// How a PCD body is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PcdEncoding {
    /// Text, one point per line.
    Ascii,
    /// Packed binary rows, little-endian.
    Binary,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Data {
    Ascii,
    Binary,
    Compressed,
}

struct Field {
    name: String,
    scalar: Option<Scalar>,
    size: usize,
    count: usize,
}

fn scalar_of(ty: &str, size: usize) -> Result<Option<Scalar>, String> {
    Ok(Some(match (ty, size) {
        ("I", 1) => Scalar::I8,
        ("U", 1) => Scalar::U8,
        ("I", 2) => Scalar::I16,
        ("U", 2) => Scalar::U16,
        ("I", 4) => Scalar::I32,
        ("U", 4) => Scalar::U32,
        ("F", 4) => Scalar::F32,
        ("F", 8) => Scalar::F64,
        ("I", 8) | ("U", 8) => return Ok(None),
        _ => return Err(format!("unsupported TYPE {ty} with SIZE {size}")),
    }))
}

fn pcd_type(s: Scalar) -> (&'static str, usize) {
    let t = match s {
        Scalar::I8 | Scalar::I16 | Scalar::I32 => "I",
        Scalar::U8 | Scalar::U16 | Scalar::U32 => "U",
        Scalar::F32 | Scalar::F64 => "F",
    };
    (t, s.size())
}

/// Parses a PCD file held in memory.
///
/// # Returns
/// The valid points, with a [`Grid`] when the file was organised or had NaN points; a
/// [`ParseError`] naming the header line, point or byte that is wrong.
pub fn parse_pcd(bytes: &[u8]) -> Result<PointCloud, ParseError> {
    let h = parse_header(bytes)?;
    let rows = data_rows(bytes, &h)?;
    cloud_of_rows(&h, &rows)
}

/// A PCD header, checked: its fields, grid, point count and encoding, and where the data starts.
struct Header {
    fields: Vec<Field>,
    width: usize,
    height: usize,
    /// Number of points (WIDTH × HEIGHT).
    n: usize,
    /// Indices of the x, y and z fields.
    xyz: [usize; 3],
    data: Data,
    /// Byte offset of the data.
    pos: usize,
    /// Number of header lines (ASCII data errors count lines from the file's start).
    lines: usize,
}

impl Header {
    /// Bytes per point.
    fn point_size(&self) -> usize {
        self.fields.iter().map(|f| f.size * f.count).sum()
    }

    /// The index of the single-valued field `name`.
    fn field(&self, name: &str) -> Option<usize> {
        self.fields.iter().position(|f| f.name == name && f.count == 1)
    }
}

/// The header's keyword lines up to DATA, then the checks that tie them together.
fn parse_header(bytes: &[u8]) -> Result<Header, ParseError> {
    let mut pos = 0;
    let mut line_no = 0;
    let (mut names, mut sizes, mut types, mut counts) = (None, None, None, None);
    let (mut width, mut height, mut points) = (None, None, None);
    let data = loop {
        line_no += 1;
        let at = format!("header line {line_no}");
        let Some(nl) = bytes[pos..].iter().position(|&b| b == b'\n') else {
            return Err(ParseError::new(at, "the header ends before its DATA line (not a PCD file, or truncated)"));
        };
        let line =
            std::str::from_utf8(&bytes[pos..pos + nl]).map_err(|_| ParseError::new(&at, "header is not text"))?;
        pos += nl + 1;
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let mut tok = line.split_ascii_whitespace();
        let key = tok.next().unwrap_or_default();
        let rest: Vec<&str> = tok.collect();
        let one_usize = |rest: &[&str]| -> Result<usize, ParseError> {
            rest.first()
                .and_then(|t| t.parse::<usize>().ok())
                .ok_or_else(|| ParseError::new(&at, format!("{key} needs a non-negative integer")))
        };
        let many_usize = |rest: &[&str]| -> Result<Vec<usize>, ParseError> {
            rest.iter()
                .map(|t| {
                    t.parse::<usize>().map_err(|_| ParseError::new(&at, format!("{key} value `{t}` is not an integer")))
                })
                .collect()
        };
        match key {
            "VERSION" | "VIEWPOINT" => {}
            "FIELDS" | "COLUMNS" => names = Some(rest.iter().map(|s| s.to_string()).collect::<Vec<_>>()),
            "SIZE" => sizes = Some(many_usize(&rest)?),
            "TYPE" => types = Some(rest.iter().map(|s| s.to_string()).collect::<Vec<_>>()),
            "COUNT" => counts = Some(many_usize(&rest)?),
            "WIDTH" => width = Some(one_usize(&rest)?),
            "HEIGHT" => height = Some(one_usize(&rest)?),
            "POINTS" => points = Some(one_usize(&rest)?),
            "DATA" => {
                break match rest.first().copied() {
                    Some("ascii") => Data::Ascii,
                    Some("binary") => Data::Binary,
                    Some("binary_compressed") => Data::Compressed,
                    other => {
                        return Err(ParseError::new(at, format!("unknown DATA encoding `{}`", other.unwrap_or(""))));
                    }
                };
            }
            other => {
                return Err(ParseError::new(at, format!("unknown header keyword `{other}`")));
            }
        }
    };
    let names = names.ok_or_else(|| ParseError::new("header", "missing FIELDS"))?;
    let nf = names.len();
    let sizes = sizes.ok_or_else(|| ParseError::new("header", "missing SIZE"))?;
    let types = types.ok_or_else(|| ParseError::new("header", "missing TYPE"))?;
    let counts = counts.unwrap_or_else(|| vec![1; nf]);
    if sizes.len() != nf || types.len() != nf || counts.len() != nf {
        return Err(ParseError::new(
            "header",
            format!(
                "FIELDS has {nf} entries but SIZE has {}, TYPE {}, COUNT {}",
                sizes.len(),
                types.len(),
                counts.len()
            ),
        ));
    }
    let mut fields = Vec::with_capacity(nf);
    for i in 0..nf {
        let scalar = scalar_of(&types[i], sizes[i])
            .map_err(|r| ParseError::new("header", format!("field `{}`: {r}", names[i])))?;
        fields.push(Field { name: names[i].clone(), scalar, size: sizes[i], count: counts[i] });
    }
    let width = width.ok_or_else(|| ParseError::new("header", "missing WIDTH"))?;
    let height = height.unwrap_or(1);
    let total = width.checked_mul(height).ok_or_else(|| ParseError::new("header", "WIDTH × HEIGHT overflows"))?;
    let n = points.unwrap_or(total);
    if n != total {
        return Err(ParseError::new("header", format!("POINTS is {n} but WIDTH × HEIGHT is {total}")));
    }
    let field_index = |name: &str| fields.iter().position(|f| f.name == name && f.count == 1);
    let (Some(fx), Some(fy), Some(fz)) = (field_index("x"), field_index("y"), field_index("z")) else {
        return Err(ParseError::new("header", "FIELDS lacks x, y or z"));
    };
    for &k in &[fx, fy, fz] {
        if !fields[k].scalar.is_some_and(Scalar::is_float) {
            return Err(ParseError::new("header", format!("field `{}` must be a float (TYPE F)", fields[k].name)));
        }
    }
    Ok(Header { fields, width, height, n, xyz: [fx, fy, fz], data, pos, lines: line_no })
}

/// The data as little-endian rows of `point_size` bytes, whatever its encoding.
fn data_rows(bytes: &[u8], h: &Header) -> Result<Vec<u8>, ParseError> {
    let (n, pos, point_size) = (h.n, h.pos, h.point_size());
    let body = &bytes[pos..];
    Ok(match h.data {
        Data::Ascii => ascii_rows(body, &h.fields, n, h.lines)?,
        Data::Binary => {
            let need =
                n.checked_mul(point_size).ok_or_else(|| ParseError::new("header", "POINTS × point size overflows"))?;
            if body.len() < need {
                return Err(ParseError::new(
                    format!("byte {}", pos + body.len()),
                    format!(
                        "binary data needs {need} bytes for {n} points but the file has {} (truncated)",
                        body.len()
                    ),
                ));
            }
            body[..need].to_vec()
        }
        Data::Compressed => decompress(body, n, point_size, &h.fields, pos)?,
    })
}

/// The cloud of the rows: points with finite coordinates, normals, every other field as an
/// attribute, and the grid when the file was organised or had NaN points.
fn cloud_of_rows(h: &Header, rows: &[u8]) -> Result<PointCloud, ParseError> {
    let (fields, n, point_size) = (&h.fields, h.n, h.point_size());
    let [fx, fy, fz] = h.xyz;
    let field_index = |name: &str| h.field(name);
    // Columns: one per (field, count element), little-endian bytes of every point.
    let mut offsets = Vec::with_capacity(fields.len());
    let mut acc = 0;
    for f in fields {
        offsets.push(acc);
        acc += f.size * f.count;
    }
    let decode = |i: usize, k: usize, c: usize| -> f64 {
        let f = &fields[k];
        let s = offsets[k] + i * point_size + c * f.size;
        f.scalar.map_or(f64::NAN, |sc| sc.decode_le(&rows[s..s + f.size]))
    };
    let mut positions = Vec::new();
    let mut cells = Vec::new();
    for i in 0..n {
        let p = [decode(i, fx, 0), decode(i, fy, 0), decode(i, fz, 0)];
        if p.iter().all(|c| c.is_finite()) {
            positions.push(p);
            cells.push(i);
        }
    }
    let mut cloud = PointCloud::from_world(&positions, None).map_err(cloud_error)?;
    drop(positions);
    let nidx = (field_index("normal_x"), field_index("normal_y"), field_index("normal_z"));
    let normal_fields = match nidx {
        (Some(a), Some(b), Some(c)) => {
            let normals = cells
                .iter()
                .map(|&i| {
                    let v = [decode(i, a, 0), decode(i, b, 0), decode(i, c, 0)];
                    if v.iter().all(|c| c.is_finite()) { v.map(|c| c as f32) } else { [0.0; 3] }
                })
                .collect();
            cloud.set_normals(Some(normals)).map_err(cloud_error)?;
            vec![a, b, c]
        }
        _ => vec![],
    };
    for (k, f) in fields.iter().enumerate() {
        if [fx, fy, fz].contains(&k) || normal_fields.contains(&k) || f.name == "_" {
            continue;
        }
        let Some(sc) = f.scalar else { continue };
        for c in 0..f.count {
            let name = if f.count == 1 { f.name.clone() } else { format!("{}_{c}", f.name) };
            let mut data = Vec::with_capacity(cells.len() * f.size);
            for &i in &cells {
                let s = offsets[k] + i * point_size + c * f.size;
                data.extend_from_slice(&rows[s..s + f.size]);
            }
            let attr = Attribute::from_le_bytes(name, sc, data)
                .ok_or_else(|| ParseError::new("header", "internal size error"))?;
            cloud.add_attribute(attr).map_err(cloud_error)?;
        }
    }
    if h.height > 1 || cells.len() != n {
        cloud.set_grid(Some(Grid { width: h.width, height: h.height, cells })).map_err(cloud_error)?;
    }
    Ok(cloud)
}

fn ascii_rows(body: &[u8], fields: &[Field], n: usize, header_lines: usize) -> Result<Vec<u8>, ParseError> {
    let text = super::as_text(body)?;
    let per_point: usize = fields.iter().map(|f| f.count).sum();
    if n.saturating_mul(per_point * 2) > body.len() + 1 {
        return Err(ParseError::new(
            "body",
            format!(
                "the header declares {n} points but the body is only {} bytes (truncated or wrong count)",
                body.len()
            ),
        ));
    }
    let point_size: usize = fields.iter().map(|f| f.size * f.count).sum();
    let mut rows = Vec::with_capacity(n * point_size);
    let mut lines = super::numbered_lines(text).filter(|(_, l)| !l.trim().is_empty());
    for i in 0..n {
        let Some((ln, line)) = lines.next() else {
            return Err(ParseError::new(
                format!("point {i}"),
                format!("the file ends after {i} of {n} points (truncated)"),
            ));
        };
        let ln = ln + header_lines;
        let toks: Vec<&str> = line.split_ascii_whitespace().collect();
        if toks.len() != per_point {
            return Err(ParseError::new(
                format!("line {ln}"),
                format!("expected {per_point} values, found {}", toks.len()),
            ));
        }
        let mut t = toks.iter();
        for f in fields {
            for _ in 0..f.count {
                let tok = t.next().copied().unwrap_or_default();
                let ok = match f.scalar {
                    Some(sc) => sc.parse_le(tok, &mut rows).is_some(),
                    None => {
                        let v = tok.parse::<i128>().ok();
                        rows.extend_from_slice(&v.unwrap_or(0).to_le_bytes()[..8]);
                        v.is_some()
                    }
                };
                if !ok {
                    return Err(ParseError::new(
                        format!("line {ln}"),
                        format!("`{tok}` is not a valid value for field `{}`", f.name),
                    ));
                }
            }
        }
    }
    Ok(rows)
}

/// LZF never expands more than this factor; a larger claim is a corrupt header, rejected before
/// allocating.
const LZF_MAX_RATIO: usize = 100;

fn decompress(
    body: &[u8],
    n: usize,
    point_size: usize,
    fields: &[Field],
    body_pos: usize,
) -> Result<Vec<u8>, ParseError> {
    let at = format!("byte {body_pos}");
    if body.len() < 8 {
        return Err(ParseError::new(at, "binary_compressed data lacks its 8-byte size header (truncated)"));
    }
    let csize = u32::from_le_bytes([body[0], body[1], body[2], body[3]]) as usize;
    let usize_ = u32::from_le_bytes([body[4], body[5], body[6], body[7]]) as usize;
    let need = n.checked_mul(point_size).ok_or_else(|| ParseError::new("header", "POINTS × point size overflows"))?;
    if usize_ != need {
        return Err(ParseError::new(
            &at,
            format!("uncompressed size {usize_} does not match {n} points × {point_size} bytes"),
        ));
    }
    if body.len() - 8 < csize {
        return Err(ParseError::new(
            &at,
            format!("compressed block of {csize} bytes but only {} remain (truncated)", body.len() - 8),
        ));
    }
    if need == 0 {
        return Ok(Vec::new());
    }
    if need > csize.saturating_mul(LZF_MAX_RATIO) {
        return Err(ParseError::new(&at, "uncompressed size is impossible for the compressed size (corrupt)"));
    }
    let soa = lzf::decompress(&body[8..8 + csize], need)
        .map_err(|e| ParseError::new(&at, format!("LZF decompression failed: {e:?} (corrupt data)")))?;
    if soa.len() != need {
        return Err(ParseError::new(&at, format!("decompressed {} bytes, expected {need} (corrupt data)", soa.len())));
    }
    // The compressed payload is field-major (all points' x, then all y, ...); rebuild rows.
    let mut rows = vec![0u8; need];
    let mut src = 0;
    let mut off = 0;
    for f in fields {
        let w = f.size * f.count;
        for i in 0..n {
            rows[i * point_size + off..i * point_size + off + w].copy_from_slice(&soa[src..src + w]);
            src += w;
        }
        off += w;
    }
    Ok(rows)
}

/// Serialises a cloud as PCD v0.7. Clouds with a [`Grid`] are written organised, skipped cells
/// as NaN (attributes 0). `x y z` are `F 4`, or `F 8` when the cloud has an origin (large
/// coordinates keep their precision; PCL's float point types then need a conversion).
pub fn write_pcd(cloud: &PointCloud, encoding: PcdEncoding) -> Vec<u8> {
    let wide = cloud.has_origin();
    let mut names = vec!["x".to_string(), "y".into(), "z".into()];
    let mut types = vec![("F", if wide { 8 } else { 4usize }); 3];
    if cloud.normals().is_some() {
        names.extend(["normal_x".to_string(), "normal_y".into(), "normal_z".into()]);
        types.extend([("F", 4); 3]);
    }
    for a in cloud.attributes() {
        names.push(a.name().to_string());
        types.push(pcd_type(a.scalar()));
    }
    let (width, height) = cloud.grid().map_or((cloud.len(), 1), |g| (g.width, g.height));
    let total = width * height;
    let join = |v: Vec<String>| v.join(" ");
    let mut out = format!(
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS {}\nSIZE {}\nTYPE {}\nCOUNT {}\nWIDTH {width}\nHEIGHT {height}\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {total}\nDATA {}\n",
        names.join(" "),
        join(types.iter().map(|t| t.1.to_string()).collect()),
        join(types.iter().map(|t| t.0.to_string()).collect()),
        join(vec!["1".to_string(); names.len()]),
        if encoding == PcdEncoding::Ascii { "ascii" } else { "binary" },
    )
    .into_bytes();
    // Map each grid cell to its point, or None for a skipped cell.
    let mut cell_point: Vec<Option<usize>> = match cloud.grid() {
        Some(g) => {
            let mut v = vec![None; total];
            for (i, &c) in g.cells.iter().enumerate() {
                v[c] = Some(i);
            }
            v
        }
        None => (0..cloud.len()).map(Some).collect(),
    };
    let nfloat = if cloud.normals().is_some() { 6 } else { 3 };
    for cell in cell_point.drain(..) {
        let floats: [f32; 6] = match cell {
            Some(i) => {
                let p = cloud.positions()[i];
                let n = cloud.normals().map_or([0.0; 3], |n| n[i]);
                [p[0], p[1], p[2], n[0], n[1], n[2]]
            }
            None => [f32::NAN; 6],
        };
        let world = cell.map_or([f64::NAN; 3], |i| cloud.world(i));
        match encoding {
            PcdEncoding::Ascii => {
                let mut fields: Vec<String> = match (wide, cell) {
                    (true, Some(i)) => crate::geometry::cloud::format_world(cloud, i).into_iter().collect(),
                    (true, None) => vec!["nan".into(); 3],
                    (false, _) => floats[..3].iter().map(|&v| crate::geometry::cloud::format_f32(v)).collect(),
                };
                fields.extend(floats[3..nfloat].iter().map(|&v| crate::geometry::cloud::format_f32(v)));
                for a in cloud.attributes() {
                    fields.push(match cell {
                        Some(i) => a.scalar().format_le(a.bytes(i)),
                        None => "0".into(),
                    });
                }
                out.extend_from_slice(fields.join(" ").as_bytes());
                out.push(b'\n');
            }
            PcdEncoding::Binary => {
                if wide {
                    world.iter().for_each(|v| out.extend_from_slice(&v.to_le_bytes()));
                } else {
                    floats[..3].iter().for_each(|v| out.extend_from_slice(&v.to_le_bytes()));
                }
                for v in &floats[3..nfloat] {
                    out.extend_from_slice(&v.to_le_bytes());
                }
                for a in cloud.attributes() {
                    match cell {
                        Some(i) => out.extend_from_slice(a.bytes(i)),
                        None => out.extend(std::iter::repeat_n(0u8, a.scalar().size())),
                    }
                }
            }
        }
    }
    out
}
