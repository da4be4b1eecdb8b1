//! Stanford PLY: ascii, binary_little_endian and binary_big_endian, any numeric type for
//! `x y z`, normals from `nx ny nz`, every other scalar vertex property kept as an attribute.
//!
//! Elements before `vertex` are parsed and skipped; reading stops after the vertex element
//! (faces are not needed for a cloud). List properties inside `vertex` are skipped.

use super::{ParseError, cloud_error};
use crate::geometry::cloud::{Attribute, PointCloud, Scalar};

/// How a PLY file's body is encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlyEncoding {
    /// Text, one element per line.
    Ascii,
    /// Binary, little-endian.
    BinaryLittleEndian,
    /// Binary, big-endian.
    BinaryBigEndian,
}

fn scalar_from_ply(name: &str) -> Option<Scalar> {
    Some(match name {
        "char" | "int8" => Scalar::I8,
        "uchar" | "uint8" => Scalar::U8,
        "short" | "int16" => Scalar::I16,
        "ushort" | "uint16" => Scalar::U16,
        "int" | "int32" => Scalar::I32,
        "uint" | "uint32" => Scalar::U32,
        "float" | "float32" => Scalar::F32,
        "double" | "float64" => Scalar::F64,
        _ => return None,
    })
}

fn ply_name(s: Scalar) -> &'static str {
    match s {
        Scalar::I8 => "char",
        Scalar::U8 => "uchar",
        Scalar::I16 => "short",
        Scalar::U16 => "ushort",
        Scalar::I32 => "int",
        Scalar::U32 => "uint",
        Scalar::F32 => "float",
        Scalar::F64 => "double",
    }
}

#[derive(Debug)]
enum Property {
    Scalar { name: String, ty: Scalar },
    List { count: Scalar, item: Scalar },
}

#[derive(Debug)]
struct Element {
    name: String,
    count: usize,
    properties: Vec<Property>,
}

struct Header {
    encoding: PlyEncoding,
    elements: Vec<Element>,
    body_start: usize,
}

fn parse_header(bytes: &[u8]) -> Result<Header, ParseError> {
    if !bytes.starts_with(b"ply\n") && !bytes.starts_with(b"ply\r\n") {
        return Err(ParseError::new("line 1", "not a PLY file (missing the `ply` magic line)"));
    }
    let mut pos = 0;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut line_no = 0;
    loop {
        line_no += 1;
        let at = format!("header line {line_no}");
        let Some(nl) = bytes[pos..].iter().position(|&b| b == b'\n') else {
            return Err(ParseError::new(at, "the header ends before `end_header`"));
        };
        let raw = &bytes[pos..pos + nl];
        pos += nl + 1;
        let line = std::str::from_utf8(raw).map_err(|_| ParseError::new(&at, "header is not text"))?;
        let line = line.trim_end_matches('\r').trim();
        let mut tok = line.split_ascii_whitespace();
        match tok.next() {
            Some("ply") if line_no == 1 => {}
            Some("end_header") => break,
            Some("comment") | Some("obj_info") | None => {}
            Some("format") => {
                let enc = match tok.next() {
                    Some("ascii") => PlyEncoding::Ascii,
                    Some("binary_little_endian") => PlyEncoding::BinaryLittleEndian,
                    Some("binary_big_endian") => PlyEncoding::BinaryBigEndian,
                    other => {
                        return Err(ParseError::new(at, format!("unknown format `{}`", other.unwrap_or(""))));
                    }
                };
                if tok.next() != Some("1.0") {
                    return Err(ParseError::new(at, "only PLY version 1.0 is supported"));
                }
                encoding = Some(enc);
            }
            Some("element") => {
                let (Some(name), Some(count)) = (tok.next(), tok.next()) else {
                    return Err(ParseError::new(at, "`element` needs a name and a count"));
                };
                let count = count.parse::<usize>().map_err(|_| {
                    ParseError::new(&at, format!("element count `{count}` is not a non-negative integer"))
                })?;
                elements.push(Element { name: name.into(), count, properties: Vec::new() });
            }
            Some("property") => {
                let Some(el) = elements.last_mut() else {
                    return Err(ParseError::new(at, "`property` before any `element`"));
                };
                let words: Vec<&str> = tok.collect();
                let ty_err = |t: &str| ParseError::new(&at, format!("unknown property type `{t}`"));
                let prop = match words.as_slice() {
                    ["list", c, i, _name] => Property::List {
                        count: scalar_from_ply(c).filter(|s| !s.is_float()).ok_or_else(|| ty_err(c))?,
                        item: scalar_from_ply(i).ok_or_else(|| ty_err(i))?,
                    },
                    [t, name] => {
                        Property::Scalar { name: (*name).into(), ty: scalar_from_ply(t).ok_or_else(|| ty_err(t))? }
                    }
                    _ => {
                        return Err(ParseError::new(at, format!("malformed property line `{line}`")));
                    }
                };
                el.properties.push(prop);
            }
            Some(other) => {
                return Err(ParseError::new(at, format!("unknown header keyword `{other}`")));
            }
        }
    }
    let encoding = encoding.ok_or_else(|| ParseError::new("header", "missing `format` line"))?;
    Ok(Header { encoding, elements, body_start: pos })
}

/// A cursor over the body that reads values in the file's encoding.
struct Body<'a> {
    bytes: &'a [u8],
    pos: usize,
    big_endian: bool,
    /// For ascii: the current line's tokens and its number.
    tokens: Vec<&'a str>,
    tok_pos: usize,
    line_no: usize,
}

impl<'a> Body<'a> {
    fn binary_scalar(&mut self, ty: Scalar, out: &mut Vec<u8>) -> bool {
        let n = ty.size();
        let Some(src) = self.bytes.get(self.pos..self.pos + n) else {
            return false;
        };
        let start = out.len();
        out.extend_from_slice(src);
        if self.big_endian {
            out[start..].reverse();
        }
        self.pos += n;
        true
    }

    /// Loads the next non-empty ascii line; false at the end of the file.
    fn next_line(&mut self) -> bool {
        while self.pos < self.bytes.len() {
            let rest = &self.bytes[self.pos..];
            let nl = rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
            self.pos += (nl + 1).min(rest.len());
            self.line_no += 1;
            let Ok(line) = std::str::from_utf8(&rest[..nl]) else {
                self.tokens = vec!["<non-text>"];
                self.tok_pos = 0;
                return true;
            };
            self.tokens = line.split_ascii_whitespace().collect();
            self.tok_pos = 0;
            if !self.tokens.is_empty() {
                return true;
            }
        }
        false
    }
}

/// Parses a PLY file held in memory.
///
/// # Returns
/// The vertex cloud, or a [`ParseError`] naming the header line or vertex that is wrong.
pub fn parse_ply(bytes: &[u8]) -> Result<PointCloud, ParseError> {
    let header = parse_header(bytes)?;
    let Some(vi) = header.elements.iter().position(|e| e.name == "vertex") else {
        return Err(ParseError::new("header", "no `vertex` element"));
    };
    let vertex = &header.elements[vi];
    let layout = vertex_layout(vertex)?;
    let mut body = Body {
        bytes,
        pos: header.body_start,
        big_endian: header.encoding == PlyEncoding::BinaryBigEndian,
        tokens: Vec::new(),
        tok_pos: 0,
        line_no: bytes[..header.body_start].iter().filter(|&&b| b == b'\n').count(),
    };
    let ascii = header.encoding == PlyEncoding::Ascii;
    skip_elements(&mut body, &header.elements[..vi], ascii)?;
    check_vertex_count(vertex, ascii, bytes.len() - header.body_start)?;
    let columns = vertex_columns(&mut body, vertex, ascii)?;
    cloud_of_columns(vertex, layout, columns)
}

/// The indices of the vertex element's `x y z`, and of `nx ny nz` when all three are there.
fn vertex_layout(vertex: &Element) -> Result<([usize; 3], Option<[usize; 3]>), ParseError> {
    let find = |n: &str| vertex.properties.iter().position(|p| matches!(p, Property::Scalar { name, .. } if name == n));
    let (Some(px), Some(py), Some(pz)) = (find("x"), find("y"), find("z")) else {
        return Err(ParseError::new("header", "the vertex element lacks x, y or z"));
    };
    let normal_idx = match (find("nx"), find("ny"), find("nz")) {
        (Some(a), Some(b), Some(c)) => Some([a, b, c]),
        _ => None,
    };
    Ok(([px, py, pz], normal_idx))
}

/// Reads past the elements before the vertex element.
fn skip_elements(body: &mut Body, elements: &[Element], ascii: bool) -> Result<(), ParseError> {
    let mut scratch = Vec::new();
    for el in elements {
        for i in 0..el.count {
            let at = || format!("{} {i}", el.name);
            if ascii {
                if !body.next_line() {
                    return Err(ParseError::new(at(), "the file ends early (truncated)"));
                }
            } else {
                for p in &el.properties {
                    read_property(body, p, &mut scratch, false).map_err(|r| ParseError::new(at(), r))?;
                }
            }
        }
    }
    Ok(())
}

/// Refuses a vertex count that the body's size cannot hold, before anything is allocated.
fn check_vertex_count(vertex: &Element, ascii: bool, remaining: usize) -> Result<(), ParseError> {
    let fixed_row: Option<usize> = vertex
        .properties
        .iter()
        .map(|p| match p {
            Property::Scalar { ty, .. } => Some(ty.size()),
            Property::List { .. } => None,
        })
        .sum();
    let min_row = if ascii { 2 * vertex.properties.len() } else { fixed_row.unwrap_or(1) };
    // An ascii value takes at least 2 bytes (digit and separator); the last line may lack its newline.
    if vertex.count.saturating_mul(min_row) > remaining + ascii as usize {
        return Err(ParseError::new(
            "vertex element",
            format!(
                "the header declares {} vertices but the body has only {remaining} bytes (truncated or wrong count)",
                vertex.count
            ),
        ));
    }
    Ok(())
}

/// The vertex element's properties as columns of little-endian bytes (lists are left empty).
fn vertex_columns(body: &mut Body, vertex: &Element, ascii: bool) -> Result<Vec<Vec<u8>>, ParseError> {
    let nprops = vertex.properties.len();
    let mut columns: Vec<Vec<u8>> = vertex
        .properties
        .iter()
        .map(|p| match p {
            Property::Scalar { ty, .. } => Vec::with_capacity(vertex.count * ty.size()),
            Property::List { .. } => Vec::new(),
        })
        .collect();
    for i in 0..vertex.count {
        let at = || format!("vertex {i}");
        if ascii {
            if !body.next_line() {
                return Err(ParseError::new(
                    at(),
                    format!("the file ends early after {i} of {} vertices (truncated)", vertex.count),
                ));
            }
            let line = body.line_no;
            for (k, p) in vertex.properties.iter().enumerate() {
                read_property(body, p, &mut columns[k], true)
                    .map_err(|r| ParseError::new(format!("vertex {i} (line {line})"), r))?;
            }
            if body.tok_pos != body.tokens.len() {
                return Err(ParseError::new(
                    format!("vertex {i} (line {line})"),
                    format!("expected {nprops} values, found {}", body.tokens.len()),
                ));
            }
        } else {
            for (k, p) in vertex.properties.iter().enumerate() {
                read_property(body, p, &mut columns[k], false).map_err(|r| ParseError::new(at(), r))?;
            }
        }
    }
    Ok(columns)
}

/// The cloud of the vertex columns: positions, normals when `nx ny nz` are there, and every
/// other scalar property as an attribute.
fn cloud_of_columns(
    vertex: &Element,
    ([px, py, pz], normal_idx): ([usize; 3], Option<[usize; 3]>),
    mut columns: Vec<Vec<u8>>,
) -> Result<PointCloud, ParseError> {
    let scalar_of = |k: usize| match &vertex.properties[k] {
        Property::Scalar { ty, .. } => *ty,
        Property::List { .. } => unreachable!("x/y/z/nx/ny/nz are found among scalar properties"),
    };
    let vec3 = |idx: [usize; 3], what: &str| -> Result<Vec<[f64; 3]>, ParseError> {
        let tys = idx.map(scalar_of);
        let mut out = Vec::with_capacity(vertex.count);
        for i in 0..vertex.count {
            let mut p = [0f64; 3];
            for a in 0..3 {
                let s = tys[a].size();
                let v = tys[a].decode_le(&columns[idx[a]][i * s..(i + 1) * s]);
                if !v.is_finite() {
                    return Err(ParseError::new(format!("vertex {i}"), format!("{what} is not finite ({v})")));
                }
                p[a] = v;
            }
            out.push(p);
        }
        Ok(out)
    };
    let positions = vec3([px, py, pz], "position")?;
    let normals = normal_idx
        .map(|idx| vec3(idx, "normal").map(|n| n.iter().map(|v| v.map(|c| c as f32)).collect()))
        .transpose()?;
    let mut cloud = PointCloud::from_world(&positions, None).map_err(cloud_error)?;
    drop(positions);
    cloud.set_normals(normals).map_err(cloud_error)?;
    let reserved = |k: usize| [px, py, pz].contains(&k) || normal_idx.is_some_and(|n| n.contains(&k));
    for (k, p) in vertex.properties.iter().enumerate() {
        if let (Property::Scalar { name, ty }, false) = (p, reserved(k)) {
            let data = std::mem::take(&mut columns[k]);
            let attr = Attribute::from_le_bytes(name.clone(), *ty, data)
                .ok_or_else(|| ParseError::new("vertex element", "internal size error"))?;
            cloud.add_attribute(attr).map_err(cloud_error)?;
        }
    }
    Ok(cloud)
}

fn read_property(body: &mut Body, p: &Property, out: &mut Vec<u8>, ascii: bool) -> Result<(), String> {
    let read_one = |body: &mut Body, ty: Scalar, out: &mut Vec<u8>| -> Result<(), String> {
        if ascii {
            let Some(tok) = body.tokens.get(body.tok_pos).copied() else {
                return Err(format!("expected more values on the line (found {})", body.tokens.len()));
            };
            body.tok_pos += 1;
            ty.parse_le(tok, out).ok_or_else(|| format!("`{tok}` is not a valid {}", ply_name(ty)))
        } else if body.binary_scalar(ty, out) {
            Ok(())
        } else {
            Err("the file ends early (truncated)".into())
        }
    };
    match p {
        Property::Scalar { ty, .. } => read_one(body, *ty, out),
        Property::List { count, item } => {
            let mut tmp = Vec::new();
            read_one(body, *count, &mut tmp)?;
            let n = count.decode_le(&tmp);
            if n < 0.0 {
                return Err(format!("negative list length {n}"));
            }
            for _ in 0..n as usize {
                tmp.clear();
                read_one(body, *item, &mut tmp)?;
            }
            Ok(())
        }
    }
}

/// Serialises a cloud as PLY: `x y z` (float, or double when the cloud has an origin, so that
/// large coordinates keep their precision), `nx ny nz` float when present, then each attribute
/// in its own type.
pub fn write_ply(cloud: &PointCloud, encoding: PlyEncoding) -> Vec<u8> {
    let enc_name = match encoding {
        PlyEncoding::Ascii => "ascii",
        PlyEncoding::BinaryLittleEndian => "binary_little_endian",
        PlyEncoding::BinaryBigEndian => "binary_big_endian",
    };
    let mut head = format!(
        "ply\nformat {enc_name} 1.0\ncomment written by sfcnet {}\nelement vertex {}\n",
        env!("CARGO_PKG_VERSION"),
        cloud.len()
    );
    let wide = cloud.has_origin();
    let xyz_ty = if wide { "double" } else { "float" };
    head.push_str(&format!("property {xyz_ty} x\nproperty {xyz_ty} y\nproperty {xyz_ty} z\n"));
    if cloud.normals().is_some() {
        head.push_str("property float nx\nproperty float ny\nproperty float nz\n");
    }
    for a in cloud.attributes() {
        head.push_str(&format!("property {} {}\n", ply_name(a.scalar()), a.name()));
    }
    head.push_str("end_header\n");
    let mut out = head.into_bytes();
    let normals = cloud.normals();
    let normal = |i: usize| normals.map(|n| n[i]).into_iter().flatten();
    match encoding {
        PlyEncoding::Ascii => {
            for i in 0..cloud.len() {
                // The file coordinates: the f32 positions themselves when there is no origin.
                let mut fields: Vec<String> = crate::geometry::cloud::format_world(cloud, i).into_iter().collect();
                fields.extend(normal(i).map(crate::geometry::cloud::format_f32));
                fields.extend(cloud.attributes().iter().map(|a| a.scalar().format_le(a.bytes(i))));
                out.extend_from_slice(fields.join(" ").as_bytes());
                out.push(b'\n');
            }
        }
        PlyEncoding::BinaryLittleEndian | PlyEncoding::BinaryBigEndian => {
            let be = encoding == PlyEncoding::BinaryBigEndian;
            for i in 0..cloud.len() {
                if wide {
                    for v in cloud.world(i) {
                        out.extend_from_slice(&if be { v.to_be_bytes() } else { v.to_le_bytes() });
                    }
                } else {
                    for v in cloud.positions()[i] {
                        out.extend_from_slice(&if be { v.to_be_bytes() } else { v.to_le_bytes() });
                    }
                }
                for v in normal(i) {
                    out.extend_from_slice(&if be { v.to_be_bytes() } else { v.to_le_bytes() });
                }
                for a in cloud.attributes() {
                    let start = out.len();
                    out.extend_from_slice(a.bytes(i));
                    if be {
                        out[start..].reverse();
                    }
                }
            }
        }
    }
    out
}
