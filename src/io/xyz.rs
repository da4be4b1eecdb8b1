//! XYZ text: one point per line, `x y z` or `x y z nx ny nz`, separated by spaces, tabs or
//! commas. Blank lines and lines starting with `#` or `//` are ignored. Every data line must
//! have the same number of values as the first. Coordinates are read as f64, so that large
//! coordinates keep their precision through the cloud's origin.

use super::{ParseError, as_text, cloud_error, numbered_lines};
use crate::geometry::cloud::PointCloud;

/// Parses XYZ text held in memory.
///
/// # Returns
/// The cloud, or a [`ParseError`] naming the line that is wrong.
pub fn parse_xyz(bytes: &[u8]) -> Result<PointCloud, ParseError> {
    let text = as_text(bytes)?;
    let mut positions = Vec::new();
    let mut world = Vec::new();
    let mut normals = Vec::new();
    let mut columns = None;
    for (ln, line) in numbered_lines(text) {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') || line.starts_with("//") {
            continue;
        }
        let at = || format!("line {ln}");
        let mut vals = [0f32; 6];
        let mut wide = [0f64; 3];
        let mut count = 0;
        for tok in line.split(|c: char| c.is_ascii_whitespace() || c == ',').filter(|t| !t.is_empty()) {
            if count == 6 {
                return Err(ParseError::new(at(), "more than 6 values (expected x y z [nx ny nz])"));
            }
            let v = tok.parse::<f64>().map_err(|_| ParseError::new(at(), format!("`{tok}` is not a number")))?;
            if !v.is_finite() {
                return Err(ParseError::new(at(), format!("value `{tok}` is not finite")));
            }
            // The f32 from the text itself, not from the f64: a second rounding could differ.
            vals[count] = tok.parse::<f32>().unwrap_or(v as f32);
            if count < 3 {
                wide[count] = v;
            }
            count += 1;
        }
        if count != 3 && count != 6 {
            return Err(ParseError::new(at(), format!("expected 3 or 6 values (x y z [nx ny nz]), found {count}")));
        }
        match columns {
            None => columns = Some(count),
            Some(c) if c != count => {
                return Err(ParseError::new(at(), format!("{count} values but earlier lines have {c}")));
            }
            _ => {}
        }
        positions.push([vals[0], vals[1], vals[2]]);
        world.push(wide);
        if count == 6 {
            normals.push([vals[3], vals[4], vals[5]]);
        }
    }
    let origin = crate::geometry::cloud::choose_origin(&world, None);
    if origin != [0.0; 3] {
        positions = world.iter().map(|p| std::array::from_fn(|a| (p[a] - origin[a]) as f32)).collect();
    }
    drop(world);
    let mut cloud = PointCloud::try_new(positions).map_err(cloud_error)?;
    cloud.set_origin(origin).map_err(cloud_error)?;
    if columns == Some(6) {
        cloud.set_normals(Some(normals)).map_err(cloud_error)?;
    }
    Ok(cloud)
}

/// Serialises a cloud as XYZ text (normals appended when present; attributes are not written).
/// Coordinates are the file coordinates, origin included.
pub fn write_xyz(cloud: &PointCloud) -> Vec<u8> {
    let mut out = String::with_capacity(cloud.len() * 32);
    for (i, p) in cloud.positions().iter().enumerate() {
        let mut line: Vec<String> = if cloud.has_origin() {
            crate::geometry::cloud::format_world(cloud, i).into_iter().collect()
        } else {
            p.iter().map(|&v| crate::geometry::cloud::format_f32(v)).collect()
        };
        if let Some(n) = cloud.normals() {
            line.extend(n[i].iter().map(|&v| crate::geometry::cloud::format_f32(v)));
        }
        out.push_str(&line.join(" "));
        out.push('\n');
    }
    out.into_bytes()
}
