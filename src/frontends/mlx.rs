//! MeshLab filter scripts (`.mlx`) over the operation registry: read a script as MeshLab writes
//! it, match each `<filter name=…>` to an operation by its MeshLab-style name and each
//! `<Param>` by name and MeshLab type, and write the script of a run back (every parameter
//! listed, as MeshLab requires).
//!
//! The format, as MeshLab 2020.09 writes it:
//!
//! ```xml
//! <!DOCTYPE FilterScript>
//! <FilterScript>
//!  <filter name="Point Set: Sharp Feature Detection">
//!   <Param type="RichEnum" value="0" name="method" enum_cardinality="2" enum_val0="learned"
//!          enum_val1="classic" description="Detection method" tooltip="…"/>
//!   <Param type="RichInt" value="24" name="k" description="…" tooltip="…"/>
//!  </filter>
//! </FilterScript>
//! ```
//!
//! `RichEnum` values are choice indices (a choice's name is accepted too); `RichBool` is
//! `true`/`false`; `RichPosition` is `x= y= z=`; `RichAbsPerc` is an absolute value (we also
//! write and read `value="1.5%"`, a percentage of the bounding-box diagonal, since the cloud is
//! not known when a script is written). A parameter a script leaves out takes its default (MeshLab itself would refuse
//! such a script; we are lenient on reading and complete on writing).

use thiserror::Error;

use crate::frontends::ops::{OpError, OpSpec, ParamType, Value, find, registry, resolve};

/// Errors of reading a script, each with the place in the file.
#[derive(Debug, Error, PartialEq)]
pub enum MlxError {
    /// Not well-formed XML.
    #[error("{origin}: not a MeshLab script: {reason}")]
    Xml {
        /// The file.
        origin: String,
        /// The parser's message (with line and column).
        reason: String,
    },
    /// Well-formed, but not what MeshLab writes or not what the registry declares.
    #[error("{origin}:{line}:{column}: {reason}")]
    At {
        /// The file.
        origin: String,
        /// 1-based line.
        line: u32,
        /// 1-based column.
        column: u32,
        /// What is wrong, with what is known.
        reason: String,
    },
}

/// One step of a script: an operation and its resolved parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// The operation.
    pub op: OpSpec,
    /// Every parameter's value, in declaration order.
    pub values: Vec<(&'static str, Value)>,
}

/// Parses a script's text; `origin` names it in errors.
///
/// # Errors
/// Malformed XML, a root other than `FilterScript`, an unknown filter or parameter, a type that
/// differs from the declared one, or a value of the wrong type or out of range; each error gives
/// the line and column and lists what is known.
pub fn parse(text: &str, origin: &str) -> Result<Vec<Step>, MlxError> {
    // MeshLab starts its scripts with `<!DOCTYPE FilterScript>`.
    let opts = roxmltree::ParsingOptions { allow_dtd: true, ..Default::default() };
    let doc = roxmltree::Document::parse_with_options(text, opts)
        .map_err(|e| MlxError::Xml { origin: origin.into(), reason: e.to_string() })?;
    let at = |node: roxmltree::Node, reason: String| {
        let pos = doc.text_pos_at(node.range().start);
        MlxError::At { origin: origin.into(), line: pos.row, column: pos.col, reason }
    };
    let root = doc.root_element();
    if root.tag_name().name() != "FilterScript" {
        return Err(at(root, format!("the root element is <{}>, expected <FilterScript>", root.tag_name().name())));
    }
    let mut steps = Vec::new();
    for f in root.children().filter(|n| n.is_element()) {
        if f.tag_name().name() != "filter" && f.tag_name().name() != "xmlfilter" {
            return Err(at(f, format!("unexpected <{}>, expected <filter>", f.tag_name().name())));
        }
        let name = f.attribute("name").ok_or_else(|| at(f, "<filter> without a name".into()))?;
        let op = find(name).map_err(|_| {
            let known: Vec<&str> = registry().iter().map(|o| o.human).collect();
            at(f, format!("unknown filter \"{name}\"; known: {}", known.join(", ")))
        })?;
        let mut given = Vec::new();
        for p in f.children().filter(|n| n.is_element()) {
            if p.tag_name().name() != "Param" {
                return Err(at(p, format!("unexpected <{}> in a filter, expected <Param>", p.tag_name().name())));
            }
            let pname = p.attribute("name").ok_or_else(|| at(p, "<Param> without a name".into()))?;
            let spec = op.params.iter().find(|s| s.name == pname).ok_or_else(|| {
                let known: Vec<&str> = op.params.iter().map(|s| s.name).collect();
                at(p, format!("filter \"{}\" has no parameter `{pname}`; known: {}", op.human, known.join(", ")))
            })?;
            let ty = p.attribute("type").unwrap_or("");
            if ty != spec.kind.meshlab() {
                return Err(at(
                    p,
                    format!("parameter `{pname}` is a {}, the script says type=\"{ty}\"", spec.kind.meshlab()),
                ));
            }
            // MeshLab writes a RichPosition as x= y= z= attributes.
            let xyz = match (p.attribute("x"), p.attribute("y"), p.attribute("z")) {
                (Some(x), Some(y), Some(z)) => Some(format!("{x},{y},{z}")),
                _ => None,
            };
            let value = match &xyz {
                Some(v) => v.as_str(),
                None => p.attribute("value").ok_or_else(|| at(p, format!("parameter `{pname}` has no value")))?,
            };
            let text = match &spec.kind {
                ParamType::Enum(choices) => match value.parse::<usize>() {
                    Ok(i) if i < choices.len() => choices[i].to_string(),
                    Ok(i) => {
                        return Err(at(
                            p,
                            format!("parameter `{pname}`: enum index {i} is outside 0..{}", choices.len()),
                        ));
                    }
                    Err(_) => value.to_string(),
                },
                _ => value.to_string(),
            };
            given.push((pname.to_string(), text));
        }
        let values = resolve(&op, &given).map_err(|e| match &e {
            OpError::BadValue { .. } => at(f, e.to_string()),
            _ => at(f, e.to_string()),
        })?;
        steps.push(Step { op, values });
    }
    Ok(steps)
}

/// Runs `steps` in order on `cloud`.
///
/// # Errors
/// The first step that fails, named.
pub fn run(steps: &[Step], cloud: &crate::PointCloud) -> Result<crate::PointCloud, OpError> {
    let mut cur = cloud.clone();
    for s in steps {
        cur = crate::frontends::ops::run(&s.op, &s.values, &cur)?;
    }
    Ok(cur)
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('"', "&quot;").replace('<', "&lt;").replace('>', "&gt;")
}

/// The script of `steps`, every parameter written with its MeshLab type, description and
/// tooltip, in the layout MeshLab writes.
pub fn write(steps: &[Step]) -> String {
    let mut out = String::from("<!DOCTYPE FilterScript>\n<FilterScript>\n");
    for s in steps {
        out.push_str(&format!(" <filter name=\"{}\">\n", escape(s.op.human)));
        for (spec, (_, v)) in s.op.params.iter().zip(&s.values) {
            if let Value::Position(q) = v {
                out.push_str(&format!(
                    "  <Param type=\"RichPosition\" x=\"{}\" y=\"{}\" z=\"{}\" name=\"{}\" description=\"{}\" tooltip=\"{}\"/>\n",
                    q[0],
                    q[1],
                    q[2],
                    spec.name,
                    escape(spec.human),
                    escape(spec.help)
                ));
                continue;
            }
            let (value, extra) = match (&spec.kind, v) {
                (ParamType::Enum(choices), Value::Enum(c)) => {
                    let i = choices.iter().position(|x| x == c).unwrap_or(0);
                    let vals: String =
                        choices.iter().enumerate().map(|(j, c)| format!(" enum_val{j}=\"{}\"", escape(c))).collect();
                    (i.to_string(), format!(" enum_cardinality=\"{}\"{vals}", choices.len()))
                }
                _ => (v.to_string(), String::new()),
            };
            out.push_str(&format!(
                "  <Param type=\"{}\" value=\"{}\" name=\"{}\"{extra} description=\"{}\" tooltip=\"{}\"/>\n",
                spec.kind.meshlab(),
                escape(&value),
                spec.name,
                escape(spec.human),
                escape(spec.help)
            ));
        }
        out.push_str(" </filter>\n");
    }
    out.push_str("</FilterScript>\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn written_scripts_read_back() {
        let ops = registry();
        let steps: Vec<Step> =
            ops.iter().map(|op| Step { op: op.clone(), values: resolve(op, &[]).unwrap() }).collect();
        let text = write(&steps);
        assert_eq!(parse(&text, "s.mlx").unwrap(), steps);
    }
}
