//! The model file: a small container around burn's parameter record, with the configuration
//! and training metadata in readable JSON and a checksum, so that a truncated, corrupted or
//! incompatible file is refused with a precise message before any tensor is built.
//!
//! Layout (little-endian):
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `SFCNETMD` |
//! | 4 | format version (1) |
//! | 8 | header length `h` |
//! | h | header: JSON [`ModelMeta`] |
//! | 8 | payload length `p` |
//! | p | payload: burn's burnpack parameter record |
//! | 4 | CRC-32 of every preceding byte |

use std::path::Path;

use burn::module::Module;
use burn::store::ModuleRecord;
use burn::tensor::{Bytes, Device};
use serde::{Deserialize, Serialize};

use super::network::SfcNet;
use super::{LearnedError, ModelConfig};

/// File magic.
const MAGIC: &[u8; 8] = b"SFCNETMD";
/// Container version written and read.
pub const FORMAT_VERSION: u32 = 1;

/// Everything about a model but its weights.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelMeta {
    /// Architecture and input settings.
    pub config: ModelConfig,
    /// Probability above which a point is labelled sharp (chosen on the validation split).
    pub threshold: f32,
    /// Free-form training record: data, seed, noise, d_max, epochs, validation metrics, date.
    #[serde(default)]
    pub training: serde_json::Value,
}

/// The metadata with the sharp-probability threshold replaced by `t`; the replaced value is
/// appended to the training record's `threshold_history`, so the file still says what its
/// training chose.
///
/// # Errors
/// [`LearnedError::Config`] when `t` is not a probability in (0, 1).
pub fn rethresholded(meta: &ModelMeta, t: f32) -> Result<ModelMeta, LearnedError> {
    if !(t > 0.0 && t < 1.0) {
        return Err(LearnedError::Config(format!("threshold {t} must lie in (0, 1)")));
    }
    let mut out = meta.clone();
    out.threshold = t;
    if !out.training.is_object() {
        out.training = serde_json::json!({ "record": out.training });
    }
    if let Some(obj) = out.training.as_object_mut() {
        let history = obj.entry("threshold_history").or_insert_with(|| serde_json::json!([]));
        if !history.is_array() {
            *history = serde_json::json!([history.clone()]);
        }
        if let Some(a) = history.as_array_mut() {
            // As the f32's shortest decimal (0.35, not 0.3499999940395355), the way the
            // `threshold` field itself is written.
            let decimal = |x: f32| x.to_string().parse::<f64>().unwrap_or(f64::from(x));
            a.push(serde_json::json!({ "replaced": decimal(meta.threshold), "by": decimal(t) }));
        }
    }
    Ok(out)
}

/// Serialises a network and its metadata into the container.
///
/// # Errors
/// A backend failure while reading the parameters.
pub fn to_bytes(net: &SfcNet, meta: &ModelMeta) -> Result<Vec<u8>, LearnedError> {
    let header = serde_json::to_vec_pretty(meta).map_err(|e| LearnedError::Backend(e.to_string()))?;
    let payload = net.clone().into_record().into_bytes().map_err(|e| LearnedError::Backend(format!("{e:?}")))?;
    let mut out = Vec::with_capacity(header.len() + payload.len() + 40);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(header.len() as u64).to_le_bytes());
    out.extend_from_slice(&header);
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&payload);
    let crc = crc32fast::hash(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    Ok(out)
}

/// Reads `n` bytes at `*at`, advancing it; names `what` when the file is too short.
fn take<'a>(b: &'a [u8], at: &mut usize, n: u64, what: &str, origin: &str) -> Result<&'a [u8], LearnedError> {
    let end = (*at as u64).checked_add(n).filter(|&e| e <= b.len() as u64).ok_or_else(|| {
        LearnedError::Model(format!(
            "{origin}: truncated: {what} needs {n} bytes at offset {at}, the file has {}",
            b.len()
        ))
    })?;
    let s = &b[*at..end as usize];
    *at = end as usize;
    Ok(s)
}

fn u64_at(b: &[u8], at: &mut usize, what: &str, origin: &str) -> Result<u64, LearnedError> {
    let s = take(b, at, 8, what, origin)?;
    Ok(u64::from_le_bytes(s.try_into().unwrap_or([0; 8])))
}

/// Parses and checks a container; `origin` names it in errors (a path, or "embedded model").
///
/// # Errors
/// [`LearnedError::Model`] saying what is wrong and where: not a model file, unknown version,
/// truncated, checksum mismatch, unreadable or inconsistent configuration, parameters that do
/// not fit the configured network.
pub fn from_bytes(bytes: &[u8], origin: &str, device: &Device) -> Result<(SfcNet, ModelMeta), LearnedError> {
    let bad = |m: String| LearnedError::Model(format!("{origin}: {m}"));
    if bytes.len() < 12 || &bytes[..8] != MAGIC {
        return Err(bad("not an sfcnet model file (magic SFCNETMD missing)".into()));
    }
    let version = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
    if version != FORMAT_VERSION {
        return Err(bad(format!("model format version {version}; this build reads version {FORMAT_VERSION}")));
    }
    let mut at = 12;
    let hlen = u64_at(bytes, &mut at, "header length", origin)?;
    let header = take(bytes, &mut at, hlen, "header", origin)?;
    let plen = u64_at(bytes, &mut at, "payload length", origin)?;
    let payload = take(bytes, &mut at, plen, "parameters", origin)?;
    let crc_bytes = take(bytes, &mut at, 4, "checksum", origin)?;
    if at != bytes.len() {
        return Err(bad(format!("{} unexpected bytes after the checksum at offset {at}", bytes.len() - at)));
    }
    let stored = u32::from_le_bytes(crc_bytes.try_into().unwrap_or([0; 4]));
    let actual = crc32fast::hash(&bytes[..at - 4]);
    if stored != actual {
        return Err(bad(format!(
            "checksum mismatch (stored {stored:08x}, computed {actual:08x}): the file is corrupted"
        )));
    }
    let meta: ModelMeta = serde_json::from_slice(header).map_err(|e| bad(format!("header: {e}")))?;
    meta.config.validate().map_err(|e| bad(format!("configuration: {e}")))?;
    if !(meta.threshold > 0.0 && meta.threshold < 1.0) {
        return Err(bad(format!("threshold {} is not a probability in (0, 1)", meta.threshold)));
    }
    check_parameters(payload).map_err(|m| bad(format!("parameters: {m}")))?;
    let record = ModuleRecord::from_bytes(Bytes::from_bytes_vec(payload.to_vec()))
        .map_err(|e| bad(format!("parameters: {e:?}")))?;
    let net = SfcNet::new(meta.config.backbone == super::Backbone::PcpNet, &meta.config.widths, 0, device)
        .try_load_record(record)
        .map_err(|e| bad(format!("parameters do not fit the configured network: {e:?}")))?;
    Ok((net, meta))
}

/// Checks every stored parameter's dtype before burn loads it: burn panics on a float parameter
/// stored as another dtype, and a model file is input from outside (the container's reader
/// checks each tensor's bytes against its shape itself).
fn check_parameters(payload: &[u8]) -> Result<(), String> {
    let reader = burn_pack::Reader::from_bytes(Bytes::from_bytes_vec(payload.to_vec())).map_err(|e| e.to_string())?;
    for t in reader.into_tensors().map_err(|e| e.to_string())? {
        if t.dtype != burn_pack::DType::F32 {
            return Err(format!("tensor `{}` is stored as {:?}; a model's parameters are F32", t.name, t.dtype));
        }
    }
    Ok(())
}

/// Writes a model file.
///
/// # Errors
/// Serialisation or I/O failure.
pub fn save(path: &Path, net: &SfcNet, meta: &ModelMeta) -> Result<(), LearnedError> {
    let b = to_bytes(net, meta)?;
    let tmp = path.with_extension("partial");
    std::fs::write(&tmp, b)
        .and_then(|_| std::fs::rename(&tmp, path))
        .map_err(|e| LearnedError::Model(format!("{}: {e}", path.display())))
}

/// Reads a model file.
///
/// # Errors
/// I/O failure or any [`from_bytes`] error.
pub fn load(path: &Path, device: &Device) -> Result<(SfcNet, ModelMeta), LearnedError> {
    let b = std::fs::read(path).map_err(|e| LearnedError::Model(format!("{}: {e}", path.display())))?;
    from_bytes(&b, &path.display().to_string(), device)
}
