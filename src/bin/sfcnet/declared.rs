//! Subcommand options declared by the operation registry ([`sfcnet::frontends::ops`]).
//!
//! An option of `detect`, `consolidate`, `extract` or `render` that is also a registry
//! parameter takes its help text, its default and its range check from that declaration, so
//! `sfcnet render --width`, `sfcnet filter render --param width=`, an `.mlx` `RichInt` and a
//! YAML `options: {width: …}` cannot drift apart. [`DECLARED`] lists every such option; the
//! tests walk the clap command against it.

use std::str::FromStr;

use sfcnet::frontends::ops::{ParamSpec, Value, find};

/// (subcommand, option id, operation, parameter): each subcommand option drawn from the registry.
pub const DECLARED: &[(&str, &str, &str, &str)] = &[
    ("detect", "k", "sharp_features", "k"),
    ("detect", "threshold", "sharp_features", "threshold"),
    ("consolidate", "k", "sharp_features", "k"),
    ("consolidate", "threshold", "sharp_features", "threshold"),
    ("consolidate", "points", "consolidate", "points"),
    ("consolidate", "join", "consolidate", "join"),
    ("consolidate", "normal_k", "estimate_normals", "k"),
    ("consolidate", "depth", "reconstruction_handoff", "depth"),
    ("extract", "k", "sharp_features", "k"),
    ("extract", "threshold", "sharp_features", "threshold"),
    ("extract", "seed", "extract_primitives", "seed"),
    ("extract", "resample", "resample_creases", "spacing"),
    ("render", "k", "sharp_features", "k"),
    ("render", "threshold", "sharp_features", "threshold"),
    ("render", "view", "render", "view"),
    ("render", "width", "render", "width"),
    ("render", "height", "render", "height"),
    ("render", "primitives", "render", "primitives"),
];

/// The declaration of `op`'s parameter `param`.
///
/// # Panics
/// When the registry has no such parameter: the names are literals of this binary, and the
/// tests check every one of them.
pub fn spec(op: &str, param: &str) -> ParamSpec {
    let o = find(op).unwrap_or_else(|e| panic!("{e}"));
    o.params.iter().find(|p| p.name == param).cloned().unwrap_or_else(|| panic!("`{op}` declares no `{param}`"))
}

/// The registry's help text of `op`'s `param`.
pub fn help(op: &str, param: &str) -> &'static str {
    spec(op, param).help
}

/// The registry's default of `op`'s `param`, as clap wants it (text that lives for the run).
pub fn default(op: &str, param: &str) -> &'static str {
    Box::leak(spec(op, param).default.to_string().into_boxed_str())
}

/// A clap value parser that checks the text against the declaration (type and range, with the
/// registry's message) before converting it to `T`.
pub fn parser<T>(op: &'static str, param: &'static str) -> impl Fn(&str) -> Result<T, String> + Clone + Send + Sync
where
    T: FromStr,
{
    move |text: &str| {
        spec(op, param).parse(op, text).map_err(|e| e.to_string())?;
        text.parse::<T>().map_err(|_| format!("`{text}` does not fit this option"))
    }
}

/// A clap value parser for a length parameter (absolute, or `N%` of the bounding-box diagonal).
pub fn length_parser(
    op: &'static str,
    param: &'static str,
) -> impl Fn(&str) -> Result<Value, String> + Clone + Send + Sync {
    move |text: &str| spec(op, param).parse(op, text).map_err(|e| e.to_string())
}
