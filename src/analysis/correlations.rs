//! Correlations between the CTRNN's inputs and its motor outputs at the same
//! time step (paper 3.2.2, footnote 6: r(a, b) = E[(a - mean a)(b - mean b)
//! / sqrt(var a var b)], Pearson's r). The paper's values (low robot):
//! r(s1, o1) 0.23, r(s1, o2) -0.52, r(s2, o1) 0.91, r(s2, o2) -0.17,
//! r(s3, o1) 0.17, r(s3, o2) 0.22. Computed here for every input s1..s4
//! against o1..o4 and psi_dot over every step of a run, on the typical
//! successful run, over the steps of all runs of the pool of successes
//! pooled, and as the distribution (median, quartiles) of the per-run r
//! over the pool. s1 is used as the network sees it (unclipped).

use std::path::Path;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::typical::Runs;
use super::{quantile, write_json};
use crate::error::Result;
use crate::eval::{EvalSetup, RunSpec};
use crate::figures;
use crate::strategies::{MakeController, Step};
use crate::table::{Num, Table};

/// The output columns.
pub const OUTPUTS: [&str; 5] = ["o1", "o2", "o3", "o4", "psi_dot"];

/// Pearson's r of two equally long series; `None` when either is constant
/// (or there are fewer than two samples).
pub fn pearson(a: &[f64], b: &[f64]) -> Option<f64> {
    let n = a.len().min(b.len());
    if n < 2 {
        return None;
    }
    let (ma, mb) = (
        a[..n].iter().sum::<f64>() / n as f64,
        b[..n].iter().sum::<f64>() / n as f64,
    );
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for i in 0..n {
        let (x, y) = (a[i] - ma, b[i] - mb);
        sab += x * y;
        saa += x * x;
        sbb += y * y;
    }
    (saa > 0.0 && sbb > 0.0).then(|| (sab / (saa * sbb).sqrt()).clamp(-1.0, 1.0))
}

/// The inputs (4) and outputs ([`OUTPUTS`]) of a run's steps, as columns.
fn columns(steps: &[Step]) -> ([Vec<f64>; 4], [Vec<f64>; 5]) {
    let mut s: [Vec<f64>; 4] = Default::default();
    let mut o: [Vec<f64>; 5] = Default::default();
    for st in steps {
        let (Some(si), Some(oi)) = (st.s, st.o) else {
            continue;
        };
        for i in 0..4 {
            s[i].push(si[i] as f64);
            o[i].push(oi[i] as f64);
        }
        o[4].push(st.psi_dot as f64);
    }
    (s, o)
}

/// r of every input against every output of `steps`: [input][output].
pub fn matrix(steps: &[Step]) -> [[Option<f64>; 5]; 4] {
    let (s, o) = columns(steps);
    let mut m = [[None; 5]; 4];
    for i in 0..4 {
        for j in 0..5 {
            m[i][j] = pearson(&s[i], &o[j]);
        }
    }
    m
}

/// One input-output pair.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Pair {
    pub input: String,
    pub output: String,
    /// On the typical run.
    pub r_typical: Option<f64>,
    /// Over the pooled steps of every run of the pool.
    pub r_pooled: Option<f64>,
    /// Median and quartiles of the per-run r over the pool.
    pub r_median: Option<f64>,
    pub r_q25: Option<f64>,
    pub r_q75: Option<f64>,
    /// The 10% and 90% quantiles of the per-run r over the pool.
    pub r_q10: Option<f64>,
    pub r_q90: Option<f64>,
    /// The paper's value, where it gives one.
    pub paper: Option<f64>,
}

#[derive(Clone, Debug, Serialize)]
pub struct Correlations {
    pub pool_runs: usize,
    pub pairs: Vec<Pair>,
}

/// The paper's r(s_i, o_j) (low robot, paper 3.2.2): (input, output, r).
pub const PAPER: [(usize, usize, f64); 6] = [
    (0, 0, 0.23),
    (0, 1, -0.52),
    (1, 0, 0.91),
    (1, 1, -0.17),
    (2, 0, 0.17),
    (2, 1, 0.22),
];

/// The correlations on the typical run and the pool (specs in the standard
/// world); `paper` marks the paper's values (the low robot's).
pub fn correlations(
    setup: &EvalSetup,
    make: MakeController,
    typical: &[RunSpec],
    pool: &[RunSpec],
    paper: bool,
) -> Correlations {
    let runs = Runs::record(setup, make, typical, pool);
    from_runs(&runs.typical, &runs.pool, paper)
}

/// [`correlations`] of recorded runs: the typical run (`typical[0]`) and
/// the pool's.
pub fn from_runs(
    t: &[(crate::cost::RunResult, Vec<Step>)],
    p: &[(crate::cost::RunResult, Vec<Step>)],
    paper: bool,
) -> Correlations {
    let mt = t.first().map(|(_, st)| matrix(st));
    let pooled: Vec<Step> = p.iter().flat_map(|(_, st)| st.iter().copied()).collect();
    let mp = matrix(&pooled);
    let per_run: Vec<[[Option<f64>; 5]; 4]> = p.par_iter().map(|(_, st)| matrix(st)).collect();
    let mut pairs = Vec::new();
    for i in 0..4 {
        for j in 0..5 {
            let v: Vec<f64> = per_run.iter().filter_map(|m| m[i][j]).collect();
            pairs.push(Pair {
                input: format!("s{}", i + 1),
                output: OUTPUTS[j].into(),
                r_typical: mt.and_then(|m| m[i][j]),
                r_pooled: mp[i][j],
                r_median: quantile(&v, 0.5),
                r_q25: quantile(&v, 0.25),
                r_q75: quantile(&v, 0.75),
                r_q10: quantile(&v, 0.1),
                r_q90: quantile(&v, 0.9),
                paper: paper
                    .then(|| PAPER.iter().find(|p| p.0 == i && p.1 == j).map(|p| p.2))
                    .flatten(),
            });
        }
    }
    Correlations {
        pool_runs: p.len(),
        pairs,
    }
}

/// The correlations of recorded runs, written into `dir` ([`write`];
/// titled after `label`); `paper`: beside the paper's (low robot).
pub fn run(dir: &Path, runs: &Runs, paper: bool, label: &str) -> Result<Correlations> {
    let c = from_runs(&runs.typical, &runs.pool, paper);
    write(dir, &c, &format!("{label}: inputs against outputs"))?;
    Ok(c)
}

impl Correlations {
    /// The pair (input i, output j), 0-based.
    pub fn pair(&self, i: usize, j: usize) -> &Pair {
        &self.pairs[i * 5 + j]
    }
}

/// `correlations.csv`, `.json` and `.png` (the pairs of o1 and o2: the
/// typical run, the pool's median with its quartiles, the paper) in `dir`.
pub fn write(dir: &Path, c: &Correlations, title: &str) -> Result<()> {
    let mut t = Table::uniform(
        [
            "input",
            "output",
            "r_typical",
            "r_pooled",
            "r_median",
            "r_q25",
            "r_q75",
            "r_q10",
            "r_q90",
            "paper",
        ],
        Num::Plain,
    );
    for p in &c.pairs {
        t.push(vec![
            p.input.as_str().into(),
            p.output.as_str().into(),
            p.r_typical.into(),
            p.r_pooled.into(),
            p.r_median.into(),
            p.r_q25.into(),
            p.r_q75.into(),
            p.r_q10.into(),
            p.r_q90.into(),
            p.paper.into(),
        ]);
    }
    crate::io::write_atomic(&dir.join("correlations.csv"), t.csv().as_bytes())?;
    write_json(&dir.join("correlations.json"), c)?;
    let shown: Vec<&Pair> = c
        .pairs
        .iter()
        .filter(|p| p.output == "o1" || p.output == "o2")
        .collect();
    let mut groups = vec![
        figures::BarGroup {
            label: "typical run".into(),
            values: shown.iter().map(|p| p.r_typical).collect(),
            whiskers: None,
        },
        figures::BarGroup {
            label: format!("pool of {} runs: median (quartiles)", c.pool_runs),
            values: shown.iter().map(|p| p.r_median).collect(),
            whiskers: Some(shown.iter().map(|p| p.r_q25.zip(p.r_q75)).collect()),
        },
    ];
    // the paper gives r for its low robot only: no empty legend entry on high
    if shown.iter().any(|p| p.paper.is_some()) {
        groups.push(figures::BarGroup {
            label: "paper (low robot)".into(),
            values: shown.iter().map(|p| p.paper).collect(),
            whiskers: None,
        });
    }
    figures::bars(
        title,
        "input, output",
        "Pearson r (same time step)",
        &shown
            .iter()
            .map(|p| format!("{},{}", p.input, p.output))
            .collect::<Vec<_>>(),
        &groups,
        Some((-1.0, 1.0)),
        &dir.join("correlations.png"),
    )
}
