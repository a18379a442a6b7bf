//! The resolved configuration of an `evolve` run, in one step as ripgrep
//! does it: built-in defaults ([`DEFAULTS`], `GaParams::default`, preset
//! `low`), then a config file (TOML; every field optional), then the
//! command-line flags ([`Overrides`], parsed by clap), then validation. The
//! fully resolved form is written as `DIR/config.toml`, and is itself a valid
//! `--config` file, so a run can be repeated exactly.

use serde::{Deserialize, Serialize};

use super::migration::{Migration, Topology, DEFAULT_MIGRATION};
use super::restart::{self, Restart};
use crate::config::{PlumeModelKind, Preset, PresetKind};
use crate::error::{Error, Result};
use crate::ga::{GaParams, Selection, Variant};
use crate::gpu::BackendChoice;

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    /// Master seed; evolution e uses seed + e.
    pub seed: u64,
    /// Evolutionary runs stepped in one batch (islands when `migration`
    /// is set, else independent).
    pub evolutions: u32,
    /// Runs per individual per generation (spread over the training scenarios).
    pub runs: u32,
    /// Post-evaluation runs of each generation's best.
    pub post_runs: u32,
    /// Re-ranking after post-evaluation: the best `post_rerank` distinct
    /// candidates of each evolution run again on `post_rerank_runs` fresh
    /// training runs, and the lowest of those costs picks the champion.
    /// 0: the paper's rule (the lowest post-evaluation cost), as in every
    /// run made before the option existed.
    #[serde(default)]
    pub post_rerank: u32,
    #[serde(default = "default_rerank_runs")]
    pub post_rerank_runs: u32,
    /// Test runs of the champion, from random starts and from inside the plume.
    pub test_runs: u32,
    /// Checkpoint every this many generations, spaced in time so that
    /// checkpoints cost at most ~2% of the run (`protocol::evolve`).
    pub checkpoint_every: u32,
    pub backend: BackendChoice,
    /// Common random numbers: every individual of a generation (and the
    /// elite, and, in post-evaluation, every generation's best) runs on the
    /// same starts, scenarios and toroid draws, drawn from one key per
    /// generation (the default). Off: every run has its own draws. A run
    /// file without the key predates it: off.
    #[serde(default)]
    pub crn: bool,
    /// The island model: the evolutions are islands that exchange migrants
    /// on this schedule (`super::islands`). Absent (and in runs made
    /// before islands): independent evolutions.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub migration: Option<Migration>,
    /// Restarts of stalled evolutions (`super::restart`, [`RunConfig::restart`]):
    /// check after every `restart_every` generations (0: never, as in runs
    /// made before the option), with `restart_runs` runs and the share
    /// `restart_below`.
    #[serde(default)]
    pub restart_every: u32,
    #[serde(default = "default_restart_runs")]
    pub restart_runs: u32,
    #[serde(default = "default_restart_below")]
    pub restart_below: f64,
    pub ga: GaParams,
    pub preset: Preset,
}

fn default_rerank_runs() -> u32 {
    DEFAULTS.post_rerank_runs
}

fn default_restart_runs() -> u32 {
    restart::DEFAULT_RUNS
}

fn default_restart_below() -> f64 {
    restart::DEFAULT_BELOW
}

/// A config file: any subset of the fields.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfigFile {
    pub seed: Option<u64>,
    pub evolutions: Option<u32>,
    pub runs: Option<u32>,
    pub post_runs: Option<u32>,
    pub post_rerank: Option<u32>,
    pub post_rerank_runs: Option<u32>,
    pub test_runs: Option<u32>,
    pub checkpoint_every: Option<u32>,
    pub backend: Option<BackendChoice>,
    pub crn: Option<bool>,
    pub migration: Option<Migration>,
    pub restart_every: Option<u32>,
    pub restart_runs: Option<u32>,
    pub restart_below: Option<f64>,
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
    #[arg(long, conflicts_with = "islands", help = with_default("Independent evolutionary runs stepped in one batch (the paper ran 6)", DEFAULTS.evolutions))]
    pub evolutions: Option<u32>,
    /// Island model (PaGMO's archipelago): N evolutions (seeds seed..seed+N-1),
    /// stepped in one batch (or spread over MPI ranks under mpirun), that
    /// send copies of their best individuals to their neighbours, where they
    /// replace the worst. Needs the pygmo GA variant (the default).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=1024))]
    pub islands: Option<u32>,
    #[arg(long, value_name = "G", value_parser = clap::value_parser!(u32).range(1..), help = with_default("With --islands: migrate after every G generations", DEFAULT_MIGRATION.every))]
    pub migrate_every: Option<u32>,
    #[arg(long, value_name = "M", value_parser = clap::value_parser!(u32).range(1..), help = with_default("With --islands: individuals (an island's M best) sent to each neighbour, where they replace the worst", DEFAULT_MIGRATION.migrants))]
    pub migrants: Option<u32>,
    #[arg(long, value_enum, help = with_default("With --islands: ring (PaGMO's: both neighbours), one-way-ring (island i to i+1) or fully-connected", DEFAULT_MIGRATION.topology))]
    pub topology: Option<Topology>,
    #[arg(long, value_name = "G", help = with_default("Restart a stalled evolution (not the paper's protocol; 0: never, the paper's): after every G generations, up to half of the run, each evolution's best runs on --restart-runs fresh training runs, and an evolution whose best ends within 6 m in less than --restart-below of them starts again from a fresh random population (docs/GA_STUDY.md, \"Stalls\")", DEFAULTS.restart_every))]
    pub restart_stalled: Option<u32>,
    #[arg(long, value_name = "R", value_parser = clap::value_parser!(u32).range(1..), help = with_default("Fresh training runs of the best at a restart check", restart::DEFAULT_RUNS))]
    pub restart_runs: Option<u32>,
    #[arg(long, value_name = "P", help = with_default("Restart when the best ends within 6 m in less than this share of the check's runs", restart::DEFAULT_BELOW))]
    pub restart_below: Option<f64>,
    #[arg(long, help = with_default("Post-evaluation runs of every generation's best", DEFAULTS.post_runs))]
    pub post_runs: Option<u32>,
    #[arg(long, value_name = "K", help = with_default("After post-evaluation, re-run the K best candidates of each evolution on --post-rerank-runs fresh training runs and pick the champion by that cost (0: the paper's rule, the lowest post-evaluation cost)", DEFAULTS.post_rerank))]
    pub post_rerank: Option<u32>,
    #[arg(long, value_name = "R", help = with_default("Fresh training runs per re-ranked candidate", DEFAULTS.post_rerank_runs))]
    pub post_rerank_runs: Option<u32>,
    #[arg(long, help = with_default("Test runs of the champion, from random starts and from inside the plume, each", DEFAULTS.test_runs))]
    pub test_runs: Option<u32>,
    #[arg(long, help = with_default("Checkpoint every K generations (spaced so that checkpoints take at most ~2% of the run: one is skipped until 50 times what the last took has passed; Ctrl-C and the end always checkpoint)", DEFAULTS.checkpoint_every))]
    pub checkpoint_every: Option<u32>,
    /// The backend (`gpuevo evolve --backend`, outside this group because
    /// it may also be given with `--resume`).
    #[arg(skip)]
    pub backend: Option<BackendChoice>,
    /// GA: pygmo (PyGMO 1.x sga as its source runs: selection of all mu
    /// slots, crossover of every selected, best-ever elite, population and
    /// best ever re-evaluated each generation; the default) or paper-text
    /// (paper 2.4 as written: generation-best elite, roulette of lambda parents).
    #[arg(long = "ga-variant", value_enum, value_name = "VARIANT")]
    pub variant: Option<Variant>,
    #[arg(long, value_enum, help = with_default("Selection of the pygmo variant: roulette over all mu slots, or best20 (the best mu/5, 5 copies each)", "best20"))]
    pub selection: Option<Selection>,
    /// Common random numbers: one set of starts, scenarios and toroid draws
    /// per generation, shared by every individual and the best ever
    /// (`--crn` = `--crn true`; default true).
    #[arg(long, num_args = 0..=1, default_missing_value = "true", value_name = "BOOL")]
    pub crn: Option<bool>,
}

/// The preset of a configuration file of either kind: a preset file
/// (`configs/*.toml`, any subset laid over the built-in preset it names) or
/// a run's `config.toml` (its `[preset]` table).
pub fn preset_from_file(path: &std::path::Path) -> Result<Preset> {
    let file = RunConfig::from_file(path)?;
    match file.preset {
        Some(p) => Ok(p),
        None => Err(Error::Config(format!(
            "{}: holds no preset: give a preset file (like configs/low.toml) or a run's config.toml",
            path.display()
        ))),
    }
}

/// Lays `over` onto `base`, table by table.
fn merge(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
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
    pub post_rerank: u32,
    pub post_rerank_runs: u32,
    pub test_runs: u32,
    pub checkpoint_every: u32,
    pub backend: BackendChoice,
    pub crn: bool,
    pub restart_every: u32,
}

pub const DEFAULTS: Defaults = Defaults {
    seed: 1,
    evolutions: 1,
    runs: 6,
    post_runs: 30,
    post_rerank: 10,
    post_rerank_runs: 300,
    test_runs: 1000,
    checkpoint_every: 10,
    backend: BackendChoice::Auto,
    crn: true,
    restart_every: 0,
};

/// A value of [`LEGACY_DEFAULTS`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Legacy {
    Bool(bool),
    Str(&'static str),
    Int(i64),
}

/// Keys added to a run's configuration after its first version, with the
/// value that reproduces the behaviour of a run written without them: a run
/// folder (config.toml, checkpoint) lacking one was made before it existed.
/// One table for both files ([`fill_legacy_keys`] for config.toml,
/// [`fill_legacy_json`] for the checkpoint); a key inside a table
/// (`ga.variant`) is filled only where that table exists.
pub const LEGACY_DEFAULTS: [(&str, Legacy); 6] = [
    ("crn", Legacy::Bool(false)),
    ("post_rerank", Legacy::Int(0)),
    ("restart_every", Legacy::Int(0)),
    ("ga.variant", Legacy::Str("paper-text")),
    ("ga.selection", Legacy::Str("roulette")),
    // every run before the field model existed had filament plumes
    ("preset.plume.model", Legacy::Str("filaments")),
];

/// Parameters only the filament model reads: a `[plume]` table that sets
/// one of them and names no `model` is a filament plume (a file written
/// before the field model existed, or by a version that left the filament
/// model's name out).
pub const FILAMENT_ONLY_KEYS: [&str; 8] = [
    "filaments_per_puff",
    "puff_lifetime_s",
    "peak0",
    "r0",
    "growth",
    "eddy_diffusivity",
    "init_spread",
    "cutoff",
];

/// Fills the [`LEGACY_DEFAULTS`] a run's `config.toml` lacks.
pub fn fill_legacy_keys(doc: &mut toml::Table) {
    fn fill(t: &mut toml::Table, keys: &[&str], v: Legacy) {
        match keys {
            [last] => {
                t.entry(*last).or_insert(match v {
                    Legacy::Bool(b) => toml::Value::Boolean(b),
                    Legacy::Str(s) => toml::Value::String(s.into()),
                    Legacy::Int(i) => toml::Value::Integer(i),
                });
            }
            [first, rest @ ..] => {
                if let Some(toml::Value::Table(sub)) = t.get_mut(*first) {
                    fill(sub, rest, v)
                }
            }
            [] => {}
        }
    }
    for (path, v) in LEGACY_DEFAULTS {
        fill(doc, &path.split('.').collect::<Vec<_>>(), v);
    }
}

/// Fills the [`LEGACY_DEFAULTS`] the configuration of a checkpoint's
/// body (JSON) lacks.
pub fn fill_legacy_json(config: &mut serde_json::Value) {
    fn fill(t: &mut serde_json::Value, keys: &[&str], v: Legacy) {
        let Some(o) = t.as_object_mut() else {
            return;
        };
        match keys {
            [last] => {
                o.entry(*last).or_insert(match v {
                    Legacy::Bool(b) => b.into(),
                    Legacy::Str(s) => s.into(),
                    Legacy::Int(i) => i.into(),
                });
            }
            [first, rest @ ..] => {
                if let Some(sub) = o.get_mut(*first) {
                    fill(sub, rest, v)
                }
            }
            [] => {}
        }
    }
    for (path, v) in LEGACY_DEFAULTS {
        fill(config, &path.split('.').collect::<Vec<_>>(), v);
    }
}

/// The top-level keys of a preset file (`configs/low.toml`): a file that has
/// any of them and no `[preset]` table is a preset file (none of them is a
/// key of a run configuration).
pub const PRESET_KEYS: [&str; 7] = [
    "name",
    "c_thr",
    "train_seeds",
    "test_seed",
    "plume",
    "robot",
    "cost",
];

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
        if let Some(v) = o.variant {
            ga.variant = v;
        }
        if let Some(v) = o.selection {
            ga.selection = v;
        }
        let d = &DEFAULTS;
        // --islands N: N evolutions that migrate (the file's schedule, or
        // the default one); the migration flags adjust a schedule
        let tuned = o.migrate_every.is_some() || o.migrants.is_some() || o.topology.is_some();
        let mut migration = match (o.islands, f.migration) {
            (Some(_), m) => Some(m.unwrap_or(DEFAULT_MIGRATION)),
            (None, Some(m)) if o.evolutions.is_none() => Some(m),
            (None, _) if tuned => {
                return Err(Error::Input(
                    "--migrate-every, --migrants and --topology set the island model's migration: give --islands N too".into(),
                ))
            }
            // --evolutions K: independent evolutions, whatever the file says
            (None, _) => None,
        };
        if let Some(m) = migration.as_mut() {
            if let Some(v) = o.migrate_every {
                m.every = v;
            }
            if let Some(v) = o.migrants {
                m.migrants = v;
            }
            if let Some(v) = o.topology {
                m.topology = v;
            }
        }
        let cfg = RunConfig {
            seed: o.seed.or(f.seed).unwrap_or(d.seed),
            evolutions: o
                .islands
                .or(o.evolutions)
                .or(f.evolutions)
                .unwrap_or(d.evolutions),
            runs: o.runs.or(f.runs).unwrap_or(d.runs),
            post_runs: o.post_runs.or(f.post_runs).unwrap_or(d.post_runs),
            post_rerank: o.post_rerank.or(f.post_rerank).unwrap_or(d.post_rerank),
            post_rerank_runs: o
                .post_rerank_runs
                .or(f.post_rerank_runs)
                .unwrap_or(d.post_rerank_runs),
            test_runs: o.test_runs.or(f.test_runs).unwrap_or(d.test_runs),
            checkpoint_every: o
                .checkpoint_every
                .or(f.checkpoint_every)
                .unwrap_or(d.checkpoint_every),
            backend: o.backend.or(f.backend).unwrap_or(d.backend),
            crn: o.crn.or(f.crn).unwrap_or(d.crn),
            migration,
            restart_every: o
                .restart_stalled
                .or(f.restart_every)
                .unwrap_or(d.restart_every),
            restart_runs: o
                .restart_runs
                .or(f.restart_runs)
                .unwrap_or(restart::DEFAULT_RUNS),
            restart_below: o
                .restart_below
                .or(f.restart_below)
                .unwrap_or(restart::DEFAULT_BELOW),
            ga,
            preset,
        };
        cfg.validate()?;
        Ok(cfg)
    }

    /// The restart rule of the run, `None` when it never restarts.
    pub fn restart(&self) -> Option<Restart> {
        (self.restart_every > 0).then_some(Restart {
            every: self.restart_every,
            runs: self.restart_runs,
            below: self.restart_below,
        })
    }

    pub fn validate(&self) -> Result<()> {
        self.ga.validate().map_err(Error::Input)?;
        for (n, v) in [
            ("runs", self.runs),
            ("evolutions", self.evolutions),
            ("post_runs", self.post_runs),
            ("post_rerank_runs", self.post_rerank_runs),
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
        if let Some(m) = &self.migration {
            if self.ga.variant != crate::ga::Variant::Pygmo {
                return Err(Error::Input(
                    "islands (migration) need the pygmo GA variant (the default), not --ga-variant paper-text".into(),
                ));
            }
            m.validate(self.evolutions, self.ga.pop)
                .map_err(Error::Input)?;
        }
        if let Some(r) = self.restart() {
            r.validate(self.ga.generations).map_err(Error::Input)?;
        }
        self.preset.validate().map_err(Error::Config)?;
        Ok(())
    }

    /// Memory the run needs at its peak (four resident scenarios, the
    /// populations and their history, one generation's batch), in bytes.
    pub fn memory_estimate(&self) -> u64 {
        let g = crate::ctrnn::N_GENES as f64 * 4.0;
        let e = self.evolutions as f64;
        let pop = self.ga.pop as f64;
        let genomes = e * pop * g * 4.0; // population, next, batch copy, checkpoint text
        let history = e * self.ga.generations as f64 * g * 4.0;
        let batch = e * pop * self.runs as f64 * crate::resources::PER_RUN_BYTES as f64;
        let post = e
            * (self.ga.generations as f64 * self.post_runs as f64
                + self.post_rerank as f64 * self.post_rerank_runs as f64
                + 2.0 * self.test_runs as f64)
            * crate::resources::PER_RUN_BYTES as f64;
        let scen = 4.0 * crate::resources::scenario_bytes(&self.preset.plume) as f64;
        (scen + genomes + history + batch.max(post)) as u64
    }

    /// Reads a config file. Its `[preset]` table may hold any subset of a
    /// preset: it is laid over the built-in preset it names (`name`, else
    /// `low`) with the plume model it names (`plume.model`, else the
    /// built-in's: [`PresetKind::text_for_model`]). Every error names the
    /// file.
    pub fn from_file(path: &std::path::Path) -> Result<RunConfigFile> {
        Self::read_file(path, false)
    }

    /// Reads a run folder's own `config.toml` (for `--resume`): as
    /// [`RunConfig::from_file`], with keys newer than the run filled in with
    /// the behaviour it was made with ([`fill_legacy_keys`]).
    pub fn from_run_file(path: &std::path::Path) -> Result<RunConfigFile> {
        Self::read_file(path, true)
    }

    fn read_file(path: &std::path::Path, legacy: bool) -> Result<RunConfigFile> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let at = |e: &dyn std::fmt::Display| Error::Config(format!("{}: {e}", path.display()));
        let mut doc: toml::Table = toml::from_str(&text).map_err(|e| at(&e))?;
        if legacy {
            fill_legacy_keys(&mut doc);
        }
        // a preset file (configs/high.toml: `name`, `c_thr`, `[plume]`, ...;
        // any subset of them) is the `[preset]` table of a run configuration
        let preset_keys: Vec<&String> = doc
            .keys()
            .filter(|k| PRESET_KEYS.contains(&k.as_str()))
            .collect();
        if !preset_keys.is_empty() && !doc.contains_key("preset") {
            if let Some(other) = doc.keys().find(|k| !PRESET_KEYS.contains(&k.as_str())) {
                return Err(at(&format!(
                    "`{other}` is a key of a run configuration but `{}` one of a preset file: a run configuration holds its preset in a [preset] table",
                    preset_keys[0]
                )));
            }
            doc = toml::Table::from_iter([("preset".to_string(), toml::Value::Table(doc))]);
        }
        if let Some(toml::Value::Table(p)) = doc.get_mut("preset") {
            if let Some(toml::Value::Table(pl)) = p.get_mut("plume") {
                if !pl.contains_key("model")
                    && FILAMENT_ONLY_KEYS.iter().any(|k| pl.contains_key(*k))
                {
                    pl.insert("model".into(), toml::Value::String("filaments".into()));
                }
            }
        }
        if let Some(toml::Value::Table(p)) = doc.get("preset") {
            let base_name = p.get("name").and_then(|n| n.as_str()).unwrap_or("low");
            let kind = PresetKind::from_name(base_name).unwrap_or(PresetKind::Low);
            // the built-in of the model the file names (an unknown name is
            // reported by the parse below), else the built-in's own
            let model = p
                .get("plume")
                .and_then(|t| t.get("model"))
                .and_then(|m| m.clone().try_into::<PlumeModelKind>().ok());
            let text = model.map_or(kind.text(), |m| kind.text_for_model(m));
            let mut base: toml::Table = toml::from_str(text).expect("built-in preset parses");
            merge(&mut base, p.clone());
            doc.insert("preset".into(), toml::Value::Table(base));
        }
        let file: RunConfigFile = toml::Value::Table(doc).try_into().map_err(|e| at(&e))?;
        if let Some(p) = &file.preset {
            p.validate().map_err(|e| at(&e))?;
        }
        Ok(file)
    }

    pub fn to_toml(&self) -> String {
        format!(
            "# gpuevo evolve: the fully resolved configuration of this run.\n# Repeat it with: gpuevo evolve --config config.toml --out NEWDIR\n{}",
            toml::to_string_pretty(self).expect("config serialises")
        )
    }
}
