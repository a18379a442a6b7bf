//! `gpuevo moth eval` and `gpuevo fsm eval`: a hand-coded strategy on a
//! preset's test (or training) scenarios, printing d_T mean and std and
//! P(d_T <= 6 m).

use anyhow::Result;
use serde::Serialize;

use super::args::{FsmEvalArgs, MothEvalArgs, StrategyEvalArgs};
use super::common::{load_preset, scenarios};
use crate::config::Preset;
use crate::config::ScenarioSet;
use crate::error::Error;
use crate::eval::{self, EvalSetup, RunPlan, StartMode};
use crate::gpu::Backend;
use crate::strategies::fsm::FsmHighParams;
use crate::strategies::moth::MothParams;
use crate::strategies::params::{FsmFile, MothFile};
use crate::strategies::{run_plan, Strategy, StrategyKind};

#[derive(Serialize)]
struct Output<P: Serialize> {
    strategy: StrategyKind,
    preset: String,
    scenario: ScenarioSet,
    start: StartMode,
    seed: u64,
    runs: usize,
    #[serde(rename = "d_T_mean")]
    d_t_mean: f64,
    #[serde(rename = "d_T_std")]
    d_t_std: f64,
    p_within_6m: f64,
    p_ever_within_6m: f64,
    params: P,
}

fn evaluate<P: Serialize>(
    preset: &Preset,
    c: &StrategyEvalArgs,
    default_start: StartMode,
    strategy: &Strategy,
    params: P,
) -> Result<()> {
    let seeds: Vec<u64> = preset.seeds(c.scenario);
    // the strategies run on the CPU runner; scenarios are generated there too
    let scen = scenarios(preset, &seeds, c.cache.as_deref(), &Backend::Cpu)?;
    let setup = EvalSetup::new(preset, scen)?;
    let start = c.start.unwrap_or(default_start);
    let ids: Vec<u32> = (0..seeds.len() as u32).collect();
    let plan = RunPlan::round_robin(
        crate::rng::key_from_seed(c.seed),
        0..1,
        &ids,
        c.runs,
        start,
        &setup.robot,
    );
    let res = run_plan(&setup, &plan, &|_| strategy.controller(&setup));
    let strategy = strategy.kind();
    let s = eval::summarize(&res);
    let out = Output {
        strategy,
        preset: preset.name.clone(),
        scenario: c.scenario,
        start,
        seed: c.seed,
        runs: s.runs,
        d_t_mean: s.d_t_mean,
        d_t_std: s.d_t_std,
        p_within_6m: s.p_within_6m,
        p_ever_within_6m: s.p_passed,
        params,
    };
    if c.json {
        outln!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        outln!(
            "{strategy} on preset {} ({:?} scenario, {start} starts, {} runs)\nd_T           {:.2} +- {:.2} m\nP(d_T <= 6 m) {:.3}\nP(ever <= 6 m) {:.3}",
            preset.name, c.scenario, s.runs, s.d_t_mean, s.d_t_std, s.p_within_6m, s.p_passed
        );
    }
    Ok(())
}

pub fn moth_eval(a: MothEvalArgs) -> Result<()> {
    let preset = load_preset(&a.preset)?;
    let p = match &a.params {
        Some(path) => MothFile::load(path)?.body.params,
        None => {
            let (Some(t_m), Some(v), Some(c_m), Some(turn)) = (a.t_m, a.v, a.c_m, a.turn) else {
                return Err(Error::Input(
                    "give --params FILE or all of --t-m, --v, --c-m and --turn".into(),
                )
                .into());
            };
            let p = MothParams {
                t_m,
                v,
                c_m,
                turn_deg_s: turn,
            };
            p.validate().map_err(Error::Input)?;
            p
        }
    };
    evaluate(&preset, &a.common, StartMode::Plume, &Strategy::Moth(p), p)
}

pub fn fsm_eval(a: FsmEvalArgs) -> Result<()> {
    let preset = load_preset(&a.preset)?;
    let want = StrategyKind::fsm_for(preset.kind());
    let genes = match &a.params {
        Some(path) => {
            let f = FsmFile::load(path)?;
            if f.body.strategy != want {
                return Err(Error::Input(format!(
                    "{} holds {} parameters but preset {} uses {want}",
                    path.display(),
                    f.body.strategy,
                    preset.name
                ))
                .into());
            }
            Some(f.body.genes)
        }
        None => None,
    };
    let mut strategy = Strategy::fsm(want, genes.as_deref());
    if let Some(side) = a.side {
        if want != StrategyKind::FsmHigh {
            return Err(
                Error::Input("--side applies to FSM-high (preset high) only".into()).into(),
            );
        }
        strategy = Strategy::FsmHigh(FsmHighParams {
            search_side: side,
            ..genes
                .as_deref()
                .map(FsmHighParams::from_genes)
                .unwrap_or_default()
        });
    }
    evaluate(&preset, &a.common, StartMode::Random, &strategy, genes)
}
