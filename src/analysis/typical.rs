//! Which runs the single-run tests use. The paper ran several of its tests
//! (Figs. 6, 13-15, 17, 24-26, the sensor replacements, the correlations)
//! on one run of its robot; here they run on a successful run chosen by a
//! stated rule, and on many successful runs, so that one lucky run cannot
//! carry a conclusion.
//!
//! **The rule.** `candidates` random starts (paper 2.4's box, drawn from
//! the analysis seed's key, run i from `(key, i)` with toroid stream i) on
//! scenario 0 of the set (the test scenario by default); the successes are
//! the runs that end within 6 m of the source (d_T <= 6 m at t = T). The
//! **typical run** is the success whose d_T is closest to the median d_T of
//! all successes (ties: the earliest start). The **pool** is the first
//! `max_pool` successes in start order. Where no candidate succeeds (a
//! poor controller), [`Successes::nearest`] is the run that ends nearest
//! the source, flagged as such, and the pool is empty. [`Runs`]: those
//! runs recorded step by step.

use serde::Serialize;

use crate::cost::RunResult;
use crate::eval::{EvalSetup, RunPlan, RunSpec, StartMode};
use crate::strategies::{run_all, Env, MakeController, Step};

/// Candidate starts of the rule (and of `gpuevo trace --typical`).
pub const CANDIDATES: u32 = 200;
/// Successful runs the distributions use.
pub const POOL: usize = 100;

/// The stated rule, for reports.
pub const RULE: &str = "the success (d_T <= 6 m at t = T) whose d_T is closest to the median d_T \
of the successes among the first 200 random starts of the analysis seed (ties: the earliest start)";

#[derive(Clone, Debug, Serialize)]
pub struct Successes {
    /// Starts tried.
    pub candidates: u32,
    /// Successes among them.
    pub successes: usize,
    /// Median d_T of the successes (m).
    #[serde(rename = "median_d_T")]
    pub median_d_t: Option<f64>,
    /// Index of the typical run among the candidates (its start is run
    /// `typical` of the key).
    pub typical: Option<u32>,
    #[serde(skip)]
    pub typical_spec: Option<RunSpec>,
    #[serde(skip)]
    pub typical_result: Option<RunResult>,
    /// Index of the run that ends nearest the source (ties: the earliest).
    pub nearest: Option<u32>,
    #[serde(skip)]
    pub nearest_spec: Option<RunSpec>,
    /// Candidate indices of the pool (the first successes).
    pub pool: Vec<u32>,
    #[serde(skip)]
    pub pool_specs: Vec<RunSpec>,
}

/// The candidate starts of key `key` on scenario `scenario`.
pub fn candidates(setup: &EvalSetup, key: u32, n: u32, scenario: u32) -> RunPlan {
    RunPlan::round_robin(key, 0..1, &[scenario], n, StartMode::Random, &setup.robot)
}

/// Applies the rule to finished candidate runs (in start order).
pub fn choose(plan: &RunPlan, results: &[RunResult], max_pool: usize) -> Successes {
    let ok: Vec<usize> = (0..results.len()).filter(|&i| results[i].ended).collect();
    let mut d: Vec<f64> = ok.iter().map(|&i| results[i].d_t).collect();
    d.sort_by(|a, b| a.total_cmp(b));
    let median = (!d.is_empty()).then(|| {
        let n = d.len();
        if n % 2 == 1 {
            d[n / 2]
        } else {
            0.5 * (d[n / 2 - 1] + d[n / 2])
        }
    });
    let typical = median.and_then(|m| {
        ok.iter().copied().min_by(|&a, &b| {
            (results[a].d_t - m)
                .abs()
                .total_cmp(&(results[b].d_t - m).abs())
                .then(a.cmp(&b))
        })
    });
    let pool: Vec<usize> = ok.iter().copied().take(max_pool).collect();
    let nearest = (0..results.len())
        .min_by(|&a, &b| results[a].d_t.total_cmp(&results[b].d_t).then(a.cmp(&b)));
    Successes {
        candidates: results.len() as u32,
        successes: ok.len(),
        median_d_t: median,
        typical: typical.map(|i| i as u32),
        typical_spec: typical.map(|i| plan.runs[i]),
        typical_result: typical.map(|i| results[i]),
        nearest: nearest.map(|i| i as u32),
        nearest_spec: nearest.map(|i| plan.runs[i]),
        pool: pool.iter().map(|&i| i as u32).collect(),
        pool_specs: pool.iter().map(|&i| plan.runs[i]).collect(),
    }
}

/// Runs the candidates of `key` in the standard world and applies the rule.
pub fn successes(
    setup: &EvalSetup,
    make: MakeController,
    key: u32,
    n: u32,
    scenario: u32,
    max_pool: usize,
) -> Successes {
    let plan = candidates(setup, key, n, scenario);
    let res: Vec<RunResult> = run_all(setup, &plan.runs, make, &Env::standard(), false)
        .into_iter()
        .map(|r| r.0)
        .collect();
    choose(&plan, &res, max_pool)
}

/// The typical run(s) and the pool, recorded step by step in the standard
/// world: what the correlations and the o4 histograms read.
pub struct Runs {
    pub typical: Vec<(RunResult, Vec<Step>)>,
    pub pool: Vec<(RunResult, Vec<Step>)>,
}

impl Runs {
    /// Runs `typical` and `pool` with a record of every step.
    pub fn record(
        setup: &EvalSetup,
        make: MakeController,
        typical: &[RunSpec],
        pool: &[RunSpec],
    ) -> Runs {
        let env = Env::standard();
        Runs {
            typical: run_all(setup, typical, make, &env, true),
            pool: run_all(setup, pool, make, &env, true),
        }
    }
}

impl Successes {
    /// One line for a log: the typical run's index, the successes, their
    /// median d_T and the pool.
    pub fn describe(&self) -> String {
        let pool = if self.pool.is_empty() {
            String::new()
        } else {
            format!("; pool: the first {} successes", self.pool.len())
        };
        format!(
            "typical run: start {} of {} ({} successes, median d_T {}){pool}",
            self.typical.map_or("-".into(), |i| i.to_string()),
            self.candidates,
            self.successes,
            self.median_d_t.map_or("-".into(), |m| format!("{m:.2} m")),
        )
    }

    /// The typical run's spec, or an error saying that none succeeded.
    pub fn typical_or_err(&self) -> crate::error::Result<RunSpec> {
        self.typical_spec.ok_or_else(|| {
            crate::Error::Input(format!(
                "none of the {} candidate starts ends within 6 m of the source: there is no \
                 typical successful run (try another --seed, or a start with --start / --start-seed)",
                self.candidates
            ))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r(d_t: f64) -> RunResult {
        RunResult {
            cost: 0.0,
            d_t,
            c_mean: 0.0,
            passed: d_t <= 6.0,
            ended: d_t <= 6.0,
            mi_norm: 0.0,
        }
    }

    #[test]
    fn the_typical_run_is_the_success_closest_to_the_median() {
        let plan = RunPlan {
            runs: (0..6)
                .map(|i| RunSpec {
                    key: 1,
                    genome: 0,
                    scenario: 0,
                    x0: i as f32,
                    y0: 0.0,
                    psi0: 0.0,
                    stream: i,
                })
                .collect(),
        };
        // successes 1.0, 5.0, 2.0, 2.6 (median 2.3); failures 30, 9
        let res = [r(1.0), r(30.0), r(5.0), r(2.0), r(9.0), r(2.6)];
        let s = choose(&plan, &res, 3);
        assert_eq!(s.successes, 4);
        assert!((s.median_d_t.unwrap() - 2.3).abs() < 1e-12);
        // 2.0 and 2.6 are both 0.3 away: the earlier start wins
        assert_eq!(s.typical, Some(3));
        assert_eq!(s.typical_spec.unwrap().x0, 3.0);
        assert_eq!(s.pool, vec![0, 2, 3]);
        let none = choose(&plan, &[r(9.0), r(8.0), r(30.0), r(8.0), r(9.0), r(7.5)], 3);
        assert_eq!(none.typical, None);
        assert!(none.typical_or_err().is_err());
        assert_eq!(none.nearest, Some(5));
        assert!(none.pool.is_empty());
        assert_eq!(s.nearest, Some(0));
    }
}
