//! `gpuevo trace` and `gpuevo analyze ...`: resolve the controller (a run
//! folder's champion, a genome, a moth file or a built-in FSM), its preset
//! (recorded in the file, `--preset` wins) and scenarios, run the analysis
//! and write its PNG + CSV + JSON into `--out`.

use std::path::PathBuf;

use anyhow::Result;

use super::args::{
    AnalyzeCmd, CorrelationsArgs, FsmChoice, GradientArgs, GridArgs, IntervalArgs, O4Args,
    PaperChoice, PuffsArgs, ReplaceArgs, RunSample, SampleArgs, StaticArgs, StrategyArgs,
    TraceArgs, WindAngleArgs,
};
use super::common::scenarios;
use crate::analysis::replace::PaperTest;
use crate::analysis::{
    animate, correlations, gradient, grid, interval_replace, o4_hist, puffs, replace, static_plume,
    trace, typical, wind_angle,
};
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

/// The typical successful run and the pool of `r` (`analysis::typical`).
fn successes(r: &Resolved, s: &SampleArgs, scenario: u32) -> typical::Successes {
    let make = |_: usize| r.strategy.controller(&r.setup);
    progress(&format!(
        "choosing the typical run: {} random starts ...",
        s.candidates
    ));
    typical::successes(
        &r.setup,
        &make,
        r.key,
        s.candidates,
        scenario,
        s.pool as usize,
    )
}

fn progress(text: &str) {
    if !crate::cli::output::quiet() {
        eprintln!("{text}");
    }
}

fn say_typical(t: &typical::Successes) {
    let pool = if t.pool.is_empty() {
        String::new()
    } else {
        format!("; pool: the first {} successes", t.pool.len())
    };
    progress(&format!(
        "typical run: start {} of {} ({} successes, median d_T {}){pool}",
        t.typical.map_or("-".into(), |i| i.to_string()),
        t.candidates,
        t.successes,
        t.median_d_t.map_or("-".into(), |m| format!("{m:.2} m")),
    ));
}

/// An error before any work when the controller named is not a CTRNN.
fn require_network(a: &StrategyArgs, what: &str) -> Result<()> {
    if a.run.is_none() && a.genome.is_none() && (a.moth.is_some() || a.fsm.is_some()) {
        let kind = if a.moth.is_some() {
            "the moth"
        } else {
            "an FSM"
        };
        return Err(Error::Input(format!(
            "{what} needs a CTRNN (--run or --genome); {kind} has no network inputs"
        ))
        .into());
    }
    Ok(())
}

/// The controller as a CTRNN genome, or an error naming the analysis.
fn need_ctrnn<'a>(r: &'a Resolved, what: &str) -> Result<&'a Genome> {
    match &r.strategy {
        Strategy::Ctrnn(g) => Ok(g),
        s => Err(Error::Input(format!(
            "{what} needs a CTRNN (--run or --genome); {} has no network inputs",
            s.kind()
        ))
        .into()),
    }
}

pub fn trace(a: TraceArgs) -> Result<()> {
    let start = a.start.as_deref().map(parse_start).transpose()?;
    let anim_path = match (&a.animate, a.gif) {
        (Some(p), _) => Some(p.clone()),
        (None, true) => Some(a.strategy.out.join("trajectory.gif")),
        (None, false) => None,
    };
    if let Some(p) = &anim_path {
        if p.extension().and_then(|e| e.to_str()) != Some("gif") {
            return Err(Error::Input(format!(
                "--animate {}: the file name must end in .gif",
                p.display()
            ))
            .into());
        }
    }
    let r = resolve_checked(&a.strategy, |p| match start {
        Some([x, y, _]) => Ok(trace::check_start(&p.plume, x, y)?),
        None => Ok(()),
    })?;
    let chosen = if a.typical {
        let t = successes(
            &r,
            &SampleArgs {
                candidates: typical::CANDIDATES,
                pool: 0,
            },
            a.scenario_index.min(r.setup.scenarios.len() as u32 - 1),
        );
        say_typical(&t);
        Some(t)
    } else {
        None
    };
    let spec = match &chosen {
        Some(t) => t.typical_or_err()?,
        None => trace::spec(
            &r.setup,
            a.scenario_index,
            start,
            a.start_seed,
            a.start_mode,
            a.strategy.seed,
        )?,
    };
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
        chosen.as_ref(),
    )?;
    eprintln!(
        "start ({:.2}, {:.2}, {:.3} rad): d_T = {:.2} m, ended within 6 m: {}, I/H = {:.3}, c_mean = {:.2}",
        spec.x0, spec.y0, spec.psi0, res.d_t, res.ended, res.mi_norm, res.c_mean
    );
    let mut wrote = String::new();
    if let Some(p) = &anim_path {
        if let Some(dir) = p.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        }
        let scen = &r.setup.scenarios[spec.scenario as usize];
        let info = animate::animate(
            scen,
            &steps,
            r.setup.robot.near_radius,
            &r.label,
            &animate::AnimOpts {
                every: a.every,
                fps: a.fps,
            },
            p,
        )?;
        wrote = format!(
            "; {} ({} frames, {}x{}, {:.1} MB)",
            p.display(),
            info.frames,
            info.width,
            info.height,
            info.bytes as f64 / 1e6
        );
    }
    eprintln!(
        "wrote trace.csv, trace.json, trajectory.png, activations.png into {}{wrote}",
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
        AnalyzeCmd::IntervalReplace(a) => interval_cmd(a),
        AnalyzeCmd::Correlations(a) => correlations_cmd(a),
        AnalyzeCmd::StaticPlume(a) => static_cmd(a),
        AnalyzeCmd::O4Histogram(a) => o4_cmd(a),
    }
}

fn print_json(v: &impl serde::Serialize) {
    outln!("{}", serde_json::to_string_pretty(v).expect("serialises"));
}

fn wind_angle_cmd(a: WindAngleArgs) -> Result<()> {
    let r = resolve(&a.strategy)?;
    let make = |_: usize| r.strategy.controller(&r.setup);
    let opts = wind_angle::WindAngleOpts {
        runs: a.runs,
        key: r.key,
        t_min: a.t_min,
        wind: r.preset.plume.wind_mean,
        bins: wind_angle::BINS,
    };
    let w = wind_angle::wind_angle(&r.setup, &make, &opts);
    let paper = r.preset.kind().map(|k| {
        let p = crate::paper::paper(k);
        (p.wind_angle_deg, p.analyses.wind_angle_sd_deg)
    });
    wind_angle::write(
        &r.out,
        &w,
        &format!("{}: wind angle during plume search", r.label),
        paper,
    )?;
    let mut doc = serde_json::json!({
        "mean_deg": w.mean_deg, "std_deg": w.std_deg, "samples": w.samples, "runs": w.runs,
    });
    if a.all_evolutions {
        let dir = a
            .strategy
            .run
            .as_ref()
            .expect("clap: --all-evolutions requires --run");
        let res = run_dir::read_results(dir)?;
        let genomes: Vec<(u32, Genome)> = res
            .evolutions
            .iter()
            .map(|e| Ok((e.evolution, run_dir::champion(dir, Some(e.evolution))?.0)))
            .collect::<crate::error::Result<_>>()?;
        let all = wind_angle::all_evolutions(&r.setup, &genomes, &opts);
        wind_angle::write_all(
            &r.out,
            &all,
            &format!("ctrnn ({}): wind angle of every evolution", r.preset.name),
            paper,
        )?;
        doc["evolutions"] = serde_json::to_value(&all).expect("serialises");
    }
    print_json(&doc);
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
        "ends": g.ends, "passes_only": g.passes_only, "never": g.never, "d_T_max": g.d_t_max,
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
    let brief = |x: &gradient::GradientSample| {
        serde_json::json!({
            "mean_deg": x.mean_deg, "frac_within_45deg": x.frac_within_45deg,
            "frac_perpendicular": x.frac_perpendicular, "resultant_length": x.resultant_length,
            "peak_abs_deg": x.peak_abs_deg, "samples": x.samples,
        })
    };
    print_json(&serde_json::json!({
        "in_odor": brief(&g.in_odor), "entire_run": brief(&g.entire_run),
    }));
    Ok(())
}

fn replace_cmd(a: ReplaceArgs) -> Result<()> {
    require_network(&a.strategy, "analyze replace")?;
    let r = resolve(&a.strategy)?;
    let genome = need_ctrnn(&r, "analyze replace")?;
    let inputs: Vec<usize> = if a.input.is_empty() {
        (0..4).collect()
    } else {
        a.input.iter().map(|i| *i as usize).collect()
    };
    let specs = match a.sample {
        RunSample::Random => None,
        RunSample::Typical | RunSample::Pool => {
            let t = successes(&r, &a.pool, 0);
            say_typical(&t);
            Some(if a.sample == RunSample::Typical {
                vec![t.typical_or_err()?]
            } else {
                t.pool_specs.clone()
            })
        }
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
                (Some(PaperChoice::S1Baseline), _) => replace::With::Paper(PaperTest::S1Baseline),
                (Some(PaperChoice::S2Low), _) => replace::With::Paper(PaperTest::S2Low),
                (Some(PaperChoice::WindDelayed), _) => replace::With::Paper(PaperTest::WindDelayed),
                (Some(PaperChoice::All), _) => replace::With::Papers,
                (None, Some(v)) => replace::With::Constant(v),
                (None, None) => replace::With::Independent,
            },
            on: a.network,
            specs,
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
    if a.onsets.len() > crate::strategies::runner::MAX_SCHEDULED_PUFFS {
        return Err(Error::Input(format!(
            "--onsets: {} onsets, at most {}",
            a.onsets.len(),
            crate::strategies::runner::MAX_SCHEDULED_PUFFS
        ))
        .into());
    }
    let r = resolve(&a.strategy)?;
    let make = |_: usize| r.strategy.controller(&r.setup);
    let plan = RunPlan::single(
        r.key,
        a.pool,
        crate::eval::StartMode::Random,
        &r.setup.robot,
    );
    let rep = puffs::puffs(
        &r.setup,
        &make,
        &puffs::PuffOpts {
            levels: a.levels,
            spec: plan.runs[0],
            pool: plan.runs.clone(),
            wind: r.preset.plume.wind_mean,
            t_first: a.t_first,
            onsets: a.onsets,
            onset_level: a.onset_level,
            genome: match &r.strategy {
                Strategy::Ctrnn(g) => Some(g.clone()),
                _ => None,
            },
        },
    );
    puffs::write(&r.out, &rep, &r.label)?;
    print_json(&rep);
    Ok(())
}

fn interval_cmd(a: IntervalArgs) -> Result<()> {
    require_network(&a.strategy, "analyze interval-replace")?;
    if a.durations.iter().any(|d| !(d.is_finite() && *d > 0.0)) {
        return Err(Error::Input(
            "--durations: every duration must be a positive number of seconds".into(),
        )
        .into());
    }
    let r = resolve(&a.strategy)?;
    let genome = need_ctrnn(&r, "analyze interval-replace")?;
    let t = successes(&r, &a.sample, 0);
    say_typical(&t);
    let typ = vec![t.typical_or_err()?];
    let o = interval_replace::IntervalOpts {
        tests: if a.test.is_empty() {
            PaperTest::ALL.to_vec()
        } else {
            a.test.clone()
        },
        durations_s: a.durations.clone(),
        onsets_per_run: a.onsets as usize,
        ..Default::default()
    };
    progress("replacing inputs for intervals on the shadow network ...");
    let rep = interval_replace::interval(&r.setup, genome, &typ, &t.pool_specs, &o);
    interval_replace::write(
        &r.out,
        &rep,
        &format!("{}: inputs replaced for D s on a shadow network", r.label),
    )?;
    print_json(&serde_json::json!({
        "typical": rep.typical.shortest_effective_s, "pool": rep.pool.shortest_effective_s,
        "pool_runs_with_onsets": rep.pool.runs_with_onsets,
    }));
    Ok(())
}

fn correlations_cmd(a: CorrelationsArgs) -> Result<()> {
    require_network(&a.strategy, "analyze correlations")?;
    let r = resolve(&a.strategy)?;
    need_ctrnn(&r, "analyze correlations")?;
    let make = |_: usize| r.strategy.controller(&r.setup);
    let t = successes(&r, &a.sample, 0);
    say_typical(&t);
    let typ = vec![t.typical_or_err()?];
    let c = correlations::correlations(
        &r.setup,
        &make,
        &typ,
        &t.pool_specs,
        r.preset.kind() == Some(PresetKind::Low),
    );
    correlations::write(&r.out, &c, &format!("{}: inputs against outputs", r.label))?;
    print_json(&c);
    Ok(())
}

fn static_cmd(a: StaticArgs) -> Result<()> {
    let r = resolve(&a.strategy)?;
    let make = |_: usize| r.strategy.controller(&r.setup);
    let rep = static_plume::static_plume(
        &r.setup,
        &make,
        &static_plume::StaticOpts {
            kinds: a.plume.clone(),
            frame: a.frame,
            pool_runs: a.runs,
            key: r.key,
        },
    );
    static_plume::write(&r.out, &rep, &r.setup, &r.label)?;
    print_json(&rep);
    Ok(())
}

fn o4_cmd(a: O4Args) -> Result<()> {
    let r = resolve(&a.strategy)?;
    let make = |_: usize| r.strategy.controller(&r.setup);
    let t = successes(&r, &a.sample, 0);
    say_typical(&t);
    let typ = vec![t.typical_or_err()?];
    let h = o4_hist::o4_hist(&r.setup, &make, &typ, &t.pool_specs);
    o4_hist::write(&r.out, &h, &r.label)?;
    let brief = |s: &o4_hist::O4Sample| {
        serde_json::json!({
            "runs": s.runs, "mi_norm_mean": s.mi_norm_mean, "mean_gap": s.mean_gap,
            "inside_mean": s.inside.mean, "outside_mean": s.outside.mean,
            "inside_frac_nonnegative": s.inside.frac_nonnegative,
            "outside_frac_nonnegative": s.outside.frac_nonnegative,
        })
    };
    print_json(&serde_json::json!({"typical": brief(&h.typical), "pool": brief(&h.pool)}));
    Ok(())
}
