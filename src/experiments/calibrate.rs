//! Strategy-level calibration of a preset over several scenario seeds
//! (`gpuevo plume calibrate`): per seed the plume's statistics that the
//! paper's conclusions rest on (sensed fraction over the plume area and over
//! the world with its border, the mean reading near the source, the
//! cross-wind profile's centre and border variability, presence upwind and
//! downwind of the source) and the paper's own strategies on that scenario
//! alone (the moth with the paper's parameters from plume starts, the
//! preset's FSM from random starts); then mean and std over the seeds.

use serde::Serialize;

use crate::config::{Preset, PresetKind};
use crate::eval::{self, EvalSetup, RunPlan, StartMode};
use crate::plume::{stats, Scenario};
use crate::rng;
use crate::strategies::moth::MothParams;
use crate::strategies::{run_plan, Strategy, StrategyKind};
use crate::table::{Num, Table};

/// One seed's row of the calibration table.
#[derive(Clone, Debug, Serialize)]
pub struct SeedRow {
    pub seed: u64,
    /// Sensed fraction (c >= C_thr) of the 80 x 80 m plume area, mean over frames.
    pub sensed_fraction_area: f64,
    /// The same area over the world with its border (120 x 120 m).
    pub sensed_fraction_world: f64,
    /// Mean reading within 6 m of the source (zeros included).
    pub near_mean_reading: f64,
    /// Its downwind half.
    pub near_mean_reading_downwind: f64,
    /// The largest temporal mean reading of a cell within 6 m of the
    /// source (where a robot parked on the best spot would read, on
    /// average), and the mean reading over the plume-start box.
    pub near_peak_mean_reading: f64,
    pub plume_box_mean_reading: f64,
    pub centre_cv: Option<f64>,
    pub border_cv: Option<f64>,
    /// Temporal std of the reading in the centre band and the border bands.
    pub centre_std: f64,
    pub border_std: Option<f64>,
    /// Sensed fraction just upwind / just downwind of the source.
    pub upwind_sensed: f64,
    pub downwind_sensed: f64,
    /// The moth with the paper's parameters, plume starts.
    pub moth_p: f64,
    #[serde(rename = "moth_d_T_mean")]
    pub moth_d_t_mean: f64,
    #[serde(rename = "moth_d_T_std")]
    pub moth_d_t_std: f64,
    /// The preset's FSM, random starts.
    pub fsm_p: f64,
    #[serde(rename = "fsm_d_T_mean")]
    pub fsm_d_t_mean: f64,
}

/// Mean and std over seeds of each column.
#[derive(Clone, Debug, Serialize)]
pub struct Spread {
    pub mean: f64,
    pub std: f64,
    pub min: f64,
    pub max: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct Calibration {
    pub preset: String,
    pub model: String,
    pub c_thr: u8,
    pub runs: u32,
    pub moth: MothParams,
    pub fsm: StrategyKind,
    pub rows: Vec<SeedRow>,
    /// Column name -> spread over seeds.
    pub summary: Vec<(String, Spread)>,
}

/// The paper's optimised moth parameters for the preset (low's for a
/// preset of the user's own).
fn paper_moth(preset: &Preset) -> MothParams {
    crate::paper::paper(preset.kind().unwrap_or(PresetKind::Low)).moth_params
}

/// One seed's row: `scenario` must be scenario `seed` of `preset`.
pub fn seed_row(
    preset: &Preset,
    scenario: Scenario,
    runs: u32,
    key_seed: u64,
    fsm_genes: Option<&[f32]>,
) -> crate::error::Result<SeedRow> {
    let thr = preset.c_thr;
    let seed = scenario.info.seed;
    let st = stats::compute(&scenario, thr);
    let near = stats::near(&scenario, thr, preset.robot.near_radius);
    let edge = stats::edge(&scenario, thr, 4.0);
    let sides = stats::source_sides(&scenario, thr);
    let box_mean = stats::box_mean_reading(&scenario, thr, preset.robot.plume_box);
    let setup = EvalSetup::new(preset, vec![scenario])?;
    let key = rng::key_from_seed(key_seed);
    let moth = Strategy::Moth(paper_moth(preset));
    let plan = RunPlan::single(key, runs, StartMode::Plume, &setup.robot);
    let m = eval::summarize(&run_plan(&setup, &plan, &|_| moth.controller(&setup)));
    let fsm = Strategy::fsm(StrategyKind::fsm_for(preset.kind()), fsm_genes);
    let plan = RunPlan::single(key, runs, StartMode::Random, &setup.robot);
    let f = eval::summarize(&run_plan(&setup, &plan, &|_| fsm.controller(&setup)));
    Ok(SeedRow {
        seed,
        sensed_fraction_area: st.sensed_fraction,
        sensed_fraction_world: st.sensed_fraction_world,
        near_mean_reading: near.mean_reading,
        near_mean_reading_downwind: near.mean_reading_downwind,
        near_peak_mean_reading: near.peak_mean_reading,
        plume_box_mean_reading: box_mean,
        centre_cv: edge.centre_cv,
        border_cv: edge.border_cv,
        centre_std: edge.centre_std,
        border_std: edge.border_std,
        upwind_sensed: sides.upwind,
        downwind_sensed: sides.downwind,
        moth_p: m.p_within_6m,
        moth_d_t_mean: m.d_t_mean,
        moth_d_t_std: m.d_t_std,
        fsm_p: f.p_within_6m,
        fsm_d_t_mean: f.d_t_mean,
    })
}

/// The table's columns, in print order, with how to read them from a row.
#[allow(clippy::type_complexity)]
pub const COLUMNS: [(&str, fn(&SeedRow) -> Option<f64>); 17] = [
    ("sensed_area", |r| Some(r.sensed_fraction_area)),
    ("sensed_world", |r| Some(r.sensed_fraction_world)),
    ("near6", |r| Some(r.near_mean_reading)),
    ("near6_down", |r| Some(r.near_mean_reading_downwind)),
    ("near6_peak", |r| Some(r.near_peak_mean_reading)),
    ("box", |r| Some(r.plume_box_mean_reading)),
    ("cv_centre", |r| r.centre_cv),
    ("cv_border", |r| r.border_cv),
    ("std_centre", |r| Some(r.centre_std)),
    ("std_border", |r| r.border_std),
    ("upwind", |r| Some(r.upwind_sensed)),
    ("downwind", |r| Some(r.downwind_sensed)),
    ("moth_P", |r| Some(r.moth_p)),
    ("moth_dT", |r| Some(r.moth_d_t_mean)),
    ("moth_dT_std", |r| Some(r.moth_d_t_std)),
    ("fsm_P", |r| Some(r.fsm_p)),
    ("fsm_dT", |r| Some(r.fsm_d_t_mean)),
];

/// Mean, std (population), min and max of the values.
pub fn spread(v: &[f64]) -> Spread {
    let n = v.len().max(1) as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    Spread {
        mean,
        std: var.sqrt(),
        min: v.iter().copied().fold(f64::INFINITY, f64::min),
        max: v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    }
}

impl Calibration {
    pub fn new(preset: &Preset, runs: u32, rows: Vec<SeedRow>) -> Calibration {
        let summary = COLUMNS
            .iter()
            .map(|(name, get)| {
                let v: Vec<f64> = rows.iter().filter_map(get).collect();
                (name.to_string(), spread(&v))
            })
            .collect();
        Calibration {
            preset: preset.name.clone(),
            model: preset.plume.model.to_string(),
            c_thr: preset.c_thr,
            runs,
            moth: paper_moth(preset),
            fsm: StrategyKind::fsm_for(preset.kind()),
            rows,
            summary,
        }
    }

    /// A Markdown table: one row per seed, then mean +- std and min-max.
    pub fn to_markdown(&self) -> String {
        let f = Num::Tenths;
        let mut t = Table::new(
            std::iter::once(("seed", Num::Plain)).chain(COLUMNS.iter().map(|(n, _)| (*n, f))),
        );
        for r in &self.rows {
            t.push(
                std::iter::once(r.seed.into())
                    .chain(COLUMNS.iter().map(|(_, get)| get(r).into()))
                    .collect(),
            );
        }
        let summary = |label: &str, cell: &dyn Fn(&Spread) -> String| {
            std::iter::once(label.into())
                .chain(self.summary.iter().map(|(_, s)| cell(s).into()))
                .collect()
        };
        t.push(summary("mean +- std", &|s| {
            format!("{} +- {}", f.show(s.mean), f.show(s.std))
        }));
        t.push(summary("min - max", &|s| {
            format!("{} - {}", f.show(s.min), f.show(s.max))
        }));
        format!(
            "preset {} ({} model, C_thr {}), {} runs per strategy and seed; moth with the paper's parameters from plume starts, {} from random starts\n\n{}",
            self.preset, self.model, self.c_thr, self.runs, self.fsm, t.markdown()
        )
    }
}
