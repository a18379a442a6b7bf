//! The parameter files of the hand-coded strategies (`gpuevo moth
//! optimize`, `gpuevo fsm optimize`): one file type, [`ParamFile`], with a
//! format tag, version, the preset it was optimised on, a body of
//! parameters ([`MothBody`] or [`FsmBody`]), how it was optimised, and a
//! CRC-32 of the parameter values. Loading checks, in this order: that the
//! file parses and is of the right kind, that the parameters are within
//! their bounds, then the checksum (a hand-written file may omit it, as a
//! genome file may). Files are written atomically.

use std::path::Path;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use super::fsm::{FsmHighParams, FsmLowParams};
use super::moth::MothParams;
use super::StrategyKind;
use crate::error::{Error, Result};
use crate::io::{f32s_checksum, write_atomic};

/// The version every parameter file is written with.
pub const VERSION: u32 = 1;

/// What a parameter file holds besides its envelope.
pub trait ParamBody: Serialize + DeserializeOwned + Clone {
    /// The `format` tag, e.g. `gpuevo-moth`.
    const FORMAT: &'static str;
    /// What the file is called in messages, e.g. `moth parameter file`.
    const WHAT: &'static str;
    /// The parameter values, in gene order (checksummed).
    fn values(&self) -> Vec<f32>;
    /// Bounds and consistency of the parameters.
    fn check(&self) -> std::result::Result<(), String>;
}

/// A strategy parameter file.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ParamFile<B> {
    pub format: String,
    pub version: u32,
    pub preset: String,
    #[serde(flatten)]
    pub body: B,
    /// Mean final distance on the training scenarios when optimised (m).
    pub train_d_t_mean: f64,
    pub generations: usize,
    pub seed: u64,
    /// CRC-32 (hex) of the parameter values as little-endian f32.
    #[serde(default)]
    pub checksum: String,
}

impl<B: ParamBody> ParamFile<B> {
    /// A new file (the checksum is filled in by [`ParamFile::save`]).
    pub fn new(preset: &str, body: B, train_d_t_mean: f64, generations: usize, seed: u64) -> Self {
        ParamFile {
            format: B::FORMAT.into(),
            version: VERSION,
            preset: preset.into(),
            body,
            train_d_t_mean,
            generations,
            seed,
            checksum: String::new(),
        }
    }

    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let head: serde_json::Value = serde_json::from_str(&text)
            .map_err(|e| Error::format(path, format!("not a {}: {e}", B::WHAT)))?;
        let (format, version) = (head.get("format"), head.get("version"));
        if format.and_then(|f| f.as_str()) != Some(B::FORMAT)
            || version.and_then(|v| v.as_u64()) != Some(VERSION as u64)
        {
            return Err(Error::format(
                path,
                format!(
                    "not a {} (expected format {} version {VERSION}, found format {} version {})",
                    B::WHAT,
                    B::FORMAT,
                    format.map_or("none".into(), |f| f.to_string()),
                    version.map_or("none".into(), |v| v.to_string()),
                ),
            ));
        }
        let f: ParamFile<B> = serde_json::from_value(head)
            .map_err(|e| Error::format(path, format!("not a {}: {e}", B::WHAT)))?;
        f.body.check().map_err(|m| Error::format(path, m))?;
        // files gpuevo writes carry a checksum; a hand-written one may omit it
        if !f.checksum.is_empty() && f.checksum != f32s_checksum(&f.body.values()) {
            return Err(Error::format(
                path,
                format!(
                    "checksum mismatch: the {} is corrupt or was edited",
                    B::WHAT
                ),
            ));
        }
        Ok(f)
    }

    pub fn save(&self, path: &Path) -> Result<()> {
        let mut f = self.clone();
        f.checksum = f32s_checksum(&f.body.values());
        let text = serde_json::to_string_pretty(&f).expect("a parameter file serialises");
        write_atomic(path, text.as_bytes())
    }
}

/// The moth's parameters as a file body (`"params": {...}`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct MothBody {
    pub params: MothParams,
}

impl ParamBody for MothBody {
    const FORMAT: &'static str = "gpuevo-moth";
    const WHAT: &'static str = "moth parameter file";
    fn values(&self) -> Vec<f32> {
        self.params.genes()
    }
    fn check(&self) -> std::result::Result<(), String> {
        self.params.validate()
    }
}

/// An FSM's parameters as a file body: which FSM, and its genes by name.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct FsmBody {
    pub strategy: StrategyKind,
    pub names: Vec<String>,
    pub genes: Vec<f32>,
}

impl FsmBody {
    /// The body for `genes` of FSM `strategy` (`FsmLow` or `FsmHigh`).
    pub fn new(strategy: StrategyKind, genes: Vec<f32>) -> FsmBody {
        let names = fsm_names(strategy).iter().map(|s| s.to_string()).collect();
        FsmBody {
            strategy,
            names,
            genes,
        }
    }
}

fn fsm_names(s: StrategyKind) -> &'static [&'static str] {
    match s {
        StrategyKind::FsmHigh => &FsmHighParams::NAMES,
        _ => &FsmLowParams::NAMES,
    }
}

/// The GA bounds of an FSM's genes (`None` for strategies that are not FSMs).
pub fn fsm_bounds(s: StrategyKind) -> Option<&'static [(f32, f32)]> {
    match s {
        StrategyKind::FsmLow => Some(&FsmLowParams::BOUNDS),
        StrategyKind::FsmHigh => Some(&FsmHighParams::BOUNDS),
        _ => None,
    }
}

impl ParamBody for FsmBody {
    const FORMAT: &'static str = "gpuevo-fsm";
    const WHAT: &'static str = "FSM parameter file";
    fn values(&self) -> Vec<f32> {
        self.genes.clone()
    }
    fn check(&self) -> std::result::Result<(), String> {
        let bounds = fsm_bounds(self.strategy).ok_or_else(|| {
            format!(
                "strategy {} is not an FSM (expected fsm-low or fsm-high)",
                self.strategy
            )
        })?;
        let names = fsm_names(self.strategy);
        if self.names.len() != names.len() || self.names.iter().zip(names).any(|(a, b)| a != b) {
            return Err(format!(
                "{} parameters are {names:?} in this gpuevo, but the file names {:?} (written by an older version?); optimise them again with `gpuevo fsm optimize`",
                self.strategy, self.names
            ));
        }
        if self.genes.len() != bounds.len()
            || self
                .genes
                .iter()
                .zip(bounds)
                .any(|(g, (lo, hi))| !(g.is_finite() && g >= lo && g <= hi))
        {
            return Err(format!(
                "{} needs {} parameters within their bounds",
                self.strategy,
                bounds.len()
            ));
        }
        Ok(())
    }
}

/// `gpuevo moth optimize` output.
pub type MothFile = ParamFile<MothBody>;
/// `gpuevo fsm optimize` output.
pub type FsmFile = ParamFile<FsmBody>;
