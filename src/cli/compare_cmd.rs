//! `gpuevo moth optimize` and `gpuevo compare`.

use std::path::{Path, PathBuf};

use anyhow::Result;

use super::args::{CompareArgs, MothOptimizeArgs};
use super::common::{bar, check_writable, load_preset, scenarios};
use crate::config::Preset;
use crate::ctrnn::Genome;
use crate::error::Error;
use crate::eval::{self, EvalSetup};
use crate::ga::GaParams;
use crate::gpu::Backend;
use crate::plume::cache;
use crate::protocol::compare;
use crate::strategies::fsm::{FsmFile, FsmHighParams, FsmLowParams, FSM_FORMAT};
use crate::strategies::moth::{MothFile, MOTH_FORMAT};

fn optimize(
    preset: &Preset,
    generations: usize,
    runs: u32,
    post_runs: u32,
    seed: u64,
    cache_dir: Option<&Path>,
) -> Result<MothFile> {
    if generations == 0 || runs == 0 || post_runs == 0 {
        return Err(Error::Input(
            "--generations, --runs and --post-runs must be at least 1".into(),
        )
        .into());
    }
    let train = scenarios(preset, &preset.train_seeds, cache_dir, &Backend::Cpu)?;
    let setup = EvalSetup::new(preset, train)?;
    let gp = GaParams {
        generations,
        ..Default::default()
    };
    let pb = bar(
        generations as u64,
        "{msg} [{bar:30}] gen {pos}/{len} ({eta})",
        "optimising the moth",
    );
    let (params, d) = compare::optimize_moth(&setup, &gp, runs, post_runs, seed, &mut |g, best| {
        pb.set_position(g as u64);
        pb.set_message(format!("optimising the moth: best mean d_T {best:6.2} m"));
    });
    pb.finish_and_clear();
    Ok(MothFile {
        format: MOTH_FORMAT.into(),
        version: 1,
        preset: preset.name.clone(),
        params,
        train_d_t_mean: d,
        generations,
        seed,
        checksum: String::new(), // filled in by save()
    })
}

fn print_moth(f: &MothFile) {
    eprintln!(
        "moth ({}): t_m = {:.2} s, v = {:.2} m/s, C_m = {:.1}, turn = {:.1} deg/s (training mean d_T {:.2} m)",
        f.preset, f.params.t_m, f.params.v, f.params.c_m, f.params.turn_deg_s, f.train_d_t_mean
    );
}

pub fn moth_optimize(a: MothOptimizeArgs) -> Result<()> {
    let preset = load_preset(&a.preset, a.config.as_deref())?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("moth-{}.json", preset.name)));
    check_writable(&out)?;
    let f = optimize(
        &preset,
        a.generations,
        a.runs,
        a.post_runs,
        a.seed,
        a.cache.as_deref(),
    )?;
    f.save(&out)?;
    print_moth(&f);
    eprintln!("wrote {}", out.display());
    Ok(())
}

pub fn fsm_optimize(a: MothOptimizeArgs) -> Result<()> {
    let preset = load_preset(&a.preset, a.config.as_deref())?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("fsm-{}.json", preset.name)));
    check_writable(&out)?;
    if a.generations == 0 || a.runs == 0 || a.post_runs == 0 {
        return Err(Error::Input(
            "--generations, --runs and --post-runs must be at least 1".into(),
        )
        .into());
    }
    let train = scenarios(
        &preset,
        &preset.train_seeds,
        a.cache.as_deref(),
        &Backend::Cpu,
    )?;
    let setup = EvalSetup::new(&preset, train)?;
    let gp = GaParams {
        generations: a.generations,
        ..Default::default()
    };
    let pb = bar(
        a.generations as u64,
        "{msg} [{bar:30}] gen {pos}/{len} ({eta})",
        "optimising the FSM",
    );
    let (genes, d) = compare::optimize_fsm(
        &setup,
        &preset.name,
        &gp,
        a.runs,
        a.post_runs,
        a.seed,
        &mut |g, best| {
            pb.set_position(g as u64);
            pb.set_message(format!("optimising the FSM: best mean d_T {best:6.2} m"));
        },
    );
    pb.finish_and_clear();
    let (strategy, names): (&str, Vec<String>) = if preset.name == "high" {
        (
            "fsm-high",
            FsmHighParams::NAMES.iter().map(|s| s.to_string()).collect(),
        )
    } else {
        (
            "fsm-low",
            FsmLowParams::NAMES.iter().map(|s| s.to_string()).collect(),
        )
    };
    let f = FsmFile {
        format: FSM_FORMAT.into(),
        version: 1,
        preset: preset.name.clone(),
        strategy: strategy.into(),
        names,
        genes,
        train_d_t_mean: d,
        generations: a.generations,
        seed: a.seed,
        checksum: String::new(), // filled in by save()
    };
    f.save(&out)?;
    let pairs: Vec<String> = f
        .names
        .iter()
        .zip(&f.genes)
        .map(|(n, g)| format!("{n} = {g:.3}"))
        .collect();
    eprintln!(
        "{strategy} ({}): {} (training mean d_T {d:.2} m)",
        preset.name,
        pairs.join(", ")
    );
    eprintln!("wrote {}", out.display());
    Ok(())
}

pub fn compare(a: CompareArgs) -> Result<()> {
    let preset = Preset::builtin(&a.preset)?;
    if a.runs == 0 {
        return Err(Error::Input("--runs must be at least 1".into()).into());
    }
    let champ_path = a.run.join("champion.json");
    if !champ_path.is_file() {
        return Err(Error::Input(format!(
            "{} has no champion.json: pass the output folder of a finished `gpuevo evolve`",
            a.run.display()
        ))
        .into());
    }
    let champion = Genome::load(&champ_path)?;
    let fsm_genes = match &a.fsm {
        Some(p) => {
            let f = FsmFile::load(p)?;
            let want = if preset.name == "high" {
                "fsm-high"
            } else {
                "fsm-low"
            };
            if f.strategy != want {
                return Err(Error::Input(format!(
                    "{} holds {} parameters but preset {} uses {want}",
                    p.display(),
                    f.strategy,
                    preset.name
                ))
                .into());
            }
            Some(f.genes)
        }
        None => None,
    };
    let moth = match &a.moth {
        Some(p) => MothFile::load(p)?,
        None => {
            let dir = a.cache.clone().unwrap_or_else(cache::default_dir);
            let path = dir.join(format!(
                "moth-{}-{:08x}.json",
                preset.name,
                cache::params_hash(&preset.plume)
            ));
            match MothFile::load(&path) {
                Ok(f) => f,
                Err(_) => {
                    eprintln!(
                        "no --moth given: optimising the moth first (cached in {})",
                        path.display()
                    );
                    let f = optimize(&preset, 400, 6, 30, 1, a.cache.as_deref())?;
                    std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
                    f.save(&path)?;
                    f
                }
            }
        }
    };
    if moth.preset != preset.name {
        eprintln!(
            "note: the moth parameters were optimised for preset '{}'",
            moth.preset
        );
    }
    print_moth(&moth);
    let backend = Backend::resolve(a.backend.backend)?;
    let test = scenarios(&preset, &[preset.test_seed], a.cache.as_deref(), &backend)?;
    let mut ev = eval::evaluator(&backend, EvalSetup::new(&preset, test)?)?;
    let c = compare::compare(
        &preset.name,
        &champion,
        moth.params,
        ev.as_mut(),
        a.runs,
        a.seed,
        fsm_genes,
    )?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&c)?);
    } else {
        println!(
            "test scenario (seed {}), {} runs each; preset {}",
            preset.test_seed, a.runs, preset.name
        );
        println!(
            "{:<10} {:<7} {:>18} {:>14}",
            "strategy", "start", "d_T mean (+-std)", "P(d_T <= 6 m)"
        );
        for r in &c.rows {
            println!(
                "{:<10} {:<7} {:>9.2} (+-{:>5.2}) {:>14.3}",
                r.strategy, r.start, r.d_t_mean, r.d_t_std, r.p_within_6m
            );
        }
        println!(
            "single-sided bootstrap ({} resamples), CTRNN closer than moth from plume starts: p = {:.4}",
            c.bootstrap_resamples, c.p_value_ctrnn_vs_moth
        );
    }
    Ok(())
}
