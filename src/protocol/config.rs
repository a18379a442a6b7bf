//! The resolved configuration of an `evolve` run, in one step as ripgrep
//! does it: built-in defaults ([`DEFAULTS`], `GaParams::default`, preset
//! `low`), then a config file (TOML; every field optional), then the
//! command-line flags ([`Overrides`], parsed by clap), then validation. The
//! fully resolved form is written as `DIR/config.toml`, and is itself a valid
//! `--config` file, so a run can be repeated exactly.

use serde::{Deserialize, Serialize};

use crate::config::{Preset, PresetKind};
use crate::error::{Error, Result};
use crate::ga::GaParams;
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
    pub ga: Option<GaParams>,
    pub preset: Option<Preset>,
}

/// Every run option a command-line flag can set (`None` = not given): the
/// clap group `gpuevo evolve` flattens, and the override layer of
/// [`RunConfig::resolve`]. Defaults are not written here: they are
/// [`DEFAULTS`] (and `GaParams::default`), quoted into the help.
#[derive(Clone, Debug, Default, clap::Args)]
pub struct Overrides {
    #[arg(long, value_enum, help = with_default("Turbulence preset", PresetKind::Low))]
    pub preset: Option<PresetKind>,
    #[arg(long, help = with_default("Generations", GaParams::default().generations))]
    pub generations: Option<usize>,
    #[arg(long, help = with_default("Population size mu", GaParams::default().pop))]
    pub pop: Option<usize>,
    #[arg(long, help = with_default("Parents selected by roulette, lambda", GaParams::default().lambda))]
    pub lambda: Option<usize>,
    #[arg(long, help = with_default("Runs per individual per generation, spread over the 3 training scenarios", DEFAULTS.runs))]
    pub runs: Option<u32>,
    #[arg(long, help = with_default("Master seed; evolution e uses seed + e", DEFAULTS.seed))]
    pub seed: Option<u64>,
    #[arg(long, help = with_default("Independent evolutionary runs stepped in one batch (the paper ran 6)", DEFAULTS.evolutions))]
    pub evolutions: Option<u32>,
    #[arg(long, help = with_default("Post-evaluation runs of every generation's best", DEFAULTS.post_runs))]
    pub post_runs: Option<u32>,
    #[arg(long, help = with_default("Test runs of the champion, from random starts and from inside the plume, each", DEFAULTS.test_runs))]
    pub test_runs: Option<u32>,
    #[arg(long, help = with_default("Checkpoint every K generations", DEFAULTS.checkpoint_every))]
    pub checkpoint_every: Option<u32>,
    /// The backend (`gpuevo evolve --backend`, outside this group because
    /// it may also be given with `--resume`).
    #[arg(skip)]
    pub backend: Option<BackendChoice>,
}

fn with_default(text: &str, v: impl std::fmt::Display) -> String {
    format!("{text} (default {v})")
}

/// The defaults of a run's own options (the GA's are `GaParams::default`,
/// the preset's `low`).
pub struct Defaults {
    pub seed: u64,
    pub evolutions: u32,
    pub runs: u32,
    pub post_runs: u32,
    pub test_runs: u32,
    pub checkpoint_every: u32,
    pub backend: BackendChoice,
}

pub const DEFAULTS: Defaults = Defaults {
    seed: 1,
    evolutions: 1,
    runs: 6,
    post_runs: 30,
    test_runs: 1000,
    checkpoint_every: 10,
    backend: BackendChoice::Auto,
};

impl RunConfig {
    pub fn resolve(file: Option<RunConfigFile>, o: &Overrides) -> Result<RunConfig> {
        let f = file.unwrap_or_default();
        let preset = match (&o.preset, f.preset) {
            (Some(kind), _) => Preset::builtin(*kind)?,
            (None, Some(p)) => {
                p.validate().map_err(Error::Config)?;
                p
            }
            (None, None) => Preset::builtin(PresetKind::Low)?,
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
        let d = &DEFAULTS;
        let cfg = RunConfig {
            seed: o.seed.or(f.seed).unwrap_or(d.seed),
            evolutions: o.evolutions.or(f.evolutions).unwrap_or(d.evolutions),
            runs: o.runs.or(f.runs).unwrap_or(d.runs),
            post_runs: o.post_runs.or(f.post_runs).unwrap_or(d.post_runs),
            test_runs: o.test_runs.or(f.test_runs).unwrap_or(d.test_runs),
            checkpoint_every: o
                .checkpoint_every
                .or(f.checkpoint_every)
                .unwrap_or(d.checkpoint_every),
            backend: o.backend.or(f.backend).unwrap_or(d.backend),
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
