//! `gpuevo trace` and `gpuevo analyze ...`: the flags to the controller's
//! source and the analysis's options, the subject resolved
//! (`analysis::subject`: its preset, recorded in the file, `--preset`
//! wins, and scenarios), then the analysis's library function
//! (`analysis::<name>::run`, the one `analysis::suite` calls), which writes
//! its PNG + CSV + JSON into `--out`; its numbers on stdout.

use anyhow::Result;

use super::args::{
    AnalyzeCmd, CorrelationsArgs, GradientArgs, GridArgs, IntervalArgs, O4Args, PuffsArgs,
    ReplaceArgs, RunSample, StaticArgs, StrategyArgs, TraceArgs, WindAngleArgs,
};
use super::common::scenarios;
use crate::analysis::subject::{Pick, Subject};
use crate::analysis::{
    animate, correlations, gradient, grid, interval_replace, o4_hist, puffs, replace, static_plume,
    trace, wind_angle,
};
use crate::config::{Preset, PresetKind};
use crate::error::Error;
use crate::eval::EvalSetup;
use crate::gpu::Backend;
use crate::protocol::run_dir;

/// An error before any work when the controller named is not a CTRNN.
fn require_network(a: &StrategyArgs, what: &str) -> Result<()> {
    match a.source() {
        Ok(s) => Ok(s.needs_network(what)?),
        Err(_) => Ok(()),
    }
}

pub fn resolve(a: &StrategyArgs) -> Result<Subject> {
    resolve_checked(a, |_| Ok(()))
}

/// As [`resolve`], running `check` on the preset before any scenario is
/// loaded or generated (cheap input errors first).
pub fn resolve_checked(
    a: &StrategyArgs,
    check: impl FnOnce(&Preset) -> Result<()>,
) -> Result<Subject> {
    let (strategy, recorded, what) = a.source()?.load()?;
    let preset = Preset::builtin(a.preset.or(recorded).unwrap_or(PresetKind::Low))?;
    check(&preset)?;
    let backend = Backend::resolve(a.backend.backend)?;
    let seeds: Vec<u64> = preset.seeds(a.scenario);
    let scen = scenarios(&preset, &seeds, a.cache.as_deref(), &backend)?;
    let setup = EvalSetup::new(&preset, scen)?;
    std::fs::create_dir_all(&a.out).map_err(|e| Error::io(&a.out, e))?;
    Ok(Subject::new(strategy, preset, setup, a.seed, &what))
}

fn progress(text: &str) {
    if !crate::cli::output::quiet() {
        eprintln!("{text}");
    }
}

pub fn trace(a: TraceArgs) -> Result<()> {
    let (start, anim, out) = (a.start_pose()?, a.gif_path(), &a.strategy.out);
    anim.as_deref().map(animate::check_path).transpose()?;
    let s = resolve_checked(&a.strategy, |p| match start {
        Some([x, y, _]) => Ok(trace::check_start(&p.plume, x, y)?),
        None => Ok(()),
    })?;
    let (scenario, start_seed, mode) = (a.scenario_index, a.start_seed, a.start_mode);
    let pick = match a.typical {
        true => Pick::Typical { scenario },
        false => Pick::Start {
            scenario,
            start,
            start_seed,
            mode,
            seed: a.strategy.seed,
        },
    };
    let opts = animate::AnimOpts {
        every: a.every,
        fps: a.fps,
    };
    let gif = anim.as_deref().map(|path| trace::Gif { path, opts });
    let done = s.trace(&pick, out, gif.as_ref(), &progress)?;
    eprintln!("{}", done.describe());
    let wrote = anim
        .as_deref()
        .zip(done.gif)
        .map_or(String::new(), |(p, i)| format!("; {}", i.describe(p)));
    let out = out.display();
    eprintln!("wrote trace.csv, trace.json, trajectory.png, activations.png into {out}{wrote}");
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
    let s = resolve(&a.strategy)?;
    let o = wind_angle::WindAngleOpts::new(a.runs, s.key, a.t_min, s.preset.plume.wind_mean);
    let (out, kind) = (&a.strategy.out, s.preset.kind());
    let w = wind_angle::run(&s.setup, &s.make(), &o, out, &s.label, kind)?;
    let mut doc = w.summary();
    if let (true, Some(dir)) = (a.all_evolutions, &a.strategy.run) {
        let genomes = run_dir::champions(dir)?;
        let name = &s.preset.name;
        let all = wind_angle::run_evolutions(&s.setup, &genomes, &o, out, name, kind)?;
        doc["evolutions"] = serde_json::to_value(&all).expect("serialises");
    }
    print_json(&doc);
    Ok(())
}

fn grid_cmd(a: GridArgs) -> Result<()> {
    let s = resolve(&a.strategy)?;
    let o = grid::GridOpts::new(a.cell, a.runs, s.key, a.world);
    let world = grid::world_name(a.world);
    let title = format!("{}: P(d_T <= 6 m) per start, {world}", s.label);
    let g = grid::run(&s.setup, &s.make(), &o, &a.strategy.out, &title)?;
    print_json(&g.summary());
    Ok(())
}

fn gradient_cmd(a: GradientArgs) -> Result<()> {
    let s = resolve(&a.strategy)?;
    let o = gradient::GradientOpts::new(a.runs, s.key, a.start, s.scenario_ids());
    let g = gradient::run(&s.setup, &s.make(), &o, &a.strategy.out, &s.label)?;
    print_json(&g.summary());
    Ok(())
}

fn replace_cmd(a: ReplaceArgs) -> Result<()> {
    require_network(&a.strategy, "analyze replace")?;
    let s = resolve(&a.strategy)?;
    let genome = s.genome("analyze replace")?;
    let (n, pool) = (a.pool.candidates, a.pool.pool);
    let specs = match a.sample {
        RunSample::Random => None,
        RunSample::Typical => Some(vec![s.successes(n, pool, 0, &progress).typical_or_err()?]),
        RunSample::Pool => Some(s.successes(n, pool, 0, &progress).pool_specs),
    };
    let o = replace::ReplaceOpts {
        runs: a.runs,
        key: s.key,
        start: a.start,
        scenarios: s.scenario_ids(),
        inputs: a.inputs(),
        with: a.with(),
        on: a.network,
        specs,
    };
    let title = format!("{}: {}", s.label, replace::network_text(a.network));
    let rep = replace::run(&s.setup, genome, &o, &a.strategy.out, &title)?;
    print_json(&rep);
    Ok(())
}

fn puffs_cmd(a: PuffsArgs) -> Result<()> {
    puffs::check_onsets(&a.onsets)?;
    let s = resolve(&a.strategy)?;
    let genome = s.ctrnn().cloned();
    let starts = puffs::starts(&s.setup, s.key, a.pool);
    let o = puffs::PuffOpts {
        levels: a.levels,
        t_first: a.t_first,
        onsets: a.onsets,
        onset_level: a.onset_level,
        ..puffs::PuffOpts::paper(starts, s.preset.plume.wind_mean, genome)?
    };
    let rep = puffs::run(&s.setup, &s.make(), &o, &a.strategy.out, &s.label)?;
    print_json(&rep);
    Ok(())
}

fn interval_cmd(a: IntervalArgs) -> Result<()> {
    require_network(&a.strategy, "analyze interval-replace")?;
    let o = interval_replace::IntervalOpts {
        tests: a.tests(),
        durations_s: a.durations.clone(),
        onsets_per_run: a.onsets as usize,
        ..Default::default()
    };
    o.check()?;
    let s = resolve(&a.strategy)?;
    let genome = s.genome("analyze interval-replace")?;
    let t = s.successes(a.sample.candidates, a.sample.pool, 0, &progress);
    let typ = [t.typical_or_err()?];
    progress("replacing inputs for intervals on the shadow network ...");
    let (setup, pool, out) = (&s.setup, &t.pool_specs, &a.strategy.out);
    let rep = interval_replace::run(setup, genome, &typ, pool, &o, out, &s.label)?;
    print_json(&rep.summary());
    Ok(())
}

fn correlations_cmd(a: CorrelationsArgs) -> Result<()> {
    require_network(&a.strategy, "analyze correlations")?;
    let s = resolve(&a.strategy)?;
    s.genome("analyze correlations")?;
    let runs = s.runs(a.sample.candidates, a.sample.pool, &progress)?;
    let low = s.preset.kind() == Some(PresetKind::Low);
    print_json(&correlations::run(&a.strategy.out, &runs, low, &s.label)?);
    Ok(())
}

fn static_cmd(a: StaticArgs) -> Result<()> {
    let s = resolve(&a.strategy)?;
    let o = static_plume::StaticOpts {
        kinds: a.plume.clone(),
        frame: a.frame,
        pool_runs: a.runs,
        key: s.key,
    };
    let rep = static_plume::run(&s.setup, &s.make(), &o, &a.strategy.out, &s.label)?;
    print_json(&rep);
    Ok(())
}

fn o4_cmd(a: O4Args) -> Result<()> {
    let s = resolve(&a.strategy)?;
    let runs = s.runs(a.sample.candidates, a.sample.pool, &progress)?;
    let radius = s.setup.robot.near_radius;
    print_json(&o4_hist::run(&a.strategy.out, &runs, radius, &s.label)?.summary());
    Ok(())
}
