//! Benchmarks of paper 2.5 / 3.2 / 4.2: the silkworm moth optimised by the
//! same GA on the same training scenarios, the FSMs, and the comparison
//! with an evolved champion on the test scenario, with a single-sided
//! bootstrap test.
//!
//! Moth optimisation: the moth only follows plumes, so (as in the paper's
//! comparison) its cost is the mean final distance d_T from starts inside
//! the plume (x in [40, 60], y in [25, 55]), `runs` runs per individual
//! spread over the training scenarios, fresh starts every generation; every
//! generation's best is post-evaluated with `post_runs` runs and the lowest
//! mean wins — the same protocol as `evolve`.

use serde::Serialize;

use crate::cost::RunResult;
use crate::eval::{self, EvalSetup, Evaluator, RunPlan, StartMode};
use crate::ga::{self, GaParams};
use crate::rng;
use crate::strategies::fsm::{FsmHigh, FsmHighParams, FsmLow, FsmLowParams};
use crate::strategies::moth::{Moth, MothParams, BOUNDS};
use crate::strategies::{run_plan, Controller};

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

/// One row of the comparison table.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    pub strategy: String,
    pub start: String,
    #[serde(rename = "d_T_mean")]
    pub d_t_mean: f64,
    #[serde(rename = "d_T_std")]
    pub d_t_std: f64,
    pub p_within_6m: f64,
    pub runs: usize,
}

fn row(strategy: &str, start: StartMode, r: &[RunResult]) -> Row {
    let s = eval::summarize(r);
    Row {
        strategy: strategy.into(),
        start: match start {
            StartMode::Random => "random".into(),
            StartMode::Plume => "plume".into(),
        },
        d_t_mean: s.d_t_mean,
        d_t_std: s.d_t_std,
        p_within_6m: s.p_within_6m,
        runs: s.runs,
    }
}

/// Single-sided bootstrap test (Efron & Tibshirani) of H0: mean(a) >= mean(b)
/// against H1: mean(a) < mean(b) (a is better: smaller distances). Both
/// samples are shifted to the pooled mean (so H0 holds), resampled with
/// replacement `resamples` times; p = the fraction of resamples whose mean
/// difference b - a is at least the observed one.
pub fn bootstrap_p(a: &[f64], b: &[f64], resamples: usize, key: u32) -> f64 {
    let ma = a.iter().sum::<f64>() / a.len() as f64;
    let mb = b.iter().sum::<f64>() / b.len() as f64;
    let pooled = (a.iter().sum::<f64>() + b.iter().sum::<f64>()) / (a.len() + b.len()) as f64;
    let a0: Vec<f64> = a.iter().map(|x| x - ma + pooled).collect();
    let b0: Vec<f64> = b.iter().map(|x| x - mb + pooled).collect();
    let observed = mb - ma;
    let mut d = rng::Draws::new(key, 0xb007);
    let mut count = 0usize;
    for _ in 0..resamples {
        let sa: f64 = (0..a0.len()).map(|_| a0[d.below(a0.len())]).sum::<f64>() / a0.len() as f64;
        let sb: f64 = (0..b0.len()).map(|_| b0[d.below(b0.len())]).sum::<f64>() / b0.len() as f64;
        if sb - sa >= observed {
            count += 1;
        }
    }
    (count as f64 + 1.0) / (resamples as f64 + 1.0)
}

/// Builds a fresh controller.
pub type Factory = Box<dyn Fn() -> Box<dyn Controller> + Sync>;

/// The preset's FSM (with `genes`, or its defaults) as a controller factory.
pub fn fsm_for(preset: &str, genes: Option<Vec<f32>>) -> (&'static str, Factory) {
    if preset == "high" {
        let p = genes
            .map(|g| FsmHighParams::from_genes(&g))
            .unwrap_or_default();
        (
            "fsm-high",
            Box::new(move || Box::new(FsmHigh::new(p)) as Box<dyn Controller>),
        )
    } else {
        let p = genes
            .map(|g| FsmLowParams::from_genes(&g))
            .unwrap_or_default();
        (
            "fsm-low",
            Box::new(move || Box::new(FsmLow::new(p)) as Box<dyn Controller>),
        )
    }
}

/// Optimises the preset's FSM parameters (from random starts: the FSMs
/// search, follow and stay); returns the genes and their post-evaluation mean d_T.
pub fn optimize_fsm(
    setup: &EvalSetup,
    preset: &str,
    gp: &GaParams,
    runs: u32,
    post_runs: u32,
    seed: u64,
    progress: &mut dyn FnMut(usize, f64),
) -> (Vec<f32>, f64) {
    let high = preset == "high";
    let bounds: &[(f32, f32)] = if high {
        &FsmHighParams::BOUNDS
    } else {
        &FsmLowParams::BOUNDS
    };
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

#[derive(Clone, Debug, Serialize)]
pub struct Comparison {
    pub preset: String,
    pub rows: Vec<Row>,
    pub p_value_ctrnn_vs_moth: f64,
    pub moth: MothParams,
    pub bootstrap_resamples: usize,
}

/// Runs the comparison on the test scenario (`test` evaluator for the
/// CTRNN; `setup` with the test scenario for the hand-coded strategies).
pub fn compare(
    preset: &str,
    champion: &crate::ctrnn::Genome,
    moth: MothParams,
    test: &mut dyn Evaluator,
    runs: u32,
    seed: u64,
    fsm_genes: Option<Vec<f32>>,
) -> crate::error::Result<Comparison> {
    let setup = test.setup().clone();
    let key = rng::key_from_seed(seed);
    let mut rows = Vec::new();
    let (fsm_name, fsm) = fsm_for(preset, fsm_genes);
    let mut ctrnn_plume = Vec::new();
    let mut moth_plume = Vec::new();
    for (i, start) in [StartMode::Plume, StartMode::Random]
        .into_iter()
        .enumerate()
    {
        // the same starts for every strategy
        let plan = RunPlan::round_robin(
            rng::derive_key(key, i as u32),
            0,
            1,
            &[0],
            runs,
            start,
            &setup.robot,
        );
        let rc = test.evaluate(std::slice::from_ref(champion), &plan)?;
        rows.push(row("ctrnn", start, &rc));
        if start == StartMode::Plume {
            let rm = run_plan(&setup, &plan, &|_| {
                Box::new(Moth::new(moth)) as Box<dyn Controller>
            });
            rows.push(row("moth", start, &rm));
            ctrnn_plume = rc.iter().map(|r| r.d_t).collect();
            moth_plume = rm.iter().map(|r| r.d_t).collect();
        }
        let rf = run_plan(&setup, &plan, &|_| fsm());
        rows.push(row(fsm_name, start, &rf));
    }
    let resamples = 10_000;
    let p = bootstrap_p(
        &ctrnn_plume,
        &moth_plume,
        resamples,
        rng::derive_key(key, 9),
    );
    Ok(Comparison {
        preset: preset.into(),
        rows,
        p_value_ctrnn_vs_moth: p,
        moth,
        bootstrap_resamples: resamples,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bootstrap_detects_a_real_difference_and_not_a_null_one() {
        let mut d = rng::Draws::new(5, 0);
        let a: Vec<f64> = (0..300).map(|_| 5.0 + 3.0 * d.normal()).collect();
        let b: Vec<f64> = (0..300).map(|_| 7.0 + 3.0 * d.normal()).collect();
        let p = bootstrap_p(&a, &b, 5000, 1);
        assert!(p < 0.001, "clear difference, p = {p}");
        // calibration under H0: about 5% of null datasets reject at 0.05
        let mut rejections = 0;
        let trials = 200;
        for t in 0..trials {
            let x: Vec<f64> = (0..60).map(|_| 5.0 + 3.0 * d.normal()).collect();
            let y: Vec<f64> = (0..60).map(|_| 5.0 + 3.0 * d.normal()).collect();
            if bootstrap_p(&x, &y, 400, 100 + t) < 0.05 {
                rejections += 1;
            }
        }
        let rate = rejections as f64 / trials as f64;
        assert!((0.01..=0.11).contains(&rate), "type I error rate {rate}");
        let p_rev = bootstrap_p(&b, &a, 5000, 1);
        assert!(p_rev > 0.9, "a worse than b: p = {p_rev}");
        assert_eq!(p, bootstrap_p(&a, &b, 5000, 1), "seeded");
    }
}
