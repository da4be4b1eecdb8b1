//! Wavefront OBJ triangle meshes: `v` (3 or more numbers: ABC's `v x y z` and colour or 8-float
//! variants are accepted, only x y z kept), `vn`, `vt`, and `f` with `a`, `a/b`, `a//c`, `a/b/c`
//! corners, negative (relative) indices, polygons fan-triangulated. Other statements (`o`, `g`,
//! `s`, `usemtl`, `mtllib`, `l`, `p`) are ignored.

use std::path::Path;

use super::{IoError, ParseError, as_text, located, numbered_lines, read_bytes};
use crate::geometry::mesh::TriMesh;

/// Reads an OBJ file.
pub fn read_obj(path: &Path) -> Result<TriMesh, IoError> {
    let bytes = read_bytes(path)?;
    let mesh = parse_obj(&bytes).map_err(|e| located(path, e))?;
    if mesh.vertices.is_empty() {
        return Err(IoError::Empty { path: path.to_path_buf() });
    }
    Ok(mesh)
}

fn resolve(tok: &str, count: usize, what: &str, at: &str) -> Result<usize, ParseError> {
    let i: i64 = tok.parse().map_err(|_| ParseError::new(at, format!("`{tok}` is not a {what} index")))?;
    let idx = if i > 0 { i - 1 } else { count as i64 + i };
    if i == 0 || idx < 0 || idx >= count as i64 {
        return Err(ParseError::new(at, format!("{what} index {i} is out of range (there are {count} so far)")));
    }
    Ok(idx as usize)
}

/// Parses OBJ text held in memory.
pub fn parse_obj(bytes: &[u8]) -> Result<TriMesh, ParseError> {
    let text = as_text(bytes)?;
    let mut vertices = Vec::new();
    let mut vn: Vec<[f32; 3]> = Vec::new();
    let mut vt_count = 0usize;
    let mut triangles = Vec::new();
    // Whether every face corner uses the same index for v and vn (then normals are per vertex).
    let mut normals_aligned = true;
    let mut corners_with_normals = 0usize;
    let mut corners = 0usize;
    for (ln, line) in numbered_lines(text) {
        let line = line.split('#').next().unwrap_or("").trim();
        let mut tok = line.split_ascii_whitespace();
        let Some(kw) = tok.next() else { continue };
        let at = format!("line {ln}");
        let floats = |tok: std::str::SplitAsciiWhitespace, min: usize| -> Result<Vec<f32>, ParseError> {
            let v: Vec<f32> = tok
                .map(|t| t.parse::<f32>().map_err(|_| ParseError::new(&at, format!("`{t}` is not a number"))))
                .collect::<Result<_, _>>()?;
            if v.len() < min {
                return Err(ParseError::new(&at, format!("`{kw}` needs at least {min} numbers, found {}", v.len())));
            }
            if let Some(bad) = v.iter().find(|x| !x.is_finite()) {
                return Err(ParseError::new(&at, format!("value {bad} is not finite")));
            }
            Ok(v)
        };
        match kw {
            "v" => {
                let v = floats(tok, 3)?;
                vertices.push([v[0], v[1], v[2]]);
            }
            "vn" => {
                let v = floats(tok, 3)?;
                vn.push([v[0], v[1], v[2]]);
            }
            "vt" => {
                floats(tok, 1)?;
                vt_count += 1;
            }
            "f" => {
                let mut idx = Vec::new();
                for c in tok {
                    let mut parts = c.split('/');
                    let v = resolve(parts.next().unwrap_or(""), vertices.len(), "vertex", &at)?;
                    if let Some(t) = parts.next().filter(|t| !t.is_empty()) {
                        resolve(t, vt_count, "texture", &at)?;
                    }
                    if let Some(n) = parts.next().filter(|t| !t.is_empty()) {
                        let n = resolve(n, vn.len(), "normal", &at)?;
                        corners_with_normals += 1;
                        normals_aligned &= n == v;
                    }
                    if parts.next().is_some() {
                        return Err(ParseError::new(&at, format!("malformed face corner `{c}`")));
                    }
                    corners += 1;
                    idx.push(v as u32);
                }
                if idx.len() < 3 {
                    return Err(ParseError::new(&at, format!("a face needs at least 3 corners, found {}", idx.len())));
                }
                for k in 1..idx.len() - 1 {
                    triangles.push([idx[0], idx[k], idx[k + 1]]);
                }
            }
            _ => {}
        }
    }
    let normals = (!vn.is_empty() && vn.len() == vertices.len() && normals_aligned && corners_with_normals == corners)
        .then_some(vn);
    Ok(TriMesh { vertices, triangles, normals })
}
