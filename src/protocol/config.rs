//! The resolved configuration of an `evolve` run: built-in defaults, then a
//! config file (TOML; every field optional), then command-line flags. The
//! fully resolved form is written as `DIR/config.toml`, and is itself a valid
//! `--config` file, so a run can be repeated exactly.

use serde::{Deserialize, Serialize};

use crate::config::Preset;
use crate::error::{Error, Result};
use crate::ga::{GaParams, Selection, Variant};
use crate::gpu::BackendChoice;

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    /// Master seed; evolution e uses seed + e.
    pub seed: u64,
    /// Independent evolutionary runs stepped in one batch.
    pub evolutions: u32,
    /// Runs per individual per generation (spread over the training scenarios).
    pub runs: u32,
    /// Post-evaluation runs of each generation's best.
    pub post_runs: u32,
    /// Test runs of the champion, from random starts and from inside the plume.
    pub test_runs: u32,
    /// Checkpoint every this many generations.
    pub checkpoint_every: u32,
    pub backend: BackendChoice,
    /// Common random numbers: every individual of a generation (and the
    /// elite, and, in post-evaluation, every generation's best) runs on the
    /// same starts, scenarios and toroid draws, drawn from one key per
    /// generation. Off: every run has its own draws (as before).
    #[serde(default)]
    pub crn: bool,
    pub ga: GaParams,
    pub preset: Preset,
}

/// A config file: any subset of the fields.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfigFile {
    pub seed: Option<u64>,
    pub evolutions: Option<u32>,
    pub runs: Option<u32>,
    pub post_runs: Option<u32>,
    pub test_runs: Option<u32>,
    pub checkpoint_every: Option<u32>,
    pub backend: Option<BackendChoice>,
    pub crn: Option<bool>,
    pub ga: Option<GaParams>,
    pub preset: Option<Preset>,
}

/// Command-line overrides (None = not given).
#[derive(Clone, Debug, Default)]
pub struct Overrides {
    pub preset: Option<String>,
    pub seed: Option<u64>,
    pub evolutions: Option<u32>,
    pub runs: Option<u32>,
    pub post_runs: Option<u32>,
    pub test_runs: Option<u32>,
    pub checkpoint_every: Option<u32>,
    pub backend: Option<BackendChoice>,
    pub pop: Option<usize>,
    pub lambda: Option<usize>,
    pub generations: Option<usize>,
    pub crn: Option<bool>,
    pub variant: Option<Variant>,
    pub selection: Option<Selection>,
}

impl RunConfig {
    pub fn resolve(file: Option<RunConfigFile>, o: &Overrides) -> Result<RunConfig> {
        let f = file.unwrap_or_default();
        let preset = match (&o.preset, f.preset) {
            (Some(name), _) => Preset::builtin(name)?,
            (None, Some(p)) => {
                p.validate().map_err(Error::Config)?;
                p
            }
            (None, None) => Preset::builtin("low")?,
        };
        let mut ga = f.ga.unwrap_or_default();
        if let Some(v) = o.pop {
            ga.pop = v;
        }
        if let Some(v) = o.lambda {
            ga.lambda = v;
        }
        if let Some(v) = o.generations {
            ga.generations = v;
        }
        if let Some(v) = o.variant {
            ga.variant = v;
        }
        if let Some(v) = o.selection {
            ga.selection = v;
        }
        let cfg = RunConfig {
            seed: o.seed.or(f.seed).unwrap_or(1),
            evolutions: o.evolutions.or(f.evolutions).unwrap_or(1),
            runs: o.runs.or(f.runs).unwrap_or(6),
            post_runs: o.post_runs.or(f.post_runs).unwrap_or(30),
            test_runs: o.test_runs.or(f.test_runs).unwrap_or(1000),
            checkpoint_every: o.checkpoint_every.or(f.checkpoint_every).unwrap_or(10),
            backend: o.backend.or(f.backend).unwrap_or(BackendChoice::Auto),
            crn: o.crn.or(f.crn).unwrap_or(false),
            ga,
            preset,
        };
        cfg.validate()?;
        Ok(cfg)
    }

    pub fn validate(&self) -> Result<()> {
        self.ga.validate().map_err(Error::Input)?;
        for (n, v) in [
            ("runs", self.runs),
            ("evolutions", self.evolutions),
            ("post_runs", self.post_runs),
            ("test_runs", self.test_runs),
            ("checkpoint_every", self.checkpoint_every),
        ] {
            if v == 0 {
                return Err(Error::Input(format!("{n} must be at least 1")));
            }
        }
        if self.evolutions > 1024 {
            return Err(Error::Input("at most 1024 evolutions".into()));
        }
        self.preset.validate().map_err(Error::Config)?;
        Ok(())
    }

    pub fn from_file(path: &std::path::Path) -> Result<RunConfigFile> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        toml::from_str(&text).map_err(|e| Error::Config(format!("{}: {e}", path.display())))
    }

    pub fn to_toml(&self) -> String {
        format!(
            "# gpuevo evolve: the fully resolved configuration of this run.\n# Repeat it with: gpuevo evolve --config config.toml --out NEWDIR\n{}",
            toml::to_string_pretty(self).expect("config serialises")
        )
    }
}
