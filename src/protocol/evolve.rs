//! `evolve`: K independent evolutions (seeds seed..seed+K-1) stepped in one
//! batch per generation, then post-evaluation and test (paper 2.4):
//!
//! 1. generation g of evolution e evaluates every individual (the elite
//!    too) on fresh random starts, key = derive(key(seed + e), g), `runs`
//!    runs spread round-robin over the three training scenarios; an
//!    individual's cost is the mean over its runs;
//! 2. the generation's row and best genome are recorded, then the GA makes
//!    the next population (its draws keyed by (seed + e, g));
//! 3. a checkpoint is written every `checkpoint_every` generations, at the
//!    end, and on Ctrl-C;
//! 4. afterwards every generation's best is post-evaluated with `post_runs`
//!    runs (10 per training scenario for 30), the lowest mean cost wins
//!    (with `post_rerank` > 0, the lowest cost of the best `post_rerank`
//!    candidates re-run on `post_rerank_runs` fresh runs), and the winner
//!    is tested on the test scenario with `test_runs` random starts and
//!    `test_runs` starts inside the plume ([`post_and_test_of`]: its stages
//!    `post_evaluate`, `rerank`, `test_champions`).
//!
//! With `crn = true` every plan above gives run slot r of every genome the
//! same start, scenario and toroid stream (one key per generation, one for
//! the post-evaluation). With `ga.variant = "pygmo"` step 1-2 are PyGMO's
//! generation (see `pygmo_generation`): two evaluations per generation.
//!
//! Evolution e depends only on seed + e and the backend, not on K. With
//! `migration` set the evolutions are islands (`super::islands`): the same
//! generations, plus migration between them on its schedule.
//!
//! Every function here can step a block of the evolutions (`active`, an
//! MPI rank's islands) with the results it gets in the whole batch: keys
//! are per evolution, and runs with their own draws (non-CRN plans, the
//! test) are given the toroid stream of their position in the whole batch
//! when their plan is built (`RunPlan::with_streams_from`). How the
//! evaluator then batches or chunks the runs changes nothing.

use std::ops::Range;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use super::islands;
use super::run_config::RunConfig;
use super::state::{BestEntry, EvoState, GenRow, RunState};
use super::transport::{self, Transport};
use crate::cost::RunResult;
use crate::ctrnn::{self, Genome};
use crate::error::{Error, Result};
use crate::eval::{self, EvalSetup, Evaluator, RunPlan, StartMode, Summary};
use crate::ga::{self, Variant};
use crate::gpu::Backend;
use crate::plume::Scenario;
use crate::rng;

const TAG_INIT: u32 = 0x1000_0001;
const TAG_GA: u32 = 0x1000_0002;
const TAG_EVAL: u32 = 0x1000_0003;
const TAG_POST: u32 = 0x1000_0004;
const TAG_TEST_RANDOM: u32 = 0x1000_0005;
const TAG_TEST_PLUME: u32 = 0x1000_0006;
const TAG_CHILDREN: u32 = 0x1000_0007;
const TAG_RERANK: u32 = 0x1000_0008;
const TAG_RESTART: u32 = 0x1000_0009;
const TAG_RESTART_POP: u32 = 0x1000_000a;

/// Key of evolution e.
pub fn evo_key(cfg: &RunConfig, e: u32) -> u32 {
    rng::key_from_seed(cfg.seed.wrapping_add(e as u64))
}

/// The state before generation 0.
pub fn initial_state(cfg: &RunConfig) -> RunState {
    let bounds = ctrnn::all_bounds();
    let evolutions = (0..cfg.evolutions)
        .map(|e| EvoState {
            population: ga::initial_population(
                cfg.ga.pop,
                &bounds,
                rng::derive_key(evo_key(cfg, e), TAG_INIT),
            ),
            rows: Vec::new(),
            bests: Vec::new(),
            best_ever: None,
            restarts: Vec::new(),
        })
        .collect();
    RunState {
        next_generation: 0,
        config: cfg.clone(),
        evolutions,
        robot_steps: 0,
    }
}

/// Progress callback: (generations done, total, the generation's best cost
/// over all evolutions, its mean cost averaged over them, robot-steps/s).
pub type Progress<'a> = &'a mut dyn FnMut(u32, u32, f64, f64, f64);

/// Per-genome mean of each component over its runs.
fn per_genome(results: &[RunResult], plan: &RunPlan, n: usize) -> Vec<[f64; 6]> {
    let mut acc = vec![[0f64; 6]; n];
    let mut cnt = vec![0u32; n];
    for (r, spec) in results.iter().zip(&plan.runs) {
        let a = &mut acc[spec.genome as usize];
        a[0] += r.cost;
        a[1] += r.d_t;
        a[2] += r.c_mean;
        a[3] += r.passed as u8 as f64;
        a[4] += r.ended as u8 as f64;
        a[5] += r.mi_norm;
        cnt[spec.genome as usize] += 1;
    }
    for (a, c) in acc.iter_mut().zip(cnt) {
        for v in a.iter_mut() {
            *v /= c.max(1) as f64;
        }
    }
    acc
}

/// Validated genomes of a checkpoint's gene vectors (a checkpoint edited to
/// hold a wrong length or out-of-bounds genes is an error, not a panic).
fn genomes_of<'a>(genes: impl IntoIterator<Item = &'a Vec<f32>>) -> Result<Vec<Genome>> {
    genes
        .into_iter()
        .map(|g| {
            Genome::new(g.clone()).map_err(|m| Error::Input(format!("checkpoint genome: {m}")))
        })
        .collect()
}

/// The plan of the genomes of index `genomes` under `key`: common
/// random numbers when the run uses them (run slot r: stream r), else
/// every run its own draws, from the stream of its position in the whole
/// batch, whose first run this plan's is at `first` (so a rank that plans
/// only its block of the evolutions gives them the draws they have in the
/// whole batch).
#[allow(clippy::too_many_arguments)]
fn plan_for(
    crn: bool,
    key: u32,
    genomes: Range<u32>,
    scen: &[u32],
    runs: u32,
    mode: StartMode,
    robot: &crate::config::RobotParams,
    first: usize,
) -> RunPlan {
    if crn {
        RunPlan::common(key, genomes, scen, runs, mode, robot)
    } else {
        RunPlan::round_robin(key, genomes, scen, runs, mode, robot).with_streams_from(first)
    }
}

/// The evaluation keys of generation `g` of evolutions `0..n` (one key per
/// evolution and generation: under CRN, the generation's common seed).
pub fn generation_keys(cfg: &RunConfig, n: usize, g: u32) -> Vec<u32> {
    (0..n as u32)
        .map(|e| rng::derive_key(rng::derive_key(evo_key(cfg, e), TAG_EVAL), g))
        .collect()
}

/// Per set, per genome `[cost, d_T, c_mean, P(passed), P(ended), I/H]`,
/// and the robot-steps simulated.
pub type SetCosts = (Vec<Vec<[f64; 6]>>, u64);

/// Evaluates one genome set per evolution (`sets[e]` under `keys[e]`,
/// `cfg.runs` runs each, CRN as `cfg.crn` says) in one batch; returns each
/// set's per-genome `[cost, d_T, c_mean, P(passed), P(ended), I/H]` means
/// and the robot-steps simulated. The whole generation is one batch where
/// the evaluator takes it (the GPU, up to its limits); a batch larger than
/// the evaluator's [`Evaluator::batch_runs`] (the CPU's `eval::CHUNK_RUNS`)
/// runs in chunks with progress lines, and stops between chunks when
/// `stop` is raised: then `Ok(None)`.
pub fn evaluate_sets(
    ev: &mut dyn Evaluator,
    cfg: &RunConfig,
    sets: &[Vec<Vec<f32>>],
    keys: &[u32],
    stop: &AtomicBool,
) -> Result<Option<SetCosts>> {
    evaluate_sets_from(ev, cfg, sets, keys, 0, stop)
}

/// [`evaluate_sets`] of evolutions `first..` of a batch whose sets all
/// have the length of `sets[0]`: their runs get the toroid streams they
/// have in the whole batch.
pub fn evaluate_sets_from(
    ev: &mut dyn Evaluator,
    cfg: &RunConfig,
    sets: &[Vec<Vec<f32>>],
    keys: &[u32],
    first: usize,
    stop: &AtomicBool,
) -> Result<Option<SetCosts>> {
    let scen: Vec<u32> = (0..ev.setup().scenarios.len() as u32).collect();
    let mut genomes = Vec::new();
    let mut plan = RunPlan { runs: Vec::new() };
    let mut offsets = Vec::with_capacity(sets.len());
    let per_set = sets.first().map_or(0, |s| s.len()) * cfg.runs as usize;
    for (set, &key) in sets.iter().zip(keys) {
        offsets.push(genomes.len());
        let g0 = genomes.len() as u32;
        plan.extend(plan_for(
            cfg.crn,
            key,
            g0..g0 + set.len() as u32,
            &scen,
            cfg.runs,
            StartMode::Random,
            &ev.setup().robot,
            first * per_set + plan.len(),
        ));
        genomes.extend(genomes_of(set)?);
    }
    let chunk = ev.batch_runs();
    let big = plan.len() > chunk;
    let mut within = |done: usize, total: usize| {
        if big {
            eprintln!("  {done} of {total} runs of this generation");
        }
        !stop.load(Ordering::SeqCst)
    };
    let Some(results) = eval::evaluate_in_chunks(ev, &genomes, &plan, chunk, &mut within)? else {
        return Ok(None);
    };
    let comp = per_genome(&results, &plan, genomes.len());
    let steps = plan.len() as u64 * ev.setup().robot.steps as u64;
    Ok(Some((
        sets.iter()
            .zip(offsets)
            .map(|(set, o)| comp[o..o + set.len()].to_vec())
            .collect(),
        steps,
    )))
}

/// A generation's row: mean and worst over `costs`, the best's components.
fn gen_row(e: usize, g: u32, costs: &[f64], best_cost: f64, b: &[f64; 6]) -> GenRow {
    GenRow {
        evolution: e as u32,
        generation: g,
        best_cost,
        mean_cost: costs.iter().sum::<f64>() / costs.len() as f64,
        worst_cost: costs.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
        best_d_t: b[1],
        best_c_mean: b[2],
        best_p_passed: b[3],
        best_p_within_6m: b[4],
        best_mi_norm: b[5],
    }
}

/// What a generation of the active evolutions gives: robot-steps, and per
/// evolution the costs of its next population when they are known (the
/// pygmo variant; empty for the paper-text one).
type Stepped = Option<(u64, Vec<Vec<f64>>)>;

/// One generation of the paper-text GA: every individual (the elite too)
/// evaluated, the generation best recorded and kept as the elite.
fn paper_text_generation(
    state: &mut RunState,
    ev: &mut dyn Evaluator,
    g: u32,
    stop: &AtomicBool,
    active: Range<usize>,
) -> Result<Stepped> {
    let cfg = state.config.clone();
    let bounds = ctrnn::all_bounds();
    let keys = generation_keys(&cfg, state.evolutions.len(), g)[active.clone()].to_vec();
    let a0 = active.start;
    let sets: Vec<Vec<Vec<f32>>> = state.evolutions[active.clone()]
        .iter()
        .map(|s| s.population.clone())
        .collect();
    let Some((comp, steps)) = evaluate_sets_from(ev, &cfg, &sets, &keys, a0, stop)? else {
        return Ok(None);
    };
    for (i, st) in state.evolutions[active.clone()].iter_mut().enumerate() {
        let e = a0 + i;
        let c = &comp[i];
        let costs: Vec<f64> = c.iter().map(|v| v[0]).collect();
        let b = ga::best_index(&costs);
        st.rows.push(gen_row(e, g, &costs, costs[b], &c[b]));
        st.bests.push(BestEntry {
            evolution: e as u32,
            generation: g,
            cost: costs[b],
            genes: st.population[b].clone(),
        });
        let key = rng::derive_key(evo_key(&cfg, e as u32), TAG_GA);
        st.population = ga::next_generation(&cfg.ga, &st.population, &costs, &bounds, key, g);
    }
    Ok(Some((steps, vec![Vec::new(); active.len()])))
}

/// One generation of PyGMO's `sga` on a stochastic problem, with this
/// generation's seed s_g:
/// 1. the population and the best ever are (re-)evaluated on s_g (at
///    generation 0: the initial population, whose best becomes the best ever);
/// 2. selection, crossover and mutation make mu children from those costs;
/// 3. the children are evaluated on s_g (under CRN: the same starts, scenarios
///    and toroid draws as step 1, so the comparison with the best ever is
///    paired); a child strictly better than the best ever replaces it;
/// 4. the best ever replaces the worst child; that is the next population.
///
/// The generation's row and recorded best are the best ever after step 3
/// with its cost on s_g; mean and worst are the children's.
///
/// Islands: on the first generation after a migration, step 1 re-chooses
/// the best ever as the best of the population (migrants included) and
/// the best ever on s_g (see `super::islands`).
fn pygmo_generation(
    state: &mut RunState,
    ev: &mut dyn Evaluator,
    g: u32,
    stop: &AtomicBool,
    active: Range<usize>,
) -> Result<Stepped> {
    let cfg = state.config.clone();
    let bounds = ctrnn::all_bounds();
    let pop = cfg.ga.pop;
    let reselect = cfg.migration.is_some_and(|m| m.follows(g));
    let keys = generation_keys(&cfg, state.evolutions.len(), g)[active.clone()].to_vec();
    let a0 = active.start;
    let sets: Vec<Vec<Vec<f32>>> = state.evolutions[active.clone()]
        .iter()
        .map(|s| {
            let mut v = s.population.clone();
            v.extend(s.best_ever.clone());
            v
        })
        .collect();
    let Some((comp, steps_a)) = evaluate_sets_from(ev, &cfg, &sets, &keys, a0, stop)? else {
        return Ok(None);
    };
    let mut bests = Vec::new();
    let mut children = Vec::new();
    for (i, st) in state.evolutions[active.clone()].iter().enumerate() {
        let e = a0 + i;
        let costs: Vec<f64> = comp[i][..pop].iter().map(|v| v[0]).collect();
        let mut best = match &st.best_ever {
            Some(genes) => (
                ga::BestEver {
                    genes: genes.clone(),
                    cost: comp[i][pop][0],
                },
                comp[i][pop],
            ),
            None => {
                let b = ga::best_index(&costs);
                (
                    ga::BestEver {
                        genes: st.population[b].clone(),
                        cost: costs[b],
                    },
                    comp[i][b],
                )
            }
        };
        if reselect {
            let b = ga::best_index(&costs);
            if costs[b] < best.0.cost {
                best = (
                    ga::BestEver {
                        genes: st.population[b].clone(),
                        cost: costs[b],
                    },
                    comp[i][b],
                );
            }
        }
        bests.push(best);
        let key = rng::derive_key(evo_key(&cfg, e as u32), TAG_GA);
        children.push(ga::pygmo_offspring(
            &cfg.ga,
            &st.population,
            &costs,
            &bounds,
            key,
            g,
        ));
    }
    // the children on the same seed; without CRN every run has its own draws
    // anyway, from a key of their own
    let keys_b: Vec<u32> = if cfg.crn {
        keys
    } else {
        keys.iter()
            .map(|&k| rng::derive_key(k, TAG_CHILDREN))
            .collect()
    };
    let Some((comp_b, steps_b)) = evaluate_sets_from(ev, &cfg, &children, &keys_b, a0, stop)?
    else {
        return Ok(None);
    };
    let mut next_costs = Vec::with_capacity(active.len());
    for (i, (st, ch)) in state.evolutions[active.clone()]
        .iter_mut()
        .zip(children)
        .enumerate()
    {
        let e = a0 + i;
        let costs: Vec<f64> = comp_b[i].iter().map(|v| v[0]).collect();
        let (mut best, mut bcomp) = bests[i].clone();
        let (next, new_best) = ga::pygmo_reinsert(ch, &costs, &mut best);
        if let Some(k) = new_best {
            bcomp = comp_b[i][k];
        }
        // the next population's costs on s_g (the best ever in the worst slot)
        let mut nc = costs.clone();
        nc[ga::worst_index(&costs)] = best.cost;
        next_costs.push(nc);
        st.rows.push(gen_row(e, g, &costs, best.cost, &bcomp));
        st.bests.push(BestEntry {
            evolution: e as u32,
            generation: g,
            cost: best.cost,
            genes: best.genes.clone(),
        });
        st.population = next;
        st.best_ever = Some(best.genes);
    }
    Ok(Some((steps_a + steps_b, next_costs)))
}

/// Runs generations `state.next_generation..` in place. Writes a checkpoint
/// through `save` every `checkpoint_every` generations and when `stop` is
/// raised (then returns `Ok(false)`); `Ok(true)` when all generations are done.
/// Islands migrate on their schedule.
pub fn run_generations(
    state: &mut RunState,
    ev: &mut dyn Evaluator,
    stop: &AtomicBool,
    save: &mut dyn FnMut(&RunState) -> Result<()>,
    progress: Progress<'_>,
) -> Result<bool> {
    run_generations_on(state, ev, stop, save, progress, &transport::Solo)
}

/// [`run_generations`] on one rank of `t`: it steps its block of the
/// evolutions ([`islands::share`]), and after every generation every rank
/// holds every evolution's state ([`islands::after_generation`]). Every
/// rank calls `save` and `progress` alike (rank 0's write the files).
/// Under several ranks a generation is never cut short: a stop asked of
/// any rank ends every rank after the same generation.
pub fn run_generations_on(
    state: &mut RunState,
    ev: &mut dyn Evaluator,
    stop: &AtomicBool,
    save: &mut dyn FnMut(&RunState) -> Result<()>,
    progress: Progress<'_>,
    t: &dyn Transport,
) -> Result<bool> {
    let cfg = state.config.clone();
    let active = islands::share(state.evolutions.len(), t.rank(), t.size());
    let never = AtomicBool::new(false);
    let eval_stop = if t.size() > 1 { &never } else { stop };
    let mut spacing = Spacing::default();
    while (state.next_generation as usize) < cfg.ga.generations {
        let g = state.next_generation;
        let t0 = Instant::now();
        let done = match cfg.ga.variant {
            Variant::PaperText => paper_text_generation(state, ev, g, eval_stop, active.clone()),
            Variant::Pygmo => pygmo_generation(state, ev, g, eval_stop, active.clone()),
        };
        // a generation changes the state only once all its evaluations
        // succeeded: after a GPU failure (out of memory, a lost device) the
        // state is that of the generations before, which one process
        // checkpoints before it reports the failure
        let done = match done {
            Err(Error::Gpu(m)) if t.size() == 1 => {
                save(state)?;
                return Err(Error::Gpu(format!(
                    "{m} (generation {g}; the checkpoint holds the {g} generations before it)"
                )));
            }
            other => other?,
        };
        // stopped inside a huge generation: it is dropped, the checkpoint
        // keeps the state before it
        let Some((steps, costs)) = done else {
            save(state)?;
            return Ok(false);
        };
        let (steps, asked) = islands::after_generation(
            t,
            state,
            g,
            active.clone(),
            costs,
            steps,
            stop.load(Ordering::SeqCst),
        )?;
        state.robot_steps += steps;
        state.next_generation = g + 1;
        restart_stalled(state, ev, g)?;
        let rows = state.evolutions.iter().map(|e| &e.rows[g as usize]);
        let best = rows
            .clone()
            .map(|r| r.best_cost)
            .fold(f64::INFINITY, f64::min);
        let mean = rows.map(|r| r.mean_cost).sum::<f64>() / state.evolutions.len() as f64;
        progress(
            g + 1,
            cfg.ga.generations as u32,
            best,
            mean,
            steps as f64 / t0.elapsed().as_secs_f64(),
        );
        // one process also honours a Ctrl-C during `progress`; ranks keep
        // to what they agreed on
        let stopping = if t.size() > 1 {
            asked
        } else {
            stop.load(Ordering::SeqCst)
        };
        let last = state.next_generation as usize == cfg.ga.generations;
        if stopping
            || last
            || (state.next_generation.is_multiple_of(cfg.checkpoint_every) && spacing.due())
        {
            spacing.save(|| save(state))?;
        }
        if stopping {
            return Ok(false);
        }
    }
    Ok(true)
}

/// How much longer than a checkpoint took the run goes on before the
/// next one is written: a checkpoint due every `checkpoint_every`
/// generations is skipped while less than this many times the last one's
/// duration has passed since it ended, so checkpoints cost at most about
/// 2% of the run (a reproduction's 6 MB checkpoint of six evolutions cost
/// 4% of the evolution when written every 10 generations). The first due
/// checkpoint, one at Ctrl-C and the last are always written; what is
/// written is the same either way, and a resume from any checkpoint gives
/// the same results.
const CHECKPOINT_SPACING: f64 = 50.0;

/// When the last checkpoint ended and what it took.
#[derive(Default)]
struct Spacing {
    last: Option<(Instant, f64)>,
}

impl Spacing {
    /// Whether a checkpoint due by the generation count is written now.
    fn due(&self) -> bool {
        self.last
            .is_none_or(|(end, took)| end.elapsed().as_secs_f64() >= CHECKPOINT_SPACING * took)
    }

    /// Runs `save` and records its duration.
    fn save(&mut self, save: impl FnOnce() -> Result<()>) -> Result<()> {
        let t = Instant::now();
        save()?;
        self.last = Some((Instant::now(), t.elapsed().as_secs_f64()));
        Ok(())
    }
}

/// After generation `g`: when the run's restart rule checks here, every
/// evolution's best (the best ever, else the generation's best) runs on
/// the rule's fresh training runs (keyed by the evolution and `g`), and the
/// evolutions it finds stalled start again from a fresh random population
/// with no best ever (`super::restart`). Every rank runs every evolution's
/// check (a few runs each), so all decide alike without a message. The
/// check is not cut short by Ctrl-C (it is a fraction of a generation):
/// the checkpoint after generation `g` holds its outcome.
fn restart_stalled(state: &mut RunState, ev: &mut dyn Evaluator, g: u32) -> Result<()> {
    let cfg = state.config.clone();
    let Some(r) = cfg
        .restart()
        .filter(|r| r.checks_after(g, cfg.ga.generations))
    else {
        return Ok(());
    };
    let scen: Vec<u32> = (0..ev.setup().scenarios.len() as u32).collect();
    let mut genomes = Vec::new();
    let mut plan = RunPlan { runs: Vec::new() };
    for (e, st) in state.evolutions.iter().enumerate() {
        let best = st
            .best_ever
            .as_ref()
            .or(st.bests.last().map(|b| &b.genes))
            .expect("a generation has run");
        let key = rng::derive_key(rng::derive_key(evo_key(&cfg, e as u32), TAG_RESTART), g);
        plan.extend(
            RunPlan::round_robin(
                key,
                e as u32..e as u32 + 1,
                &scen,
                r.runs,
                StartMode::Random,
                &ev.setup().robot,
            )
            .with_streams_from(e * r.runs as usize),
        );
        genomes.extend(genomes_of([best])?);
    }
    let chunk = ev.batch_runs();
    let res = eval::evaluate_in_chunks(ev, &genomes, &plan, chunk, &mut |_, _| true)?
        .expect("never stopped");
    state.robot_steps += plan.len() as u64 * ev.setup().robot.steps as u64;
    let bounds = ctrnn::all_bounds();
    for (e, st) in state.evolutions.iter_mut().enumerate() {
        let ended = res[e * r.runs as usize..(e + 1) * r.runs as usize]
            .iter()
            .filter(|x| x.ended)
            .count();
        if r.stalled(ended) {
            let key = rng::derive_key(rng::derive_key(evo_key(&cfg, e as u32), TAG_RESTART_POP), g);
            st.population = ga::initial_population(cfg.ga.pop, &bounds, key);
            st.best_ever = None;
            st.restarts.push(g);
        }
    }
    Ok(())
}

/// What post-evaluation and test found for one evolution (its champion's
/// genes are those of its best of `champion_generation` in the run's state).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize, PartialEq)]
pub struct EvoResult {
    pub evolution: u32,
    pub seed: u64,
    /// Generation whose best won the post-evaluation.
    pub champion_generation: u32,
    /// Its mean cost over the post-evaluation runs.
    pub post_cost_mean: f64,
    pub post_runs: u32,
    /// With re-ranking (`post_rerank` > 0): the mean cost over
    /// `post_rerank_runs` fresh training runs that chose the champion among
    /// the best post-evaluated candidates (an unbiased estimate of its
    /// training cost); absent under the paper's rule.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub selection_cost_mean: Option<f64>,
    /// Generations after which the evolution restarted (`--restart-stalled`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub restarts: Vec<u32>,
    pub test_random: Summary,
    pub test_plume: Summary,
}

/// Post-evaluates every generation's best (all evolutions in one batch),
/// then tests each evolution's champion on the test scenario.
/// Stops with `Error::Interrupted` between chunks when `stop` is raised;
/// `progress(runs done, total)` reports both stages' runs.
pub fn post_and_test(
    state: &RunState,
    ev: &mut dyn Evaluator,
    test: &mut dyn Evaluator,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Vec<EvoResult>> {
    post_and_test_of(state, 0..state.evolutions.len(), ev, test, stop, progress)
}

/// [`post_and_test`] of evolutions `active` only (an MPI rank's block),
/// with the results they get in the whole batch: the post-evaluation
/// (`post_evaluate`), with `post_rerank` > 0 the re-ranking (`rerank`),
/// then the test (`test_champions`).
pub fn post_and_test_of(
    state: &RunState,
    active: Range<usize>,
    ev: &mut dyn Evaluator,
    test: &mut dyn Evaluator,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Vec<EvoResult>> {
    let cfg = &state.config;
    let test_total = 2 * active.len() * cfg.test_runs as usize;
    let rerank_total = active.len() * cfg.post_rerank as usize * cfg.post_rerank_runs as usize;
    let mut stages = Stages {
        done: 0,
        stop,
        progress,
    };
    let post = post_evaluate(state, &active, ev, &mut stages, rerank_total + test_total)?;
    let mut champions = post.champions(&active);
    if cfg.post_rerank > 0 {
        champions = rerank(state, &active, ev, &post, &mut stages, test_total)?;
    }
    let tres = test_champions(state, &active, test, &champions, &mut stages)?;
    let per = cfg.test_runs as usize;
    Ok(state.evolutions[active.clone()]
        .iter()
        .enumerate()
        .map(|(i, st)| {
            let e = active.start + i;
            let c = champions[i];
            let base = i * 2 * per;
            EvoResult {
                evolution: e as u32,
                seed: cfg.seed + e as u64,
                champion_generation: st.bests[c.best].generation,
                post_cost_mean: c.post_cost,
                post_runs: cfg.post_runs,
                selection_cost_mean: c.selection_cost,
                restarts: st.restarts.clone(),
                test_random: eval::summarize(&tres[base..base + per]),
                test_plume: eval::summarize(&tres[base + per..base + 2 * per]),
            }
        })
        .collect())
}

/// The stages of [`post_and_test_of`] in turn: the runs done so far, the
/// caller's progress report and its stop flag.
struct Stages<'a> {
    done: usize,
    stop: &'a AtomicBool,
    progress: &'a mut dyn FnMut(usize, usize),
}

impl Stages<'_> {
    /// Runs one stage's `plan` in chunks of `chunk` runs, reporting its
    /// runs after those done before, out of those plus `later` (the runs
    /// the stages after it will have); `Error::Interrupted` when stopped.
    fn run(
        &mut self,
        ev: &mut dyn Evaluator,
        genomes: &[Genome],
        plan: &RunPlan,
        chunk: usize,
        later: usize,
    ) -> Result<Vec<RunResult>> {
        let (before, total) = (self.done, self.done + plan.len() + later);
        let (progress, stop) = (&mut *self.progress, self.stop);
        let mut between = |done: usize, _: usize| {
            progress(before + done, total);
            !stop.load(Ordering::SeqCst)
        };
        let res = eval::evaluate_in_chunks(ev, genomes, plan, chunk, &mut between)?.ok_or_else(
            || {
                Error::Interrupted(
                    "Ctrl-C during post-evaluation; the evolution itself is complete and checkpointed: \
                     `gpuevo evolve --resume DIR` post-evaluates and tests again"
                        .into(),
                )
            },
        )?;
        self.done += res.len();
        Ok(res)
    }
}

/// An evolution's champion: its best of generation index `best`, the mean
/// cost of that best in the post-evaluation and, after re-ranking, its
/// mean cost over the re-ranking's runs.
#[derive(Clone, Copy)]
struct Champion {
    best: usize,
    post_cost: f64,
    selection_cost: Option<f64>,
}

/// What the post-evaluation ran and found.
struct PostEvaluation {
    /// The distinct genomes of every evolution's bests.
    genomes: Vec<Genome>,
    /// `slots[e][i]`: where best i of evolution e sits in `genomes`.
    slots: Vec<Vec<usize>>,
    /// Per genome, its mean cost components over its runs.
    comp: Vec<[f64; 6]>,
}

impl PostEvaluation {
    /// The paper's rule: each active evolution's best with the lowest
    /// post-evaluation cost.
    fn champions(&self, active: &Range<usize>) -> Vec<Champion> {
        self.slots[active.clone()]
            .iter()
            .map(|slot| {
                let costs: Vec<f64> = slot.iter().map(|&i| self.comp[i][0]).collect();
                let w = ga::best_index(&costs);
                Champion {
                    best: w,
                    post_cost: costs[w],
                    selection_cost: None,
                }
            })
            .collect()
    }
}

/// Post-evaluation: every generation's best of the active evolutions on
/// `post_runs` runs of the training scenarios, in one batch.
fn post_evaluate(
    state: &RunState,
    active: &Range<usize>,
    ev: &mut dyn Evaluator,
    stages: &mut Stages,
    later: usize,
) -> Result<PostEvaluation> {
    let cfg = &state.config;
    let scen: Vec<u32> = (0..ev.setup().scenarios.len() as u32).collect();
    let mut genomes = Vec::new();
    let mut plan = RunPlan { runs: Vec::new() };
    // slot[e][i]: where best i of evolution e sits in `genomes`. Under CRN
    // identical genomes get identical results, so each distinct genome of an
    // evolution is run once (the pygmo variant's best ever repeats a lot).
    let mut slots: Vec<Vec<usize>> = Vec::new();
    for (e, st) in state.evolutions.iter().enumerate() {
        let key = rng::derive_key(evo_key(cfg, e as u32), TAG_POST);
        let g0 = genomes.len();
        let mut slot = Vec::with_capacity(st.bests.len());
        let mut seen: std::collections::HashMap<Vec<u32>, usize> = Default::default();
        for b in &st.bests {
            if cfg.crn {
                let bits: Vec<u32> = b.genes.iter().map(|x| x.to_bits()).collect();
                if let Some(&i) = seen.get(&bits) {
                    slot.push(i);
                    continue;
                }
                seen.insert(bits, genomes.len());
            }
            slot.push(genomes.len());
            genomes.extend(genomes_of([&b.genes])?);
        }
        // every evolution's genomes are counted (so later ones keep their
        // places), only the active ones' runs are planned
        if active.contains(&e) {
            plan.extend(plan_for(
                cfg.crn,
                key,
                g0 as u32..genomes.len() as u32,
                &scen,
                cfg.post_runs,
                StartMode::Random,
                &ev.setup().robot,
                g0 * cfg.post_runs as usize,
            ));
        }
        slots.push(slot);
    }
    let chunk = ev.batch_runs();
    let res = stages.run(ev, &genomes, &plan, chunk, later)?;
    let comp = per_genome(&res, &plan, genomes.len());
    Ok(PostEvaluation {
        genomes,
        slots,
        comp,
    })
}

/// Re-ranking: the best `post_rerank` distinct candidates of each active
/// evolution run again on `post_rerank_runs` fresh training runs, and the
/// lowest of those costs picks the champion (the lowest of hundreds of
/// 30-run means is biased low by the noise: the winner's curse).
fn rerank(
    state: &RunState,
    active: &Range<usize>,
    ev: &mut dyn Evaluator,
    post: &PostEvaluation,
    stages: &mut Stages,
    later: usize,
) -> Result<Vec<Champion>> {
    let cfg = &state.config;
    let (k, rr) = (cfg.post_rerank as usize, cfg.post_rerank_runs);
    let scen: Vec<u32> = (0..ev.setup().scenarios.len() as u32).collect();
    let (comp, slots) = (&post.comp, &post.slots);
    let mut rgenomes = Vec::new();
    let mut rplan = RunPlan { runs: Vec::new() };
    let mut picks: Vec<Vec<usize>> = Vec::new();
    for e in active.clone() {
        let slot = &slots[e];
        let mut order: Vec<usize> = (0..slot.len()).collect();
        order.sort_by(|&a, &b| {
            comp[slot[a]][0]
                .total_cmp(&comp[slot[b]][0])
                .then(a.cmp(&b))
        });
        let mut seen = std::collections::HashSet::new();
        let pick: Vec<usize> = order
            .into_iter()
            .filter(|&w| seen.insert(slot[w]))
            .take(k)
            .collect();
        let g0 = rgenomes.len();
        rgenomes.extend(pick.iter().map(|&w| post.genomes[slot[w]].clone()));
        rplan.extend(plan_for(
            cfg.crn,
            rng::derive_key(evo_key(cfg, e as u32), TAG_RERANK),
            g0 as u32..(g0 + pick.len()) as u32,
            &scen,
            rr,
            StartMode::Random,
            &ev.setup().robot,
            e * k * rr as usize,
        ));
        picks.push(pick);
    }
    let rres = stages.run(ev, &rgenomes, &rplan, eval::CHUNK_RUNS, later)?;
    let rcomp = per_genome(&rres, &rplan, rgenomes.len());
    let mut g0 = 0;
    let mut champions = Vec::with_capacity(picks.len());
    for (i, pick) in picks.iter().enumerate() {
        let costs: Vec<f64> = (0..pick.len()).map(|j| rcomp[g0 + j][0]).collect();
        let j = ga::best_index(&costs);
        let w = pick[j];
        champions.push(Champion {
            best: w,
            post_cost: comp[slots[active.start + i][w]][0],
            selection_cost: Some(costs[j]),
        });
        g0 += pick.len();
    }
    Ok(champions)
}

/// The test: every active evolution's champion on `test_runs` random starts
/// and as many inside the plume of the test scenario, in one batch (per
/// evolution its random runs, then its plume runs).
fn test_champions(
    state: &RunState,
    active: &Range<usize>,
    test: &mut dyn Evaluator,
    champions: &[Champion],
    stages: &mut Stages,
) -> Result<Vec<RunResult>> {
    let cfg = &state.config;
    let champ_genomes = genomes_of(
        state.evolutions[active.clone()]
            .iter()
            .zip(champions)
            .map(|(st, c)| &st.bests[c.best].genes),
    )?;
    let mut tplan = RunPlan { runs: Vec::new() };
    let per = cfg.test_runs as usize;
    for (i, e) in active.clone().enumerate() {
        let k = evo_key(cfg, e as u32);
        for (j, (tag, mode)) in [
            (TAG_TEST_RANDOM, StartMode::Random),
            (TAG_TEST_PLUME, StartMode::Plume),
        ]
        .into_iter()
        .enumerate()
        {
            tplan.extend(
                RunPlan::round_robin(
                    rng::derive_key(k, tag),
                    i as u32..i as u32 + 1,
                    &[0],
                    cfg.test_runs,
                    mode,
                    &test.setup().robot,
                )
                .with_streams_from((2 * e + j) * per),
            );
        }
    }
    let chunk = test.batch_runs();
    stages.run(test, &champ_genomes, &tplan, chunk, 0)
}

/// Opens the training and test evaluators.
pub fn evaluators(
    cfg: &RunConfig,
    backend: &Backend,
    train: Vec<Scenario>,
    test: Scenario,
) -> Result<(Box<dyn Evaluator>, Box<dyn Evaluator>)> {
    let tr = eval::evaluator(backend, EvalSetup::new(&cfg.preset, train)?)?;
    let te = eval::evaluator(backend, EvalSetup::new(&cfg.preset, vec![test])?)?;
    Ok((tr, te))
}
