//! Optimisation of the hand-coded strategies' parameters with the same GA
//! (`ga`) on the same training scenarios as `evolve` (paper 2.5).
//!
//! The moth only follows plumes, so (as in the paper's comparison) its cost
//! is the mean final distance d_T from starts inside the plume (x in
//! [40, 60], y in [25, 55]); the FSMs search, follow and stay, so theirs is
//! the mean d_T from random starts. `runs` runs per individual spread over
//! the training scenarios, fresh starts every generation; every generation's
//! best is post-evaluated with `post_runs` runs and the lowest mean wins —
//! the same protocol as `evolve`.

use crate::eval::{EvalSetup, RunPlan, StartMode};
use crate::ga::{self, GaParams};
use crate::rng;
use crate::strategies::fsm::{FsmHigh, FsmHighParams, FsmLow, FsmLowParams};
use crate::strategies::moth::{Moth, MothParams, BOUNDS};
use crate::strategies::params::{fsm_bounds, MothBody, MothFile};
use crate::strategies::{run_plan, Controller, StrategyKind};

/// What one optimisation runs: GA generations, runs per individual per
/// generation, post-evaluation runs of each generation's best, seed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OptimizeSettings {
    pub generations: u32,
    pub runs: u32,
    pub post_runs: u32,
    pub seed: u64,
}

impl OptimizeSettings {
    /// The GA's parameters: the paper's, for `generations` generations.
    pub fn ga(&self) -> GaParams {
        GaParams {
            generations: self.generations as usize,
            ..Default::default()
        }
    }
}

/// The defaults of `gpuevo moth optimize` and `gpuevo fsm optimize` (and of
/// the moth `compare` and `reproduce` optimise).
pub const OPTIMIZE_DEFAULTS: OptimizeSettings = OptimizeSettings {
    generations: 400,
    runs: 6,
    post_runs: 30,
    seed: 1,
};

/// Builds a controller from a parameter vector.
pub type Maker<'a> = &'a (dyn Fn(&[f32]) -> Box<dyn Controller> + Sync);

/// Mean d_T of parameter vectors over a plan (genome index = vector).
fn param_costs(
    setup: &EvalSetup,
    plan: &RunPlan,
    params: &[Vec<f32>],
    make: Maker<'_>,
) -> Vec<f64> {
    let res = run_plan(setup, plan, &|spec| make(&params[spec.genome as usize]));
    let mut sum = vec![0f64; params.len()];
    let mut n = vec![0u32; params.len()];
    for (r, s) in res.iter().zip(&plan.runs) {
        sum[s.genome as usize] += r.d_t;
        n[s.genome as usize] += 1;
    }
    sum.iter()
        .zip(n)
        .map(|(s, n)| s / n.max(1) as f64)
        .collect()
}

/// Optimises a controller's parameters (within `bounds`) with the GA for the
/// lowest mean final distance from `start`, post-evaluating every
/// generation's best; returns the winner and its post-evaluation mean d_T.
#[allow(clippy::too_many_arguments)]
pub fn optimize_params(
    setup: &EvalSetup,
    bounds: &[(f32, f32)],
    make: Maker<'_>,
    start: StartMode,
    gp: &GaParams,
    runs: u32,
    post_runs: u32,
    seed: u64,
    progress: &mut dyn FnMut(usize, f64),
) -> (Vec<f32>, f64) {
    let key = rng::key_from_seed(seed);
    let scen: Vec<u32> = (0..setup.scenarios.len() as u32).collect();
    let mut pop = ga::initial_population(gp.pop, bounds, rng::derive_key(key, 1));
    let mut bests = Vec::new();
    for g in 0..gp.generations {
        let k = rng::derive_key(rng::derive_key(key, 2), g as u32);
        let plan = RunPlan::round_robin(k, 0, pop.len() as u32, &scen, runs, start, &setup.robot);
        let costs = param_costs(setup, &plan, &pop, make);
        let b = ga::best_index(&costs);
        bests.push(pop[b].clone());
        progress(g + 1, costs[b]);
        pop = ga::next_generation(gp, &pop, &costs, bounds, rng::derive_key(key, 3), g as u32);
    }
    let plan = RunPlan::round_robin(
        rng::derive_key(key, 4),
        0,
        bests.len() as u32,
        &scen,
        post_runs,
        start,
        &setup.robot,
    );
    let post = param_costs(setup, &plan, &bests, make);
    let w = ga::best_index(&post);
    (bests[w].clone(), post[w])
}

/// Optimises the moth's parameters (from plume starts: the moth only follows
/// plumes); returns them and their post-evaluation mean d_T.
pub fn optimize_moth(
    setup: &EvalSetup,
    gp: &GaParams,
    runs: u32,
    post_runs: u32,
    seed: u64,
    progress: &mut dyn FnMut(usize, f64),
) -> (MothParams, f64) {
    let make = |g: &[f32]| Box::new(Moth::new(MothParams::from_genes(g))) as Box<dyn Controller>;
    let (g, d) = optimize_params(
        setup,
        &BOUNDS,
        &make,
        StartMode::Plume,
        gp,
        runs,
        post_runs,
        seed,
        progress,
    );
    (MothParams::from_genes(&g), d)
}

/// The moth optimised on the training scenarios of `setup` (preset
/// `preset`) with `s`, as its parameter file.
pub fn moth_file(
    setup: &EvalSetup,
    preset: &str,
    s: &OptimizeSettings,
    progress: &mut dyn FnMut(usize, f64),
) -> MothFile {
    let (params, d) = optimize_moth(setup, &s.ga(), s.runs, s.post_runs, s.seed, progress);
    MothFile::new(
        preset,
        MothBody { params },
        d,
        s.generations as usize,
        s.seed,
    )
}

/// Optimises the preset's FSM parameters (from random starts: the FSMs
/// search, follow and stay); returns the genes and their post-evaluation mean d_T.
#[allow(clippy::too_many_arguments)]
pub fn optimize_fsm(
    setup: &EvalSetup,
    fsm: StrategyKind,
    gp: &GaParams,
    runs: u32,
    post_runs: u32,
    seed: u64,
    progress: &mut dyn FnMut(usize, f64),
) -> (Vec<f32>, f64) {
    let high = fsm == StrategyKind::FsmHigh;
    let bounds = fsm_bounds(fsm).expect("an FSM");
    let make = move |g: &[f32]| -> Box<dyn Controller> {
        if high {
            Box::new(FsmHigh::new(FsmHighParams::from_genes(g)))
        } else {
            Box::new(FsmLow::new(FsmLowParams::from_genes(g)))
        }
    };
    optimize_params(
        setup,
        bounds,
        &make,
        StartMode::Random,
        gp,
        runs,
        post_runs,
        seed,
        progress,
    )
}
