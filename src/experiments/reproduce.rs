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
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

mod done;
mod markdown;
use done::StageNumbers;
pub use markdown::{balance_markdown, preset_markdown, readings_markdown};

use crate::analysis::suite::{self, Numbers, SuiteOpts};
use crate::config::{Preset, PresetKind};
use crate::error::{Error, Result};
use crate::eval::{self, EvalSetup, RunPlan, StartMode};
use crate::experiments::compare::{self, Comparison};
use crate::experiments::optimize::{self, OptimizeSettings, OPTIMIZE_DEFAULTS};
use crate::experiments::paper_check;
use crate::gpu::{Backend, BackendChoice};
use crate::paper::{implied_concentrations, paper};
use crate::plume::cache;
use crate::protocol::evolve::EvoResult;
use crate::protocol::job::{self, GenerationDone, Hooks};
use crate::protocol::report::Results;
use crate::protocol::run_config::{Overrides, RunConfig};
use crate::protocol::run_dir::{self, Resumed, RunDir};
use crate::protocol::transport::Solo;
use crate::provenance::Provenance;
use crate::rng;
use crate::strategies::moth::Moth;
use crate::strategies::params::MothFile;
use crate::strategies::{run_plan, Controller, StrategyKind};

pub use super::report::{
    Best, CompareRow, EvolutionRow, PaperMoth, PaperNumbers, PresetReport, Report, Stage,
    REPORT_FORMAT, REPORT_VERSION,
};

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
            dist: r.dist,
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

/// Runs stage `name` of a reproduction (`f` returns its value and whether
/// its outputs were there already) and records how long it took.
fn timed<T>(
    stages: &mut Vec<Stage>,
    name: String,
    f: impl FnOnce() -> Result<(T, bool)>,
) -> Result<T> {
    let (t, steps) = (Instant::now(), eval::robot_steps());
    let (v, skipped) = f()?;
    stages.push(Stage::since(name, t, steps, skipped));
    Ok(v)
}

/// What the comparison stage leaves for the report.
struct Compared {
    moth: Option<CompareRow>,
    ctrnn_plume: Option<CompareRow>,
    fsm: Option<CompareRow>,
    fsm_plume: Option<CompareRow>,
    p_value_ctrnn_vs_moth: f64,
    paper_moth: CompareRow,
}

/// Stage 3: the champion against the optimised moth and the preset's FSM
/// on the test scenario, and the moth with the paper's parameters on the
/// same plume starts (`compare.json`, `compare_runs.csv`,
/// `compare_cdf.png`).
fn compare_stage(
    o: &Opts,
    kind: PresetKind,
    preset: &Preset,
    setup: &EvalSetup,
    edir: &Path,
    moth: &MothFile,
    backend: &Backend,
) -> Result<Compared> {
    let name = kind.name();
    let pdir = o.out.join(name);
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
    let pm = paper(kind).moth_params;
    let paper_moth = eval::summarize(&run_plan(setup, &plan, &|_| {
        Box::new(Moth::new(pm)) as Box<dyn Controller>
    }));
    crate::table::write_json(
        &pdir.join("compare.json"),
        &c,
        &Provenance::now(backend.name(), &ev.describe()),
    )?;
    crate::io::write_atomic(
        &pdir.join("compare_runs.csv"),
        c.runs_csv(preset.test_seed).as_bytes(),
    )?;
    c.write_cdf_png(&pdir.join("compare_cdf.png"))?;
    Ok(Compared {
        moth: row(&c, StrategyKind::Moth, StartMode::Plume),
        ctrnn_plume: row(&c, StrategyKind::Ctrnn, StartMode::Plume),
        fsm: row(&c, fsm, StartMode::Random),
        fsm_plume: row(&c, fsm, StartMode::Plume),
        p_value_ctrnn_vs_moth: c.p_value_ctrnn_vs_moth,
        paper_moth: CompareRow {
            dist: paper_moth.distances(),
            runs: paper_moth.runs,
        },
    })
}

/// Stage 4: every analysis of the champion with the analysis commands'
/// defaults (`DIR/<preset>/analyses`).
fn analyses_stage(
    o: &Opts,
    kind: PresetKind,
    preset: &Preset,
    setup: &EvalSetup,
    edir: &Path,
    obs: &mut dyn Observer,
) -> Result<Numbers> {
    let name = kind.name();
    obs.stage(&format!("analyses ({name}): the typical run, wind angle, gradient, grids, replacements, puffs, correlations, static plumes, o4 ..."));
    let (champion, _) = run_dir::champion(edir, None)?;
    let label = format!("ctrnn ({name}, champion)");
    let evolutions = run_dir::champions(edir)?;
    suite::run(
        setup,
        &champion,
        &o.out.join(name).join("analyses"),
        &SuiteOpts {
            kind: Some(kind),
            label: &label,
            key: rng::key_from_seed(ANALYSIS_SEED),
            wind: preset.plume.wind_mean,
            evolutions,
        },
        &mut |what| obs.stage(&format!("analyses ({name}): {what}")),
    )
}

/// What a preset's evolutions and moth are (stages 1-2) and where they are.
struct Evolved<'a> {
    kind: PresetKind,
    preset: &'a Preset,
    edir: &'a Path,
    results: &'a Results,
    moth: &'a MothFile,
}

/// Stages 3 and 4 of a preset: the comparison and every analysis of the
/// champion, each timed.
fn compare_and_analyse(
    o: &Opts,
    e: &Evolved,
    backend: &Backend,
    obs: &mut dyn Observer,
    stages: &mut Vec<Stage>,
) -> Result<StageNumbers> {
    let (kind, preset) = (e.kind, e.preset);
    let name = kind.name();
    // the comparison's time includes loading the test scenario the
    // analyses share
    let (setup, c) = timed(stages, format!("{name}: comparison"), || {
        obs.stage(&format!("comparison ({name}) ..."));
        let test = cache::load_all(
            &o.cache,
            preset,
            &[preset.test_seed],
            backend,
            &mut |s, f, n| obs.frames(s, f, n),
        )?;
        let setup = EvalSetup::new(preset, test)?;
        let c = compare_stage(o, kind, preset, &setup, e.edir, e.moth, backend)?;
        Ok(((setup, c), false))
    })?;
    let numbers = timed(stages, format!("{name}: analyses"), || {
        Ok((analyses_stage(o, kind, preset, &setup, e.edir, obs)?, false))
    })?;
    let stats = crate::plume::stats::compute(&setup.scenarios[0], setup.c_thr);
    Ok(StageNumbers {
        moth: c.moth,
        ctrnn_plume: c.ctrnn_plume,
        fsm: c.fsm,
        fsm_plume: c.fsm_plume,
        p_value_ctrnn_vs_moth: c.p_value_ctrnn_vs_moth,
        paper_moth: c.paper_moth,
        sensed_fraction: stats.sensed_fraction,
        sensed_fraction_world: stats.sensed_fraction_world,
        analyses: numbers,
    })
}

/// Stages 3-4, or their numbers reloaded from a finished reproduction
/// (`done`): they then count as skipped, the comparison with the time
/// the reload took.
fn compared_or_reloaded(
    o: &Opts,
    e: &Evolved,
    backend: &Backend,
    obs: &mut dyn Observer,
    stages: &mut Vec<Stage>,
) -> Result<StageNumbers> {
    let name = e.kind.name();
    let pdir = o.out.join(name);
    let fp = fingerprint(o, e.preset, backend, e.edir, &pdir.join("moth.json"))?;
    let (t, steps) = (Instant::now(), eval::robot_steps());
    match done::load(&pdir, &fp) {
        done::Loaded::Done(n) => {
            // the reload's time on the comparison, none on the analyses
            stages.push(Stage::since(format!("{name}: comparison"), t, steps, true));
            stages.push(Stage::since(
                format!("{name}: analyses"),
                Instant::now(),
                steps,
                true,
            ));
            Ok(*n)
        }
        found => {
            if let done::Loaded::Stale(why) = found {
                obs.stage(&format!(
                    "{name}/{}: {why}; running the comparison and the analyses again",
                    done::FILE
                ));
            }
            let n = compare_and_analyse(o, e, backend, obs, stages)?;
            done::save(&pdir, &fp, &STAGE_OUTPUTS, &n)?;
            Ok(n)
        }
    }
}

/// The preset `kind` of this reproduction (its plume model included).
fn preset_of(o: &Opts, kind: PresetKind) -> Result<Preset> {
    match o.model {
        Some(m) => Preset::builtin_with_model(kind, m),
        None => Preset::builtin(kind),
    }
}

/// One preset's four stages and its report.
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
    let preset = preset_of(o, kind)?;
    let edir = pdir.join("evolve");
    let finished = run_dir::is_finished(&edir);
    let results = timed(stages, format!("{name}: evolve"), || {
        Ok((
            evolve_stage(o, &preset, &edir, backend, stop, obs)?,
            finished,
        ))
    })?;
    let moth = timed(stages, format!("{name}: moth"), || {
        moth_stage(o, &preset, &pdir.join("moth.json"), backend, obs)
    })?;
    let e = Evolved {
        kind,
        preset: &preset,
        edir: &edir,
        results: &results,
        moth: &moth,
    };
    let n = compared_or_reloaded(o, &e, backend, obs, stages)?;
    Ok(preset_report(&e, n).checked(kind))
}

/// The report of one preset from its stages' results (the paper check
/// still empty: `PresetReport::checked`).
fn preset_report(e: &Evolved, n: StageNumbers) -> PresetReport {
    let (kind, results) = (e.kind, e.results);
    let p = paper(kind);
    let best = results.best();
    let tr = &best.test_random;
    PresetReport {
        best: Best {
            evolution: results.best_evolution,
            cost_mean: tr.cost_mean,
            dist: tr.distances(),
            mi_norm_mean: tr.mi_norm_mean,
        },
        best_plume: best.test_plume.distances(),
        evolutions: results
            .evolutions
            .iter()
            .map(|ev| evolution_row(ev, &e.preset.cost))
            .collect(),
        moth: n.moth,
        moth_params: e.moth.body.params,
        moth_paper_params: PaperMoth {
            dist: n.paper_moth.dist,
            runs: n.paper_moth.runs,
            params: p.moth_params,
        },
        ctrnn_plume: n.ctrnn_plume,
        fsm: n.fsm,
        fsm_plume: n.fsm_plume,
        p_value_ctrnn_vs_moth: n.p_value_ctrnn_vs_moth,
        wind_angle_mean_deg: n.analyses.wind_angle_mean_deg,
        wind_angle_std_deg: n.analyses.wind_angle_std_deg,
        grid_p_mean: n.analyses.grid_toroid.p_mean,
        sensed_fraction: n.sensed_fraction,
        sensed_fraction_world: n.sensed_fraction_world,
        model: e.preset.plume.model.to_string(),
        paper: PaperNumbers {
            cost: p.cost,
            random: p.random,
            mi_norm_mean: p.mi_norm_mean,
            plume: p.plume,
            moth: p.moth,
            fsm_p_within_6m: p.fsm_p_within_6m,
            p_value_below: p.p_value_below,
        },
        paper_implied_c_mean: implied_concentrations(kind),
        analyses: n.analyses,
        paper_check: Vec::new(),
        paper_check_matched: 0,
        paper_check_differs: 0,
        paper_check_missing: 0,
        paper_check_inconsistent: 0,
        paper_check_share: 0.0,
        paper_check_sets: Vec::new(),
        paper_check_sets_matched: 0,
    }
}

/// One evolution's row of the report.
fn evolution_row(e: &EvoResult, cost: &crate::config::CostParams) -> EvolutionRow {
    let t = &e.test_random;
    EvolutionRow {
        evolution: e.evolution,
        dist: t.distances(),
        mi_norm_mean: t.mi_norm_mean,
        mi_norm_std: t.mi_norm_std,
        cost_mean: t.cost_mean,
        cost_std: t.cost_std,
        plume_p_within_6m: e.test_plume.p_within_6m,
        c_mean_mean: t.c_mean_mean,
        p_passed: t.p_passed,
        balance: t.balance(cost),
        post_cost_mean: e.post_cost_mean,
        selection_cost_mean: e.selection_cost_mean,
        plume_c_mean_mean: e.test_plume.c_mean_mean,
    }
}

impl PresetReport {
    /// The report with its paper check filled in (from the report itself).
    pub fn checked(mut self, kind: PresetKind) -> PresetReport {
        let rows = paper_check::checks(kind, &self);
        let sets = paper_check::set_checks(kind, &self);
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
