//! The controller an analysis command runs on ([`Subject`]): where it
//! comes from ([`Source`]: a run folder's champion, a genome file, a moth
//! file or a built-in FSM) and the preset it records, its setup, the
//! analysis seed's key and the label the titles name it by; the typical
//! run and the pool it is analysed on (`typical`), and the run
//! `gpuevo trace` records ([`Pick`], [`Subject::trace`]).

use std::path::Path;

use super::animate::AnimInfo;
use super::trace::{self, Gif, Traced};
use super::typical::{self, Runs, Successes};
use crate::config::{Preset, PresetKind};
use crate::cost::RunResult;
use crate::ctrnn::Genome;
use crate::error::{Error, Result};
use crate::eval::{EvalSetup, RunSpec, StartMode};
use crate::protocol::run_dir;
use crate::strategies::params::MothFile;
use crate::strategies::{run_one, Controller, Env, Strategy, StrategyKind};

/// Where the controller comes from.
#[derive(Clone, Copy, Debug)]
pub enum Source<'a> {
    /// An `evolve` output folder's champion (of evolution `evolution`).
    Run {
        dir: &'a Path,
        evolution: Option<u32>,
    },
    Genome(&'a Path),
    Moth(&'a Path),
    /// A built-in FSM with its default parameters.
    Fsm(StrategyKind),
}

impl<'a> Source<'a> {
    /// The source among the flags given (`--run`, `--genome`, `--moth`,
    /// `--fsm`, the first wins), or an error naming them.
    pub fn from_flags(
        run: Option<&'a Path>,
        evolution: Option<u32>,
        genome: Option<&'a Path>,
        moth: Option<&'a Path>,
        fsm: Option<StrategyKind>,
    ) -> Result<Self> {
        Ok(match (run, genome, moth, fsm) {
            (Some(dir), ..) => Source::Run { dir, evolution },
            (_, Some(p), ..) => Source::Genome(p),
            (_, _, Some(p), _) => Source::Moth(p),
            (.., Some(k)) => Source::Fsm(k),
            _ => {
                return Err(Error::Input(
                    "name a controller: --run DIR (an evolve output folder), --genome FILE, --moth FILE or --fsm low|high"
                        .into(),
                ))
            }
        })
    }

    /// Loads the controller: its strategy, the preset it records (an FSM:
    /// its own) and what it is for the label ("champion", "evolution 2",
    /// the genome's file name, "moth", the FSM's name).
    pub fn load(&self) -> Result<(Strategy, Option<PresetKind>, String)> {
        Ok(match *self {
            Source::Run { dir, evolution } => {
                let (genome, recorded) = run_dir::champion(dir, evolution)?;
                let what = evolution.map_or("champion".into(), |k| format!("evolution {k}"));
                (Strategy::Ctrnn(genome), recorded, what)
            }
            Source::Genome(p) => {
                let name = p.file_name().map(|f| f.to_string_lossy().into_owned());
                let recorded = run_dir::recorded_preset(p);
                let genome = Genome::load(p)?;
                (Strategy::Ctrnn(genome), recorded, name.unwrap_or_default())
            }
            Source::Moth(p) => {
                let f = MothFile::load(p)?;
                let recorded = PresetKind::from_name(&f.preset);
                (Strategy::Moth(f.body.params), recorded, "moth".into())
            }
            Source::Fsm(k) => {
                let preset = match k {
                    StrategyKind::FsmHigh => PresetKind::High,
                    _ => PresetKind::Low,
                };
                (Strategy::fsm(k, None), Some(preset), k.name().into())
            }
        })
    }

    /// An error before any work unless the source is a CTRNN (`what`: the
    /// analysis that needs its network).
    pub fn needs_network(&self, what: &str) -> Result<()> {
        let kind = match self {
            Source::Moth(_) => "the moth",
            Source::Fsm(_) => "an FSM",
            _ => return Ok(()),
        };
        Err(Error::Input(format!(
            "{what} needs a CTRNN (--run or --genome); {kind} has no network inputs"
        )))
    }
}

/// A controller with its preset and setup.
pub struct Subject {
    pub strategy: Strategy,
    pub preset: Preset,
    pub setup: EvalSetup,
    /// The analysis seed's key (`rng::key_from_seed`).
    pub key: u32,
    /// For titles: "ctrnn (low, evolution 2)".
    pub label: String,
}

/// How `gpuevo trace` picks its run.
#[derive(Clone, Copy, Debug)]
pub enum Pick {
    /// The typical successful run of the rule (`typical::CANDIDATES`
    /// starts) on scenario `scenario` (the set's last at most).
    Typical { scenario: u32 },
    /// [`trace::spec`]'s run.
    Start {
        scenario: u32,
        start: Option<[f32; 3]>,
        start_seed: Option<u64>,
        mode: StartMode,
        seed: u64,
    },
}

/// What [`Subject::trace`] recorded and wrote.
pub struct TraceDone {
    pub spec: RunSpec,
    pub result: RunResult,
    pub gif: Option<AnimInfo>,
}

impl TraceDone {
    /// The run's start and numbers, for a log.
    pub fn describe(&self) -> String {
        let (p, r) = (&self.spec, &self.result);
        format!(
            "start ({:.2}, {:.2}, {:.3} rad): d_T = {:.2} m, ended within 6 m: {}, I/H = {:.3}, c_mean = {:.2}",
            p.x0, p.y0, p.psi0, r.d_t, r.ended, r.mi_norm, r.c_mean
        )
    }
}

impl Subject {
    /// `seed`: the analysis seed; `what`: the label's last words.
    pub fn new(
        strategy: Strategy,
        preset: Preset,
        setup: EvalSetup,
        seed: u64,
        what: &str,
    ) -> Self {
        let label = format!("{} ({}, {what})", strategy.kind(), preset.name);
        Subject {
            strategy,
            preset,
            setup,
            key: crate::rng::key_from_seed(seed),
            label,
        }
    }

    /// The controller's factory, as the analyses take it.
    pub fn make(&self) -> impl Fn(usize) -> Box<dyn Controller> + Sync + '_ {
        |_| self.strategy.controller(&self.setup)
    }

    /// Every scenario of the set.
    pub fn scenario_ids(&self) -> Vec<u32> {
        (0..self.setup.scenarios.len() as u32).collect()
    }

    /// The controller's genome when it is a CTRNN.
    pub fn ctrnn(&self) -> Option<&Genome> {
        match &self.strategy {
            Strategy::Ctrnn(g) => Some(g),
            _ => None,
        }
    }

    /// The controller as a CTRNN genome, or an error naming the analysis.
    pub fn genome(&self, what: &str) -> Result<&Genome> {
        self.ctrnn().ok_or_else(|| {
            Error::Input(format!(
                "{what} needs a CTRNN (--run or --genome); {} has no network inputs",
                self.strategy.kind()
            ))
        })
    }

    /// The rule's typical run and pool of `pool` among `candidates` starts
    /// on scenario `scenario`; `log` hears of the choice.
    pub fn successes(
        &self,
        candidates: u32,
        pool: u32,
        scenario: u32,
        log: &dyn Fn(&str),
    ) -> Successes {
        log(&format!(
            "choosing the typical run: {candidates} random starts ..."
        ));
        let make = self.make();
        let (key, pool) = (self.key, pool as usize);
        let t = typical::successes(&self.setup, &make, key, candidates, scenario, pool);
        log(&t.describe());
        t
    }

    /// The typical run (an error where none succeeds) and the pool on
    /// scenario 0, recorded.
    pub fn runs(&self, candidates: u32, pool: u32, log: &dyn Fn(&str)) -> Result<Runs> {
        let t = self.successes(candidates, pool, 0, log);
        let typ = [t.typical_or_err()?];
        Ok(Runs::record(&self.setup, &self.make(), &typ, &t.pool_specs))
    }

    /// Records the run `pick` names and writes its trace into `dir` (and,
    /// with `gif`, its animation: [`trace::run`]).
    pub fn trace(
        &self,
        pick: &Pick,
        dir: &Path,
        gif: Option<&Gif>,
        log: &dyn Fn(&str),
    ) -> Result<TraceDone> {
        let setup = &self.setup;
        let (spec, chosen) = match *pick {
            Pick::Typical { scenario } => {
                let last = (setup.scenarios.len() as u32).saturating_sub(1);
                let t = self.successes(typical::CANDIDATES, 0, scenario.min(last), log);
                (t.typical_or_err()?, Some(t))
            }
            Pick::Start {
                scenario,
                start,
                start_seed,
                mode,
                seed,
            } => (
                trace::spec(setup, scenario, start, start_seed, mode, seed)?,
                None,
            ),
        };
        let mut ctrl = self.strategy.controller(setup);
        let (result, steps) = run_one(setup, &spec, ctrl.as_mut(), &Env::standard(), true);
        let traced = Traced {
            spec,
            kind: self.strategy.kind(),
            result,
            steps: &steps,
            label: &self.label,
            typical: chosen.as_ref(),
        };
        let gif = trace::run(dir, setup, &traced, gif)?;
        Ok(TraceDone { spec, result, gif })
    }
}
