//! The paper's whole protocol, per preset, as one library call ([`run`]):
//!
//! 1. `evolve` of K evolutions in one batch, with post-evaluation and the
//!    tests from random and plume starts (`DIR/<preset>/evolve`, a run
//!    folder of `protocol::run_dir`);
//! 2. the silkworm moth optimised by the same GA (`DIR/<preset>/moth.json`);
//! 3. the comparison on the test scenario: the champion against the moth and
//!    the preset's FSM, same starts, single-sided bootstrap; plus the moth
//!    with the paper's own parameters (`DIR/<preset>/compare.json`,
//!    `compare_runs.csv`, `compare_cdf.png`);
//! 4. every analysis of the champion with the commands' defaults
//!    (`analysis::suite`: the typical successful run's trace and
//!    animation, wind angle of the champion and of every evolution,
//!    gradient, generalisation maps on the toroid and in an infinite world,
//!    the paper's replacements on the typical run and the pool of
//!    successes, interval replacements, puffs, correlations, static
//!    plumes, o4 histograms; `DIR/<preset>/analyses/`).
//!
//! The typed [`Report`] (`DIR/report.json`) and its Markdown
//! (`DIR/report.md`) put every number beside the paper's (`crate::paper`),
//! and the paper check (`crate::experiments::paper_check`) lists every quantitative
//! result of the paper with ours, its tolerance and the verdict.
//! A stage whose outputs are there and verify is skipped (a finished
//! evolution, a readable moth file), so an interrupted reproduction
//! continues where it stopped. The comparison and the analyses keep their
//! numbers in `DIR/<preset>/stages.json` (`done`): a finished
//! reproduction resumes by verifying that file (its checksum, the inputs'
//! fingerprint, every output file's size and CRC-32) and reloading them,
//! in seconds; anything that does not verify runs again.

use std::cell::RefCell;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use serde::{Deserialize, Serialize};

mod done;
use done::StageNumbers;

use crate::analysis::suite::{self, Numbers, SuiteOpts};
use crate::analysis::write_json;
use crate::config::{Preset, PresetKind};
use crate::cost;
use crate::cost::Reading;
use crate::error::{Error, Result};
use crate::eval::{self, EvalSetup, RunPlan, StartMode};
use crate::experiments::compare::{self, Comparison};
use crate::experiments::optimize::{self, OptimizeSettings, OPTIMIZE_DEFAULTS};
use crate::experiments::paper_check::{self, Check, EvoNumbers, Ours};
use crate::gpu::{Backend, BackendChoice};
use crate::paper::{implied_concentrations, paper, Distances, ImpliedConcentration};
use crate::plume::cache;
use crate::protocol::job::{self, GenerationDone, Hooks};
use crate::protocol::report::Results;
use crate::protocol::run_config::{Overrides, RunConfig};
use crate::protocol::run_dir::{self, Resumed, RunDir};
use crate::protocol::transport::Solo;
use crate::provenance::Provenance;
use crate::rng;
use crate::strategies::moth::{Moth, MothParams};
use crate::strategies::params::MothFile;
use crate::strategies::{run_plan, Controller, StrategyKind};

/// What to reproduce.
#[derive(Clone, Debug)]
pub struct Opts {
    pub presets: Vec<PresetKind>,
    /// Evolutions per preset, stepped in one batch (the paper ran 6).
    pub evolutions: u32,
    /// Master seed (evolution e uses seed + e; also the test starts and the bootstrap).
    pub seed: u64,
    /// Generations of the evolutions and of the moth's optimisation
    /// (`None`: the paper's 400).
    pub generations: Option<u64>,
    /// Test runs per strategy and start kind (the paper: 1000).
    pub test_runs: u32,
    pub out: PathBuf,
    pub backend: BackendChoice,
    /// The scenario cache.
    pub cache: PathBuf,
    /// The plume model (`None`: the built-in presets' own, the field model;
    /// `filaments`: the presets of `configs/<preset>-filaments.toml`).
    pub model: Option<crate::config::PlumeModelKind>,
    /// How the evolutions run (`None`: each preset's [`EvolutionMode::default_for`]).
    pub mode: Option<EvolutionMode>,
}

/// How a reproduction's evolutions run: as the islands of one archipelago
/// (PaGMO's ring, one migrant, after every `migrate_every` generations),
/// or independent, the paper's text, with stalled ones restarted after
/// every `restart_every` generations up to half of the run (0: never).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EvolutionMode {
    Islands { migrate_every: u32 },
    Independent { restart_every: u32 },
}

impl EvolutionMode {
    /// Each preset's default, from docs/GA_STUDY.md ("Stalls"): on high,
    /// 48 independent evolutions had 8 stalled below P 0.3 and restarts
    /// left 4 of 48, while 24 islands migrating every 50 generations had
    /// none below 0.5 and kept the champions' identification (I/H 0.47;
    /// every 10 generations: 0.28); on low, where the independent
    /// evolutions reproduce the paper, an archipelago shares one solution
    /// and so its failures (one of eight archipelagos failed from plume
    /// starts), and restarts after every 100 generations removed the one
    /// stall of 48 without changing a champion. The intervals are those
    /// of a run of the paper's 400 generations scaled to `generations`
    /// (an eighth and a quarter of the run; none below 2 and 4 generations).
    pub fn default_for(kind: PresetKind, generations: usize) -> EvolutionMode {
        match kind {
            PresetKind::High => EvolutionMode::Islands {
                migrate_every: (generations / 8).max(1) as u32,
            },
            PresetKind::Low => EvolutionMode::Independent {
                restart_every: (generations / 4) as u32,
            },
        }
    }
}

/// How a reproduction shows its progress (every method may do nothing).
pub trait Observer {
    /// A stage starts (one line of text).
    fn stage(&mut self, _text: &str) {}
    /// A scenario's frames while it is generated.
    fn frames(&mut self, _seed: u64, _done: u32, _total: u32) {}
    /// A generation of the evolution finished.
    fn generation(&mut self, _g: GenerationDone) {}
    /// Post-evaluation and test runs done.
    fn post(&mut self, _done: usize, _total: usize) {}
    /// A generation of the moth's optimisation finished, of `total`.
    fn optimise(&mut self, _generation: usize, _total: u32, _best_d_t: f64) {}
}

/// The seed the analyses use (the analysis commands' default).
pub const ANALYSIS_SEED: u64 = 1;

/// A row of the comparison.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct CompareRow {
    #[serde(rename = "d_T_mean")]
    pub d_t_mean: f64,
    #[serde(rename = "d_T_std")]
    pub d_t_std: f64,
    pub p_within_6m: f64,
    pub runs: usize,
}

/// The best evolution on the test scenario from random starts.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct Best {
    pub evolution: u32,
    pub cost_mean: f64,
    #[serde(rename = "d_T_mean")]
    pub d_t_mean: f64,
    #[serde(rename = "d_T_std")]
    pub d_t_std: f64,
    pub p_within_6m: f64,
    pub mi_norm_mean: f64,
}

/// One evolution's test results (random starts unless named `plume_`),
/// with every component of its cost (Eq. 12) and the post-evaluation
/// cost on the training scenarios that chose its champion.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct EvolutionRow {
    pub evolution: u32,
    pub p_within_6m: f64,
    pub mi_norm_mean: f64,
    pub mi_norm_std: f64,
    pub cost_mean: f64,
    pub cost_std: f64,
    #[serde(rename = "d_T_mean")]
    pub d_t_mean: f64,
    #[serde(rename = "d_T_std")]
    pub d_t_std: f64,
    pub plume_p_within_6m: f64,
    pub c_mean_mean: f64,
    pub p_passed: f64,
    /// The terms of Eq. 12 that add up to `cost_mean`.
    pub balance: cost::Balance,
    /// Mean cost of the champion's post-evaluation (training scenarios).
    pub post_cost_mean: f64,
    /// Its cost on the re-ranking's fresh training runs, where re-ranking
    /// chose it (`--post-rerank`).
    pub selection_cost_mean: Option<f64>,
    pub plume_c_mean_mean: f64,
}

/// The moth with the paper's parameters, from plume starts.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct PaperMoth {
    #[serde(rename = "d_T_mean")]
    pub d_t_mean: f64,
    #[serde(rename = "d_T_std")]
    pub d_t_std: f64,
    pub p_within_6m: f64,
    pub runs: usize,
    pub params: MothParams,
}

/// The paper's numbers as the report lists them.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct PaperNumbers {
    pub cost: f64,
    #[serde(rename = "d_T_mean")]
    pub d_t_mean: f64,
    #[serde(rename = "d_T_std")]
    pub d_t_std: f64,
    pub p_within_6m: f64,
    pub mi_norm_mean: f64,
    pub plume: Distances,
    pub moth: Distances,
    pub fsm_p_within_6m: f64,
    /// The bootstrap's bound as printed: p < this.
    pub p_value_below: f64,
}

/// One preset's reproduction beside the paper.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct PresetReport {
    pub best: Best,
    pub best_plume: Distances,
    pub evolutions: Vec<EvolutionRow>,
    pub moth: Option<CompareRow>,
    pub moth_params: MothParams,
    pub moth_paper_params: PaperMoth,
    pub ctrnn_plume: Option<CompareRow>,
    pub fsm: Option<CompareRow>,
    pub fsm_plume: Option<CompareRow>,
    pub p_value_ctrnn_vs_moth: f64,
    pub wind_angle_mean_deg: Option<f64>,
    pub wind_angle_std_deg: Option<f64>,
    pub grid_p_mean: f64,
    /// Sensed fraction of the test scenario at the preset's threshold, over
    /// the plume area and over the world (border included).
    pub sensed_fraction: f64,
    pub sensed_fraction_world: f64,
    /// The plume model of the preset (`field` or `filaments`).
    pub model: String,
    pub paper: PaperNumbers,
    /// The mean concentration Eq. 12 implies for each row of the paper's
    /// table (`paper::implied_concentrations`).
    pub paper_implied_c_mean: Vec<ImpliedConcentration>,
    /// Every analysis's numbers (`analysis::suite`).
    pub analyses: Numbers,
    /// Every quantitative result of the paper beside ours.
    pub paper_check: Vec<Check>,
    pub paper_check_matched: usize,
    pub paper_check_differs: usize,
    pub paper_check_missing: usize,
    /// Rows the paper's own numbers cannot satisfy (left out of the share).
    pub paper_check_inconsistent: usize,
    /// Matched over the consistent rows.
    pub paper_check_share: f64,
    /// Tables 1-2 as sets (`paper_check::set_checks`), beside the
    /// rank-paired rows of `paper_check`.
    pub paper_check_sets: Vec<Check>,
    pub paper_check_sets_matched: usize,
}

/// How long a stage took, and whether its outputs were there already.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Stage {
    pub name: String,
    pub seconds: f64,
    pub skipped: bool,
}

/// `DIR/report.json`.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Report {
    pub format: String,
    pub version: u32,
    pub presets: BTreeMap<String, PresetReport>,
    pub evolutions: u32,
    pub seed: u64,
    pub generations: u64,
    pub test_runs: u32,
    pub stages: Vec<Stage>,
    pub wall_s: f64,
    pub provenance: Provenance,
}

pub const REPORT_FORMAT: &str = "gpuevo-report";
pub const REPORT_VERSION: u32 = 1;

/// Runs (or continues) the reproduction `o`; writes `report.json` and
/// `report.md` into `o.out` and returns the report and its Markdown.
/// Raising `stop` ends it at the next safe point of an evolution with
/// `Error::Interrupted`.
pub fn run(o: &Opts, stop: &AtomicBool, obs: &mut dyn Observer) -> Result<(Report, String)> {
    let t0 = Instant::now();
    crate::io::check_dir_writable(&o.out)?;
    let _lock = crate::io::lock_dir(&o.out)?;
    let backend = Backend::resolve(o.backend)?;
    let mut presets = BTreeMap::new();
    let mut stages = Vec::new();
    let mut md = String::from(
        "# gpuevo reproduction of de Croon et al. (2013)\n\nEvery number is on the test scenario; \
         `paper` is the paper's Table 1-2 and sections 3.2/4.2. Produced by `gpuevo reproduce`.\n",
    );
    for (pi, &kind) in o.presets.iter().enumerate() {
        obs.stage(&format!(
            "== preset {kind} ({} of {}): evolve, moth, comparison, analyses",
            pi + 1,
            o.presets.len()
        ));
        let rep = one_preset(o, kind, &backend, stop, obs, &mut stages)?;
        md += &preset_markdown(kind, &rep);
        presets.insert(kind.name().to_string(), rep);
    }
    let (m, n, x) = presets
        .values()
        .fold((0, 0, 0), |(m, n, x), r: &PresetReport| {
            (
                m + r.paper_check_matched,
                n + r.paper_check.len() - r.paper_check_inconsistent,
                x + r.paper_check_inconsistent,
            )
        });
    md += &format!(
        "\nPaper check over every preset: {m} of {n} consistent quantitative results of the paper \
         matched ({x} rows inconsistent in the paper left out; tolerances in \
         `src/experiments/paper_check.rs`).\n"
    );
    let wall = t0.elapsed().as_secs_f64();
    let prov = Provenance::now(backend.name(), &backend.describe());
    md += &format!(
        "\nWall time {wall:.0} s on {} ({}); gpuevo {} ({}).\n",
        prov.adapter, prov.host_cpu, prov.gpuevo_version, prov.commit
    );
    let report = Report {
        format: REPORT_FORMAT.into(),
        version: REPORT_VERSION,
        presets,
        evolutions: o.evolutions,
        seed: o.seed,
        generations: o
            .generations
            .unwrap_or(crate::ga::GaParams::default().generations as u64),
        test_runs: o.test_runs,
        stages,
        wall_s: wall,
        provenance: prov,
    };
    // keys in alphabetical order at every level, as every report so far
    let doc = serde_json::to_value(&report).expect("the report serialises");
    crate::io::write_atomic(
        &o.out.join("report.json"),
        serde_json::to_string_pretty(&doc)
            .expect("serialises")
            .as_bytes(),
    )?;
    crate::io::write_atomic(&o.out.join("report.md"), md.as_bytes())?;
    Ok((report, md))
}

/// Stage 1: the evolutions (continued, or read back when finished).
fn evolve_stage(
    o: &Opts,
    preset: &Preset,
    edir: &Path,
    backend: &Backend,
    stop: &AtomicBool,
    obs: &mut dyn Observer,
) -> Result<Results> {
    let resume = edir.join(run_dir::CONFIG).exists();
    let cfg = if resume {
        let mut cfg = run_dir::read_config(edir)?;
        if o.backend != cfg.backend {
            eprintln!(
                "note: resuming with --backend {:?} (the run used {:?}); results match an uninterrupted run only on the same backend",
                o.backend, cfg.backend
            );
        }
        cfg.backend = o.backend;
        cfg
    } else {
        let generations = o
            .generations
            .map_or(crate::ga::GaParams::default().generations, |g| g as usize);
        let mode = o.mode.unwrap_or(EvolutionMode::default_for(
            preset.kind().unwrap_or(PresetKind::Low),
            generations,
        ));
        let (migrate, restart) = match mode {
            EvolutionMode::Islands { migrate_every } => (Some(migrate_every), Some(0)),
            EvolutionMode::Independent { restart_every } => (None, Some(restart_every)),
        };
        let mut cfg = RunConfig::resolve(
            None,
            &Overrides {
                preset: preset.kind(),
                seed: Some(o.seed),
                generations: o.generations.map(|g| g as usize),
                test_runs: Some(o.test_runs),
                backend: Some(o.backend),
                restart_stalled: restart,
                // islands take the evolutions' count from --islands
                evolutions: migrate.is_none().then_some(o.evolutions),
                islands: migrate.map(|_| o.evolutions),
                migrate_every: migrate,
                ..Default::default()
            },
        )?;
        // the preset of this reproduction, plume model included (the
        // overrides name only its kind, which resolves to the built-in)
        cfg.preset = preset.clone();
        cfg.validate()?;
        cfg
    };
    crate::resources::check("this run", cfg.memory_estimate())?;
    let start = if resume {
        match RunDir::resume(edir, &cfg, run_dir::ResumeOptions::backend_given())? {
            Resumed::Run(d, st) => Some((d, *st)),
            Resumed::Finished => None,
        }
    } else {
        Some(RunDir::create(edir, &cfg, false)?)
    };
    let Some((dir, mut state)) = start else {
        return run_dir::read_results(edir);
    };
    obs.stage(&format!("evolve: {}", edir.display()));
    let obs = RefCell::new(obs);
    let outcome = job::run(
        &Solo,
        Some(&dir),
        &mut state,
        &o.cache,
        backend,
        Hooks {
            stop,
            frames: &mut |s, f, n| obs.borrow_mut().frames(s, f, n),
            generation: &mut |g| obs.borrow_mut().generation(g),
            post: &mut |d, n| obs.borrow_mut().post(d, n),
        },
    )?;
    match outcome {
        job::Outcome::Done(res) => Ok(*res),
        _ => Err(Error::Interrupted(format!(
            "the evolution in {} is checkpointed: `gpuevo reproduce` with the same flags continues it",
            edir.display()
        ))),
    }
}

/// Stage 2: the moth optimised by the same GA (kept once written).
fn moth_stage(
    o: &Opts,
    preset: &Preset,
    path: &Path,
    backend: &Backend,
    obs: &mut dyn Observer,
) -> Result<(MothFile, bool)> {
    if let Ok(f) = MothFile::load(path) {
        return Ok((f, true));
    }
    obs.stage(&format!("optimising the moth ({}) ...", preset.name));
    let train = cache::load_all(
        &o.cache,
        preset,
        &preset.train_seeds,
        backend,
        &mut |s, f, n| obs.frames(s, f, n),
    )?;
    let setup = EvalSetup::new(preset, train)?;
    let settings = OptimizeSettings {
        generations: o
            .generations
            .map_or(OPTIMIZE_DEFAULTS.generations, |g| g as u32),
        ..OPTIMIZE_DEFAULTS
    };
    let f = optimize::moth_file(&setup, &preset.name, &settings, &mut |g, best| {
        obs.optimise(g, settings.generations, best)
    });
    f.save(path)?;
    Ok((f, false))
}

fn row(c: &Comparison, st: StrategyKind, start: StartMode) -> Option<CompareRow> {
    c.rows
        .iter()
        .find(|r| r.strategy == st && r.start == start)
        .map(|r| CompareRow {
            d_t_mean: r.d_t_mean,
            d_t_std: r.d_t_std,
            p_within_6m: r.p_within_6m,
            runs: r.runs,
        })
}

/// The files of the comparison and analysis stages (under `DIR/<preset>`).
const STAGE_OUTPUTS: [&str; 4] = [
    "compare.json",
    "compare_runs.csv",
    "compare_cdf.png",
    "analyses",
];

/// What the comparison and the analyses are computed from: when any of it
/// changes, a resumed reproduction runs them again.
fn fingerprint(
    o: &Opts,
    preset: &Preset,
    backend: &Backend,
    edir: &Path,
    moth: &Path,
) -> Result<serde_json::Value> {
    let crc = |p: &Path| {
        std::fs::read(p)
            .map(|b| crc32fast::hash(&b))
            .map_err(|e| Error::io(p, e))
    };
    Ok(serde_json::json!({
        "seed": o.seed,
        "test_runs": o.test_runs,
        "preset": preset,
        "backend": backend.name(),
        "evolve_manifest_crc32": crc(&edir.join(run_dir::MANIFEST))?,
        "moth_crc32": crc(moth)?,
        "gpuevo": format!("{} {}", env!("CARGO_PKG_VERSION"), env!("GPUEVO_COMMIT")),
    }))
}

/// Stages 3 and 4 of a preset: the comparison (with the paper-parameter
/// moth on the same starts) and every analysis of the champion.
#[allow(clippy::too_many_arguments)]
fn compare_and_analyse(
    o: &Opts,
    kind: PresetKind,
    preset: &Preset,
    edir: &Path,
    results: &Results,
    moth: &MothFile,
    backend: &Backend,
    obs: &mut dyn Observer,
    stages: &mut Vec<Stage>,
) -> Result<StageNumbers> {
    let name = kind.name();
    let pdir = o.out.join(name);
    let p = paper(kind);
    // 3. comparison (and the paper-parameter moth on the same starts)
    let t = Instant::now();
    obs.stage(&format!("comparison ({name}) ..."));
    let test = cache::load_all(
        &o.cache,
        preset,
        &[preset.test_seed],
        backend,
        &mut |s, f, n| obs.frames(s, f, n),
    )?;
    let setup = EvalSetup::new(preset, test)?;
    let mut ev = eval::evaluator(backend, setup.clone())?;
    let (champion, _) = run_dir::champion(edir, None)?;
    let fsm = StrategyKind::fsm_for(Some(kind));
    let c = compare::compare(
        name,
        fsm,
        &champion,
        moth.body.params,
        ev.as_mut(),
        o.test_runs,
        o.seed,
        None,
    )?;
    let key = rng::key_from_seed(o.seed);
    let plan = RunPlan::single(
        rng::derive_key(key, 0),
        o.test_runs,
        StartMode::Plume,
        &setup.robot,
    );
    let pm = p.moth_params;
    let paper_moth = eval::summarize(&run_plan(&setup, &plan, &|_| {
        Box::new(Moth::new(pm)) as Box<dyn Controller>
    }));
    write_json(&pdir.join("compare.json"), &c)?;
    crate::io::write_atomic(
        &pdir.join("compare_runs.csv"),
        c.runs_csv(preset.test_seed).as_bytes(),
    )?;
    c.write_cdf_png(&pdir.join("compare_cdf.png"))?;
    stages.push(Stage {
        name: format!("{name}: comparison"),
        seconds: t.elapsed().as_secs_f64(),
        skipped: false,
    });

    // 4. every analysis of the champion, with the analysis commands' defaults
    let t = Instant::now();
    obs.stage(&format!("analyses ({name}): the typical run, wind angle, gradient, grids, replacements, puffs, correlations, static plumes, o4 ..."));
    let adir = pdir.join("analyses");
    let label = format!("ctrnn ({name}, champion)");
    let evolutions = results
        .evolutions
        .iter()
        .map(|e| Ok((e.evolution, run_dir::champion(edir, Some(e.evolution))?.0)))
        .collect::<Result<Vec<_>>>()?;
    let numbers = suite::run(
        &setup,
        &champion,
        &adir,
        &SuiteOpts {
            kind: Some(kind),
            label: &label,
            key: rng::key_from_seed(ANALYSIS_SEED),
            wind: preset.plume.wind_mean,
            evolutions,
        },
        &mut |what| obs.stage(&format!("analyses ({name}): {what}")),
    )?;
    let stats = crate::plume::stats::compute(&setup.scenarios[0], setup.c_thr);
    stages.push(Stage {
        name: format!("{name}: analyses"),
        seconds: t.elapsed().as_secs_f64(),
        skipped: false,
    });

    Ok(StageNumbers {
        moth: row(&c, StrategyKind::Moth, StartMode::Plume),
        ctrnn_plume: row(&c, StrategyKind::Ctrnn, StartMode::Plume),
        fsm: row(&c, fsm, StartMode::Random),
        fsm_plume: row(&c, fsm, StartMode::Plume),
        p_value_ctrnn_vs_moth: c.p_value_ctrnn_vs_moth,
        paper_moth: CompareRow {
            d_t_mean: paper_moth.d_t_mean,
            d_t_std: paper_moth.d_t_std,
            p_within_6m: paper_moth.p_within_6m,
            runs: paper_moth.runs,
        },
        sensed_fraction: stats.sensed_fraction,
        sensed_fraction_world: stats.sensed_fraction_world,
        analyses: numbers,
    })
}

fn one_preset(
    o: &Opts,
    kind: PresetKind,
    backend: &Backend,
    stop: &AtomicBool,
    obs: &mut dyn Observer,
    stages: &mut Vec<Stage>,
) -> Result<PresetReport> {
    let name = kind.name();
    let pdir = o.out.join(name);
    std::fs::create_dir_all(&pdir).map_err(|e| Error::io(&pdir, e))?;
    let preset = match o.model {
        Some(m) => Preset::builtin_with_model(kind, m)?,
        None => Preset::builtin(kind)?,
    };
    let p = paper(kind);

    // 1. evolve
    let t = Instant::now();
    let edir = pdir.join("evolve");
    let finished = run_dir::is_finished(&edir);
    let results = evolve_stage(o, &preset, &edir, backend, stop, obs)?;
    stages.push(Stage {
        name: format!("{name}: evolve"),
        seconds: t.elapsed().as_secs_f64(),
        skipped: finished,
    });
    let best = results.best();

    // 2. the moth optimised by the same GA
    let t = Instant::now();
    let (moth, skipped) = moth_stage(o, &preset, &pdir.join("moth.json"), backend, obs)?;
    stages.push(Stage {
        name: format!("{name}: moth"),
        seconds: t.elapsed().as_secs_f64(),
        skipped,
    });

    // 3-4. the comparison and the analyses, or their numbers reloaded
    // from a finished reproduction
    let fp = fingerprint(o, &preset, backend, &edir, &pdir.join("moth.json"))?;
    let t = Instant::now();
    let (n, reloaded) = match done::load(&pdir, &fp) {
        done::Loaded::Done(n) => (*n, true),
        found => {
            if let done::Loaded::Stale(why) = found {
                obs.stage(&format!(
                    "{name}/{}: {why}; running the comparison and the analyses again",
                    done::FILE
                ));
            }
            let n = compare_and_analyse(
                o, kind, &preset, &edir, &results, &moth, backend, obs, stages,
            )?;
            done::save(&pdir, &fp, &STAGE_OUTPUTS, &n)?;
            (n, false)
        }
    };
    if reloaded {
        let seconds = t.elapsed().as_secs_f64();
        for what in ["comparison", "analyses"] {
            stages.push(Stage {
                name: format!("{name}: {what}"),
                seconds: if what == "comparison" { seconds } else { 0.0 },
                skipped: true,
            });
        }
    }
    let numbers = n.analyses;

    let (tr, tp) = (&best.test_random, &best.test_plume);
    Ok(PresetReport {
        best: Best {
            evolution: results.best_evolution,
            cost_mean: tr.cost_mean,
            d_t_mean: tr.d_t_mean,
            d_t_std: tr.d_t_std,
            p_within_6m: tr.p_within_6m,
            mi_norm_mean: tr.mi_norm_mean,
        },
        best_plume: Distances {
            d_t_mean: tp.d_t_mean,
            d_t_std: tp.d_t_std,
            p_within_6m: tp.p_within_6m,
        },
        evolutions: results
            .evolutions
            .iter()
            .map(|e| EvolutionRow {
                evolution: e.evolution,
                p_within_6m: e.test_random.p_within_6m,
                mi_norm_mean: e.test_random.mi_norm_mean,
                mi_norm_std: e.test_random.mi_norm_std,
                cost_mean: e.test_random.cost_mean,
                cost_std: e.test_random.cost_std,
                d_t_mean: e.test_random.d_t_mean,
                d_t_std: e.test_random.d_t_std,
                plume_p_within_6m: e.test_plume.p_within_6m,
                c_mean_mean: e.test_random.c_mean_mean,
                p_passed: e.test_random.p_passed,
                balance: e.test_random.balance(&preset.cost),
                post_cost_mean: e.post_cost_mean,
                selection_cost_mean: e.selection_cost_mean,
                plume_c_mean_mean: e.test_plume.c_mean_mean,
            })
            .collect(),
        moth: n.moth,
        moth_params: moth.body.params,
        moth_paper_params: PaperMoth {
            d_t_mean: n.paper_moth.d_t_mean,
            d_t_std: n.paper_moth.d_t_std,
            p_within_6m: n.paper_moth.p_within_6m,
            runs: n.paper_moth.runs,
            params: p.moth_params,
        },
        ctrnn_plume: n.ctrnn_plume,
        fsm: n.fsm,
        fsm_plume: n.fsm_plume,
        p_value_ctrnn_vs_moth: n.p_value_ctrnn_vs_moth,
        wind_angle_mean_deg: numbers.wind_angle_mean_deg,
        wind_angle_std_deg: numbers.wind_angle_std_deg,
        grid_p_mean: numbers.grid_toroid.p_mean,
        sensed_fraction: n.sensed_fraction,
        sensed_fraction_world: n.sensed_fraction_world,
        model: preset.plume.model.to_string(),
        paper: PaperNumbers {
            cost: p.cost,
            d_t_mean: p.random.d_t_mean,
            d_t_std: p.random.d_t_std,
            p_within_6m: p.random.p_within_6m,
            mi_norm_mean: p.mi_norm_mean,
            plume: p.plume,
            moth: p.moth,
            fsm_p_within_6m: p.fsm_p_within_6m,
            p_value_below: p.p_value_below,
        },
        paper_implied_c_mean: implied_concentrations(kind),
        analyses: numbers,
        paper_check: Vec::new(),
        paper_check_matched: 0,
        paper_check_differs: 0,
        paper_check_missing: 0,
        paper_check_inconsistent: 0,
        paper_check_share: 0.0,
        paper_check_sets: Vec::new(),
        paper_check_sets_matched: 0,
    }
    .checked(kind))
}

impl PresetReport {
    /// The report with its paper check filled in.
    pub fn checked(mut self, kind: PresetKind) -> PresetReport {
        let dist = |r: &CompareRow| Distances {
            d_t_mean: r.d_t_mean,
            d_t_std: r.d_t_std,
            p_within_6m: r.p_within_6m,
        };
        let champion = self
            .evolutions
            .iter()
            .position(|e| e.evolution == self.best.evolution)
            .unwrap_or(0);
        let ours = Ours {
            evolutions: self
                .evolutions
                .iter()
                .map(|e| EvoNumbers {
                    evolution: e.evolution,
                    cost: e.cost_mean,
                    cost_no_bonuses: e.cost_mean - e.balance.passed - e.balance.ended,
                    cost_std: e.cost_std,
                    d_t: e.d_t_mean,
                    d_t_std: e.d_t_std,
                    p: e.p_within_6m,
                    mi: e.mi_norm_mean,
                    mi_std: e.mi_norm_std,
                })
                .collect(),
            champion,
            plume: self.best_plume,
            moth_paper_params: Distances {
                d_t_mean: self.moth_paper_params.d_t_mean,
                d_t_std: self.moth_paper_params.d_t_std,
                p_within_6m: self.moth_paper_params.p_within_6m,
            },
            moth_optimised: self.moth.as_ref().map(dist),
            fsm_p: self.fsm.map(|f| f.p_within_6m),
            p_value: self.p_value_ctrnn_vs_moth,
            sensed_area: Some(self.sensed_fraction),
            sensed_world: Some(self.sensed_fraction_world),
            analyses: Some(&self.analyses),
        };
        let rows = paper_check::checks(kind, &ours);
        let sets = paper_check::set_checks(kind, &ours);
        let c = paper_check::counts(&rows);
        (
            self.paper_check_matched,
            self.paper_check_differs,
            self.paper_check_missing,
            self.paper_check_inconsistent,
            self.paper_check_share,
        ) = (c.matched, c.differs, c.missing, c.inconsistent, c.share());
        self.paper_check_sets_matched = paper_check::counts(&sets).matched;
        self.paper_check = rows;
        self.paper_check_sets = sets;
        self
    }
}

/// A number with 3 decimals, `-` when there is none (not finite).
fn f3(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.3}")
    } else {
        "-".into()
    }
}

/// A number with 2 decimals, `-` when there is none (not finite).
fn f2(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.2}")
    } else {
        "-".into()
    }
}

/// One preset's section of `report.md`.
pub fn preset_markdown(kind: PresetKind, r: &PresetReport) -> String {
    let name = kind.name();
    let p = &r.paper;
    let nan = f64::NAN;
    let part = |row: &Option<CompareRow>| {
        row.map_or((nan, nan, nan), |w| (w.d_t_mean, w.d_t_std, w.p_within_6m))
    };
    let (b, bp) = (&r.best, &r.best_plume);
    let mut s = format!("\n## Preset {name} ({} model)\n\n", r.model);
    s += "| | ours | paper |\n|---|---|---|\n";
    let _ = writeln!(
        s,
        "| best evolved robot: C mean | {} | {} |",
        f2(b.cost_mean),
        f2(p.cost)
    );
    let _ = writeln!(
        s,
        "| d_T (+-std), random starts (m) | {} (+-{}) | {} (+-{}) |",
        f2(b.d_t_mean),
        f2(b.d_t_std),
        f2(p.d_t_mean),
        f2(p.d_t_std)
    );
    let _ = writeln!(
        s,
        "| P(d_T <= 6 m), random starts | {} | {} |",
        f3(b.p_within_6m),
        f3(p.p_within_6m)
    );
    let _ = writeln!(
        s,
        "| I(Q;O4)/H(Q) | {} | {} |",
        f3(b.mi_norm_mean),
        f3(p.mi_norm_mean)
    );
    let _ = writeln!(
        s,
        "| d_T (+-std), plume starts (m) | {} (+-{}) | {} (+-{}) |",
        f2(bp.d_t_mean),
        f2(bp.d_t_std),
        f2(p.plume.d_t_mean),
        f2(p.plume.d_t_std)
    );
    let _ = writeln!(
        s,
        "| P(d_T <= 6 m), plume starts | {} | {} |",
        f3(bp.p_within_6m),
        f3(p.plume.p_within_6m)
    );
    let m = part(&r.moth);
    let _ = writeln!(
        s,
        "| optimised moth, plume starts: d_T, P | {} (+-{}), {} | {} (+-{}), {} |",
        f2(m.0),
        f2(m.1),
        f3(m.2),
        f2(p.moth.d_t_mean),
        f2(p.moth.d_t_std),
        f3(p.moth.p_within_6m)
    );
    let mp = &r.moth_paper_params;
    let _ = writeln!(
        s,
        "| moth with the paper's parameters: d_T, P | {} (+-{}), {} | {} (+-{}), {} |",
        f2(mp.d_t_mean),
        f2(mp.d_t_std),
        f3(mp.p_within_6m),
        f2(p.moth.d_t_mean),
        f2(p.moth.d_t_std),
        f3(p.moth.p_within_6m)
    );
    let _ = writeln!(
        s,
        "| FSM, random starts: P | {} | {} |",
        f3(part(&r.fsm).2),
        f3(p.fsm_p_within_6m)
    );
    let pv = r.p_value_ctrnn_vs_moth;
    let _ = writeln!(
        s,
        "| bootstrap p (CTRNN closer than moth, plume starts) | {} | < {} |",
        if pv.is_finite() {
            format!("{pv:.4}")
        } else {
            "-".into()
        },
        p.p_value_below
    );
    let _ = writeln!(
        s,
        "| wind angle while searching (deg, circular mean +- sd) | {} (+-{}) | {:.1} (+-{:.1}) |",
        f2(r.wind_angle_mean_deg.unwrap_or(nan)),
        f2(r.wind_angle_std_deg.unwrap_or(nan)),
        paper(kind).wind_angle_deg,
        paper(kind).analyses.wind_angle_sd_deg
    );
    let _ = writeln!(
        s,
        "| generalisation map, toroid: mean P | {} | |",
        f3(r.grid_p_mean)
    );
    let _ = write!(
        s,
        "\nEvery evolution (random starts; {}):\n\n| evolution | P(d_T <= 6 m) | I/H | C mean | P plume |\n|---|---|---|---|---|\n",
        paper(kind).evolutions_note
    );
    for e in &r.evolutions {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} |",
            e.evolution,
            f3(e.p_within_6m),
            f3(e.mi_norm_mean),
            f2(e.cost_mean),
            f3(e.plume_p_within_6m)
        );
    }
    s += &balance_markdown(kind, r);
    let a = &r.analyses;
    let t = &a.typical;
    let o = |x: Option<f64>| x.map_or("-".into(), f2);
    let of = |x: Option<f32>| x.map_or("-".into(), |v| format!("{v:.1}"));
    let _ = write!(
        s,
        "\nThe typical successful run ({}){}: start {} of {} ({} successes), d_T {} m, I/H {}, first odor at {} s, \
         within 6 m from {} s; over the pool of {} successes: first odor {} s, within 6 m {} s (median).\n",
        t.rule,
        if t.fallback {
            " - none succeeded, so the run that ends nearest the source"
        } else {
            ""
        },
        t.index.map_or("-".into(), |i| i.to_string()),
        t.candidates,
        t.successes,
        o(t.d_t),
        o(t.mi_norm),
        of(t.first_odor_s),
        of(t.first_near_s),
        t.pool_runs,
        o(t.pool_first_odor_s.median),
        o(t.pool_first_near_s.median),
    );
    let _ = write!(
        s,
        "\n### Paper check ({name})\n\n{}\nTables 1-2 as sets (our k-th lowest beside the paper's k-th lowest of each column, \
         beside the rank-paired rows above; not in the share above): {}",
        paper_check::markdown(&r.paper_check),
        paper_check::markdown(&r.paper_check_sets)
    );
    s += &format!(
        "\nFigures: [trajectory]({name}/analyses/trace/trajectory.png) ([animation]({name}/analyses/trace/trajectory.gif)), \
         [activations]({name}/analyses/trace/activations.png), \
         [wind angle]({name}/analyses/wind-angle/wind_angle.png) ([every evolution]({name}/analyses/wind-angle/wind_angle_evolutions.png)), \
         [gradient]({name}/analyses/gradient/gradient.png), \
         generalisation maps: [P]({name}/analyses/grid/grid.png), [d_T]({name}/analyses/grid/grid_d_T.png), [classes]({name}/analyses/grid/grid_class.png), \
         infinite world [P]({name}/analyses/grid-infinite/grid.png), [d_T]({name}/analyses/grid-infinite/grid_d_T.png), [classes]({name}/analyses/grid-infinite/grid_class.png), \
         [replacements]({name}/analyses/replace/pool/replace.png), [interval replacements]({name}/analyses/interval-replace/interval_replace.png), \
         [timed puffs]({name}/analyses/puffs/puffs_timed.png) ([turn rate]({name}/analyses/puffs/puffs_timed_turn.png)), \
         [artificial source c = 30]({name}/analyses/puffs/puffs_c30.png), [c = 75]({name}/analyses/puffs/puffs_c75.png), \
         [correlations]({name}/analyses/correlations/correlations.png), \
         [static snapshot]({name}/analyses/static-plume/static_snapshot.png), [static artificial plume]({name}/analyses/static-plume/static_artificial.png), \
         [o4 histogram]({name}/analyses/o4-histogram/o4_histogram.png) ([pool]({name}/analyses/o4-histogram/o4_histogram_pool.png)), \
         [fitness]({name}/evolve/fitness.png), [d_T of every strategy]({name}/compare_cdf.png).\n"
    );
    s
}

/// The cost balance of every evolution (test scenario, random starts):
/// each term of Eq. 12 in cost points, the components behind them, the
/// training cost that chose the champion; then the concentration that
/// Eq. 12 implies for each row of the paper's table.
pub fn balance_markdown(kind: PresetKind, r: &PresetReport) -> String {
    let mut s = String::from(
        "\nCost balance (Eq. 12, test scenario, random starts; terms in cost points, they add up to C): \
         `c` is the mean reading over a run, `passed` the share of runs that came within 6 m, \
         `post C` the champion's mean cost in post-evaluation on the training scenarios, \
         `rerank C` its cost on the fresh training runs of the re-ranking that chose it.\n\n\
         | evolution | C | d_T | -2 c | -50 passed | -50 P | -150 I/H | c | passed | P | I/H | post C | rerank C | c, plume starts |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for e in &r.evolutions {
        let b = &e.balance;
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            e.evolution,
            f2(e.cost_mean),
            f2(b.distance),
            f2(b.concentration),
            f2(b.passed),
            f2(b.ended),
            f2(b.identification),
            f2(e.c_mean_mean),
            f3(e.p_passed),
            f3(e.p_within_6m),
            f3(e.mi_norm_mean),
            f2(e.post_cost_mean),
            f2(e.selection_cost_mean.unwrap_or(f64::NAN)),
            f2(e.plume_c_mean_mean),
        );
    }
    s += "\nThe paper's table inverted under both readings of Eq. 12 (as printed: c = (d_T - C - 50 passed - 50 P - \
          150 I/H) / 2, where the paper does not report the share passed: `all` assumes every run passed, `ended` \
          only those that ended within 6 m; without the bonuses B1, B2: c = (d_T - C - 150 I/H) / 2):\n\n\
          | paper evolution | C | d_T | P | I/H | c (all passed) | c (passed = P) | c >= 0 possible | c without B1, B2 | c >= 0 possible without B1, B2 |\n\
          |---|---|---|---|---|---|---|---|---|---|\n";
    let yes = |b: bool| if b { "yes" } else { "no" };
    for (row, c) in crate::paper::table(kind)
        .iter()
        .zip(&r.paper_implied_c_mean)
    {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            row.robot,
            row.cost,
            row.d_t_mean,
            row.p_within_6m,
            row.mi_norm_mean,
            f2(c.passed_all),
            f2(c.passed_ended),
            yes(c.consistent),
            f2(c.no_bonuses),
            yes(c.consistent_no_bonuses),
        );
    }
    s + &readings_markdown(kind, r)
}

/// Eq. 12's two readings row by row: the paper's rows ranked by C beside
/// our evolution of the same rank, our C as printed and without B1, B2,
/// the c the paper's row implies under each, ours, and the paper check's
/// verdict of that C (which reading it matches).
pub fn readings_markdown(kind: PresetKind, r: &PresetReport) -> String {
    let mut s = String::from(
        "\nEq. 12's two readings (the paper's rows ranked by C beside our evolution of the same rank; \
         evolution minimises the printed form):\n\n\
         | rank | paper robot | paper C | our evolution | our C as printed | our C without B1, B2 | \
         paper's c as printed (all passed..passed = P) | paper's c without B1, B2 | our c | verdict |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut pt = crate::paper::table(kind).to_vec();
    pt.sort_by(|a, b| a.cost.total_cmp(&b.cost));
    let mut ev: Vec<&EvolutionRow> = r.evolutions.iter().collect();
    ev.sort_by(|a, b| a.cost_mean.total_cmp(&b.cost_mean));
    let tname = match kind {
        PresetKind::Low => "Table 1",
        PresetKind::High => "Table 2",
    };
    for (k, row) in pt.iter().enumerate() {
        let imp = r.paper_implied_c_mean.iter().find(|c| c.robot == row.robot);
        let e = ev.get(k);
        let src = format!("{tname}, robot {}", row.robot);
        let verdict = r
            .paper_check
            .iter()
            .find(|c| c.source == src && c.quantity == "C mean")
            .map_or("-".to_string(), |c| match (c.verdict, &c.reading) {
                (paper_check::Verdict::Matched, Some(rd)) => format!("matched ({rd})"),
                (paper_check::Verdict::Inconsistent, _) => "inconsistent in the paper".into(),
                (v, _) => format!("{v:?}").to_lowercase(),
            });
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {verdict} |",
            k + 1,
            row.robot,
            row.cost,
            e.map_or("-".into(), |e| e.evolution.to_string()),
            e.map_or("-".into(), |e| f2(e.balance.total_under(Reading::Printed))),
            e.map_or("-".into(), |e| f2(e
                .balance
                .total_under(Reading::NoBonuses))),
            imp.map_or("-".into(), |c| format!(
                "{}..{}",
                f2(c.passed_all),
                f2(c.passed_ended)
            )),
            imp.map_or("-".into(), |c| f2(c.no_bonuses)),
            e.map_or("-".into(), |e| f2(e.c_mean_mean)),
        );
    }
    s
}
