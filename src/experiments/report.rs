//! The typed results of a reproduction (`DIR/report.json`): one
//! [`PresetReport`] per preset (the best robot, every evolution with its
//! cost balance, the moth and FSM of the comparison, the analyses' numbers,
//! the paper's numbers and the paper check's rows), the stages' timings and
//! the [`Report`] around them. Distances are `paper::Distances` everywhere,
//! flattened into their parents so the JSON keys stay `d_T_mean`,
//! `d_T_std`, `p_within_6m`. Every type reads back from its JSON (the
//! golden tests render reports from a file).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::analysis::suite::Numbers;
use crate::cost;
use crate::paper::{Distances, ImpliedConcentration};
use crate::provenance::Provenance;
use crate::strategies::moth::MothParams;

/// A row of the comparison.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct CompareRow {
    /// d_T (m) and P(d_T <= 6 m).
    #[serde(flatten)]
    pub dist: Distances,
    pub runs: usize,
}

/// The best evolution on the test scenario from random starts.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct Best {
    pub evolution: u32,
    pub cost_mean: f64,
    /// d_T (m) and P(d_T <= 6 m).
    #[serde(flatten)]
    pub dist: Distances,
    pub mi_norm_mean: f64,
}

/// One evolution's test results (random starts unless named `plume_`),
/// with every component of its cost (Eq. 12) and the post-evaluation
/// cost on the training scenarios that chose its champion.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct EvolutionRow {
    pub evolution: u32,
    /// d_T (m) and P(d_T <= 6 m).
    #[serde(flatten)]
    pub dist: Distances,
    pub mi_norm_mean: f64,
    pub mi_norm_std: f64,
    pub cost_mean: f64,
    pub cost_std: f64,
    pub plume_p_within_6m: f64,
    pub c_mean_mean: f64,
    pub p_passed: f64,
    /// The terms of Eq. 12 that add up to `cost_mean`.
    pub balance: cost::Balance,
    /// Mean cost of the champion's post-evaluation (training scenarios).
    pub post_cost_mean: f64,
    /// Its cost on the re-ranking's fresh training runs, where re-ranking
    /// chose it (`--post-rerank`).
    pub selection_cost_mean: Option<f64>,
    pub plume_c_mean_mean: f64,
}

/// The moth with the paper's parameters, from plume starts.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct PaperMoth {
    /// d_T (m) and P(d_T <= 6 m).
    #[serde(flatten)]
    pub dist: Distances,
    pub runs: usize,
    pub params: MothParams,
}

/// The paper's numbers as the report lists them.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct PaperNumbers {
    pub cost: f64,
    /// The best robot from random starts.
    #[serde(flatten)]
    pub random: Distances,
    pub mi_norm_mean: f64,
    pub plume: Distances,
    pub moth: Distances,
    pub fsm_p_within_6m: f64,
    /// The bootstrap's bound as printed: p < this.
    pub p_value_below: f64,
}

/// One preset's reproduction beside the paper.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct PresetReport {
    pub best: Best,
    pub best_plume: Distances,
    pub evolutions: Vec<EvolutionRow>,
    pub moth: Option<CompareRow>,
    pub moth_params: MothParams,
    pub moth_paper_params: PaperMoth,
    pub ctrnn_plume: Option<CompareRow>,
    pub fsm: Option<CompareRow>,
    pub fsm_plume: Option<CompareRow>,
    pub p_value_ctrnn_vs_moth: f64,
    pub wind_angle_mean_deg: Option<f64>,
    pub wind_angle_std_deg: Option<f64>,
    pub grid_p_mean: f64,
    /// Sensed fraction of the test scenario at the preset's threshold, over
    /// the plume area and over the world (border included).
    pub sensed_fraction: f64,
    pub sensed_fraction_world: f64,
    /// The plume model of the preset (`field` or `filaments`).
    pub model: String,
    pub paper: PaperNumbers,
    /// The mean concentration Eq. 12 implies for each row of the paper's
    /// table (`paper::implied_concentrations`).
    pub paper_implied_c_mean: Vec<ImpliedConcentration>,
    /// Every analysis's numbers (`analysis::suite`).
    pub analyses: Numbers,
    /// Every quantitative result of the paper beside ours.
    pub paper_check: Vec<Check>,
    pub paper_check_matched: usize,
    pub paper_check_differs: usize,
    pub paper_check_missing: usize,
    /// Rows the paper's own numbers cannot satisfy (left out of the share).
    pub paper_check_inconsistent: usize,
    /// Matched over the consistent rows.
    pub paper_check_share: f64,
    /// Tables 1-2 as sets (`paper_check::set_checks`), beside the
    /// rank-paired rows of `paper_check`.
    pub paper_check_sets: Vec<Check>,
    pub paper_check_sets_matched: usize,
}

/// How long a stage took, and whether its outputs were there already.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Stage {
    pub name: String,
    pub seconds: f64,
    pub skipped: bool,
    /// Robot-steps the stage ran (every evaluator's and the scalar
    /// runner's, `eval::robot_steps`) and their end-to-end rate over its
    /// wall time.
    #[serde(default)]
    pub robot_steps: u64,
    #[serde(default)]
    pub robot_steps_per_s: f64,
}

impl Stage {
    /// Stage `name`, begun at `t0` when the process had run `steps0`
    /// robot-steps, ending now.
    pub fn since(name: String, t0: std::time::Instant, steps0: u64, skipped: bool) -> Stage {
        let seconds = t0.elapsed().as_secs_f64();
        let robot_steps = crate::eval::robot_steps() - steps0;
        Stage {
            name,
            seconds,
            skipped,
            robot_steps,
            robot_steps_per_s: if seconds > 0.0 {
                robot_steps as f64 / seconds
            } else {
                0.0
            },
        }
    }
}

/// `DIR/report.json`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Report {
    pub format: String,
    pub version: u32,
    pub presets: BTreeMap<String, PresetReport>,
    pub evolutions: u32,
    pub seed: u64,
    pub generations: u64,
    pub test_runs: u32,
    pub stages: Vec<Stage>,
    pub wall_s: f64,
    pub provenance: Provenance,
}

pub const REPORT_FORMAT: &str = "gpuevo-report";
pub const REPORT_VERSION: u32 = 1;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    Matched,
    Differs,
    /// We have no number for it (a stage or analysis did not give one).
    Missing,
    /// The paper's own row cannot hold (a Table row's C that neither
    /// reading of Eq. 12 produces with c >= 0): left out of the share.
    Inconsistent,
}

/// One row of the check.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Check {
    /// Where the paper states it ("Table 1", "3.2.1", "Fig. 20", ...).
    pub source: String,
    pub quantity: String,
    /// The paper's value as printed.
    pub paper: String,
    pub ours: Option<f64>,
    pub tolerance: String,
    pub verdict: Verdict,
    /// For a cost: the reading(s) of Eq. 12 it was checked under, and
    /// (when matched) the one(s) it matches, e.g. `without B1, B2`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reading: Option<String>,
    /// What ours is (which run, which sample).
    pub note: String,
}
