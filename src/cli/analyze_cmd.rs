//! `gpuevo trace` and `gpuevo analyze ...`: resolve the controller (a run
//! folder's champion, a genome, a moth file or a built-in FSM), its preset
//! (recorded in the file, `--preset` wins) and scenarios, run the analysis
//! and write its PNG + CSV + JSON into `--out`.

use std::path::PathBuf;

use anyhow::Result;

use super::args::{
    AnalyzeCmd, FsmChoice, GradientArgs, GridArgs, PuffsArgs, ReplaceArgs, StrategyArgs, TraceArgs,
    WindAngleArgs,
};
use super::common::scenarios;
use crate::analysis::{gradient, grid, puffs, replace, trace, wind_angle};
use crate::config::{Preset, PresetKind};
use crate::ctrnn::Genome;
use crate::error::Error;
use crate::eval::{EvalSetup, RunPlan};
use crate::gpu::Backend;
use crate::protocol::run_dir;
use crate::rng;
use crate::strategies::params::MothFile;
use crate::strategies::{run_one, Env, Strategy, StrategyKind, World};

/// A resolved strategy: its parameters, preset, setup and output folder.
pub struct Resolved {
    pub strategy: Strategy,
    pub preset: Preset,
    pub setup: EvalSetup,
    pub out: PathBuf,
    pub key: u32,
    /// For titles: "ctrnn (low, evolution 2)".
    pub label: String,
}

pub fn resolve(a: &StrategyArgs) -> Result<Resolved> {
    resolve_checked(a, |_| Ok(()))
}

/// As [`resolve`], running `check` on the preset before any scenario is
/// loaded or generated (cheap input errors first).
pub fn resolve_checked(
    a: &StrategyArgs,
    check: impl FnOnce(&Preset) -> Result<()>,
) -> Result<Resolved> {
    let (strategy, recorded, what) = if let Some(dir) = &a.run {
        let (genome, recorded) = run_dir::champion(dir, a.evolution)?;
        let what = match a.evolution {
            Some(k) => format!("evolution {k}"),
            None => "champion".into(),
        };
        (Strategy::Ctrnn(genome), recorded, what)
    } else if let Some(p) = &a.genome {
        (
            Strategy::Ctrnn(Genome::load(p)?),
            run_dir::recorded_preset(p),
            p.file_name()
                .map(|f| f.to_string_lossy().into_owned())
                .unwrap_or_default(),
        )
    } else if let Some(p) = &a.moth {
        let f = MothFile::load(p)?;
        (
            Strategy::Moth(f.body.params),
            PresetKind::from_name(&f.preset),
            "moth".into(),
        )
    } else if let Some(f) = a.fsm {
        let (k, p) = match f {
            FsmChoice::Low => (StrategyKind::FsmLow, PresetKind::Low),
            FsmChoice::High => (StrategyKind::FsmHigh, PresetKind::High),
        };
        (Strategy::fsm(k, None), Some(p), k.name().into())
    } else {
        return Err(Error::Input(
            "name a controller: --run DIR (an evolve output folder), --genome FILE, --moth FILE or --fsm low|high"
                .into(),
        )
        .into());
    };
    let kind = a.preset.or(recorded).unwrap_or(PresetKind::Low);
    let preset = Preset::builtin(kind)?;
    check(&preset)?;
    let backend = Backend::resolve(a.backend.backend)?;
    let seeds: Vec<u64> = preset.seeds(a.scenario);
    let scen = scenarios(&preset, &seeds, a.cache.as_deref(), &backend)?;
    let setup = EvalSetup::new(&preset, scen)?;
    std::fs::create_dir_all(&a.out).map_err(|e| Error::io(&a.out, e))?;
    let label = format!("{} ({}, {what})", strategy.kind(), preset.name);
    Ok(Resolved {
        strategy,
        preset,
        setup,
        out: a.out.clone(),
        key: rng::key_from_seed(a.seed),
        label,
    })
}

fn scenario_ids(r: &Resolved) -> Vec<u32> {
    (0..r.setup.scenarios.len() as u32).collect()
}

fn parse_start(s: &str) -> Result<[f32; 3]> {
    let v: Vec<f32> = s
        .split(',')
        .map(|p| p.trim().parse::<f32>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| Error::Input(format!("--start {s}: expected three numbers x,y,psi")))?;
    if v.len() != 3 || v.iter().any(|x| !x.is_finite()) {
        return Err(Error::Input(format!("--start {s}: expected three numbers x,y,psi")).into());
    }
    Ok([v[0], v[1], v[2]])
}

pub fn trace(a: TraceArgs) -> Result<()> {
    let start = a.start.as_deref().map(parse_start).transpose()?;
    let r = resolve_checked(&a.strategy, |p| match start {
        Some([x, y, _]) => Ok(trace::check_start(&p.plume, x, y)?),
        None => Ok(()),
    })?;
    let spec = trace::spec(
        &r.setup,
        a.scenario_index,
        start,
        a.start_seed,
        a.start_mode,
        a.strategy.seed,
    )?;
    let mut ctrl = r.strategy.controller(&r.setup);
    let (res, steps) = run_one(&r.setup, &spec, ctrl.as_mut(), &Env::standard(), true);
    trace::write(
        &r.out,
        &r.setup,
        &spec,
        r.strategy.kind(),
        &res,
        &steps,
        &r.label,
    )?;
    eprintln!(
        "start ({:.2}, {:.2}, {:.3} rad): d_T = {:.2} m, ended within 6 m: {}, I/H = {:.3}, c_mean = {:.2}",
        spec.x0, spec.y0, spec.psi0, res.d_t, res.ended, res.mi_norm, res.c_mean
    );
    if a.gif {
        let track: Vec<(f32, f32, bool)> = steps.iter().map(|s| (s.x, s.y, s.o4)).collect();
        let scen = &r.setup.scenarios[spec.scenario as usize];
        crate::plume::render::write_track_gif(
            scen,
            &track,
            a.gif_every,
            3,
            &r.out.join("trajectory.gif"),
        )?;
    }
    eprintln!(
        "wrote trace.csv, trace.json, trajectory.png, activations.png{} into {}",
        if a.gif { ", trajectory.gif" } else { "" },
        r.out.display()
    );
    Ok(())
}

pub fn analyze(c: AnalyzeCmd) -> Result<()> {
    match c {
        AnalyzeCmd::WindAngle(a) => wind_angle_cmd(a),
        AnalyzeCmd::Grid(a) => grid_cmd(a),
        AnalyzeCmd::Gradient(a) => gradient_cmd(a),
        AnalyzeCmd::Replace(a) => replace_cmd(a),
        AnalyzeCmd::Puffs(a) => puffs_cmd(a),
    }
}

fn print_json(v: &impl serde::Serialize) {
    outln!("{}", serde_json::to_string_pretty(v).expect("serialises"));
}

fn wind_angle_cmd(a: WindAngleArgs) -> Result<()> {
    let r = resolve(&a.strategy)?;
    let make = |_: usize| r.strategy.controller(&r.setup);
    let w = wind_angle::wind_angle(
        &r.setup,
        &make,
        &wind_angle::WindAngleOpts {
            runs: a.runs,
            key: r.key,
            t_min: a.t_min,
            wind: r.preset.plume.wind_mean,
            bins: wind_angle::BINS,
        },
    );
    let paper = r
        .preset
        .kind()
        .map(|k| crate::paper::paper(k).wind_angle_deg);
    wind_angle::write(
        &r.out,
        &w,
        &format!("{}: wind angle during plume search", r.label),
        paper,
    )?;
    print_json(&serde_json::json!({
        "mean_deg": w.mean_deg, "std_deg": w.std_deg, "samples": w.samples, "runs": w.runs,
    }));
    Ok(())
}

fn grid_cmd(a: GridArgs) -> Result<()> {
    let r = resolve(&a.strategy)?;
    let make = |_: usize| r.strategy.controller(&r.setup);
    let g = grid::grid(
        &r.setup,
        &make,
        &grid::GridOpts {
            cell: a.cell,
            runs_per_cell: a.runs,
            key: r.key,
            world: a.world,
            wind: None,
            scenario: 0,
        },
    )?;
    let world = match a.world {
        World::Toroid => "random toroid",
        World::Infinite => "infinite world",
    };
    grid::write(
        &r.out,
        &g,
        &r.setup,
        &format!("{}: P(d_T <= 6 m) per start, {world}", r.label),
    )?;
    print_json(&serde_json::json!({
        "p_mean": g.p_mean, "world": g.world, "cells": g.cells.len(), "runs_per_cell": g.runs_per_cell,
    }));
    Ok(())
}

fn gradient_cmd(a: GradientArgs) -> Result<()> {
    let r = resolve(&a.strategy)?;
    let make = |_: usize| r.strategy.controller(&r.setup);
    let g = gradient::gradient(
        &r.setup,
        &make,
        &gradient::GradientOpts {
            runs: a.runs,
            key: r.key,
            start: a.start,
            h: 1.0,
            bins: 36,
            scenarios: scenario_ids(&r),
        },
    );
    gradient::write(
        &r.out,
        &g,
        &format!("{}: heading relative to the gradient", r.label),
    )?;
    print_json(&serde_json::json!({
        "mean_deg": g.mean_deg, "frac_within_45deg": g.frac_within_45deg,
        "frac_perpendicular": g.frac_perpendicular, "samples": g.samples,
    }));
    Ok(())
}

fn replace_cmd(a: ReplaceArgs) -> Result<()> {
    let r = resolve(&a.strategy)?;
    let Strategy::Ctrnn(genome) = &r.strategy else {
        return Err(Error::Input(format!(
            "analyze replace needs a CTRNN (--run or --genome); {} has no network inputs",
            r.strategy.kind()
        ))
        .into());
    };
    let inputs: Vec<usize> = if a.input.is_empty() {
        (0..4).collect()
    } else {
        a.input.iter().map(|i| *i as usize).collect()
    };
    let rep = replace::replace(
        &r.setup,
        genome,
        &replace::ReplaceOpts {
            runs: a.runs,
            key: r.key,
            start: a.start,
            scenarios: scenario_ids(&r),
            inputs,
            with: match (a.paper, a.constant) {
                (Some(t), _) => replace::With::Paper(t),
                (None, Some(v)) => replace::With::Constant(v),
                (None, None) => replace::With::Independent,
            },
            on: a.network,
        },
    );
    let what = match a.network {
        crate::strategies::ReplaceOn::Shadow => "inputs replaced on a shadow network (o4 scored)",
        crate::strategies::ReplaceOn::Driving => "inputs replaced on the driving network",
    };
    replace::write(&r.out, &rep, &format!("{}: {what}", r.label))?;
    print_json(&rep);
    Ok(())
}

fn puffs_cmd(a: PuffsArgs) -> Result<()> {
    let r = resolve(&a.strategy)?;
    let make = |_: usize| r.strategy.controller(&r.setup);
    let plan = RunPlan::round_robin(
        r.key,
        0,
        1,
        &[0],
        1,
        crate::eval::StartMode::Random,
        &r.setup.robot,
    );
    let rep = puffs::puffs(
        &r.setup,
        &make,
        &puffs::PuffOpts {
            levels: a.levels,
            spec: plan.runs[0],
            wind: r.preset.plume.wind_mean,
            t_first: a.t_first,
        },
    );
    puffs::write(&r.out, &rep, &r.label)?;
    print_json(&rep);
    Ok(())
}
