//! An `evolve` run from its state to its results, on one rank of a
//! [`Transport`]: the scenarios, the evaluators, the generations with their
//! checkpoints, the post-evaluation and test, and (on the rank that holds
//! the run folder) the files. The caller chooses how progress shows
//! ([`Hooks`]) and when to stop (a flag it raises, e.g. on Ctrl-C).

use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use super::evolve;
use super::islands;
use super::report::{Results, Timing};
use super::run_dir::RunDir;
use super::state::RunState;
use super::transport::{self, Transport};
use crate::error::{Error, Result};
use crate::gpu::Backend;
use crate::plume::cache;

/// A finished generation, for progress displays.
#[derive(Clone, Copy, Debug)]
pub struct GenerationDone {
    /// Generations done, of `total`.
    pub done: u32,
    pub total: u32,
    /// The generation's best cost over all evolutions, and its mean cost
    /// averaged over them.
    pub best: f64,
    pub mean: f64,
    /// Robot-steps per second of the generation.
    pub rate: f64,
}

/// How a run shows its progress, and when it stops.
pub struct Hooks<'a> {
    /// Raised (e.g. by Ctrl-C): stop at the next safe point.
    pub stop: &'a AtomicBool,
    /// A scenario's frames while it is generated: (seed, done, total).
    pub frames: &'a mut dyn FnMut(u64, u32, u32),
    pub generation: &'a mut dyn FnMut(GenerationDone),
    /// Post-evaluation and test runs: (done, total).
    pub post: &'a mut dyn FnMut(usize, usize),
}

/// How a run ended.
#[derive(Debug)]
pub enum Outcome {
    /// Finished: its results (also written, on the rank with the folder).
    Done(Box<Results>),
    /// Stopped during the generations; the checkpoint holds the state.
    Stopped,
    /// Stopped during post-evaluation and test (the evolution is complete
    /// and checkpointed: resuming post-evaluates and tests again).
    StoppedAfterEvolution,
}

/// Runs (or continues) `state` on this rank of `t` with scenarios from
/// the cache `cache_dir`: this rank steps its block of the islands, every
/// rank ends with every island's state; `dir` is the run folder on the rank
/// that writes it (rank 0), `None` elsewhere.
pub fn run(
    t: &dyn Transport,
    dir: Option<&RunDir>,
    state: &mut RunState,
    cache_dir: &Path,
    backend: &Backend,
    hooks: Hooks<'_>,
) -> Result<Outcome> {
    let cfg = state.config.clone();
    let p = &cfg.preset;
    let t0 = Instant::now();
    // (in one call: missing ones are generated side by side on the CPU)
    let seeds = [p.train_seeds.as_slice(), &[p.test_seed]].concat();
    let mut train = cache::load_all(cache_dir, p, &seeds, backend, hooks.frames)?;
    let test = train.pop().expect("the test scenario");
    let t_scen = t0.elapsed().as_secs_f64();
    let (mut ev, mut tev) = evolve::evaluators(&cfg, backend, train, test)?;

    let t1 = Instant::now();
    let mut save = |s: &RunState| -> Result<()> {
        match dir {
            Some(d) => d.save(s),
            None => Ok(()),
        }
    };
    let generation = hooks.generation;
    let mut progress = |done: u32, total: u32, best: f64, mean: f64, rate: f64| {
        generation(GenerationDone {
            done,
            total,
            best,
            mean,
            rate,
        })
    };
    let done =
        evolve::run_generations_on(state, ev.as_mut(), hooks.stop, &mut save, &mut progress, t)?;
    if !done {
        return Ok(Outcome::Stopped);
    }
    let t_evo = t1.elapsed().as_secs_f64();
    if let Some(d) = dir {
        d.write_fitness(state)?;
        eprintln!(
            "evolution done in {t_evo:.1} s; post-evaluating {} bests per evolution and testing the champions ...",
            cfg.ga.generations
        );
    }
    let t2 = Instant::now();
    // ranks are not stopped inside the post-evaluation (they would wait
    // for each other); one process is
    let never = AtomicBool::new(false);
    let post_stop = if t.size() > 1 { &never } else { hooks.stop };
    let active = islands::share(state.evolutions.len(), t.rank(), t.size());
    let res = match evolve::post_and_test_of(
        state,
        active,
        ev.as_mut(),
        tev.as_mut(),
        post_stop,
        hooks.post,
    ) {
        Err(Error::Interrupted(_)) => return Ok(Outcome::StoppedAfterEvolution),
        r => r?,
    };
    // every rank's champions, in island order
    let res = transport::gather_json(t, res)?;
    let timing = Timing {
        scenarios: t_scen,
        evolution: t_evo,
        post_and_test: t2.elapsed().as_secs_f64(),
    };
    let prov = crate::provenance::Provenance::now(backend.name(), &backend.describe());
    let results = Results::new(state, res, &backend.describe(), prov, timing);
    if let Some(d) = dir {
        d.write_results(state, &results)?;
    }
    Ok(Outcome::Done(Box::new(results)))
}
