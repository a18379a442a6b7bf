//! Which inputs matter (paper 4.2.3): on a shadow copy of the network, one
//! sensory input (s1..s4) is replaced by its value at the same step of an
//! independent run (another start of the same controller), or by a
//! constant, while the robot's world is unchanged; P(d_T <= 6 m) and
//! I(Q;O4)/H(Q) with and without the replacement, over the same starts.

use std::path::Path;
use std::sync::Arc;

use serde::Serialize;

use super::{simulate_all, write_json, Agent, Env, Replace};
use crate::ctrnn::Genome;
use crate::error::Result;
use crate::eval::{self, EvalSetup, RunPlan, StartMode};
use crate::figures::{self, Series, PALETTE};
use crate::rng;

/// What replaces the input.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum With {
    /// Its value at the same step of an independent run.
    Independent,
    /// A constant.
    Constant(f32),
}

#[derive(Clone, Debug)]
pub struct ReplaceOpts {
    pub runs: u32,
    pub key: u32,
    pub start: StartMode,
    pub scenarios: Vec<u32>,
    /// Input indices (0 = s1).
    pub inputs: Vec<usize>,
    pub with: With,
}

#[derive(Clone, Debug, Serialize)]
pub struct Row {
    /// "none" (the network as evolved) or s1..s4.
    pub input: String,
    pub p_within_6m: f64,
    pub mi_norm_mean: f64,
    #[serde(rename = "d_T_mean")]
    pub d_t_mean: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct ReplaceReport {
    pub with: With,
    pub runs: u32,
    pub rows: Vec<Row>,
    /// d_T of every run per row (same order as the starts), for plots.
    #[serde(skip)]
    pub d_t: Vec<Vec<f64>>,
}

fn row(input: String, r: &[crate::cost::RunResult]) -> Row {
    let s = eval::summarize(r);
    Row {
        input,
        p_within_6m: s.p_within_6m,
        mi_norm_mean: s.mi_norm_mean,
        d_t_mean: s.d_t_mean,
    }
}

pub fn replace(setup: &EvalSetup, genome: &Genome, o: &ReplaceOpts) -> ReplaceReport {
    let plan = RunPlan::round_robin(o.key, 0, 1, &o.scenarios, o.runs, o.start, &setup.robot);
    let env = Env::standard();
    let plain = |_: usize| Agent::ctrnn(genome, setup, None);
    let base = simulate_all(setup, &plan.runs, &plain, &env, false);
    let mut rows = vec![row(
        "none".into(),
        &base.iter().map(|r| r.0).collect::<Vec<_>>(),
    )];
    let mut d_t = vec![base.iter().map(|r| r.0.d_t).collect()];
    // the independent runs: the same controller from other starts
    let other = if o.with == With::Independent {
        let p2 = RunPlan::round_robin(
            rng::derive_key(o.key, 77),
            0,
            1,
            &o.scenarios,
            o.runs,
            o.start,
            &setup.robot,
        );
        simulate_all(setup, &p2.runs, &plain, &env, true)
    } else {
        Vec::new()
    };
    for &input in &o.inputs {
        let series: Vec<Arc<Vec<f32>>> = other
            .iter()
            .map(|(_, st)| Arc::new(st.iter().map(|s| s.s.expect("ctrnn")[input]).collect()))
            .collect();
        let make = |i: usize| {
            let rep = match o.with {
                With::Constant(value) => Replace::Const { input, value },
                With::Independent => Replace::Series {
                    input,
                    values: series[i].clone(),
                },
            };
            Agent::ctrnn(genome, setup, Some(rep))
        };
        let res = simulate_all(setup, &plan.runs, &make, &env, false);
        let rr: Vec<_> = res.iter().map(|r| r.0).collect();
        rows.push(row(format!("s{}", input + 1), &rr));
        d_t.push(rr.iter().map(|r| r.d_t).collect());
    }
    ReplaceReport {
        with: o.with,
        runs: o.runs,
        rows,
        d_t,
    }
}

/// `replace.json`, `replace.csv` and `replace.png` (CDF of d_T per row).
pub fn write(dir: &Path, r: &ReplaceReport, title: &str) -> Result<()> {
    write_json(&dir.join("replace.json"), r)?;
    let mut csv = String::from("input,p_within_6m,mi_norm_mean,d_T_mean\n");
    for w in &r.rows {
        csv.push_str(&format!(
            "{},{},{},{}\n",
            w.input, w.p_within_6m, w.mi_norm_mean, w.d_t_mean
        ));
    }
    crate::io::write_atomic(&dir.join("replace.csv"), csv.as_bytes())?;
    let series: Vec<Series> = r
        .rows
        .iter()
        .zip(&r.d_t)
        .enumerate()
        .map(|(i, (w, d))| Series {
            label: if w.input == "none" {
                format!("as evolved: P = {:.3}", w.p_within_6m)
            } else {
                format!("{} replaced: P = {:.3}", w.input, w.p_within_6m)
            },
            color: PALETTE[i % PALETTE.len()],
            points: cdf(d),
        })
        .collect();
    figures::line_plot(
        title,
        "final distance to the source d_T (m)",
        "fraction of runs with d_T <= x",
        &series,
        &dir.join("replace.png"),
    )
}

pub use crate::figures::cdf;
