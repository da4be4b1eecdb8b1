//! YAML pipelines in the spirit of PDAL's: a mapping whose `pipeline:` key lists stages, each
//! with a `type`, an optional `tag`, optional `inputs` (tags of earlier stages; the previous
//! stage by default) and snake_case `options`. Every stage is an operation of the registry
//! ([`crate::frontends::ops`]), so names, defaults, ranges and help are the registry's. The schema is
//! documented in `docs/pipelines.md` and published as `docs/pipeline.schema.json`.
//!
//! Stage types: `readers.ply|pcd|xyz|obj|las|e57` (option `filename`, a glob pattern allowed:
//! the pipeline then runs once per matched file; `scan` for E57), `filters.<operation>` for
//! every registry operation (`filters.primitives` = `extract_primitives`),
//! `handoff.reconstruction`, `writers.ply|pcd|xyz` (`filename`, `ascii`), `writers.las`
//! (`filename`, PDAL's `minor_version` and `scale_x|y|z`, `classify_sharp`) and `writers.png`
//! (`filename`, `view`, `width`, `height`, `primitives`, `graph`) and `writers.crease_graph`
//! (`filename` .json or .obj). In writer file names `{stem}` is replaced by the input file's stem.
//!
//! Everything is validated before anything runs, with the line and column of the offending
//! YAML node and the expected type or the valid names. A run keeps every output in a staging
//! folder until all stages of that input succeeded, then moves them into place: a failing input
//! writes nothing, and the other inputs' results are kept.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use serde_saphyr::Spanned;
use thiserror::Error;

use crate::frontends::ops::{OpSpec, ParamType, Streaming, Value, find, registry};

/// The pipeline format version this build reads.
pub const VERSION: u32 = 1;

/// Errors of a pipeline, each with its place in the YAML.
#[derive(Debug, Error, PartialEq)]
pub enum PipelineError {
    /// The YAML does not have the pipeline's shape (the parser's message has the place).
    #[error("{origin}: {reason}")]
    Yaml {
        /// The file.
        origin: String,
        /// What is wrong, with line and column.
        reason: String,
    },
    /// A well-formed pipeline with an invalid stage, option or reference.
    #[error("{origin}:{line}:{column}: {reason}")]
    At {
        /// The file.
        origin: String,
        /// 1-based line.
        line: u64,
        /// 1-based column.
        column: u64,
        /// What is wrong, with the expected type or the valid names.
        reason: String,
    },
    /// A `--set` override that does not apply.
    #[error("--set {set}: {reason}")]
    Set {
        /// The override.
        set: String,
        /// Why.
        reason: String,
    },
    /// A glob pattern without a match, or an unreadable pattern.
    #[error("{0}")]
    Input(String),
}

/// An option value as written in YAML.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
enum Scalar {
    Bool(bool),
    Int(i64),
    Float(f64),
    Text(String),
    List(Vec<f64>),
}

impl Scalar {
    fn text(&self) -> String {
        match self {
            Scalar::Bool(b) => b.to_string(),
            Scalar::Int(i) => i.to_string(),
            Scalar::Float(x) => x.to_string(),
            Scalar::Text(s) => s.clone(),
            Scalar::List(v) => v.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(","),
        }
    }
}

/// A pipeline file: an object with `pipeline` (and `version`), or, as PDAL also takes, a bare
/// list of stages.
#[derive(Debug)]
struct FileDef {
    version: Option<Spanned<u32>>,
    pipeline: Vec<Spanned<StageEntry>>,
}

impl<'de> Deserialize<'de> for FileDef {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = FileDef;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a mapping with `pipeline` (and `version`), or a list of stages")
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<FileDef, A::Error> {
                let mut pipeline = Vec::new();
                while let Some(s) = seq.next_element()? {
                    pipeline.push(s);
                }
                Ok(FileDef { version: None, pipeline })
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<FileDef, A::Error> {
                let (mut version, mut pipeline) = (None, None);
                while let Some(k) = map.next_key::<String>()? {
                    match k.as_str() {
                        "version" => version = Some(map.next_value()?),
                        "pipeline" => pipeline = Some(map.next_value()?),
                        other => {
                            return Err(serde::de::Error::unknown_field(other, &["version", "pipeline"]));
                        }
                    }
                }
                let pipeline = pipeline.ok_or_else(|| serde::de::Error::missing_field("pipeline"))?;
                Ok(FileDef { version, pipeline })
            }
        }
        d.deserialize_any(V)
    }
}

/// A stage as written: a bare file name (a reader first, a writer last, by its extension, as
/// PDAL reads it), or a mapping.
#[derive(Debug)]
enum StageEntry {
    File(String),
    Stage(StageDef),
}

/// A stage mapping: `type`, `tag`, `inputs` (a list, or one tag), and options either beside
/// `type` (PDAL's form) or under `options`.
#[derive(Debug, Default)]
struct StageDef {
    kind: Option<Spanned<String>>,
    tag: Option<Spanned<String>>,
    inputs: Option<Vec<Spanned<String>>>,
    options: Vec<(Spanned<String>, Spanned<Scalar>)>,
}

/// `inputs`: a list of tags, or one tag (placed where the `inputs` value is).
enum InputsDef {
    Many(Vec<Spanned<String>>),
    One(String),
}

impl<'de> Deserialize<'de> for InputsDef {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        // A visitor, not an untagged enum: serde's buffering would drop the places.
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = InputsDef;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a tag or a list of tags")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<InputsDef, E> {
                Ok(InputsDef::One(v.to_string()))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<InputsDef, A::Error> {
                let mut v = Vec::new();
                while let Some(s) = seq.next_element()? {
                    v.push(s);
                }
                Ok(InputsDef::Many(v))
            }
        }
        d.deserialize_any(V)
    }
}

impl<'de> Deserialize<'de> for StageEntry {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = StageEntry;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a stage: a mapping with `type`, or a file name")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<StageEntry, E> {
                Ok(StageEntry::File(v.to_string()))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<StageEntry, A::Error> {
                let mut def = StageDef::default();
                while let Some(k) = map.next_key::<Spanned<String>>()? {
                    match k.value.as_str() {
                        "type" => def.kind = Some(map.next_value()?),
                        "tag" => def.tag = Some(map.next_value()?),
                        "inputs" => {
                            let v: Spanned<InputsDef> = map.next_value()?;
                            def.inputs = Some(match v.value {
                                InputsDef::Many(list) => list,
                                InputsDef::One(tag) => vec![Spanned::new(tag, v.referenced, v.defined)],
                            });
                        }
                        "options" => {
                            let nested: HashMap<Spanned<String>, Spanned<Scalar>> = map.next_value()?;
                            def.options.extend(nested);
                        }
                        _ => {
                            let v: Spanned<Scalar> = map.next_value()?;
                            def.options.push((k, v));
                        }
                    }
                }
                Ok(StageEntry::Stage(def))
            }
        }
        d.deserialize_any(V)
    }
}

/// One validated stage.
#[derive(Debug, Clone, PartialEq)]
pub struct Stage {
    /// The stage type as written (`filters.sharp_features`).
    pub kind: String,
    /// Its tag (given, or `stageN`).
    pub tag: String,
    /// Index of the stage whose output it takes (`None` for readers).
    pub input: Option<usize>,
    /// The registry operation it runs.
    pub op: OpSpec,
    /// Every parameter's value, in declaration order.
    pub values: Vec<(&'static str, Value)>,
    /// Where the stage is defined (line, column).
    pub at: (u64, u64),
}

/// A validated pipeline.
#[derive(Debug, Clone, PartialEq)]
pub struct Pipeline {
    /// The stages in order.
    pub stages: Vec<Stage>,
}

/// The stage types and the operation each runs, as the registry declares them.
pub fn stage_types() -> Vec<(String, &'static str)> {
    registry().into_iter().flat_map(|op| op.stages.iter().map(move |s| (s.to_string(), op.name))).collect()
}

fn op_of(kind: &str) -> Option<OpSpec> {
    stage_types().into_iter().find(|(k, _)| k == kind).and_then(|(_, op)| find(op).ok())
}

/// Parses and validates a pipeline; `sets` are `tag.option=value` overrides.
///
/// # Errors
/// [`PipelineError`] with the place and the expected type or valid names: YAML of the wrong
/// shape, an unknown version, stage type, option or tag, a value of the wrong type or out of
/// range, a reader that takes inputs, an input that is not an earlier stage (which is also what
/// rules out cycles), a reader extension that does not match its type, or a pipeline without a
/// reader.
pub fn parse(text: &str, origin: &str, sets: &[String]) -> Result<Pipeline, PipelineError> {
    let file: FileDef = serde_saphyr::from_str(text)
        .map_err(|e| PipelineError::Yaml { origin: origin.into(), reason: e.to_string() })?;
    let here = Here { origin };
    if let Some(v) = &file.version
        && v.value != VERSION
    {
        return Err(here.at(
            v.referenced.line(),
            v.referenced.column(),
            format!("version {} is not supported (this build reads {VERSION})", v.value),
        ));
    }
    if file.pipeline.is_empty() {
        return Err(PipelineError::Yaml { origin: origin.into(), reason: "the pipeline has no stage".into() });
    }
    let mut overrides = parse_sets(sets)?;
    let types: Vec<String> = stage_types().into_iter().map(|(k, _)| k).collect();
    let mut stages: Vec<Stage> = Vec::new();
    let last = file.pipeline.len() - 1;
    for (i, sd) in file.pipeline.iter().enumerate() {
        let (line, col) = (sd.referenced.line(), sd.referenced.column());
        let file_stage;
        let def = match &sd.value {
            StageEntry::Stage(d) => d,
            StageEntry::File(name) => {
                file_stage = bare_file_stage(&here, name, sd, i, last)?;
                &file_stage
            }
        };
        let Some(kind_def) = &def.kind else {
            return Err(here.at(line, col, "a stage needs a `type` (or is a bare file name)".into()));
        };
        let (line, col) = (kind_def.referenced.line(), kind_def.referenced.column());
        let kind = kind_def.value.as_str();
        let op = op_of(kind)
            .ok_or_else(|| here.at(line, col, format!("unknown stage type `{kind}`; valid: {}", types.join(", "))))?;
        let tag = def.tag.as_ref().map_or_else(|| format!("stage{}", i + 1), |t| t.value.clone());
        if let Some(t) = &def.tag
            && stages.iter().any(|s| s.tag == t.value)
        {
            return Err(here.at(
                t.referenced.line(),
                t.referenced.column(),
                format!("tag `{}` is used twice", t.value),
            ));
        }
        let input = stage_input(&here, def, &op, kind, i, &stages, (line, col))?;
        let values = stage_values(&here, def, &op, kind, &tag, &mut overrides, (line, col))?;
        stages.push(Stage { kind: kind.into(), tag, input, op, values, at: (line, col) });
    }
    if let Some(o) = overrides.iter().find(|o| !o.used) {
        let tags: Vec<&str> = stages.iter().map(|s| s.tag.as_str()).collect();
        return Err(PipelineError::Set {
            set: o.to_string(),
            reason: format!("no stage is tagged `{}`; tags: {}", o.tag, tags.join(", ")),
        });
    }
    if !stages.iter().any(|s| s.op.reader) {
        return Err(PipelineError::Yaml {
            origin: origin.into(),
            reason: "the pipeline has no reader (readers.ply, …)".into(),
        });
    }
    Ok(Pipeline { stages })
}

/// The pipeline being parsed, for errors that name their place in it.
struct Here<'a> {
    origin: &'a str,
}

impl Here<'_> {
    fn at(&self, line: u64, column: u64, reason: String) -> PipelineError {
        PipelineError::At { origin: self.origin.into(), line, column, reason }
    }
}

/// A `TAG.OPTION=VALUE` override, and whether a stage took it.
struct Override {
    tag: String,
    option: String,
    value: String,
    used: bool,
}

impl std::fmt::Display for Override {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}.{}={}", self.tag, self.option, self.value)
    }
}

fn parse_sets(sets: &[String]) -> Result<Vec<Override>, PipelineError> {
    sets.iter()
        .map(|s| {
            let bad = || PipelineError::Set { set: s.clone(), reason: "expected TAG.OPTION=VALUE".into() };
            let (lhs, value) = s.split_once('=').ok_or_else(bad)?;
            let (tag, option) = lhs.split_once('.').ok_or_else(bad)?;
            Ok(Override {
                tag: tag.trim().into(),
                option: option.trim().into(),
                value: value.trim().into(),
                used: false,
            })
        })
        .collect()
}

/// The stage a bare file name stands for: the reader of its extension as the first stage, the
/// writer as the last.
fn bare_file_stage(
    here: &Here,
    name: &str,
    sd: &Spanned<StageEntry>,
    i: usize,
    last: usize,
) -> Result<StageDef, PipelineError> {
    let (line, col) = (sd.referenced.line(), sd.referenced.column());
    let ext = Path::new(name).extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let ext = if ext == "txt" { "xyz".to_string() } else { ext };
    let role = match i {
        0 => "readers",
        i if i == last => "writers",
        _ => {
            return Err(here.at(
                line,
                col,
                format!("a bare file name (`{name}`) is a reader as the first stage or a writer as the last; write `type:` here"),
            ));
        }
    };
    let kind = format!("{role}.{ext}");
    if op_of(&kind).is_none() {
        return Err(here.at(line, col, format!("`{name}`: no {role} stage for the extension `.{ext}`")));
    }
    let span = |value: String| Spanned { value, referenced: sd.referenced, defined: sd.defined };
    Ok(StageDef {
        kind: Some(span(kind)),
        options: vec![(
            span("filename".into()),
            Spanned { value: Scalar::Text(name.to_string()), referenced: sd.referenced, defined: sd.defined },
        )],
        ..StageDef::default()
    })
}

/// The index of the stage whose output stage `i` takes: none for a reader, the one named in
/// `inputs`, else the previous stage.
fn stage_input(
    here: &Here,
    def: &StageDef,
    op: &OpSpec,
    kind: &str,
    i: usize,
    stages: &[Stage],
    (line, col): (u64, u64),
) -> Result<Option<usize>, PipelineError> {
    match (&def.inputs, op.reader) {
        (Some(list), true) if !list.is_empty() => Err(here.at(
            list[0].referenced.line(),
            list[0].referenced.column(),
            format!("a reader takes no inputs (`{kind}`)"),
        )),
        (_, true) => Ok(None),
        (Some(list), false) => {
            if list.len() != 1 {
                let (l, c) = list.first().map_or((line, col), |x| (x.referenced.line(), x.referenced.column()));
                return Err(here.at(l, c, format!("`{kind}` takes exactly one input, {} given", list.len())));
            }
            let name = &list[0];
            let j = stages.iter().position(|s| s.tag == name.value).ok_or_else(|| {
                let known: Vec<&str> = stages.iter().map(|s| s.tag.as_str()).collect();
                here.at(
                    name.referenced.line(),
                    name.referenced.column(),
                    format!(
                        "input `{}` is not an earlier stage (inputs must come before, which also rules out cycles); earlier tags: {}",
                        name.value,
                        if known.is_empty() { "none".into() } else { known.join(", ") }
                    ),
                )
            })?;
            Ok(Some(j))
        }
        (None, false) if i == 0 => {
            Err(here.at(line, col, format!("`{kind}` needs an input, and it is the first stage: start with a reader")))
        }
        (None, false) => Ok(Some(i - 1)),
    }
}

/// Every parameter's value for one stage: the defaults, then the stage's options, then the
/// overrides of its tag; with the checks on the file name a stage needs.
fn stage_values(
    here: &Here,
    def: &StageDef,
    op: &OpSpec,
    kind: &str,
    tag: &str,
    overrides: &mut [Override],
    (line, col): (u64, u64),
) -> Result<Vec<(&'static str, Value)>, PipelineError> {
    let mut values: Vec<(&'static str, Value)> = op.params.iter().map(|p| (p.name, p.default.clone())).collect();
    let mut opts: Vec<(&Spanned<String>, &Spanned<Scalar>)> = def.options.iter().map(|(k, v)| (k, v)).collect();
    opts.sort_by_key(|(k, _)| (k.referenced.line(), k.referenced.column()));
    if let Some(w) = opts.windows(2).find(|w| w[0].0.value == w[1].0.value) {
        let k = w[1].0;
        return Err(here.at(
            k.referenced.line(),
            k.referenced.column(),
            format!("option `{}` is given twice", k.value),
        ));
    }
    let known = || op.params.iter().map(|p| p.name).collect::<Vec<_>>().join(", ");
    let mut seen_filename = false;
    for (k, v) in opts {
        let pi = op.params.iter().position(|p| p.name == k.value).ok_or_else(|| {
            here.at(
                k.referenced.line(),
                k.referenced.column(),
                format!("`{kind}` has no option `{}`; valid: {}", k.value, known()),
            )
        })?;
        let spec = &op.params[pi];
        if let (ParamType::Path { .. }, Scalar::Text(_)) | (ParamType::Enum(_), Scalar::Text(_)) =
            (&spec.kind, &v.value)
        {
        } else if matches!(spec.kind, ParamType::Path { .. } | ParamType::Enum(_)) {
            return Err(here.at(
                v.referenced.line(),
                v.referenced.column(),
                format!("option `{}` expects a string ({})", spec.name, spec.kind.meshlab()),
            ));
        }
        values[pi].1 = spec
            .parse(op.name, &v.value.text())
            .map_err(|e| here.at(v.referenced.line(), v.referenced.column(), e.to_string()))?;
        seen_filename |= spec.name == "filename";
    }
    for o in overrides.iter_mut().filter(|o| o.tag == tag) {
        let pi = op.params.iter().position(|p| p.name == o.option).ok_or_else(|| PipelineError::Set {
            set: o.to_string(),
            reason: format!("`{kind}` has no option `{}`; valid: {}", o.option, known()),
        })?;
        values[pi].1 = op.params[pi]
            .parse(op.name, &o.value)
            .map_err(|e| PipelineError::Set { set: o.to_string(), reason: e.to_string() })?;
        seen_filename |= o.option == "filename";
        o.used = true;
    }
    let takes_file = op.params.iter().any(|p| p.name == "filename");
    if takes_file && !seen_filename {
        return Err(here.at(line, col, format!("`{kind}` needs the option `filename`")));
    }
    if let (Some(ext), true) = (kind.strip_prefix("readers.").or_else(|| kind.strip_prefix("writers.")), takes_file) {
        let f = values.iter().find(|(n, _)| *n == "filename").map(|(_, v)| v.to_string()).unwrap_or_default();
        let fext = Path::new(&f).extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
        let ok = fext == ext
            || (ext == "xyz" && ["txt", "pts", "xyzn"].contains(&fext.as_str()))
            || (ext == "las" && fext == "laz")
            || (ext == "crease_graph" && ["json", "obj"].contains(&fext.as_str()));
        if !ok {
            return Err(here.at(line, col, format!("`{kind}` expects a .{ext} file name, got `{f}`")));
        }
    }
    Ok(values)
}

/// One run of a pipeline: the input files substituted into its readers.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    /// The input this run is named after (the first reader's file).
    pub input: PathBuf,
    /// The stages with file names resolved.
    pub stages: Vec<Stage>,
}

fn value_of<'a>(s: &'a Stage, name: &str) -> Option<&'a Value> {
    s.values.iter().find(|(n, _)| *n == name).map(|(_, v)| v)
}

/// Expands the first reader's glob into one job per file, substituting `{stem}` into every
/// written path.
///
/// # Errors
/// A bad pattern, or a pattern that matches nothing.
pub fn jobs(p: &Pipeline) -> Result<Vec<Job>, PipelineError> {
    let ri = p.stages.iter().position(|s| s.op.reader).unwrap_or(0);
    let pattern = value_of(&p.stages[ri], "filename").map(|v| v.to_string()).unwrap_or_default();
    let files: Vec<PathBuf> = if pattern.contains(['*', '?', '[']) {
        let mut f: Vec<PathBuf> = glob::glob(&pattern)
            .map_err(|e| PipelineError::Input(format!("pattern `{pattern}`: {e}")))?
            .filter_map(Result::ok)
            .collect();
        f.sort();
        if f.is_empty() {
            return Err(PipelineError::Input(format!("pattern `{pattern}` matches no file")));
        }
        f
    } else {
        vec![PathBuf::from(&pattern)]
    };
    Ok(files
        .into_iter()
        .map(|file| {
            let stem = file.file_stem().and_then(|s| s.to_str()).unwrap_or("out").to_string();
            let stages = p
                .stages
                .iter()
                .enumerate()
                .map(|(i, s)| {
                    let mut s = s.clone();
                    for (spec, (_, v)) in s.op.params.iter().zip(s.values.iter_mut()) {
                        match (&spec.kind, &*v) {
                            (ParamType::Path { save: false }, _) if i == ri => {
                                *v = Value::Path(file.display().to_string())
                            }
                            (ParamType::Path { save: true }, Value::Path(t)) => {
                                *v = Value::Path(t.replace("{stem}", &stem))
                            }
                            _ => {}
                        }
                    }
                    s
                })
                .collect();
            Job { input: file, stages }
        })
        .collect())
}

/// Runs one job: every output goes to a staging folder first and is moved into place only when
/// all stages succeeded. Returns the files written. A large LAS/LAZ file through a reader, the
/// learned sharp features and a LAS/LAZ writer is streamed, as `sfcnet detect` streams it.
///
/// # Errors
/// The first failing stage, named by its tag and type.
pub fn run_job(job: &Job) -> Result<Vec<PathBuf>, String> {
    run_job_streaming(job, Streaming::Auto)
}

/// [`run_job`], streaming as `streaming` says ([`crate::frontends::ops::run_streamed_chain`]).
///
/// # Errors
/// As [`run_job`], and [`Streaming::On`] for a job that cannot stream.
pub fn run_job_streaming(job: &Job, streaming: Streaming) -> Result<Vec<PathBuf>, String> {
    let staging = tempfile::tempdir().map_err(|e| e.to_string())?;
    let mut moves: Vec<(PathBuf, PathBuf)> = Vec::new();
    let staged: Vec<Vec<(&'static str, Value)>> = job
        .stages
        .iter()
        .map(|s| {
            let mut values = s.values.clone();
            for (spec, (_, v)) in s.op.params.iter().zip(values.iter_mut()) {
                if let (ParamType::Path { save: true }, Value::Path(t)) = (&spec.kind, &*v) {
                    let ext = Path::new(t).extension().and_then(|e| e.to_str()).unwrap_or("out");
                    let tmp = staging.path().join(format!("{}.{ext}", moves.len()));
                    moves.push((tmp.clone(), PathBuf::from(t)));
                    *v = Value::Path(tmp.display().to_string());
                }
            }
            values
        })
        .collect();
    let chain = match (&job.stages[..], &staged[..]) {
        ([a, b, c], [va, vb, vc]) if a.input.is_none() && b.input == Some(0) && c.input == Some(1) => {
            Some(([&a.op, &b.op, &c.op], [&va[..], &vb[..], &vc[..]]))
        }
        _ => None,
    };
    let streamed = match chain {
        Some((ops, values)) => crate::frontends::ops::run_streamed_chain(ops, values, streaming).map_err(|e| {
            let tags: Vec<String> = job.stages.iter().map(|s| format!("`{}` ({})", s.tag, s.kind)).collect();
            format!("stages {} (streamed): {e}", tags.join(", "))
        })?,
        None if streaming == Streaming::On => {
            return Err("streaming needs a pipeline of a LAS/LAZ reader, sharp features and a LAS/LAZ writer, one after another".into());
        }
        None => false,
    };
    if !streamed {
        let mut outputs: Vec<Option<crate::PointCloud>> = vec![None; job.stages.len()];
        for (i, (s, values)) in job.stages.iter().zip(&staged).enumerate() {
            let empty = crate::PointCloud::default();
            let input = match s.input {
                Some(j) => outputs[j].as_ref().ok_or_else(|| format!("stage `{}`: its input did not run", s.tag))?,
                None => &empty,
            };
            let out = crate::frontends::ops::run(&s.op, values, input)
                .map_err(|e| format!("stage `{}` ({}): {e}", s.tag, s.kind))?;
            outputs[i] = Some(out);
        }
    }
    let mut written = Vec::new();
    for (tmp, dst) in moves {
        if let Some(parent) = dst.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent).map_err(|e| format!("{}: {e}", parent.display()))?;
        }
        if std::fs::rename(&tmp, &dst).is_err() {
            std::fs::copy(&tmp, &dst).map_err(|e| format!("{}: {e}", dst.display()))?;
        }
        written.push(dst);
    }
    Ok(written)
}

/// A readable plan of a job (`--dry-run`).
pub fn describe(job: &Job) -> String {
    let mut out = format!("{}:\n", job.input.display());
    for s in &job.stages {
        let from = s.input.map_or(String::new(), |j| format!(" <- {}", job.stages[j].tag));
        let opts: Vec<String> = s.values.iter().map(|(n, v)| format!("{n}={v}")).collect();
        out.push_str(&format!("  {} [{}]{from}: {}\n", s.kind, s.tag, opts.join(" ")));
    }
    out
}

/// The JSON Schema (draft 2020-12) of the pipeline format, generated from the registry so that
/// it cannot drift from what [`parse`] accepts (`docs/pipeline.schema.json` is this, checked by
/// a test).
pub fn json_schema() -> serde_json::Value {
    use serde_json::json;
    let param = |p: &crate::frontends::ops::ParamSpec| {
        let mut s = match &p.kind {
            ParamType::Bool => json!({"type": "boolean"}),
            ParamType::Int { min, max } => json!({"type": "integer", "minimum": min, "maximum": max}),
            ParamType::Float { min, max } => json!({"type": "number", "minimum": min, "maximum": max}),
            ParamType::Enum(c) => json!({"enum": c}),
            ParamType::Path { .. } => json!({"type": "string", "minLength": 1}),
            ParamType::AbsPerc { max_percent } => json!({"oneOf": [
                {"type": "number", "exclusiveMinimum": 0},
                {"type": "string", "pattern": "^[0-9]*\\.?[0-9]+([eE][-+]?[0-9]+)?%$", "description": format!("a percentage of the bounding-box diagonal, at most {max_percent}%")}
            ]}),
            ParamType::Position => json!({"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3}),
        };
        s["description"] = json!(p.help);
        s["default"] = match &p.default {
            Value::Bool(b) => json!(b),
            Value::Int(i) => json!(i),
            Value::Float(x) => json!(x),
            Value::Enum(t) | Value::Path(t) => json!(t),
            Value::Length { value, percent: false } => json!(value),
            Value::Length { .. } => json!(p.default.to_string()),
            Value::Position(v) => json!(v),
        };
        s
    };
    let stages: Vec<serde_json::Value> = stage_types()
        .into_iter()
        .filter_map(|(kind, op)| find(op).ok().map(|o| (kind, o)))
        .map(|(kind, op)| {
            let props: serde_json::Map<String, serde_json::Value> =
                op.params.iter().map(|p| (p.name.to_string(), param(p))).collect();
            let mut opts = json!({"type": "object", "additionalProperties": false, "properties": props.clone()});
            let has_file = op.params.iter().any(|p| p.name == "filename");
            if has_file {
                opts["required"] = json!(["filename"]);
            }
            // PDAL's form: the options beside `type`, or nested under `options`.
            let mut properties = json!({
                "type": {"const": kind},
                "tag": {"type": "string", "minLength": 1},
                "inputs": {"oneOf": [
                    {"type": "array", "items": {"type": "string"}, "maxItems": if op.reader { 0 } else { 1 }},
                    {"type": "string"}
                ]},
                "options": opts
            });
            for (k, v) in props {
                properties[k] = v;
            }
            let mut stage = json!({
                "type": "object",
                "description": op.description,
                "additionalProperties": false,
                "required": ["type"],
                "properties": properties
            });
            if has_file {
                stage["anyOf"] = json!([{"required": ["filename"]}, {"required": ["options"]}]);
            }
            stage
        })
        .collect();
    let mut items = stages;
    items.push(json!({
        "type": "string",
        "description": "A bare file name: a reader as the first stage, a writer as the last, by its extension.",
        "pattern": "\\.(ply|pcd|xyz|txt|obj|png)$"
    }));
    let list = json!({"type": "array", "minItems": 1, "items": {"oneOf": items}});
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": "https://github.com/sfcnet/sfcnet/docs/pipeline.schema.json",
        "title": "sfcnet pipeline",
        "description": "A YAML (or JSON) pipeline for `sfcnet pipeline run`: stages run in order, each on the output of the previous stage or of the stage its `inputs` names. See docs/pipelines.md.",
        "oneOf": [
            {
                "type": "object",
                "additionalProperties": false,
                "required": ["pipeline"],
                "properties": {"version": {"const": VERSION}, "pipeline": list}
            },
            list
        ]
    })
}
