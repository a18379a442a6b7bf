//! The comparison of paper 3.2 / 4.2: an evolved champion against the
//! optimised silkworm moth (`experiments::optimize`) and the preset's FSM on the
//! test scenario, with the same starts for every strategy, and a
//! single-sided bootstrap test. Each row records what ran it (`ran_on`:
//! the CTRNN on the evaluator of the chosen backend, the moth and FSM on
//! the scalar CPU runner), and [`Comparison::json`] is the one document of
//! `compare --json` and of `reproduce`'s `compare.json`.

use serde::Serialize;

use crate::paper::Distances;
use crate::provenance::Provenance;

use crate::cost::RunResult;
use crate::eval::{self, Evaluator, RunPlan, StartMode};
use crate::rng;
use crate::strategies::moth::{Moth, MothParams};
use crate::strategies::runner::SCALAR_RUNNER;
use crate::strategies::{run_plan, Controller, Strategy, StrategyKind};

/// One row of the comparison table.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    pub strategy: StrategyKind,
    pub start: StartMode,
    /// d_T (m) and P(d_T <= 6 m).
    #[serde(flatten)]
    pub dist: Distances,
    pub runs: usize,
    /// What ran the strategy: the evaluator's description for the CTRNN,
    /// `strategies::runner::SCALAR_RUNNER` for the moth and the FSM.
    pub ran_on: String,
}

fn row(strategy: StrategyKind, start: StartMode, r: &[RunResult], ran_on: &str) -> Row {
    let s = eval::summarize(r);
    Row {
        strategy,
        start,
        dist: s.distances(),
        runs: s.runs,
        ran_on: ran_on.into(),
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

#[derive(Clone, Debug, Serialize)]
pub struct Comparison {
    pub preset: String,
    pub rows: Vec<Row>,
    pub p_value_ctrnn_vs_moth: f64,
    pub moth: MothParams,
    pub bootstrap_resamples: usize,
    /// Every run of every row (for `--save-runs` and the CDF plot).
    #[serde(skip)]
    pub runs: Vec<RunRecord>,
}

/// One run of the comparison.
#[derive(Clone, Debug)]
pub struct RunRecord {
    pub strategy: StrategyKind,
    pub start: StartMode,
    pub spec: crate::eval::RunSpec,
    pub result: RunResult,
}

impl Comparison {
    /// The comparison as JSON with the provenance of its run under
    /// `provenance` (`backend` ran the CTRNN; each row says what ran it).
    pub fn json(&self, backend: &str, adapter: &str) -> serde_json::Value {
        crate::table::with_provenance(self, &Provenance::now(backend, adapter))
    }

    /// The comparison as `gpuevo compare` prints it: a row per strategy and
    /// start kind, then the bootstrap.
    pub fn text(&self, test_seed: u64, runs: u32) -> String {
        let mut s = format!(
            "test scenario (seed {test_seed}), {runs} runs each; preset {}\n{:<10} {:<7} {:>18} {:>14}\n",
            self.preset, "strategy", "start", "d_T mean (+-std)", "P(d_T <= 6 m)"
        );
        for r in &self.rows {
            s += &format!(
                "{:<10} {:<7} {:>9.2} (+-{:>5.2}) {:>14.3}\n",
                r.strategy, r.start, r.dist.d_t_mean, r.dist.d_t_std, r.dist.p_within_6m
            );
        }
        s + &format!(
            "single-sided bootstrap ({} resamples), CTRNN closer than moth from plume starts: p = {:.4}\n",
            self.bootstrap_resamples, self.p_value_ctrnn_vs_moth
        )
    }

    /// The per-run CSV (`eval::RUNS_CSV_HEADER`; scenario = the test seed).
    pub fn runs_csv(&self, test_seed: u64) -> String {
        let mut s = String::from(crate::eval::RUNS_CSV_HEADER);
        for r in &self.runs {
            s += &crate::eval::runs_csv_line(r.strategy.name(), test_seed, &r.spec, &r.result);
        }
        s
    }

    /// The empirical CDF of d_T per strategy and start kind, as a figure.
    pub fn write_cdf_png(&self, path: &std::path::Path) -> crate::error::Result<()> {
        use crate::figures::{Series, PALETTE};
        let series: Vec<Series> = self
            .rows
            .iter()
            .enumerate()
            .map(|(i, row)| {
                let d: Vec<f64> = self
                    .runs
                    .iter()
                    .filter(|r| r.strategy == row.strategy && r.start == row.start)
                    .map(|r| r.result.d_t)
                    .collect();
                Series {
                    label: format!(
                        "{} from {} starts: P(d_T <= 6 m) = {:.3}",
                        row.strategy, row.start, row.dist.p_within_6m
                    ),
                    color: PALETTE[i % PALETTE.len()],
                    points: crate::figures::cdf(&d),
                }
            })
            .collect();
        crate::figures::line_plot(
            &format!("{}: final distance on the test scenario", self.preset),
            "final distance to the source d_T (m)",
            "fraction of runs with d_T <= x",
            &series,
            path,
        )
    }
}

/// Runs the comparison on the test scenario (`test` evaluator for the
/// CTRNN; its setup for the hand-coded strategies) with FSM `fsm`.
#[allow(clippy::too_many_arguments)]
pub fn compare(
    preset: &str,
    fsm_kind: StrategyKind,
    champion: &crate::ctrnn::Genome,
    moth: MothParams,
    test: &mut dyn Evaluator,
    runs: u32,
    seed: u64,
    fsm_genes: Option<Vec<f32>>,
) -> crate::error::Result<Comparison> {
    let setup = test.setup().clone();
    let ctrnn_on = test.describe();
    let key = rng::key_from_seed(seed);
    let mut rows = Vec::new();
    let mut records = Vec::new();
    let fsm = Strategy::fsm(fsm_kind, fsm_genes.as_deref());
    let mut ctrnn_plume = Vec::new();
    let mut moth_plume = Vec::new();
    for (i, start) in [StartMode::Plume, StartMode::Random]
        .into_iter()
        .enumerate()
    {
        // the same starts for every strategy
        let plan = RunPlan::single(rng::derive_key(key, i as u32), runs, start, &setup.robot);
        let rc = test.evaluate(std::slice::from_ref(champion), &plan)?;
        rows.push(row(StrategyKind::Ctrnn, start, &rc, &ctrnn_on));
        let mut keep = |strategy: StrategyKind, res: &[RunResult]| {
            records.extend(plan.runs.iter().zip(res).map(|(spec, result)| RunRecord {
                strategy,
                start,
                spec: *spec,
                result: *result,
            }))
        };
        keep(StrategyKind::Ctrnn, &rc);
        if start == StartMode::Plume {
            let rm = run_plan(&setup, &plan, &|_| {
                Box::new(Moth::new(moth)) as Box<dyn Controller>
            });
            rows.push(row(StrategyKind::Moth, start, &rm, SCALAR_RUNNER));
            keep(StrategyKind::Moth, &rm);
            ctrnn_plume = rc.iter().map(|r| r.d_t).collect();
            moth_plume = rm.iter().map(|r| r.d_t).collect();
        }
        let rf = run_plan(&setup, &plan, &|_| fsm.controller(&setup));
        rows.push(row(fsm_kind, start, &rf, SCALAR_RUNNER));
        keep(fsm_kind, &rf);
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
        runs: records,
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
