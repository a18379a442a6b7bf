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
use crate::ctrnn::Genome;
use crate::error::{Error, Result};
use crate::io::write_atomic;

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
        // a checkpoint without the newer keys was made before them: fill
        // them in with the behaviour it was made with
        if let Some(c) = doc.get_mut("config").and_then(|c| c.as_object_mut()) {
            c.entry("crn").or_insert(false.into());
            if let Some(ga) = c.get_mut("ga").and_then(|g| g.as_object_mut()) {
                ga.entry("variant").or_insert("paper-text".into());
                ga.entry("selection").or_insert("roulette".into());
            }
        }
        let ck: Checkpoint =
            serde_json::from_value(doc).map_err(|e| bad(&format!("corrupt body: {e}")))?;
        ck.validate().map_err(|m| bad(&m))?;
        Ok(ck)
    }

    /// The contents agree with each other and the configuration: every
    /// evolution has `pop` valid genomes (length and bounds) and exactly one
    /// row and one best per finished generation, in order.
    pub fn validate(&self) -> std::result::Result<(), String> {
        let cfg = &self.config;
        cfg.validate().map_err(|e| e.to_string())?;
        let g = self.next_generation as usize;
        if g > cfg.ga.generations {
            return Err(format!(
                "next generation {g} is past the run's {} generations",
                cfg.ga.generations
            ));
        }
        if self.evolutions.len() != cfg.evolutions as usize {
            return Err(format!(
                "it holds {} evolutions but the configuration has {}",
                self.evolutions.len(),
                cfg.evolutions
            ));
        }
        for (e, st) in self.evolutions.iter().enumerate() {
            if st.population.len() != cfg.ga.pop {
                return Err(format!(
                    "the population of evolution {e} has {} individuals but the configuration says pop = {}",
                    st.population.len(),
                    cfg.ga.pop
                ));
            }
            for (i, genes) in st.population.iter().enumerate() {
                Genome::new(genes.clone())
                    .map_err(|m| format!("evolution {e}, individual {i}: {m}"))?;
            }
            if st.rows.len() != g || st.bests.len() != g {
                return Err(format!(
                    "evolution {e} records {} generation rows and {} bests, but the next generation is {g}",
                    st.rows.len(),
                    st.bests.len()
                ));
            }
            for (k, (r, b)) in st.rows.iter().zip(&st.bests).enumerate() {
                if r.generation as usize != k
                    || b.generation as usize != k
                    || r.evolution as usize != e
                    || b.evolution as usize != e
                {
                    return Err(format!(
                        "evolution {e}: entry {k} is labelled evolution {} generation {}",
                        r.evolution, r.generation
                    ));
                }
                Genome::new(b.genes.clone())
                    .map_err(|m| format!("evolution {e}, best of generation {k}: {m}"))?;
            }
        }
        Ok(())
    }
}
