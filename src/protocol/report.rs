//! The contents of a run's output files: the per-generation table and
//! bests, the fitness figure, the champions' documents, the typed
//! [`Results`] (`results.json`, read back by every command that uses a
//! finished run) and its Markdown, CSV and terminal tables. Which file is
//! which, and writing them into the folder, is `super::run_dir`.

use std::fmt::Write as _;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::evolve::EvoResult;
use super::migration::Migration;
use super::state::RunState;
use crate::ctrnn::Genome;
use crate::error::{Error, Result};
use crate::figures::{line_plot, Series};
use crate::provenance::Provenance;
use crate::table::{Num, Table};

pub const GEN_CSV_HEADER: &str =
    "evolution,generation,best_cost,mean_cost,worst_cost,best_d_T,best_c_mean,best_p_passed,best_p_within_6m,best_mi_norm";

/// The text of `generations.csv` for a run's state.
pub fn generations_csv(state: &RunState) -> String {
    let mut t = Table::uniform(GEN_CSV_HEADER.split(','), Num::Plain);
    let n = state
        .evolutions
        .iter()
        .map(|e| e.rows.len())
        .max()
        .unwrap_or(0);
    for g in 0..n {
        for r in state.evolutions.iter().filter_map(|e| e.rows.get(g)) {
            t.push(vec![
                r.evolution.into(),
                r.generation.into(),
                r.best_cost.into(),
                r.mean_cost.into(),
                r.worst_cost.into(),
                r.best_d_t.into(),
                r.best_c_mean.into(),
                r.best_p_passed.into(),
                r.best_p_within_6m.into(),
                r.best_mi_norm.into(),
            ]);
        }
    }
    t.csv()
}

/// The text of `best_per_generation.jsonl` for a run's state.
pub fn bests_jsonl(state: &RunState) -> String {
    let mut s = String::new();
    for e in &state.evolutions {
        for b in &e.bests {
            s.push_str(&serde_json::to_string(b).expect("serialises"));
            s.push('\n');
        }
    }
    s
}

/// The cost per generation of every evolution as a PNG at `path`.
pub fn fitness_png(path: &Path, state: &RunState) -> Result<()> {
    let palette = [
        [31, 119, 180],
        [214, 39, 40],
        [44, 160, 44],
        [148, 103, 189],
        [140, 86, 75],
        [23, 190, 207],
    ];
    // one line per evolution for its best; the population mean is one line
    // (averaged over the evolutions), so the legend names every line
    let k = state.evolutions.len();
    let n = state
        .evolutions
        .iter()
        .map(|e| e.rows.len())
        .min()
        .unwrap_or(0);
    let mean: Vec<(f64, f64)> = (0..n)
        .map(|g| {
            let m = state
                .evolutions
                .iter()
                .map(|e| e.rows[g].mean_cost)
                .sum::<f64>()
                / k as f64;
            (state.evolutions[0].rows[g].generation as f64, m)
        })
        .collect();
    let mut series = vec![Series {
        label: if k > 1 {
            format!("population mean (average of {k} evolutions)")
        } else {
            "population mean".into()
        },
        color: [170, 170, 170],
        points: mean,
    }];
    for (i, e) in state.evolutions.iter().enumerate() {
        series.push(Series {
            label: if k > 1 {
                format!("best of the generation (its runs), evolution {i}")
            } else {
                "best of the generation (its runs)".into()
            },
            color: palette[i % palette.len()],
            points: e
                .rows
                .iter()
                .map(|r| (r.generation as f64, r.best_cost))
                .collect(),
        });
    }
    line_plot(
        "Cost per generation (lower is better)",
        "generation",
        "cost C = d_T - 2 c_mean - 50 B1 - 50 B2 - 150 I/H",
        &series,
        path,
    )
}

/// `results.json`: the run's configuration in brief, where it ran, and
/// what post-evaluation and test found for every evolution.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Results {
    pub format: String,
    pub version: u32,
    pub preset: String,
    pub seed: u64,
    pub generations: usize,
    pub pop: usize,
    pub runs: u32,
    /// The island model's migration schedule (absent: independent evolutions).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub migration: Option<Migration>,
    pub backend: String,
    #[serde(flatten)]
    pub provenance: Provenance,
    /// Evolution whose champion has the lowest post-evaluation cost.
    pub best_evolution: u32,
    pub evolutions: Vec<EvoResult>,
    pub timing_s: Timing,
    pub robot_steps: u64,
}

pub const RESULTS_FORMAT: &str = "gpuevo-results";
pub const RESULTS_VERSION: u32 = 1;

impl Results {
    pub fn new(
        state: &RunState,
        evolutions: Vec<EvoResult>,
        backend: &str,
        provenance: Provenance,
        timing: Timing,
    ) -> Results {
        let c = &state.config;
        Results {
            format: RESULTS_FORMAT.into(),
            version: RESULTS_VERSION,
            preset: c.preset.name.clone(),
            seed: c.seed,
            generations: c.ga.generations,
            pop: c.ga.pop,
            runs: c.runs,
            migration: c.migration,
            backend: backend.to_string(),
            provenance,
            best_evolution: best_evolution(&evolutions) as u32,
            evolutions,
            timing_s: timing,
            robot_steps: state.robot_steps,
        }
    }

    /// The best evolution's results.
    pub fn best(&self) -> &EvoResult {
        &self.evolutions[self.best_evolution as usize]
    }
}

#[derive(Serialize, Deserialize, Clone, Copy, Debug, Default, PartialEq)]
pub struct Timing {
    pub scenarios: f64,
    pub evolution: f64,
    pub post_and_test: f64,
}

/// The evolution with the lowest selection cost (the first of equals): the
/// re-ranked cost where re-ranking ran, else the post-evaluation cost.
pub fn best_evolution(res: &[EvoResult]) -> usize {
    let cost = |r: &EvoResult| r.selection_cost_mean.unwrap_or(r.post_cost_mean);
    let mut b = 0;
    for (i, r) in res.iter().enumerate() {
        if cost(r) < cost(&res[b]) {
            b = i;
        }
    }
    b
}

/// The genome file of evolution `r`'s champion (`champion_e<K>.json`, and
/// `champion.json` for the best): its genes from the run's state.
pub fn champion_doc(state: &RunState, r: &EvoResult) -> Result<serde_json::Value> {
    let genes = state.evolutions[r.evolution as usize].bests[r.champion_generation as usize]
        .genes
        .clone();
    let g = Genome::new(genes).map_err(|m| Error::Input(format!("champion: {m}")))?;
    Ok(g.to_json(serde_json::json!({
        "preset": state.config.preset.name,
        "evolution": r.evolution,
        "seed": r.seed,
        "generation": r.champion_generation,
        "post_cost_mean": r.post_cost_mean,
        "post_runs": r.post_runs,
    })))
}

/// The flat table beside `results.json`: one row per evolution and start
/// kind (test scenario), for pandas. Distances in m; cost and c_mean in
/// the paper's units (cost points, u8 concentration).
pub fn results_csv(res: &[EvoResult]) -> String {
    let mut t = Table::uniform(
        [
            "evolution",
            "seed",
            "start",
            "champion_generation",
            "post_cost_mean",
            "post_runs",
            "runs",
            "cost_mean",
            "cost_std",
            "d_T_mean_m",
            "d_T_std_m",
            "c_mean_mean",
            "p_passed",
            "p_within_6m",
            "mi_norm_mean",
            "mi_norm_std",
        ],
        Num::Plain,
    );
    for r in res {
        for (start, s) in [("random", &r.test_random), ("plume", &r.test_plume)] {
            t.push(vec![
                r.evolution.into(),
                r.seed.into(),
                start.into(),
                r.champion_generation.into(),
                r.post_cost_mean.into(),
                r.post_runs.into(),
                s.runs.into(),
                s.cost_mean.into(),
                s.cost_std.into(),
                s.d_t_mean.into(),
                s.d_t_std.into(),
                s.c_mean_mean.into(),
                s.p_passed.into(),
                s.p_within_6m.into(),
                s.mi_norm_mean.into(),
                s.mi_norm_std.into(),
            ]);
        }
    }
    t.csv()
}

/// The paper's Table 1 columns, one row per evolution.
pub fn table_markdown(state: &RunState, res: &[EvoResult]) -> String {
    let c = &state.config;
    let n = c.test_runs;
    let mut t = Table::new([
        ("evolution", Num::Plain),
        ("champion gen", Num::Plain),
        ("C mean", Num::Fixed(1)),
        ("d_T", Num::Plain),
        ("P(d_T <= 6 m)", Num::Fixed(3)),
        ("I/H", Num::Plain),
        ("d_T (plume start)", Num::Plain),
        ("P (plume start)", Num::Fixed(3)),
    ]);
    for r in res {
        let (s, p) = (&r.test_random, &r.test_plume);
        t.push(vec![
            r.evolution.into(),
            r.champion_generation.into(),
            s.cost_mean.into(),
            Num::Fixed(2).pm(s.d_t_mean, s.d_t_std).into(),
            s.p_within_6m.into(),
            Num::Fixed(3).pm(s.mi_norm_mean, s.mi_norm_std).into(),
            Num::Fixed(2).pm(p.d_t_mean, p.d_t_std).into(),
            p.p_within_6m.into(),
        ]);
    }
    // the paper's row of the preset of that name (low's for a preset of one's own)
    let kind = c.preset.kind().unwrap_or(crate::config::PresetKind::Low);
    let paper = crate::paper::paper(kind).table_row;
    format!(
        "# gpuevo evolve: {} turbulence, seed {}, {} generations, pop {}, R = {}\n\n\
         Test scenario (seed {}), R = {n} from random starts; the last two columns start inside the plume.\n\n\
         {}{paper}\n",
        c.preset.name,
        c.seed,
        c.ga.generations,
        c.ga.pop,
        c.runs,
        c.preset.test_seed,
        t.markdown()
    )
}

/// A plain-text version of the table for the terminal.
pub fn table_text(res: &[EvoResult]) -> String {
    let mut s = String::from("evo  gen   C mean        d_T (+-std)   P(d<=6)   I/H (+-std)      plume: d_T     P(d<=6)\n");
    for r in res {
        let (t, p) = (&r.test_random, &r.test_plume);
        let _ = writeln!(
            s,
            "{:>3} {:>4} {:>8.1} {:>7.2} (+-{:>5.2}) {:>8.3} {:>6.3} (+-{:.3}) {:>7.2} (+-{:>5.2}) {:>7.3}",
            r.evolution, r.champion_generation, t.cost_mean, t.d_t_mean, t.d_t_std, t.p_within_6m, t.mi_norm_mean, t.mi_norm_std, p.d_t_mean, p.d_t_std, p.p_within_6m
        );
    }
    s
}
