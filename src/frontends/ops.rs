//! The operation registry: every processing step declared once, with a machine name, a
//! MeshLab-style human name, a python-style name, a description and typed parameters (defaults,
//! ranges, help), so that `sfcnet filters`, `sfcnet filter NAME …` and (later) MeshLab scripts
//! and YAML pipelines share one declaration.

use thiserror::Error;

use crate::geometry::normalize::bbox_diagonal;

use crate::detect::{DetectorConfig, Method, Thinning, detect_cloud};
use crate::geometry::cloud::PointCloud;
use crate::geometry::neighbors::farthest_point_sampling;
use crate::geometry::normalize::Normalization;
use crate::handoff::{DEFAULT_NORMAL_K as NORMAL_K, DEFAULT_SEED as HANDOFF_SEED, SharpPoints, handoff_cloud};

/// Errors of the registry; each lists what is known.
#[derive(Debug, Error, PartialEq)]
pub enum OpError {
    /// No operation has this name.
    #[error("unknown operation `{name}`; known: {known}")]
    UnknownOperation {
        /// The name asked for.
        name: String,
        /// The known machine names.
        known: String,
    },
    /// The operation has no such parameter.
    #[error("operation `{op}` has no parameter `{name}`; known: {known}")]
    UnknownParameter {
        /// The operation.
        op: String,
        /// The parameter asked for.
        name: String,
        /// Its known parameters.
        known: String,
    },
    /// A value does not parse as the parameter's type or lies outside its range.
    #[error("operation `{op}`, parameter `{name}`: {reason}")]
    BadValue {
        /// The operation.
        op: String,
        /// The parameter.
        name: String,
        /// Expected type or range.
        reason: String,
    },
    /// The operation failed on the data.
    #[error("operation `{op}`: {reason}")]
    Failed {
        /// The operation.
        op: String,
        /// Why.
        reason: String,
    },
}

/// The type of a parameter (with MeshLab's name for it).
#[derive(Debug, Clone, PartialEq)]
pub enum ParamType {
    /// `RichBool`.
    Bool,
    /// `RichInt` within `[min, max]`.
    Int {
        /// Smallest value.
        min: i64,
        /// Largest value.
        max: i64,
    },
    /// `RichFloat` within `[min, max]`.
    Float {
        /// Smallest value.
        min: f64,
        /// Largest value.
        max: f64,
    },
    /// `RichEnum` with these choices.
    Enum(&'static [&'static str]),
    /// `RichAbsPerc`: a length, absolute in input units (`0.02`) or a percentage of the
    /// bounding-box diagonal (`1.5%`, MeshLab's convention), at most `max_percent` %.
    AbsPerc {
        /// Largest percentage (and, through the diagonal, largest absolute value).
        max_percent: f64,
    },
    /// `RichPosition`: a 3D point in input coordinates (`x,y,z`, or `[x, y, z]` in YAML).
    Position,
    /// A file path: `RichOpenFile` for a file read, `RichSaveFile` for one written.
    Path {
        /// Whether the file is written.
        save: bool,
    },
}

impl ParamType {
    /// MeshLab's type name.
    pub fn meshlab(&self) -> &'static str {
        match self {
            ParamType::Bool => "RichBool",
            ParamType::Int { .. } => "RichInt",
            ParamType::Float { .. } => "RichFloat",
            ParamType::Enum(_) => "RichEnum",
            ParamType::AbsPerc { .. } => "RichAbsPerc",
            ParamType::Position => "RichPosition",
            ParamType::Path { save: false } => "RichOpenFile",
            ParamType::Path { save: true } => "RichSaveFile",
        }
    }
}

/// A parameter value.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A flag.
    Bool(bool),
    /// An integer.
    Int(i64),
    /// A number.
    Float(f64),
    /// One of an enum's choices.
    Enum(String),
    /// A file path.
    Path(String),
    /// A length: `percent` of the bounding-box diagonal, or absolute.
    Length {
        /// The number.
        value: f64,
        /// Whether it is a percentage of the diagonal.
        percent: bool,
    },
    /// A 3D position.
    Position([f64; 3]),
}

impl Value {
    /// A length in input units for a cloud whose bounding-box diagonal is `diagonal`.
    pub fn length(&self, diagonal: f64) -> f64 {
        match self {
            Value::Length { value, percent: true } => value / 100.0 * diagonal,
            Value::Length { value, percent: false } | Value::Float(value) => *value,
            _ => 0.0,
        }
    }
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Bool(b) => write!(f, "{b}"),
            Value::Int(i) => write!(f, "{i}"),
            Value::Float(x) => write!(f, "{x}"),
            Value::Enum(s) | Value::Path(s) => write!(f, "{s}"),
            Value::Length { value, percent: true } => write!(f, "{value}%"),
            Value::Length { value, percent: false } => write!(f, "{value}"),
            Value::Position(p) => write!(f, "{},{},{}", p[0], p[1], p[2]),
        }
    }
}

/// One declared parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamSpec {
    /// snake_case name (CLI `--param`, YAML `options`).
    pub name: &'static str,
    /// MeshLab-style description.
    pub human: &'static str,
    /// Its type and range.
    pub kind: ParamType,
    /// Its default.
    pub default: Value,
    /// Help text.
    pub help: &'static str,
}

impl ParamSpec {
    /// Parses `text` as this parameter's value, checking the type and range.
    pub fn parse(&self, op: &str, text: &str) -> Result<Value, OpError> {
        let bad = |reason: String| OpError::BadValue { op: op.into(), name: self.name.into(), reason };
        match &self.kind {
            ParamType::Bool => match text {
                "true" | "1" => Ok(Value::Bool(true)),
                "false" | "0" => Ok(Value::Bool(false)),
                _ => Err(bad(format!("`{text}` is not a bool (true/false)"))),
            },
            ParamType::Int { min, max } => {
                let v: i64 = text.parse().map_err(|_| bad(format!("`{text}` is not an integer")))?;
                if v < *min || v > *max {
                    return Err(bad(format!("{v} is outside [{min}, {max}]")));
                }
                Ok(Value::Int(v))
            }
            ParamType::Float { min, max } => {
                let v: f64 = text.parse().map_err(|_| bad(format!("`{text}` is not a number")))?;
                if !v.is_finite() || v < *min || v > *max {
                    return Err(bad(format!("{v} is outside [{min}, {max}]")));
                }
                Ok(Value::Float(v))
            }
            ParamType::AbsPerc { max_percent } => {
                let (num, percent) = match text.strip_suffix('%') {
                    Some(n) => (n.trim(), true),
                    None => (text, false),
                };
                let v: f64 = num
                    .parse()
                    .map_err(|_| bad(format!("`{text}` is not a length (a number, or a percentage like 1.5%)")))?;
                if !v.is_finite() || v <= 0.0 || (percent && v > *max_percent) {
                    return Err(bad(format!("{text} is outside (0, {max_percent}%] (or a positive absolute length)")));
                }
                Ok(Value::Length { value: v, percent })
            }
            ParamType::Position => {
                let t = text.trim().trim_start_matches('[').trim_end_matches(']');
                let parts: Vec<&str> = t.split(',').map(str::trim).collect();
                let nums: Vec<f64> =
                    parts.iter().filter_map(|p| p.parse::<f64>().ok()).filter(|v| v.is_finite()).collect();
                if parts.len() != 3 || nums.len() != 3 {
                    return Err(bad(format!("`{text}` is not a position (three finite numbers x,y,z)")));
                }
                Ok(Value::Position([nums[0], nums[1], nums[2]]))
            }
            ParamType::Path { .. } => {
                if text.is_empty() {
                    return Err(bad("an empty path".into()));
                }
                Ok(Value::Path(text.into()))
            }
            ParamType::Enum(choices) => {
                if choices.contains(&text) {
                    Ok(Value::Enum(text.into()))
                } else {
                    Err(bad(format!("`{text}` is not one of {}", choices.join(", "))))
                }
            }
        }
    }
}

/// How an operation runs: its resolved arguments and the current cloud in, the new cloud out.
pub type RunFn = fn(&Args, &PointCloud) -> Result<PointCloud, String>;

/// One declared operation: its names, parameters, pipeline stage types and the function that
/// runs it, in one entry, so that the declaration and the implementation cannot disagree.
#[derive(Debug, Clone)]
pub struct OpSpec {
    /// Machine name (`sharp_features`).
    pub name: &'static str,
    /// MeshLab-style name ("Point Set: Sharp Feature Detection").
    pub human: &'static str,
    /// python-style name (`apply_sharp_feature_detection`).
    pub python: &'static str,
    /// What it does.
    pub description: &'static str,
    /// Its parameters.
    pub params: Vec<ParamSpec>,
    /// The pipeline stage types that run it (`filters.sharp_features`, `readers.ply`, ...).
    pub stages: &'static [&'static str],
    /// Whether it starts a chain (reads a cloud rather than transforming one).
    pub reader: bool,
    /// Runs it.
    pub run: RunFn,
}

impl PartialEq for OpSpec {
    /// Operations are the same when their declarations are (`run` is the name's function).
    fn eq(&self, o: &OpSpec) -> bool {
        (self.name, self.human, self.python, self.description, &self.params, self.stages, self.reader)
            == (o.name, o.human, o.python, o.description, &o.params, o.stages, o.reader)
    }
}

/// The resolved arguments of one call, read by type: a name the operation does not declare, or
/// a value of another type than the accessor's, is an error naming both, never a default.
pub struct Args<'a> {
    op: &'static str,
    values: &'a [(&'static str, Value)],
}

impl<'a> Args<'a> {
    /// The arguments `values` of operation `op`.
    pub fn new(op: &'static str, values: &'a [(&'static str, Value)]) -> Args<'a> {
        Args { op, values }
    }

    fn get(&self, name: &str) -> Result<&'a Value, String> {
        self.values
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| v)
            .ok_or_else(|| format!("parameter `{name}` is not declared by `{}`", self.op))
    }

    fn wrong(&self, name: &str, v: &Value, want: &str) -> String {
        format!("parameter `{name}` of `{}` holds {v:?}, not {want}", self.op)
    }

    /// An integer parameter.
    pub fn int(&self, name: &str) -> Result<i64, String> {
        match self.get(name)? {
            Value::Int(i) => Ok(*i),
            v => Err(self.wrong(name, v, "an integer")),
        }
    }

    /// A non-negative integer parameter as a count.
    pub fn count(&self, name: &str) -> Result<usize, String> {
        let i = self.int(name)?;
        usize::try_from(i).map_err(|_| format!("parameter `{name}` of `{}` is {i}, not a count", self.op))
    }

    /// A number parameter.
    pub fn float(&self, name: &str) -> Result<f64, String> {
        match self.get(name)? {
            Value::Float(x) => Ok(*x),
            v => Err(self.wrong(name, v, "a number")),
        }
    }

    /// A flag parameter.
    pub fn flag(&self, name: &str) -> Result<bool, String> {
        match self.get(name)? {
            Value::Bool(b) => Ok(*b),
            v => Err(self.wrong(name, v, "a flag")),
        }
    }

    /// An enum parameter's choice.
    pub fn choice(&self, name: &str) -> Result<&'a str, String> {
        match self.get(name)? {
            Value::Enum(c) => Ok(c),
            v => Err(self.wrong(name, v, "a choice")),
        }
    }

    /// A path parameter.
    pub fn path(&self, name: &str) -> Result<&'a str, String> {
        match self.get(name)? {
            Value::Path(p) => Ok(p),
            v => Err(self.wrong(name, v, "a path")),
        }
    }

    /// A length parameter in input units, for a cloud of bounding-box diagonal `diagonal`.
    pub fn length(&self, name: &str, diagonal: f64) -> Result<f64, String> {
        match self.get(name)? {
            v @ Value::Length { .. } => Ok(v.length(diagonal)),
            v => Err(self.wrong(name, v, "a length")),
        }
    }

    /// A position parameter.
    pub fn position(&self, name: &str) -> Result<[f64; 3], String> {
        match self.get(name)? {
            Value::Position(p) => Ok(*p),
            v => Err(self.wrong(name, v, "a position")),
        }
    }
}

fn detection_params() -> Vec<ParamSpec> {
    vec![
        ParamSpec {
            name: "method",
            human: "Detection method",
            kind: ParamType::Enum(&["learned", "classic"]),
            default: Value::Enum("learned".into()),
            help: "learned: the embedded SFCNet model; classic: covariance analysis of k neighbours.",
        },
        ParamSpec {
            name: "k",
            human: "Neighbours per point",
            kind: ParamType::Int { min: 3, max: 1024 },
            default: Value::Int(crate::detect::classic::DEFAULT_K as i64),
            help: "Neighbourhood size of the covariance analysis (classic method).",
        },
        ParamSpec {
            name: "threshold",
            human: "Sharpness threshold",
            kind: ParamType::Float { min: -1.0, max: 1.0 },
            default: Value::Float(-1.0),
            help: "Classic: fixed threshold on the sharpness score in [0,1], negative for the adaptive one. Learned: probability in (0,1), negative for the model's own.",
        },
        ParamSpec {
            name: "passes",
            human: "Test-time passes",
            kind: ParamType::Int { min: 1, max: crate::detect::learned::MAX_PASSES as i64 },
            default: Value::Int(crate::detect::learned::DEFAULT_PASSES as i64),
            help: "Learned method: runs of the network on turned views and shifted voxel grids, averaged (N passes take N times as long; the classic method ignores it).",
        },
        ParamSpec {
            name: "thin",
            human: "Network density (points)",
            kind: ParamType::Int { min: -1, max: i64::MAX },
            default: Value::Int(-1),
            help: "Learned method: a cloud of more points is subsampled for the network as if this many had been drawn (its training density; every point is still answered); -1: the model's mean training cloud size, 0: every voxel.",
        },
        ParamSpec {
            name: "refine",
            human: "Refine labels by crease distance",
            kind: ParamType::Bool,
            default: Value::Bool(true),
            help: "Learned method: re-decide each label as the distance test it is defined by, against the crease lines of the consolidated points (false: the network's probability alone).",
        },
    ]
}

fn points_param() -> ParamSpec {
    ParamSpec {
        name: "points",
        human: "Number of points (0: all)",
        kind: ParamType::Int { min: 0, max: i64::MAX },
        default: Value::Int(0),
        help: "Farthest-point subsampling to this many points; 0 keeps all.",
    }
}

fn path_param(save: bool, help: &'static str) -> ParamSpec {
    ParamSpec {
        name: "filename",
        human: if save { "Output file" } else { "Input file" },
        kind: ParamType::Path { save },
        default: Value::Path(if save { "out.ply".into() } else { "in.ply".into() }),
        help,
    }
}

fn las_write_params() -> Vec<ParamSpec> {
    let mut v = vec![
        ParamSpec {
            name: "filename",
            human: "Output file",
            kind: ParamType::Path { save: true },
            default: Value::Path("out.las".into()),
            help: "The .las or .laz file to write.",
        },
        ParamSpec {
            name: "minor_version",
            human: "LAS minor version",
            kind: ParamType::Int { min: 2, max: 4 },
            default: Value::Int(4),
            help: "LAS 1.2, 1.3 or 1.4 (PDAL's minor_version); extra bytes need no particular version.",
        },
        ParamSpec {
            name: "classify_sharp",
            human: "Classification of sharp points",
            kind: ParamType::Int { min: -1, max: 255 },
            default: Value::Int(-1),
            help: "Give points whose `sharp` attribute is 1 this classification code; -1 leaves every classification as it is.",
        },
    ];
    for (name, human, help) in [
        ("scale_x", "Scale x", "Grid step in x (PDAL's scale_x); 0: the input's grid, else 10^-7 of the extent."),
        ("scale_y", "Scale y", "Grid step in y; 0 as for scale_x."),
        ("scale_z", "Scale z", "Grid step in z; 0 as for scale_x."),
    ] {
        v.push(ParamSpec {
            name,
            human,
            kind: ParamType::Float { min: 0.0, max: 1e9 },
            default: Value::Float(0.0),
            help,
        });
    }
    v
}

/// Every operation, in a stable order.
pub fn registry() -> Vec<OpSpec> {
    [file_ops(), point_set_ops(), feature_ops(), picture_ops(), curve_ops()].concat()
}

/// Reading and writing files.
fn file_ops() -> Vec<OpSpec> {
    vec![
        OpSpec {
            name: "read",
            human: "File: Import Point Cloud",
            python: "load_new_point_cloud",
            description: "Reads a cloud (PLY, PCD, XYZ/TXT, OBJ, LAS/LAZ, E57 by extension); replaces the current one.",
            params: vec![
                path_param(false, "The file to read."),
                ParamSpec {
                    name: "scan",
                    human: "E57 scan",
                    kind: ParamType::Int { min: -1, max: i64::from(u16::MAX) },
                    default: Value::Int(-1),
                    help: "E57 only: read this scan (0-based); -1 reads every scan, each with its pose, into one cloud.",
                },
            ],
            stages: &["readers.ply", "readers.pcd", "readers.xyz", "readers.obj", "readers.las", "readers.e57"],
            reader: true,
            run: run_read,
        },
        OpSpec {
            name: "write",
            human: "File: Export Point Cloud",
            python: "save_current_point_cloud",
            description: "Writes the current cloud (PLY, PCD, XYZ, E57 by extension) and passes it on unchanged.",
            params: vec![
                path_param(true, "The file to write."),
                ParamSpec {
                    name: "ascii",
                    human: "Text encoding",
                    kind: ParamType::Bool,
                    default: Value::Bool(false),
                    help: "Write PLY/PCD as text instead of binary.",
                },
            ],
            stages: &["writers.ply", "writers.pcd", "writers.xyz", "writers.e57"],
            reader: false,
            run: run_write,
        },
        OpSpec {
            name: "write_las",
            human: "File: Export LAS/LAZ",
            python: "save_current_point_cloud_las",
            description: "Writes the current cloud as LAS 1.4 (LAZ when the name ends in .laz): a LAS input's grid and fields kept, every other attribute as extra bytes; passes the cloud on unchanged.",
            params: las_write_params(),
            stages: &["writers.las"],
            reader: false,
            run: run_write_las,
        },
    ]
}

/// Point-set preparation: normalisation, cropping, subsampling, normals.
fn point_set_ops() -> Vec<OpSpec> {
    vec![
        OpSpec {
            name: "normalize",
            human: "Point Set: Normalize to Unit Box",
            python: "apply_normalize_to_unit_box",
            description: "Centres the bounding box at the origin and scales by half its longest side, so the cloud fits [-1,1]^3.",
            params: vec![],
            stages: &["filters.normalize"],
            reader: false,
            run: run_normalize,
        },
        OpSpec {
            name: "crop",
            human: "Selection: Crop to Box",
            python: "apply_crop_to_box",
            description: "Keeps the points inside the axis-aligned box from `min` to `max` (input coordinates), with their attributes.",
            params: vec![
                ParamSpec {
                    name: "min",
                    human: "Box minimum corner",
                    kind: ParamType::Position,
                    default: Value::Position([-1e30; 3]),
                    help: "Lowest x, y, z kept.",
                },
                ParamSpec {
                    name: "max",
                    human: "Box maximum corner",
                    kind: ParamType::Position,
                    default: Value::Position([1e30; 3]),
                    help: "Highest x, y, z kept.",
                },
            ],
            stages: &["filters.crop"],
            reader: false,
            run: run_crop,
        },
        OpSpec {
            name: "subsample",
            human: "Sampling: Point Cloud Subsampling",
            python: "generate_point_cloud_subsampling",
            description: "Keeps `points` points by farthest-point sampling, or one centroid per voxel of side `voxel`.",
            params: vec![
                ParamSpec {
                    name: "method",
                    human: "Method",
                    kind: ParamType::Enum(&["farthest", "voxel"]),
                    default: Value::Enum("farthest".into()),
                    help: "farthest: farthest-point sampling; voxel: one centroid per occupied voxel.",
                },
                ParamSpec {
                    name: "points",
                    human: "Number of points",
                    kind: ParamType::Int { min: 1, max: i64::MAX },
                    default: Value::Int(10_000),
                    help: "Points kept by farthest-point sampling.",
                },
                ParamSpec {
                    name: "voxel",
                    human: "Voxel size",
                    kind: ParamType::AbsPerc { max_percent: 100.0 },
                    default: Value::Length { value: 1.0, percent: true },
                    help: "Voxel side: absolute (input units) or a percentage of the bounding-box diagonal.",
                },
                seed_param("Seed of the first farthest-point sample."),
            ],
            stages: &["filters.subsample"],
            reader: false,
            run: run_subsample,
        },
        OpSpec {
            name: "estimate_normals",
            human: "Normals: Compute Oriented Normals",
            python: "compute_oriented_normals",
            description: "PCA normals of the k nearest neighbours, oriented consistently over the whole cloud (minimum spanning tree).",
            params: vec![ParamSpec {
                name: "k",
                human: "Neighbours per point",
                kind: ParamType::Int { min: 3, max: 1024 },
                default: Value::Int(NORMAL_K as i64),
                help: "Neighbourhood size.",
            }],
            stages: &["filters.estimate_normals"],
            reader: false,
            run: run_estimate_normals,
        },
    ]
}

/// Detection, consolidation and the reconstruction hand-off.
fn feature_ops() -> Vec<OpSpec> {
    vec![
        OpSpec {
            name: "sharp_features",
            human: "Point Set: Sharp Feature Detection",
            python: "apply_sharp_feature_detection",
            description: "Labels every point sharp or smooth and adds sharp, sharpness, dx dy dz and red green blue, as `sfcnet detect` writes them.",
            params: detection_params(),
            stages: &["filters.sharp_features"],
            reader: false,
            run: run_sharp_features,
        },
        OpSpec {
            name: "consolidate",
            human: "Point Set: Sharp Feature Consolidation",
            python: "apply_sharp_feature_consolidation",
            description: "Moves sharp points onto their creases, subsamples, and adds normals oriented over the whole cloud (the reconstruction hand-off).",
            params: {
                let mut p = detection_params();
                p.push(points_param());
                p.push(ParamSpec {
                    name: "join",
                    human: "Keep original sharp points",
                    kind: ParamType::Bool,
                    default: Value::Bool(false),
                    help: "Add the consolidated points beside the originals instead of replacing them.",
                });
                p
            },
            stages: &["filters.consolidate"],
            reader: false,
            run: run_consolidate,
        },
        OpSpec {
            name: "reconstruction_handoff",
            human: "Point Set: Reconstruction Hand-off (Screened Poisson)",
            python: "generate_reconstruction_handoff",
            description: "Consolidates as `consolidate` does and writes a MeshLab Screened Poisson script for the result (run it with `meshlabserver -i CLOUD -o MESH -s SCRIPT`).",
            params: {
                let mut p = detection_params();
                p.push(points_param());
                p.push(ParamSpec {
                    name: "script",
                    human: "Reconstruction script",
                    kind: ParamType::Path { save: true },
                    default: Value::Path("poisson.mlx".into()),
                    help: "Where the MeshLab Screened Poisson script is written.",
                });
                p.push(ParamSpec {
                    name: "depth",
                    human: "Reconstruction depth",
                    kind: ParamType::Int { min: 1, max: 16 },
                    default: Value::Int(8),
                    help: "Octree depth of the Screened Poisson reconstruction.",
                });
                p
            },
            stages: &["handoff.reconstruction"],
            reader: false,
            run: run_reconstruction_handoff,
        },
    ]
}

/// Pictures.
fn picture_ops() -> Vec<OpSpec> {
    vec![OpSpec {
        name: "render",
        human: "Render: Save Snapshot (PNG)",
        python: "save_snapshot",
        description: "Draws the cloud into a PNG (sharp points red from a `sharp` attribute, others grey; optionally the extracted primitives in blue) and passes it on unchanged.",
        params: vec![
            path_param(true, "The PNG to write."),
            ParamSpec {
                name: "view",
                human: "View",
                kind: ParamType::Enum(&["iso", "top", "front", "side"]),
                default: Value::Enum("iso".into()),
                help: "Viewing direction.",
            },
            ParamSpec {
                name: "width",
                human: "Width (pixels)",
                kind: ParamType::Int { min: 1, max: 16384 },
                default: Value::Int(1024),
                help: "Image width.",
            },
            ParamSpec {
                name: "height",
                human: "Height (pixels)",
                kind: ParamType::Int { min: 1, max: 16384 },
                default: Value::Int(768),
                help: "Image height.",
            },
            ParamSpec {
                name: "primitives",
                human: "Draw primitives",
                kind: ParamType::Bool,
                default: Value::Bool(false),
                help: "Extract segments and circles from the sharp points and draw them.",
            },
            ParamSpec {
                name: "graph",
                human: "Draw crease graph",
                kind: ParamType::Bool,
                default: Value::Bool(false),
                help: "Build the crease graph of the sharp points and draw it: curves coloured by instance, corners as dots.",
            },
        ],
        stages: &["writers.png"],
        reader: false,
        run: run_render,
    }]
}

/// Curves from the sharp points: primitives, resampling, the crease graph.
fn curve_ops() -> Vec<OpSpec> {
    vec![
        OpSpec {
            name: "extract_primitives",
            human: "Point Set: Extract Feature Lines and Circles",
            python: "compute_feature_primitives",
            description: "Fits segments and circles/arcs to the consolidated sharp points (RANSAC) and adds `primitive` (int: primitive index, -1 for none) to every point.",
            params: {
                let mut p = detection_params();
                p.push(seed_param("Seed of the RANSAC sampling."));
                p
            },
            stages: &["filters.extract_primitives", "filters.primitives"],
            reader: false,
            run: run_extract_primitives,
        },
        OpSpec {
            name: "resample_creases",
            human: "Point Set: Resample Creases Uniformly",
            python: "generate_uniform_crease_resampling",
            description: "Replaces the points of each extracted primitive by points at uniform spacing along it (beyond the paper: consolidated points are unevenly spread).",
            params: {
                let mut p = detection_params();
                p.push(ParamSpec {
                    name: "spacing",
                    human: "Spacing",
                    kind: ParamType::AbsPerc { max_percent: 100.0 },
                    default: Value::Length { value: 0.3, percent: true },
                    help: "Distance between consecutive samples: absolute (input units) or a percentage of the bounding-box diagonal.",
                });
                p.push(seed_param("Seed of the RANSAC sampling."));
                p
            },
            stages: &["filters.resample_creases"],
            reader: false,
            run: run_resample_creases,
        },
        OpSpec {
            name: "crease_graph",
            human: "Point Set: Crease Graph (Curves and Corners)",
            python: "compute_crease_graph",
            description: "Groups the consolidated sharp points into creases (segments, arcs, circles, ellipses, B-splines) joined at shared corners, and adds `crease` (int: curve index, -1 for none) to every point.",
            params: graph_params(),
            stages: &["filters.crease_graph", "filters.graph"],
            reader: false,
            run: run_crease_graph,
        },
        OpSpec {
            name: "write_crease_graph",
            human: "Point Set: Save Crease Graph",
            python: "save_crease_graph",
            description: "Writes the crease graph of the cloud's sharp points: the JSON document of docs/crease-graph.md (.json) or OBJ polylines sharing their corner vertices (.obj).",
            params: {
                let mut p = graph_params();
                p.insert(
                    0,
                    ParamSpec {
                        name: "filename",
                        human: "Output file",
                        kind: ParamType::Path { save: true },
                        default: Value::Path("graph.json".into()),
                        help: "The .json or .obj file to write.",
                    },
                );
                p
            },
            stages: &["writers.crease_graph"],
            reader: false,
            run: run_write_crease_graph,
        },
    ]
}

/// The detection parameters and the crease graph's own (0 lengths: derived from the cloud).
fn graph_params() -> Vec<ParamSpec> {
    let mut p = detection_params();
    p.push(ParamSpec {
        name: "link_radius",
        human: "Link radius",
        kind: ParamType::Float { min: 0.0, max: f64::MAX },
        default: Value::Float(0.0),
        help: "Neighbourhood and link radius of the creases (input units); 0: 2.5 times the cloud's point spacing.",
    });
    p.push(ParamSpec {
        name: "corner_radius",
        human: "Corner radius",
        kind: ParamType::Float { min: 0.0, max: f64::MAX },
        default: Value::Float(0.0),
        help: "Reach within which crease ends meet at one corner (input units); 0: twice the link radius.",
    });
    p.push(ParamSpec {
        name: "min_points",
        human: "Fewest points of a crease",
        kind: ParamType::Int { min: 3, max: i64::from(u32::MAX) },
        default: Value::Int(crate::extract::graph::GraphParams::default().min_points as i64),
        help: "Chains of fewer consolidated sharp points are not creases.",
    });
    p
}

/// Detection, then the crease graph of the consolidated sharp points, in file coordinates.
fn graph_of(cloud: &PointCloud, a: &Args) -> Result<crate::extract::graph::CreaseGraph, String> {
    let f = features(cloud, a)?;
    let len = |name: &str| -> Result<Option<f32>, String> {
        let v = a.float(name)?;
        Ok((v > 0.0).then_some(v as f32))
    };
    let params = crate::extract::graph::GraphParams {
        link_radius: len("link_radius")?,
        corner_radius: len("corner_radius")?,
        min_points: a.count("min_points")?,
    };
    Ok(crate::extract::graph::graph_features(&f, &params).translated(cloud.origin()))
}

fn run_crease_graph(a: &Args, cloud: &PointCloud) -> Result<PointCloud, String> {
    let g = graph_of(cloud, a)?;
    let mut out = cloud.clone();
    out.set_attribute(crate::geometry::cloud::Attribute::from_i32("crease", &g.crease_index())).map_err(err)?;
    Ok(out)
}

fn run_write_crease_graph(a: &Args, cloud: &PointCloud) -> Result<PointCloud, String> {
    let path = std::path::Path::new(a.path("filename")?);
    let g = graph_of(cloud, a)?;
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let text = match ext.as_deref() {
        Some("json") => serde_json::to_string_pretty(&g.to_json()).map_err(err)?,
        Some("obj") => g.to_obj(g.link_radius / 2.0),
        _ => return Err(format!("{}: the crease graph is written as .json or .obj", path.display())),
    };
    std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(cloud.clone())
}

fn seed_param(help: &'static str) -> ParamSpec {
    ParamSpec {
        name: "seed",
        human: "Random seed",
        kind: ParamType::Int { min: 0, max: i64::MAX },
        default: Value::Int(0),
        help,
    }
}

/// Detection, then extraction on the consolidated sharp points: the normalisation, the
/// primitives in input coordinates, and each input point's primitive index (−1 for none).
fn primitives_of(
    cloud: &PointCloud,
    a: &Args,
) -> Result<(Normalization, Vec<crate::extract::Primitive>, Vec<i32>), String> {
    let f = features(cloud, a)?;
    let params = crate::extract::ExtractParams { seed: a.int("seed")? as u64, ..Default::default() };
    let ex = crate::extract::extract_features(&f, &params);
    let id = ex.assignment.iter().map(|p| p.map_or(-1, |p| p as i32)).collect();
    Ok((f.normalization, ex.primitives.into_iter().map(|e| e.primitive).collect(), id))
}

/// The operation called `name` (machine, human or python name).
pub fn find(name: &str) -> Result<OpSpec, OpError> {
    let all = registry();
    all.iter().find(|o| o.name == name || o.human == name || o.python == name).cloned().ok_or_else(|| {
        OpError::UnknownOperation {
            name: name.into(),
            known: all.iter().map(|o| o.name).collect::<Vec<_>>().join(", "),
        }
    })
}

/// Resolved parameter values of one call: the defaults overridden by `given` (`key`, text).
pub fn resolve(op: &OpSpec, given: &[(String, String)]) -> Result<Vec<(&'static str, Value)>, OpError> {
    let mut values: Vec<(&'static str, Value)> = op.params.iter().map(|p| (p.name, p.default.clone())).collect();
    for (k, text) in given {
        let Some(i) = op.params.iter().position(|p| p.name == k) else {
            return Err(OpError::UnknownParameter {
                op: op.name.into(),
                name: k.clone(),
                known: if op.params.is_empty() {
                    "none".into()
                } else {
                    op.params.iter().map(|p| p.name).collect::<Vec<_>>().join(", ")
                },
            });
        };
        values[i].1 = op.params[i].parse(op.name, text)?;
    }
    Ok(values)
}

/// The library configuration of the declared detection parameters ([`detection_params`]).
fn detector_config(a: &Args) -> Result<DetectorConfig, String> {
    let method = if a.choice("method")? == "classic" { Method::Classic } else { Method::Learned };
    Ok(DetectorConfig {
        method,
        k: a.count("k")?,
        passes: a.count("passes")?,
        thinning: Thinning::from_signed(a.int("thin")?),
        refine: a.flag("refine")?,
        ..DetectorConfig::default()
    }
    .with_signed_threshold(a.float("threshold")?))
}

/// The features of `cloud`: those it carries (`sharp`, `dx dy dz`), else detected.
fn features(cloud: &PointCloud, a: &Args) -> Result<crate::detect::Features, String> {
    crate::detect::features_of(cloud, &detector_config(a)?).map_err(|e| e.to_string())
}

/// One centroid per occupied voxel of side `side` (input units, voxels aligned with the
/// bounding box's minimum corner), in first-seen voxel order.
fn voxel_centroids(points: &[[f32; 3]], side: f64) -> Vec<[f32; 3]> {
    if points.is_empty() || side <= 0.0 {
        return Vec::new();
    }
    let lo = (0..3).map(|a| points.iter().map(|p| p[a] as f64).fold(f64::INFINITY, f64::min)).collect::<Vec<f64>>();
    let mut cells: std::collections::HashMap<[i64; 3], ([f64; 3], usize, usize)> = std::collections::HashMap::new();
    for (i, &p) in points.iter().enumerate() {
        let key = [0, 1, 2].map(|a| ((p[a] as f64 - lo[a]) / side).floor() as i64);
        let e = cells.entry(key).or_insert(([0.0; 3], 0, i));
        for (acc, c) in e.0.iter_mut().zip(p) {
            *acc += c as f64;
        }
        e.1 += 1;
    }
    let mut v: Vec<([f64; 3], usize, usize)> = cells.into_values().collect();
    v.sort_by_key(|c| c.2);
    v.into_iter().map(|(s, n, _)| s.map(|c| (c / n as f64) as f32)).collect()
}

/// Runs `op` with `values` on `cloud`.
///
/// # Errors
/// [`OpError::Failed`] with the operation's reason.
pub fn run(op: &OpSpec, values: &[(&'static str, Value)], cloud: &PointCloud) -> Result<PointCloud, OpError> {
    (op.run)(&Args::new(op.name, values), cloud).map_err(|reason| OpError::Failed { op: op.name.into(), reason })
}

fn err(e: impl std::fmt::Display) -> String {
    e.to_string()
}

fn run_read(a: &Args, _: &PointCloud) -> Result<PointCloud, String> {
    let scan = usize::try_from(a.int("scan")?).ok();
    crate::io::read_cloud_scan(std::path::Path::new(a.path("filename")?), None, scan).map(|(c, _)| c).map_err(err)
}

fn run_write(a: &Args, cloud: &PointCloud) -> Result<PointCloud, String> {
    let opts = crate::io::WriteOptions { ascii: a.flag("ascii")?, big_endian: false, ..Default::default() };
    crate::io::write_cloud(std::path::Path::new(a.path("filename")?), cloud, None, opts).map_err(err)?;
    Ok(cloud.clone())
}

fn run_write_las(a: &Args, cloud: &PointCloud) -> Result<PointCloud, String> {
    let path = std::path::Path::new(a.path("filename")?);
    crate::io::write_las(path, cloud, &las_write_options(a, path)?).map_err(err)?;
    Ok(cloud.clone())
}

/// The LAS options that `write_las`'s arguments `a` name, for a write to `path`.
fn las_write_options(a: &Args, path: &std::path::Path) -> Result<crate::io::LasWriteOptions, String> {
    let scale = [a.float("scale_x")?, a.float("scale_y")?, a.float("scale_z")?];
    let classify = a.int("classify_sharp")?;
    if scale.iter().any(|&s| s > 0.0) && !scale.iter().all(|&s| s > 0.0) {
        return Err("scale_x, scale_y and scale_z are set together (all 0 for the automatic grid)".into());
    }
    Ok(crate::io::LasWriteOptions {
        compress: false,
        minor_version: Some(a.int("minor_version")? as u8),
        scale: scale.iter().all(|&s| s > 0.0).then_some(scale),
        offset: None,
        classify_sharp: u8::try_from(classify).ok(),
    }
    .for_path(path))
}

/// Runs the chain `read` → `sharp_features` → `write_las` (each stage's resolved `values`) as
/// a streamed detection ([`crate::output::stream`]) when `streaming` asks for it: always for
/// [`Streaming::On`], for [`Streaming::Auto`] when the CLI's `detect` would
/// ([`crate::output::stream::streams_by_default`]). Returns whether it ran; the output file is
/// the one the three stages write one after another.
///
/// # Errors
/// [`Streaming::On`] for a chain that cannot stream (another shape, another method, a scan
/// index, not LAS/LAZ in and out), or the detection's error.
pub fn run_streamed_chain(
    ops: [&OpSpec; 3],
    values: [&[(&'static str, Value)]; 3],
    streaming: Streaming,
) -> Result<bool, String> {
    use crate::output::stream::{DEFAULT_CHUNK_POINTS, detect_las_streamed, streams_by_default};
    if streaming == Streaming::Off {
        return Ok(false);
    }
    let refuse = |why: &str| {
        if streaming == Streaming::On { Err(format!("streaming needs {why}")) } else { Ok(false) }
    };
    if ops.map(|o| o.name) != ["read", "sharp_features", "write_las"] {
        return refuse("a pipeline of a LAS/LAZ reader, sharp features and a LAS/LAZ writer, one after another");
    }
    let (r, d, w) =
        (Args::new("read", values[0]), Args::new("sharp_features", values[1]), Args::new("write_las", values[2]));
    let cfg = detector_config(&d)?;
    if r.int("scan")? >= 0 || cfg.method != Method::Learned {
        return refuse("the learned method and no scan index");
    }
    let (input, output) = (std::path::Path::new(r.path("filename")?), std::path::Path::new(w.path("filename")?));
    let las = |p: &std::path::Path| crate::io::Format::from_path(p) == Some(crate::io::Format::Las);
    if !(las(input) && las(output)) {
        return refuse("LAS/LAZ input and output");
    }
    // Without thinning a streamed detection would hold every sharp point: that stays in memory.
    if streaming == Streaming::Auto
        && (cfg.thinning == Thinning::Off || !streams_by_default(input, None, output, None).map_err(err)?)
    {
        return Ok(false);
    }
    let det = cfg.build_learned().map_err(err)?;
    detect_las_streamed(input, output, &det, &las_write_options(&w, output)?, DEFAULT_CHUNK_POINTS, true)
        .map_err(err)?;
    Ok(true)
}

/// Whether a file-to-file detection reads a LAS/LAZ file in chunks ([`crate::output::stream`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Streaming {
    /// Where it can, above [`crate::output::stream::STREAM_AUTO_POINTS`] points.
    #[default]
    Auto,
    /// Always; an error where it cannot.
    On,
    /// Never.
    Off,
}

fn run_reconstruction_handoff(a: &Args, cloud: &PointCloud) -> Result<PointCloud, String> {
    let f = features(cloud, a)?;
    let n = a.count("points")?;
    let out =
        handoff_cloud(cloud, &f, SharpPoints::Replace, (n > 0).then_some(n), NORMAL_K, HANDOFF_SEED).map_err(err)?;
    let depth = u32::try_from(a.int("depth")?).map_err(err)?;
    let p = crate::handoff::PoissonParams { depth, ..Default::default() };
    let script = a.path("script")?;
    std::fs::write(script, crate::handoff::screened_poisson_mlx(&p)).map_err(|e| format!("{script}: {e}"))?;
    Ok(out)
}

fn run_crop(a: &Args, cloud: &PointCloud) -> Result<PointCloud, String> {
    let (lo, hi) = (a.position("min")?, a.position("max")?);
    let keep: Vec<usize> =
        (0..cloud.len()).filter(|&i| (0..3).all(|k| (lo[k]..=hi[k]).contains(&cloud.world(i)[k]))).collect();
    if keep.is_empty() {
        return Err("no point lies inside the box".into());
    }
    cloud.select(&keep).map_err(err)
}

fn run_render(a: &Args, cloud: &PointCloud) -> Result<PointCloud, String> {
    let n = cloud.len();
    let sharp: Vec<bool> = match cloud.attribute("sharp") {
        Some(s) => (0..n).map(|i| s.get(i) != 0.0).collect(),
        None => vec![false; n],
    };
    let view = crate::output::render::View::from_name(a.choice("view")?).unwrap_or(crate::output::render::View::Iso);
    let (w, h) = (a.count("width")?, a.count("height")?);
    let img = if a.flag("graph")? {
        let g = graph_of_sharp(cloud, &sharp)?;
        let step = bbox_diagonal(cloud.positions()) / w.max(h).max(1) as f64 * 0.5;
        crate::output::render::render_overlay(
            cloud.positions(),
            &sharp,
            &crate::output::render::graph_overlay(&g, step),
            view,
            w,
            h,
        )
    } else {
        let prims = if a.flag("primitives")? {
            let norm = Normalization::fit(cloud.positions()).map_err(err)?;
            crate::extract::primitives_of_sharp(cloud.positions(), &sharp, &norm)
        } else {
            Vec::new()
        };
        crate::output::render::render(cloud.positions(), &sharp, &prims, view, w, h)
    }
    .map_err(err)?;
    crate::output::render::write_png(std::path::Path::new(a.path("filename")?), &img, w, h).map_err(err)?;
    Ok(cloud.clone())
}

/// The crease graph that pictures draw, with the default parameters: of the cloud's own
/// detection (`sharp`, `dx dy dz`) when it carries one, else of the points flagged `sharp` where
/// they are.
fn graph_of_sharp(cloud: &PointCloud, sharp: &[bool]) -> Result<crate::extract::graph::CreaseGraph, String> {
    if let Some(f) = crate::detect::features_from_attributes(cloud) {
        return Ok(crate::extract::graph::graph_features(
            &f.map_err(err)?,
            &crate::extract::graph::GraphParams::default(),
        ));
    }
    let norm = Normalization::fit(cloud.positions()).map_err(err)?;
    let detection = crate::detect::Detection {
        sharp: sharp.to_vec(),
        score: sharp.iter().map(|&s| s as u8 as f32).collect(),
        displacement: vec![[0.0; 3]; sharp.len()],
    };
    let f = crate::detect::Features { detection, consolidated: cloud.positions().to_vec(), normalization: norm };
    Ok(crate::extract::graph::graph_features(&f, &crate::extract::graph::GraphParams::default()))
}

fn run_normalize(_: &Args, cloud: &PointCloud) -> Result<PointCloud, String> {
    let norm = Normalization::fit(cloud.positions()).map_err(err)?;
    let mut out = cloud.clone();
    out.set_positions(norm.apply_all(cloud.positions())).map_err(err)?;
    // The normalised cloud has coordinates of its own: no origin, no LAS grid.
    out.set_origin([0.0; 3]).map_err(err)?;
    out.set_quantization(None);
    Ok(out)
}

fn run_subsample(a: &Args, cloud: &PointCloud) -> Result<PointCloud, String> {
    let pts = if a.choice("method")? == "voxel" {
        voxel_centroids(cloud.positions(), a.length("voxel", bbox_diagonal(cloud.positions()))?)
    } else {
        let keep = farthest_point_sampling(cloud.positions(), a.count("points")?, a.int("seed")? as u64);
        keep.iter().map(|&i| cloud.positions()[i]).collect()
    };
    let mut out = PointCloud::try_new(pts).map_err(err)?;
    out.set_frame_of(cloud);
    Ok(out)
}

fn run_estimate_normals(a: &Args, cloud: &PointCloud) -> Result<PointCloud, String> {
    let k = a.count("k")?;
    let mut n = crate::handoff::estimate_normals(cloud.positions(), k).map_err(err)?;
    crate::handoff::orient_normals(cloud.positions(), &mut n, k).map_err(err)?;
    let mut out = cloud.clone();
    out.set_normals(Some(n)).map_err(err)?;
    Ok(out)
}

fn run_sharp_features(a: &Args, cloud: &PointCloud) -> Result<PointCloud, String> {
    let detector = detector_config(a)?.build().map_err(err)?;
    let f = detect_cloud(cloud.positions(), detector.as_ref()).map_err(err)?;
    crate::output::annotate(cloud, &f).map_err(err)
}

fn run_consolidate(a: &Args, cloud: &PointCloud) -> Result<PointCloud, String> {
    let f = features(cloud, a)?;
    let mode = if a.flag("join")? { SharpPoints::Join } else { SharpPoints::Replace };
    let n = a.count("points")?;
    handoff_cloud(cloud, &f, mode, (n > 0).then_some(n), NORMAL_K, HANDOFF_SEED).map_err(err)
}

fn run_extract_primitives(a: &Args, cloud: &PointCloud) -> Result<PointCloud, String> {
    let (_, _, id) = primitives_of(cloud, a)?;
    let mut out = cloud.clone();
    let data = id.iter().flat_map(|v| v.to_le_bytes()).collect();
    let attr = crate::geometry::cloud::Attribute::from_le_bytes("primitive", crate::geometry::cloud::Scalar::I32, data)
        .ok_or("internal size error")?;
    out.set_attribute(attr).map_err(err)?;
    Ok(out)
}

fn run_resample_creases(a: &Args, cloud: &PointCloud) -> Result<PointCloud, String> {
    let (_, prims, id) = primitives_of(cloud, a)?;
    let spacing = a.length("spacing", bbox_diagonal(cloud.positions()))?;
    let mut pts: Vec<[f32; 3]> = (0..cloud.len()).filter(|&i| id[i] < 0).map(|i| cloud.positions()[i]).collect();
    for p in &prims {
        pts.extend(p.sample(spacing).into_iter().map(|q| q.map(|c| c as f32)));
    }
    let mut out = PointCloud::try_new(pts).map_err(err)?;
    out.set_frame_of(cloud);
    Ok(out)
}
