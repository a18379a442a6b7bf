//! Which inputs matter (paper 3.2.3, 4.2.3): CTRNN inputs replaced while
//! the robot's world is unchanged, P(d_T <= 6 m) and I(Q;O4)/H(Q) with and
//! without the replacement, over the same starts.
//!
//! By default the replacement is the paper's test: the robot runs on the
//! normal network, a copy of it runs on the replaced inputs, and only the
//! copy's o4 is scored ([`ReplaceOn::Shadow`]), so every trajectory and P
//! stay as evolved and only I/H can move. With [`ReplaceOn::Driving`] the
//! network that sees the replaced inputs also drives the robot.
//!
//! `replace.png` shows I/H per row as bars for the shadow network (where
//! every trajectory, and so d_T, is the same in every row) and the CDF of
//! d_T per row for the driving network.
//!
//! What replaces an input ([`With`]): its value at the same step of an
//! independent run (another start of the same controller), a constant, or
//! one of the paper's three tests ([`PaperTest`]).

use std::path::Path;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::write_json;
use crate::ctrnn::Genome;
use crate::error::Result;
use crate::eval::{self, EvalSetup, RunPlan, RunSpec, StartMode};
use crate::figures::{self, Series, PALETTE};
use crate::rng;
use crate::strategies::{run_all, Controller, CtrnnController, Env, Replace, ReplaceOn};
use crate::table::{Num, Table};

/// The paper's replacements.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum PaperTest {
    /// s1 set to -1.0 where it is below 1.5 (paper 3.2.3: the detection of
    /// a concentration increase stays, the baseline goes).
    S1Baseline,
    /// s2 set to -1.0 (paper 3.2.3).
    S2Low,
    /// s3 and s4 after t = 700 s replaced by their values 500 s earlier
    /// (paper 4.2.3).
    WindDelayed,
}

impl PaperTest {
    /// The three tests, in the paper's order.
    pub const ALL: [PaperTest; 3] = [
        PaperTest::S1Baseline,
        PaperTest::S2Low,
        PaperTest::WindDelayed,
    ];

    /// The CLI's name of the test.
    pub fn name(self) -> &'static str {
        match self {
            PaperTest::S1Baseline => "s1-baseline",
            PaperTest::S2Low => "s2-low",
            PaperTest::WindDelayed => "wind-delayed",
        }
    }

    pub fn label(self) -> &'static str {
        match self {
            PaperTest::S1Baseline => "s1 = -1 where s1 < 1.5",
            PaperTest::S2Low => "s2 = -1",
            PaperTest::WindDelayed => "s3 and s4 after 700 s from 500 s earlier",
        }
    }

    pub fn replace(self) -> Replace {
        match self {
            PaperTest::S1Baseline => Replace::Below {
                input: 0,
                below: 1.5,
                value: -1.0,
            },
            PaperTest::S2Low => Replace::Const {
                input: 1,
                value: -1.0,
            },
            PaperTest::WindDelayed => Replace::Delayed {
                inputs: vec![2, 3],
                after_s: 700.0,
                lag_s: 500.0,
            },
        }
    }
}

/// What replaces the input.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum With {
    /// Its value at the same step of an independent run.
    Independent,
    /// A constant.
    Constant(f32),
    /// One of the paper's tests (the inputs it names; `inputs` is unused).
    Paper(PaperTest),
    /// The paper's three tests, one row each (`inputs` is unused).
    Papers,
}

#[derive(Clone, Debug)]
pub struct ReplaceOpts {
    pub runs: u32,
    pub key: u32,
    pub start: StartMode,
    pub scenarios: Vec<u32>,
    /// Input indices (0 = s1), replaced one at a time.
    pub inputs: Vec<usize>,
    pub with: With,
    /// Which network sees the replaced inputs.
    pub on: ReplaceOn,
    /// The runs to replace on (the typical successful run, the pool of
    /// successes: `analysis::typical`); `None`: `runs` starts of `start`
    /// cycling through `scenarios`.
    pub specs: Option<Vec<RunSpec>>,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Row {
    /// "none" (the network as evolved), s1..s4, or the paper's test.
    pub input: String,
    pub p_within_6m: f64,
    pub mi_norm_mean: f64,
    #[serde(rename = "d_T_mean")]
    pub d_t_mean: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct ReplaceReport {
    pub with: With,
    /// The network that saw the replaced inputs.
    pub network: ReplaceOn,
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
    let plan = match &o.specs {
        Some(specs) => RunPlan {
            runs: specs.clone(),
        },
        None => RunPlan::round_robin(o.key, 0..1, &o.scenarios, o.runs, o.start, &setup.robot),
    };
    let n_runs = plan.runs.len() as u32;
    let env = Env::standard();
    let (rs, cf) = (setup.robot_static(), setup.robot.cf_init);
    let plain = |_: usize| Box::new(CtrnnController::new(genome, rs, cf)) as Box<dyn Controller>;
    let base = run_all(setup, &plan.runs, &plain, &env, false);
    let mut rows = vec![row(
        "none".into(),
        &base.iter().map(|r| r.0).collect::<Vec<_>>(),
    )];
    let mut d_t = vec![base.iter().map(|r| r.0.d_t).collect()];
    // the independent runs: the same controller from other starts
    let other = if o.with == With::Independent {
        let p2 = RunPlan::round_robin(
            rng::derive_key(o.key, 77),
            0..1,
            &o.scenarios,
            n_runs,
            o.start,
            &setup.robot,
        );
        run_all(setup, &p2.runs, &plain, &env, true)
    } else {
        Vec::new()
    };
    // (label, the replacement of run i)
    type Case<'a> = (String, Box<dyn Fn(usize) -> Replace + Sync + 'a>);
    let mut cases: Vec<Case> = Vec::new();
    match o.with {
        With::Paper(t) => cases.push((t.label().into(), Box::new(move |_| t.replace()))),
        With::Papers => {
            for t in PaperTest::ALL {
                cases.push((t.label().into(), Box::new(move |_| t.replace())));
            }
        }
        With::Constant(value) => {
            for &input in &o.inputs {
                cases.push((
                    format!("s{}", input + 1),
                    Box::new(move |_| Replace::Const { input, value }),
                ));
            }
        }
        With::Independent => {
            for &input in &o.inputs {
                let series: Vec<Arc<Vec<f32>>> = other
                    .iter()
                    .map(|(_, st)| {
                        Arc::new(st.iter().map(|s| s.s.expect("a CTRNN")[input]).collect())
                    })
                    .collect();
                cases.push((
                    format!("s{}", input + 1),
                    Box::new(move |i| Replace::Series {
                        input,
                        values: series[i].clone(),
                    }),
                ));
            }
        }
    }
    for (label, rep) in &cases {
        let make = |i: usize| {
            Box::new(CtrnnController::new(genome, rs, cf).replacing(rep(i), o.on))
                as Box<dyn Controller>
        };
        let res = run_all(setup, &plan.runs, &make, &env, false);
        let rr: Vec<_> = res.iter().map(|r| r.0).collect();
        rows.push(row(label.clone(), &rr));
        d_t.push(rr.iter().map(|r| r.d_t).collect());
    }
    ReplaceReport {
        with: o.with,
        network: o.on,
        runs: n_runs,
        rows,
        d_t,
    }
}

/// A row's short name for axes: "as evolved", s1..s4 or the paper test's name.
fn short(input: &str) -> String {
    if input == "none" {
        return "as evolved".into();
    }
    PaperTest::ALL
        .iter()
        .find(|t| t.label() == input)
        .map_or(input.to_string(), |t| t.name().to_string())
}

/// What a title says of the network that saw the replaced inputs.
pub fn network_text(on: ReplaceOn) -> &'static str {
    match on {
        ReplaceOn::Shadow => "inputs replaced on a shadow network (o4 scored)",
        ReplaceOn::Driving => "inputs replaced on the driving network",
    }
}

/// The replacements on `genome`, written into `dir` ([`write`]).
pub fn run(
    setup: &EvalSetup,
    genome: &Genome,
    o: &ReplaceOpts,
    dir: &Path,
    title: &str,
) -> Result<ReplaceReport> {
    let r = replace(setup, genome, o);
    write(dir, &r, title)?;
    Ok(r)
}

/// `replace.json`, `replace.csv` and `replace.png`: on the shadow network
/// (every trajectory as evolved) the I/H of every row as bars, on the
/// driving network the CDF of d_T per row.
pub fn write(dir: &Path, r: &ReplaceReport, title: &str) -> Result<()> {
    if r.network == ReplaceOn::Shadow {
        write_json(&dir.join("replace.json"), r)?;
        write_csv(dir, r)?;
        return figures::bars(
            &format!("{title}, {} runs", r.runs),
            "inputs replaced on the copy whose o4 is scored",
            "I(Q;O4)/H(Q), mean over the runs",
            &r.rows.iter().map(|w| short(&w.input)).collect::<Vec<_>>(),
            &[figures::BarGroup {
                label: format!(
                    "I/H (P = {:.3} in every row: the robot drives as evolved)",
                    r.rows.first().map_or(f64::NAN, |w| w.p_within_6m)
                ),
                values: r.rows.iter().map(|w| Some(w.mi_norm_mean)).collect(),
                whiskers: None,
            }],
            Some((0.0, 1.0)),
            &dir.join("replace.png"),
        );
    }
    write_csv(dir, r)?;
    write_driving_png(dir, r, title)?;
    write_json(&dir.join("replace.json"), r)
}

fn write_csv(dir: &Path, r: &ReplaceReport) -> Result<()> {
    let mut t = Table::uniform(
        ["input", "p_within_6m", "mi_norm_mean", "d_T_mean"],
        Num::Plain,
    );
    for w in &r.rows {
        t.push(vec![
            w.input.as_str().into(),
            w.p_within_6m.into(),
            w.mi_norm_mean.into(),
            w.d_t_mean.into(),
        ]);
    }
    crate::io::write_atomic(&dir.join("replace.csv"), t.csv().as_bytes())
}

fn write_driving_png(dir: &Path, r: &ReplaceReport, title: &str) -> Result<()> {
    let series: Vec<Series> = r
        .rows
        .iter()
        .zip(&r.d_t)
        .enumerate()
        .map(|(i, (w, d))| Series {
            label: if w.input == "none" {
                format!(
                    "as evolved: P = {:.3}, I/H = {:.3}",
                    w.p_within_6m, w.mi_norm_mean
                )
            } else {
                format!(
                    "{} replaced: P = {:.3}, I/H = {:.3}",
                    w.input, w.p_within_6m, w.mi_norm_mean
                )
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
