//! The in-memory point cloud: f32 positions in a local frame with an f64 origin, optional
//! normals, typed per-point attributes and the optional organisation (WIDTH×HEIGHT grid) that
//! depth sensors and PCL use.
//!
//! A point's coordinates in the file are `origin + position`. Readers choose the origin (see
//! [`choose_origin`]) so that geo-referenced clouds (UTM eastings near 10⁶ m) keep their
//! precision, and writers add it back; every stage in between works on the local f32 positions.

use thiserror::Error;

/// Errors raised when a [`PointCloud`] would be inconsistent.
#[derive(Debug, Error, PartialEq)]
pub enum CloudError {
    /// A per-point array does not have one entry per point.
    #[error("{what} has {got} entries but the cloud has {expected} points")]
    LengthMismatch {
        /// Which array is wrong.
        what: String,
        /// Its length.
        got: usize,
        /// The number of points.
        expected: usize,
    },
    /// A position or normal is NaN or infinite.
    #[error("{what} of point {index} is not finite")]
    NonFinite {
        /// "position" or "normal".
        what: &'static str,
        /// Index of the offending point.
        index: usize,
    },
    /// Two attributes share a name.
    #[error("attribute `{0}` is already present")]
    DuplicateAttribute(String),
    /// The organisation does not match the points.
    #[error("invalid organisation: {0}")]
    Grid(String),
    /// A point index beyond the cloud.
    #[error("point index {index} is out of range for a cloud of {len} points")]
    Index {
        /// The index.
        index: usize,
        /// The cloud's size.
        len: usize,
    },
}

/// The scalar type of an attribute, as PLY and PCD know them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Scalar {
    /// Signed 8-bit integer.
    I8,
    /// Unsigned 8-bit integer.
    U8,
    /// Signed 16-bit integer.
    I16,
    /// Unsigned 16-bit integer.
    U16,
    /// Signed 32-bit integer.
    I32,
    /// Unsigned 32-bit integer.
    U32,
    /// 32-bit float.
    F32,
    /// 64-bit float.
    F64,
}

impl Scalar {
    /// Size of one value in bytes.
    pub fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    /// Whether this is a floating-point type.
    pub fn is_float(self) -> bool {
        matches!(self, Scalar::F32 | Scalar::F64)
    }

    /// Decodes one little-endian value into f64 (exact for every type).
    pub fn decode_le(self, b: &[u8]) -> f64 {
        match self {
            Scalar::I8 => b[0] as i8 as f64,
            Scalar::U8 => b[0] as f64,
            Scalar::I16 => i16::from_le_bytes([b[0], b[1]]) as f64,
            Scalar::U16 => u16::from_le_bytes([b[0], b[1]]) as f64,
            Scalar::I32 => i32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Scalar::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Scalar::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Scalar::F64 => f64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]),
        }
    }

    /// Encodes `v` (already known to be representable) as little-endian bytes appended to `out`.
    pub fn encode_le(self, v: f64, out: &mut Vec<u8>) {
        match self {
            Scalar::I8 => out.push(v as i8 as u8),
            Scalar::U8 => out.push(v as u8),
            Scalar::I16 => out.extend_from_slice(&(v as i16).to_le_bytes()),
            Scalar::U16 => out.extend_from_slice(&(v as u16).to_le_bytes()),
            Scalar::I32 => out.extend_from_slice(&(v as i32).to_le_bytes()),
            Scalar::U32 => out.extend_from_slice(&(v as u32).to_le_bytes()),
            Scalar::F32 => out.extend_from_slice(&(v as f32).to_le_bytes()),
            Scalar::F64 => out.extend_from_slice(&v.to_le_bytes()),
        }
    }

    /// Formats the little-endian value `b` as text, exactly (shortest round-trip for floats).
    pub fn format_le(self, b: &[u8]) -> String {
        match self {
            Scalar::F32 => format_f32(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            Scalar::F64 => {
                let v = self.decode_le(b);
                if v.is_nan() { "nan".into() } else { v.to_string() }
            }
            _ => (self.decode_le(b) as i64).to_string(),
        }
    }

    /// Parses one text token as this type; `None` when it is not a number of this type.
    pub fn parse_le(self, tok: &str, out: &mut Vec<u8>) -> Option<()> {
        match self {
            Scalar::I8 => out.push(tok.parse::<i8>().ok()? as u8),
            Scalar::U8 => out.push(tok.parse::<u8>().ok()?),
            Scalar::I16 => out.extend_from_slice(&tok.parse::<i16>().ok()?.to_le_bytes()),
            Scalar::U16 => out.extend_from_slice(&tok.parse::<u16>().ok()?.to_le_bytes()),
            Scalar::I32 => out.extend_from_slice(&tok.parse::<i32>().ok()?.to_le_bytes()),
            Scalar::U32 => out.extend_from_slice(&tok.parse::<u32>().ok()?.to_le_bytes()),
            Scalar::F32 => out.extend_from_slice(&parse_float(tok)?.to_le_bytes()),
            Scalar::F64 => out.extend_from_slice(&parse_double(tok)?.to_le_bytes()),
        }
        Some(())
    }
}

/// Formats an f32 as the shortest text that reads back to the same value; NaN as `nan` (PCL's way).
pub fn format_f32(v: f32) -> String {
    if v.is_nan() { "nan".into() } else { v.to_string() }
}

/// The file coordinates of point `i` as text: origin + position, with the fewest decimals that
/// still name the same f32 position, so `500000.1` stays `500000.1` and not
/// `500000.10000000149`.
///
/// # Example
/// ```
/// let c = sfcnet::PointCloud::from_world(&[[500_000.1, 0.0, 7.0], [500_003.0, 2.0, 9.0]], None).unwrap();
/// assert_eq!(sfcnet::geometry::cloud::format_world(&c, 0), ["500000.1", "0", "7"]);
/// ```
///
/// # Panics
/// When `i` is out of range.
pub fn format_world(cloud: &PointCloud, i: usize) -> [String; 3] {
    let (p, o) = (cloud.positions()[i], cloud.origin());
    std::array::from_fn(|a| format_coordinate(o[a], p[a]))
}

/// `origin + local` as text with the fewest decimals that still name the same f32 `local`
/// (see [`format_world`]).
pub fn format_coordinate(origin: f64, local: f32) -> String {
    let v = origin + local as f64;
    if origin == 0.0 {
        return format_f32(local);
    }
    let mag = local.abs();
    let next = f32::from_bits(mag.to_bits().saturating_add(1));
    let gap = if next.is_finite() { (next - mag) as f64 } else { f64::from(f32::EPSILON) * mag as f64 };
    let finest = (-(gap / 2.0).log10()).ceil().clamp(0.0, 17.0) as usize;
    for d in finest.saturating_sub(4)..=finest {
        let s = format!("{v:.d$}");
        if s.parse::<f64>().is_ok_and(|back| (back - origin) as f32 == local) {
            return trim_decimals(s);
        }
    }
    v.to_string()
}

fn trim_decimals(s: String) -> String {
    if !s.contains('.') {
        return s;
    }
    let t = s.trim_end_matches('0').trim_end_matches('.');
    if t.is_empty() || t == "-" { "0".into() } else { t.to_string() }
}

/// Parses an f32, accepting `nan`/`inf` spellings as C's `strtof` does.
pub fn parse_float(tok: &str) -> Option<f32> {
    tok.parse::<f32>().ok()
}

/// Parses an f64, accepting `nan`/`inf` spellings as C's `strtod` does.
pub fn parse_double(tok: &str) -> Option<f64> {
    tok.parse::<f64>().ok()
}

/// One named per-point attribute, stored as little-endian bytes of its original type so that
/// reading and writing keep every bit (packed PCL `rgb` floats included).
#[derive(Debug, Clone, PartialEq)]
pub struct Attribute {
    name: String,
    scalar: Scalar,
    data: Vec<u8>,
}

impl Attribute {
    /// Builds an attribute from raw little-endian bytes.
    ///
    /// # Returns
    /// `None` when `data` is not a whole number of values.
    pub fn from_le_bytes(name: impl Into<String>, scalar: Scalar, data: Vec<u8>) -> Option<Self> {
        data.len().is_multiple_of(scalar.size()).then(|| Attribute { name: name.into(), scalar, data })
    }

    /// Builds an f32 attribute.
    pub fn from_f32(name: impl Into<String>, values: &[f32]) -> Self {
        let data = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        Attribute { name: name.into(), scalar: Scalar::F32, data }
    }

    /// Builds an i32 attribute.
    pub fn from_i32(name: impl Into<String>, values: &[i32]) -> Self {
        let data = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        Attribute { name: name.into(), scalar: Scalar::I32, data }
    }

    /// Builds a u8 attribute.
    pub fn from_u8(name: impl Into<String>, values: Vec<u8>) -> Self {
        Attribute { name: name.into(), scalar: Scalar::U8, data: values }
    }

    /// The attribute's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Its scalar type.
    pub fn scalar(&self) -> Scalar {
        self.scalar
    }

    /// Number of values.
    pub fn len(&self) -> usize {
        self.data.len() / self.scalar.size()
    }

    /// Whether it holds no value.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// The little-endian bytes of value `i`.
    pub fn bytes(&self, i: usize) -> &[u8] {
        let s = self.scalar.size();
        &self.data[i * s..(i + 1) * s]
    }

    /// Value `i` converted to f64 (exact for every scalar type).
    pub fn get(&self, i: usize) -> f64 {
        self.scalar.decode_le(self.bytes(i))
    }

    /// All values as f64.
    pub fn to_f64(&self) -> Vec<f64> {
        (0..self.len()).map(|i| self.get(i)).collect()
    }
}

/// The organisation of a cloud read from an organised PCD (a depth image): `cells[i]` is the
/// row-major grid cell of point `i`; cells without a point held NaN and were skipped.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// Grid width (PCD `WIDTH`).
    pub width: usize,
    /// Grid height (PCD `HEIGHT`).
    pub height: usize,
    /// Grid cell of every point, strictly increasing.
    pub cells: Vec<usize>,
}

impl Grid {
    /// Number of grid cells that held no valid point.
    pub fn skipped(&self) -> usize {
        self.width * self.height - self.cells.len()
    }
}

/// The integer grid that LAS stores coordinates on: `coordinate = offset + scale · integer`.
/// A cloud read from LAS keeps its file's grid so that writing it back gives the same integers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quantization {
    /// Grid step per axis (LAS `x_scale_factor` …), positive.
    pub scale: [f64; 3],
    /// Grid offset per axis (LAS `x_offset` …).
    pub offset: [f64; 3],
}

impl Quantization {
    /// The grid value nearest to `v` on `axis`.
    pub fn snap(&self, axis: usize, v: f64) -> f64 {
        self.offset[axis] + self.scale[axis] * ((v - self.offset[axis]) / self.scale[axis]).round()
    }
}

/// The origin a reader gives a cloud whose file coordinates are `points`.
///
/// The origin stays zero when every coordinate is an f32 value already (nothing to keep), or
/// when casting to f32 would move no point by more than a millionth of the cloud's extent.
/// Otherwise (a point at 5·10⁵ m keeps only ~3 cm as f32) it is the centre of the bounding box,
/// rounded to a power of ten below the extent (or snapped to `grid`), so the local positions
/// are small and exact to about 10⁻⁷ of the extent. With a `grid`, f32 must also hold every
/// point to a quarter grid step. A cloud without extent (one point, or coincident points) and
/// without a grid keeps the zero origin.
///
/// # Example
/// ```
/// let far = [[500_000.1, 4_000_000.2, 10.0], [500_010.7, 4_000_020.3, 12.5]];
/// let o = sfcnet::geometry::cloud::choose_origin(&far, None);
/// assert_eq!(o, [500_010.0, 4_000_010.0, 10.0]); // the centre, rounded to tens (extent 20.1)
/// assert_eq!(sfcnet::geometry::cloud::choose_origin(&[[0.5, 1.0, 2.0]], None), [0.0; 3]);
/// ```
pub fn choose_origin(points: &[[f64; 3]], grid: Option<&Quantization>) -> [f64; 3] {
    let Some(first) = points.first() else { return [0.0; 3] };
    // Coordinates that are f32 values already (a float PLY or PCD) lose nothing as they are.
    if points.iter().all(|p| p.iter().all(|&c| f64::from(c as f32) == c)) {
        return [0.0; 3];
    }
    let (mut lo, mut hi) = (*first, *first);
    for p in points {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    origin_for_bounds(lo, hi, grid)
}

/// [`choose_origin`] from the bounding box alone (LAS headers carry it), so a streaming reader
/// can place points before it has seen them all.
pub fn origin_for_bounds(lo: [f64; 3], hi: [f64; 3], grid: Option<&Quantization>) -> [f64; 3] {
    let extent = (0..3).map(|a| hi[a] - lo[a]).fold(0.0f64, f64::max);
    let far = (0..3).map(|a| lo[a].abs().max(hi[a].abs())).fold(0.0f64, f64::max);
    if !(extent.is_finite() && far.is_finite()) {
        return [0.0; 3];
    }
    let tolerance = match grid {
        // On an integer grid f32 must also hold every point to a quarter step, so that a writer
        // with the same grid gives the same integers back.
        Some(g) => (extent * 1e-6).min(g.scale.iter().copied().fold(f64::INFINITY, f64::min) / 4.0),
        // A lone point (or coincident ones) has no extent to be precise about.
        None if extent == 0.0 => return [0.0; 3],
        None => extent * 1e-6,
    };
    // f32 rounding moves a coordinate c by up to |c|·2⁻²⁴.
    if far * 2f64.powi(-24) <= tolerance {
        return [0.0; 3];
    }
    std::array::from_fn(|a| {
        let c = 0.5 * (lo[a] + hi[a]);
        match grid {
            Some(g) => g.snap(a, c),
            None => {
                let step = 10f64.powf(extent.log10().floor());
                (c / step).round() * step
            }
        }
    })
}

/// A point cloud with f32 positions in a local frame, optional normals and per-point attributes.
///
/// Every per-point array has exactly one entry per point and positions are finite: the
/// constructors check both, so downstream stages never meet a NaN. The file coordinates of
/// point `i` are [`PointCloud::world`]`(i)` = origin + position.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PointCloud {
    positions: Vec<[f32; 3]>,
    normals: Option<Vec<[f32; 3]>>,
    attributes: Vec<Attribute>,
    grid: Option<Grid>,
    origin: [f64; 3],
    quantization: Option<Quantization>,
}

fn first_non_finite(v: &[[f32; 3]]) -> Option<usize> {
    v.iter().position(|p| !p.iter().all(|c| c.is_finite()))
}

impl PointCloud {
    /// Builds a cloud from positions.
    ///
    /// # Panics
    /// When a coordinate is not finite; see [`PointCloud::try_new`].
    pub fn new(positions: Vec<[f32; 3]>) -> Self {
        Self::try_new(positions).expect("finite positions")
    }

    /// The points `indices` (in that order) with their normals and attributes; the
    /// organisation grid is dropped.
    ///
    /// # Errors
    /// An index out of range.
    pub fn select(&self, indices: &[usize]) -> Result<PointCloud, CloudError> {
        if let Some(&bad) = indices.iter().find(|&&i| i >= self.len()) {
            return Err(CloudError::Index { index: bad, len: self.len() });
        }
        let mut out = PointCloud::try_new(indices.iter().map(|&i| self.positions()[i]).collect())?;
        out.origin = self.origin;
        out.quantization = self.quantization;
        if let Some(n) = self.normals() {
            out.set_normals(Some(indices.iter().map(|&i| n[i]).collect()))?;
        }
        for a in self.attributes() {
            let data: Vec<u8> = indices.iter().flat_map(|&i| a.bytes(i).iter().copied()).collect();
            if let Some(attr) = Attribute::from_le_bytes(a.name(), a.scalar(), data) {
                out.add_attribute(attr)?;
            }
        }
        Ok(out)
    }

    /// Builds a cloud from positions, rejecting NaN and infinite coordinates.
    ///
    /// # Example
    /// ```
    /// let c = sfcnet::PointCloud::try_new(vec![[0.0, 1.0, 2.0]]).unwrap();
    /// assert_eq!(c.len(), 1);
    /// assert!(sfcnet::PointCloud::try_new(vec![[f32::NAN, 0.0, 0.0]]).is_err());
    /// ```
    pub fn try_new(positions: Vec<[f32; 3]>) -> Result<Self, CloudError> {
        if let Some(index) = first_non_finite(&positions) {
            return Err(CloudError::NonFinite { what: "position", index });
        }
        Ok(PointCloud { positions, ..Default::default() })
    }

    /// Builds a cloud from file coordinates in f64, choosing the origin with [`choose_origin`].
    ///
    /// # Example
    /// ```
    /// let c = sfcnet::PointCloud::from_world(&[[500_000.3, 0.0, 0.0], [500_001.3, 1.0, 1.0]], None).unwrap();
    /// assert_eq!(c.origin(), [500_001.0, 1.0, 1.0]);
    /// assert_eq!(c.positions()[0], [-0.7, -1.0, -1.0]);
    /// assert!((c.world(1)[0] - 500_001.3).abs() < 1e-6);
    /// ```
    ///
    /// # Errors
    /// A coordinate that is not finite.
    pub fn from_world(points: &[[f64; 3]], grid: Option<Quantization>) -> Result<Self, CloudError> {
        if let Some(index) = points.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
            return Err(CloudError::NonFinite { what: "position", index });
        }
        let origin = choose_origin(points, grid.as_ref());
        let local = points.iter().map(|p| std::array::from_fn(|a| (p[a] - origin[a]) as f32)).collect();
        let mut cloud = PointCloud::try_new(local)?;
        cloud.origin = origin;
        cloud.quantization = grid;
        Ok(cloud)
    }

    /// The f64 origin of the local frame: file coordinates = origin + position.
    pub fn origin(&self) -> [f64; 3] {
        self.origin
    }

    /// Sets the origin (the positions are not moved).
    ///
    /// # Errors
    /// A coordinate that is not finite.
    pub fn set_origin(&mut self, origin: [f64; 3]) -> Result<(), CloudError> {
        if !origin.iter().all(|c| c.is_finite()) {
            return Err(CloudError::NonFinite { what: "origin", index: 0 });
        }
        self.origin = origin;
        Ok(())
    }

    /// Whether the origin is not zero, i.e. writers must add it back in f64.
    pub fn has_origin(&self) -> bool {
        self.origin != [0.0; 3]
    }

    /// The file coordinates of point `i` (origin + position, in f64).
    ///
    /// # Panics
    /// When `i` is out of range.
    pub fn world(&self, i: usize) -> [f64; 3] {
        let p = self.positions[i];
        std::array::from_fn(|a| self.origin[a] + p[a] as f64)
    }

    /// Gives this cloud the origin and integer grid of `other`, for a cloud derived from it.
    pub fn set_frame_of(&mut self, other: &PointCloud) {
        self.origin = other.origin;
        self.quantization = other.quantization;
    }

    /// The LAS integer grid the coordinates came on, when read from LAS/LAZ.
    pub fn quantization(&self) -> Option<Quantization> {
        self.quantization
    }

    /// Sets (or removes) the integer grid that a LAS writer uses.
    pub fn set_quantization(&mut self, grid: Option<Quantization>) {
        self.quantization = grid;
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether the cloud has no point.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Point positions.
    pub fn positions(&self) -> &[[f32; 3]] {
        &self.positions
    }

    /// Normals, when the cloud has them.
    pub fn normals(&self) -> Option<&[[f32; 3]]> {
        self.normals.as_deref()
    }

    /// Extra per-point attributes in file order.
    pub fn attributes(&self) -> &[Attribute] {
        &self.attributes
    }

    /// The attribute called `name`.
    pub fn attribute(&self, name: &str) -> Option<&Attribute> {
        self.attributes.iter().find(|a| a.name == name)
    }

    /// The organisation, for clouds read from organised PCD files.
    pub fn grid(&self) -> Option<&Grid> {
        self.grid.as_ref()
    }

    /// Replaces the positions (same count), e.g. with consolidated ones.
    pub fn set_positions(&mut self, positions: Vec<[f32; 3]>) -> Result<(), CloudError> {
        self.check_len("positions", positions.len())?;
        if let Some(index) = first_non_finite(&positions) {
            return Err(CloudError::NonFinite { what: "position", index });
        }
        self.positions = positions;
        Ok(())
    }

    /// Sets (or removes) the normals.
    pub fn set_normals(&mut self, normals: Option<Vec<[f32; 3]>>) -> Result<(), CloudError> {
        if let Some(n) = &normals {
            self.check_len("normals", n.len())?;
            if let Some(index) = first_non_finite(n) {
                return Err(CloudError::NonFinite { what: "normal", index });
            }
        }
        self.normals = normals;
        Ok(())
    }

    /// Adds an attribute; a name already present is an error.
    pub fn add_attribute(&mut self, attribute: Attribute) -> Result<(), CloudError> {
        self.check_len(&format!("attribute `{}`", attribute.name), attribute.len())?;
        if self.attribute(&attribute.name).is_some() {
            return Err(CloudError::DuplicateAttribute(attribute.name));
        }
        self.attributes.push(attribute);
        Ok(())
    }

    /// Adds an attribute, replacing one of the same name.
    pub fn set_attribute(&mut self, attribute: Attribute) -> Result<(), CloudError> {
        self.remove_attribute(&attribute.name);
        self.add_attribute(attribute)
    }

    /// Removes the attribute called `name`, returning it.
    pub fn remove_attribute(&mut self, name: &str) -> Option<Attribute> {
        let i = self.attributes.iter().position(|a| a.name == name)?;
        Some(self.attributes.remove(i))
    }

    /// Sets the organisation; cells must be strictly increasing and inside the grid.
    pub fn set_grid(&mut self, grid: Option<Grid>) -> Result<(), CloudError> {
        if let Some(g) = &grid {
            self.check_len("grid cells", g.cells.len())?;
            let total = g.width.checked_mul(g.height).ok_or_else(|| CloudError::Grid("size overflows".into()))?;
            if g.cells.windows(2).any(|w| w[0] >= w[1]) || g.cells.last().is_some_and(|&c| c >= total) {
                return Err(CloudError::Grid("cells must be increasing and inside the grid".into()));
            }
        }
        self.grid = grid;
        Ok(())
    }

    fn check_len(&self, what: &str, got: usize) -> Result<(), CloudError> {
        if got != self.positions.len() {
            return Err(CloudError::LengthMismatch { what: what.into(), got, expected: self.positions.len() });
        }
        Ok(())
    }

    /// Axis-aligned bounds `(min, max)`; `None` for an empty cloud.
    pub fn bounds(&self) -> Option<([f32; 3], [f32; 3])> {
        let first = *self.positions.first()?;
        Some(self.positions.iter().fold((first, first), |(mut lo, mut hi), p| {
            for a in 0..3 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
            (lo, hi)
        }))
    }
}
