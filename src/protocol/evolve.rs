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
//!    runs (10 per training scenario for 30), the lowest mean cost wins, and
//!    the winner is tested on the test scenario with `test_runs` random
//!    starts and `test_runs` starts inside the plume.
//!
//! Evolution e depends only on seed + e and the backend, not on K.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use super::checkpoint::{BestEntry, Checkpoint, EvoState, GenRow};
use super::config::RunConfig;
use crate::cost::RunResult;
use crate::ctrnn::{self, Genome};
use crate::error::{Error, Result};
use crate::eval::{self, EvalSetup, Evaluator, RunPlan, StartMode, Summary};
use crate::ga;
use crate::gpu::Backend;
use crate::plume::Scenario;
use crate::rng;

const TAG_INIT: u32 = 0x1000_0001;
const TAG_GA: u32 = 0x1000_0002;
const TAG_EVAL: u32 = 0x1000_0003;
const TAG_POST: u32 = 0x1000_0004;
const TAG_TEST_RANDOM: u32 = 0x1000_0005;
const TAG_TEST_PLUME: u32 = 0x1000_0006;

/// Key of evolution e.
pub fn evo_key(cfg: &RunConfig, e: u32) -> u32 {
    rng::key_from_seed(cfg.seed.wrapping_add(e as u64))
}

/// The state before generation 0.
pub fn initial_checkpoint(cfg: &RunConfig) -> Checkpoint {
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
        })
        .collect();
    Checkpoint {
        next_generation: 0,
        config: cfg.clone(),
        evolutions,
        robot_steps: 0,
    }
}

/// Progress callback: (generation done, total, best cost of evolution 0, mean cost, robot-steps/s).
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

/// Runs generations `ck.next_generation..` in place. Writes a checkpoint
/// through `save` every `checkpoint_every` generations and when `stop` is
/// raised (then returns `Ok(false)`); `Ok(true)` when all generations are done.
pub fn run_generations(
    ck: &mut Checkpoint,
    ev: &mut dyn Evaluator,
    stop: &AtomicBool,
    save: &mut dyn FnMut(&Checkpoint) -> Result<()>,
    progress: Progress<'_>,
) -> Result<bool> {
    let cfg = ck.config.clone();
    let bounds = ctrnn::all_bounds();
    let pop = cfg.ga.pop;
    let scen: Vec<u32> = (0..ev.setup().scenarios.len() as u32).collect();
    while (ck.next_generation as usize) < cfg.ga.generations {
        let g = ck.next_generation;
        let t0 = Instant::now();
        let mut genomes = Vec::with_capacity(pop * ck.evolutions.len());
        let mut plan = RunPlan { runs: Vec::new() };
        for (e, st) in ck.evolutions.iter().enumerate() {
            let key = rng::derive_key(rng::derive_key(evo_key(&cfg, e as u32), TAG_EVAL), g);
            plan.extend(RunPlan::round_robin(
                key,
                (e * pop) as u32,
                pop as u32,
                &scen,
                cfg.runs,
                StartMode::Random,
                &ev.setup().robot,
            ));
            genomes.extend(genomes_of(&st.population)?);
        }
        // a huge generation runs in chunks: progress, and Ctrl-C between them
        // (the unfinished generation is then dropped; the checkpoint keeps
        // the previous one)
        let big = plan.len() > eval::CHUNK_RUNS;
        let mut within = |done: usize, total: usize| {
            if big {
                eprintln!("  generation {g}: {done} of {total} runs");
            }
            !stop.load(Ordering::SeqCst)
        };
        let results =
            match eval::evaluate_in_chunks(ev, &genomes, &plan, eval::CHUNK_RUNS, &mut within)? {
                Some(r) => r,
                None => {
                    save(ck)?;
                    return Ok(false);
                }
            };
        let comp = per_genome(&results, &plan, genomes.len());
        let steps = plan.len() as u64 * ev.setup().robot.steps as u64;
        ck.robot_steps += steps;
        for (e, st) in ck.evolutions.iter_mut().enumerate() {
            let c = &comp[e * pop..(e + 1) * pop];
            let costs: Vec<f64> = c.iter().map(|v| v[0]).collect();
            let b = ga::best_index(&costs);
            let n = costs.len() as f64;
            st.rows.push(GenRow {
                evolution: e as u32,
                generation: g,
                best_cost: costs[b],
                mean_cost: costs.iter().sum::<f64>() / n,
                worst_cost: costs.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
                best_d_t: c[b][1],
                best_c_mean: c[b][2],
                best_p_passed: c[b][3],
                best_p_within_6m: c[b][4],
                best_mi_norm: c[b][5],
            });
            st.bests.push(BestEntry {
                evolution: e as u32,
                generation: g,
                cost: costs[b],
                genes: st.population[b].clone(),
            });
            let key = rng::derive_key(evo_key(&cfg, e as u32), TAG_GA);
            st.population = ga::next_generation(&cfg.ga, &st.population, &costs, &bounds, key, g);
        }
        ck.next_generation = g + 1;
        let r0 = &ck.evolutions[0].rows[g as usize];
        progress(
            g + 1,
            cfg.ga.generations as u32,
            r0.best_cost,
            r0.mean_cost,
            steps as f64 / t0.elapsed().as_secs_f64(),
        );
        let stopping = stop.load(Ordering::SeqCst);
        if stopping
            || ck.next_generation.is_multiple_of(cfg.checkpoint_every)
            || ck.next_generation as usize == cfg.ga.generations
        {
            save(ck)?;
        }
        if stopping {
            return Ok(false);
        }
    }
    Ok(true)
}

/// What post-evaluation and test found for one evolution.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct EvoResult {
    pub evolution: u32,
    pub seed: u64,
    /// Generation whose best won the post-evaluation.
    pub champion_generation: u32,
    /// Its mean cost over the post-evaluation runs.
    pub post_cost_mean: f64,
    pub post_runs: u32,
    pub test_random: Summary,
    pub test_plume: Summary,
    #[serde(skip)]
    pub genes: Vec<f32>,
}

/// Post-evaluates every generation's best (all evolutions in one batch),
/// then tests each evolution's champion on the test scenario.
/// Stops with `Error::Interrupted` between chunks when `stop` is raised;
/// `progress(runs done, total)` reports both stages' runs.
pub fn post_and_test(
    ck: &Checkpoint,
    ev: &mut dyn Evaluator,
    test: &mut dyn Evaluator,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Vec<EvoResult>> {
    let cfg = &ck.config;
    let scen: Vec<u32> = (0..ev.setup().scenarios.len() as u32).collect();
    let mut genomes = Vec::new();
    let mut plan = RunPlan { runs: Vec::new() };
    let mut offsets = Vec::new();
    for (e, st) in ck.evolutions.iter().enumerate() {
        offsets.push(genomes.len());
        let key = rng::derive_key(evo_key(cfg, e as u32), TAG_POST);
        let n = st.bests.len() as u32;
        plan.extend(RunPlan::round_robin(
            key,
            genomes.len() as u32,
            n,
            &scen,
            cfg.post_runs,
            StartMode::Random,
            &ev.setup().robot,
        ));
        genomes.extend(genomes_of(st.bests.iter().map(|b| &b.genes))?);
    }
    let total_runs = plan.len() + 2 * ck.evolutions.len() * cfg.test_runs as usize;
    let interrupted = || {
        Error::Interrupted(
            "Ctrl-C during post-evaluation; the evolution itself is complete and checkpointed: \
             `gpuevo evolve --resume DIR` post-evaluates and tests again"
                .into(),
        )
    };
    let mut between = |done: usize, _: usize| {
        progress(done, total_runs);
        !stop.load(Ordering::SeqCst)
    };
    let res = eval::evaluate_in_chunks(ev, &genomes, &plan, eval::CHUNK_RUNS, &mut between)?
        .ok_or_else(interrupted)?;
    let post_done = res.len();
    let comp = per_genome(&res, &plan, genomes.len());
    let mut champions = Vec::new();
    for (e, st) in ck.evolutions.iter().enumerate() {
        let costs: Vec<f64> = comp[offsets[e]..offsets[e] + st.bests.len()]
            .iter()
            .map(|c| c[0])
            .collect();
        let w = ga::best_index(&costs);
        champions.push((w, costs[w]));
    }
    // test: every champion, random starts and inside the plume, one batch
    let champ_genomes = genomes_of(
        ck.evolutions
            .iter()
            .zip(&champions)
            .map(|(st, &(w, _))| &st.bests[w].genes),
    )?;
    let mut tplan = RunPlan { runs: Vec::new() };
    for e in 0..ck.evolutions.len() as u32 {
        let k = evo_key(cfg, e);
        tplan.extend(RunPlan::round_robin(
            rng::derive_key(k, TAG_TEST_RANDOM),
            e,
            1,
            &[0],
            cfg.test_runs,
            StartMode::Random,
            &test.setup().robot,
        ));
        tplan.extend(RunPlan::round_robin(
            rng::derive_key(k, TAG_TEST_PLUME),
            e,
            1,
            &[0],
            cfg.test_runs,
            StartMode::Plume,
            &test.setup().robot,
        ));
    }
    let mut between = |done: usize, _: usize| {
        progress(post_done + done, total_runs);
        !stop.load(Ordering::SeqCst)
    };
    let tres =
        eval::evaluate_in_chunks(test, &champ_genomes, &tplan, eval::CHUNK_RUNS, &mut between)?
            .ok_or_else(interrupted)?;
    let per = cfg.test_runs as usize;
    Ok(ck
        .evolutions
        .iter()
        .enumerate()
        .map(|(e, st)| {
            let (w, c) = champions[e];
            let base = e * 2 * per;
            EvoResult {
                evolution: e as u32,
                seed: cfg.seed + e as u64,
                champion_generation: st.bests[w].generation,
                post_cost_mean: c,
                post_runs: cfg.post_runs,
                test_random: eval::summarize(&tres[base..base + per]),
                test_plume: eval::summarize(&tres[base + per..base + 2 * per]),
                genes: st.bests[w].genes.clone(),
            }
        })
        .collect())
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
