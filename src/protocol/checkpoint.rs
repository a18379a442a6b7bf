//! Checkpoints: the full GA state after a generation (populations of every
//! evolution, the per-generation rows and best genomes so far, the next
//! generation to run). The GA's randomness is a pure function of (seed,
//! evolution, generation), so this is all a resumed run needs to continue
//! exactly as an uninterrupted one.
//!
//! File: one JSON header line `{"format", "version", "crc32", "bytes"}`, then
//! the JSON body; the CRC-32 covers the body. Written atomically.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::config::RunConfig;
use crate::error::{Error, Result};
use crate::plume::scenario::write_atomic;

pub const FORMAT: &str = "gpuevo-checkpoint";
pub const VERSION: u32 = 1;
pub const FILE: &str = "checkpoint.json";

/// One row of `generations.csv`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct GenRow {
    pub evolution: u32,
    pub generation: u32,
    pub best_cost: f64,
    pub mean_cost: f64,
    pub worst_cost: f64,
    #[serde(rename = "best_d_T")]
    pub best_d_t: f64,
    pub best_c_mean: f64,
    pub best_p_passed: f64,
    pub best_p_within_6m: f64,
    pub best_mi_norm: f64,
}

/// A generation's best individual (one line of `best_per_generation.jsonl`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct BestEntry {
    pub evolution: u32,
    pub generation: u32,
    pub cost: f64,
    pub genes: Vec<f32>,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct EvoState {
    pub population: Vec<Vec<f32>>,
    pub rows: Vec<GenRow>,
    pub bests: Vec<BestEntry>,
    /// The `pygmo` variant's best ever (`bestX`), re-evaluated with the
    /// population every generation; `None` before generation 0 and for the
    /// paper-text variant.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub best_ever: Option<Vec<f32>>,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Checkpoint {
    pub next_generation: u32,
    pub config: RunConfig,
    pub evolutions: Vec<EvoState>,
    /// Robot-steps simulated so far (for the summary).
    pub robot_steps: u64,
}

#[derive(Serialize, Deserialize)]
struct Header {
    format: String,
    version: u32,
    crc32: u32,
    bytes: u64,
}

impl Checkpoint {
    pub fn save(&self, dir: &Path) -> Result<()> {
        let body = serde_json::to_vec(self).expect("checkpoint serialises");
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

    pub fn load(dir: &Path) -> Result<Checkpoint> {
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
        if body.len() as u64 != h.bytes {
            return Err(bad(&format!(
                "truncated: {} of {} bytes",
                body.len(),
                h.bytes
            )));
        }
        if crc32fast::hash(body) != h.crc32 {
            return Err(bad("checksum mismatch: the file is corrupt"));
        }
        serde_json::from_slice(body).map_err(|e| bad(&format!("corrupt body: {e}")))
    }
}
