//! The checkpoint file (`checkpoint.json`) of a run's live state
//! (`super::state::RunState`): one JSON header line `{"format", "version",
//! "crc32", "bytes"}`, then the JSON body; the CRC-32 covers the body.
//! Written atomically. A body made before a key of the configuration
//! existed gets the value that reproduces how it was made
//! (`super::run_config::LEGACY_DEFAULTS`).

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::run_config::fill_legacy_json;
use super::state::RunState;
use crate::error::{Error, Result};
use crate::io::write_atomic;

pub const FORMAT: &str = "gpuevo-checkpoint";
pub const VERSION: u32 = 1;
pub const FILE: &str = "checkpoint.json";

#[derive(Serialize, Deserialize)]
struct Header {
    format: String,
    version: u32,
    crc32: u32,
    bytes: u64,
}

/// Writes `state` as `dir/checkpoint.json`.
pub fn save(dir: &Path, state: &RunState) -> Result<()> {
    let body = serde_json::to_vec(state).expect("run state serialises");
    let header = Header {
        format: FORMAT.into(),
        version: VERSION,
        crc32: crc32fast::hash(&body),
        bytes: body.len() as u64,
    };
    let mut out = serde_json::to_vec(&header).expect("header serialises");
    out.push(b'\n');
    out.extend_from_slice(&body);
    write_atomic(&dir.join(FILE), &out)
}

/// Reads and checks `dir/checkpoint.json`: header, checksum, length, and
/// the state's own consistency.
pub fn load(dir: &Path) -> Result<RunState> {
    let path = dir.join(FILE);
    let bytes = std::fs::read(&path).map_err(|e| Error::io(&path, e))?;
    let bad = |m: &str| {
        Error::format(
            &path,
            format!("{m}; the checkpoint cannot be used (start again with --force)"),
        )
    };
    let nl = bytes
        .iter()
        .position(|&b| b == b'\n')
        .ok_or_else(|| bad("no header line"))?;
    let h: Header =
        serde_json::from_slice(&bytes[..nl]).map_err(|_| bad("not a gpuevo checkpoint"))?;
    if h.format != FORMAT {
        return Err(bad("not a gpuevo checkpoint"));
    }
    if h.version != VERSION {
        return Err(bad(&format!(
            "checkpoint version {} is not supported (expected {VERSION})",
            h.version
        )));
    }
    let body = &bytes[nl + 1..];
    // the checksum first: an edited file is "edited", not "truncated"
    if crc32fast::hash(body) != h.crc32 {
        return Err(bad(&format!(
            "checksum mismatch: the file was edited or is corrupt ({} bytes; the header records {})",
            body.len(),
            h.bytes
        )));
    }
    if body.len() as u64 != h.bytes {
        return Err(bad(&format!(
            "the header records {} bytes but the body has {}",
            h.bytes,
            body.len()
        )));
    }
    let mut doc: serde_json::Value =
        serde_json::from_slice(body).map_err(|e| bad(&format!("corrupt body: {e}")))?;
    if let Some(c) = doc.get_mut("config") {
        fill_legacy_json(c);
    }
    let st: RunState =
        serde_json::from_value(doc).map_err(|e| bad(&format!("corrupt body: {e}")))?;
    st.validate().map_err(|m| bad(&m))?;
    Ok(st)
}
