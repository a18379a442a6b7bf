//! The checkpoint file (`checkpoint.json`) of a run's live state
//! (`super::state::RunState`): one JSON header line `{"format", "version",
//! "crc32", "bytes"}`, then the JSON body; the CRC-32 covers the body.
//! Written atomically. A body made before a key of the configuration
//! existed gets the value that reproduces how it was made
//! (`super::run_config::LEGACY_DEFAULTS`).

use std::path::Path;

use super::run_config::fill_legacy_json;
use super::state::RunState;
use crate::error::{Error, Result};
use crate::io::{read_framed, write_framed};

pub const FORMAT: &str = "gpuevo-checkpoint";
pub const VERSION: u32 = 1;
pub const FILE: &str = "checkpoint.json";

/// Writes `state` as `dir/checkpoint.json`.
pub fn save(dir: &Path, state: &RunState) -> Result<()> {
    let body = serde_json::to_vec(state).expect("run state serialises");
    write_framed(&dir.join(FILE), FORMAT, VERSION, &body)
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
    let body = read_framed(&bytes, FORMAT, VERSION, "checkpoint").map_err(|m| bad(&m))?;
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
