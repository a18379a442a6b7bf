//! Optimisation of the hand-coded strategies' parameters with the same GA
//! (`ga`) on the same training scenarios as `evolve` (paper 2.5).
//!
//! The moth only follows plumes, so (as in the paper's comparison) its cost
//! is the mean final distance d_T from starts inside the plume (x in
//! [40, 60], y in [25, 55]); the FSMs search, follow and stay, so theirs is
//! by default P(d_T <= 6 m) from random starts, the number the paper reports
//! for them (mean d_T, which lost runs dominate, favours parameters that end
//! moderately close more often over ones that end at the source; the paper's
//! cost, Eq. 12, rewards the mean concentration too, and the FSMs do not
//! identify the source): see `Objective`. `runs` runs per individual spread over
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

/// What a strategy's parameters are optimised for (minimised, mean over runs).
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "kebab-case")]
#[value(rename_all = "kebab-case")]
pub enum Objective {
    /// The final distance to the source d_T (m).
    DT,
    /// The paper's cost (Eq. 12) with the preset's weights.
    Cost,
    /// 1 - P(d_T <= 6 m), the fraction of runs that do not end within the
    /// radius, with d_T / 1000 m added to break ties between equal counts.
    P,
}

impl Objective {
    /// One run's contribution.
    pub fn of(self, r: &crate::cost::RunResult) -> f64 {
        match self {
            Objective::DT => r.d_t,
            Objective::Cost => r.cost,
            Objective::P => (!r.ended) as u8 as f64 + r.d_t / 1000.0,
        }
    }
}

/// Mean objective and mean d_T of parameter vectors over a plan (genome
/// index = vector).
fn param_costs(
    setup: &EvalSetup,
    plan: &RunPlan,
    params: &[Vec<f32>],
    make: Maker<'_>,
    objective: Objective,
) -> (Vec<f64>, Vec<f64>) {
    let res = run_plan(setup, plan, &|spec| make(&params[spec.genome as usize]));
    let mut sum = vec![0f64; params.len()];
    let mut sum_d = vec![0f64; params.len()];
    let mut n = vec![0u32; params.len()];
    for (r, s) in res.iter().zip(&plan.runs) {
        sum[s.genome as usize] += objective.of(r);
        sum_d[s.genome as usize] += r.d_t;
        n[s.genome as usize] += 1;
    }
    let mean = |v: &[f64]| -> Vec<f64> {
        v.iter()
            .zip(&n)
            .map(|(s, n)| s / (*n).max(1) as f64)
            .collect()
    };
    (mean(&sum), mean(&sum_d))
}

/// The result of an optimisation: the winner, its post-evaluation mean
/// objective and mean d_T.
#[derive(Clone, Debug)]
pub struct Optimized {
    pub genes: Vec<f32>,
    pub objective: f64,
    pub d_t_mean: f64,
}

/// Optimises a controller's parameters (within `bounds`) with the GA for the
/// lowest mean `objective` from `start`, post-evaluating every generation's
/// best; returns the winner with its post-evaluation means.
#[allow(clippy::too_many_arguments)]
pub fn optimize_params(
    setup: &EvalSetup,
    bounds: &[(f32, f32)],
    make: Maker<'_>,
    start: StartMode,
    objective: Objective,
    gp: &GaParams,
    runs: u32,
    post_runs: u32,
    seed: u64,
    progress: &mut dyn FnMut(usize, f64),
) -> Optimized {
    let key = rng::key_from_seed(seed);
    let scen: Vec<u32> = (0..setup.scenarios.len() as u32).collect();
    let mut pop = ga::initial_population(gp.pop, bounds, rng::derive_key(key, 1));
    let mut bests = Vec::new();
    for g in 0..gp.generations {
        let k = rng::derive_key(rng::derive_key(key, 2), g as u32);
        let plan = RunPlan::round_robin(k, 0..pop.len() as u32, &scen, runs, start, &setup.robot);
        let (costs, _) = param_costs(setup, &plan, &pop, make, objective);
        let b = ga::best_index(&costs);
        bests.push(pop[b].clone());
        progress(g + 1, costs[b]);
        pop = ga::next_generation(gp, &pop, &costs, bounds, rng::derive_key(key, 3), g as u32);
    }
    let plan = RunPlan::round_robin(
        rng::derive_key(key, 4),
        0..bests.len() as u32,
        &scen,
        post_runs,
        start,
        &setup.robot,
    );
    let (post, post_d) = param_costs(setup, &plan, &bests, make, objective);
    let w = ga::best_index(&post);
    Optimized {
        genes: bests[w].clone(),
        objective: post[w],
        d_t_mean: post_d[w],
    }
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
    let o = optimize_params(
        setup,
        &BOUNDS,
        &make,
        StartMode::Plume,
        Objective::DT,
        gp,
        runs,
        post_runs,
        seed,
        progress,
    );
    (MothParams::from_genes(&o.genes), o.d_t_mean)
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
/// search, follow and stay) for `objective`.
#[allow(clippy::too_many_arguments)]
pub fn optimize_fsm(
    setup: &EvalSetup,
    fsm: StrategyKind,
    objective: Objective,
    gp: &GaParams,
    runs: u32,
    post_runs: u32,
    seed: u64,
    progress: &mut dyn FnMut(usize, f64),
) -> Optimized {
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
        objective,
        gp,
        runs,
        post_runs,
        seed,
        progress,
    )
}
