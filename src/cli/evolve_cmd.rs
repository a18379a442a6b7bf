//! `gpuevo evolve`: resolves the run configuration, prepares the output
//! folder (or resumes one), loads scenarios, runs the protocol with a
//! progress bar and checkpoints, and prints the paper's Table 1.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use anyhow::Result;

use super::args::EvolveArgs;
use super::common::{bar, scenarios};
use crate::error::Error;
use crate::gpu::Backend;
use crate::protocol::checkpoint::{self, Checkpoint};
use crate::protocol::config::{Overrides, RunConfig};
use crate::protocol::{evolve, report};

/// Exit code after Ctrl-C (checkpoint written).
pub const EXIT_INTERRUPTED: i32 = 130;

fn default_out(cfg: &RunConfig) -> PathBuf {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    PathBuf::from("runs").join(format!("{}-seed{}-{secs}", cfg.preset.name, cfg.seed))
}

fn prepare_dir(dir: &Path, force: bool) -> Result<()> {
    if dir.exists() {
        if !dir.is_dir() {
            return Err(
                Error::Input(format!("{} exists and is not a folder", dir.display())).into(),
            );
        }
        let non_empty = std::fs::read_dir(dir)
            .map_err(|e| Error::io(dir, e))?
            .next()
            .is_some();
        if non_empty && !force {
            return Err(Error::Input(format!(
                "{} is not empty: continue it with --resume {}, or overwrite it with --force",
                dir.display(),
                dir.display()
            ))
            .into());
        }
    }
    std::fs::create_dir_all(dir)
        .map_err(|e| Error::Input(format!("cannot create {}: {e}", dir.display())))?;
    Ok(())
}

pub fn run(a: EvolveArgs) -> Result<()> {
    let t_start = Instant::now();
    let (dir, cfg, mut ck) = match &a.resume {
        Some(dir) => {
            let path = dir.join("config.toml");
            if !path.exists() {
                return Err(Error::Input(format!(
                    "{} has no config.toml: not an evolve output folder",
                    dir.display()
                ))
                .into());
            }
            let file = RunConfig::from_file(&path)?;
            let mut cfg = RunConfig::resolve(Some(file), &Overrides::default())?;
            if let Some(b) = a.backend {
                if b != cfg.backend {
                    eprintln!("note: resuming with --backend {b:?} (the run used {:?}); results match an uninterrupted run only on the same backend", cfg.backend);
                }
                cfg.backend = b;
            }
            let ck = if dir.join(checkpoint::FILE).exists() {
                let mut ck = Checkpoint::load(dir)?;
                ck.config.backend = cfg.backend;
                if ck.config != cfg {
                    return Err(Error::Input(format!(
                        "{} does not match the checkpoint (was it edited?)",
                        path.display()
                    ))
                    .into());
                }
                ck
            } else {
                eprintln!(
                    "no checkpoint yet in {}: starting from generation 0",
                    dir.display()
                );
                evolve::initial_checkpoint(&cfg)
            };
            eprintln!(
                "resuming {} at generation {}",
                dir.display(),
                ck.next_generation
            );
            (dir.clone(), cfg, ck)
        }
        None => {
            let file = a.config.as_deref().map(RunConfig::from_file).transpose()?;
            let o = Overrides {
                preset: a.preset.clone(),
                seed: a.seed,
                evolutions: a.evolutions,
                runs: a.runs,
                post_runs: a.post_runs,
                test_runs: a.test_runs,
                checkpoint_every: a.checkpoint_every,
                backend: a.backend,
                pop: a.pop,
                lambda: a.lambda,
                generations: a.generations,
                crn: a.crn,
                variant: a.ga_variant,
                selection: a.selection,
            };
            let cfg = RunConfig::resolve(file, &o)?;
            let dir = a.out.clone().unwrap_or_else(|| default_out(&cfg));
            prepare_dir(&dir, a.force)?;
            crate::plume::scenario::write_atomic(
                &dir.join("config.toml"),
                cfg.to_toml().as_bytes(),
            )?;
            let ck = evolve::initial_checkpoint(&cfg);
            (dir, cfg, ck)
        }
    };
    let backend = Backend::resolve(cfg.backend)?;
    eprintln!("backend: {}", backend.describe());
    eprintln!("output:  {}", dir.display());

    let t0 = Instant::now();
    let p = &cfg.preset;
    let train = scenarios(p, &p.train_seeds, a.cache.as_deref(), &backend)?;
    let test = scenarios(p, &[p.test_seed], a.cache.as_deref(), &backend)?.remove(0);
    let t_scen = t0.elapsed().as_secs_f64();
    let (mut ev, mut tev) = evolve::evaluators(&cfg, &backend, train, test)?;

    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        let _ = ctrlc::set_handler(move || {
            if stop.swap(true, Ordering::SeqCst) {
                eprintln!("\nsecond Ctrl-C: exiting without a checkpoint");
                std::process::exit(EXIT_INTERRUPTED);
            }
            eprintln!("\nCtrl-C: finishing this generation and writing a checkpoint ...");
        });
    }
    let total = cfg.ga.generations as u64;
    let pb = bar(
        total,
        "{msg} [{bar:30}] gen {pos}/{len} ({eta})",
        "evolving",
    );
    pb.set_position(ck.next_generation as u64);
    let t1 = Instant::now();
    let k = cfg.evolutions;
    let mut progress = |g: u32, _t: u32, best: f64, mean: f64, rate: f64| {
        pb.set_position(g as u64);
        pb.set_message(format!(
            "best {best:8.1} mean {mean:8.1} | {:5.1} M robot-steps/s{}",
            rate / 1e6,
            if k > 1 { " | evolution 0 shown" } else { "" }
        ));
    };
    let mut save = |c: &Checkpoint| -> crate::error::Result<()> {
        c.save(&dir)?;
        evolve::write_progress_files(&dir, c)
    };
    let steps_before = ck.robot_steps;
    let done = evolve::run_generations(&mut ck, ev.as_mut(), &stop, &mut save, &mut progress)?;
    pb.finish_and_clear();
    let t_evo = t1.elapsed().as_secs_f64();
    if !done {
        eprintln!(
            "interrupted: checkpoint written at generation {} of {}; continue with: gpuevo evolve --resume {}",
            ck.next_generation,
            cfg.ga.generations,
            dir.display()
        );
        std::process::exit(EXIT_INTERRUPTED);
    }
    report::write_fitness_png(&dir, &ck)?;
    eprintln!("evolution done in {t_evo:.1} s; post-evaluating {} bests per evolution and testing the champions ...", cfg.ga.generations);
    let t2 = Instant::now();
    let res = evolve::post_and_test(&ck, ev.as_mut(), tev.as_mut())?;
    let t_post = t2.elapsed().as_secs_f64();
    let timing = report::Timing {
        scenarios: t_scen,
        evolution: t_evo,
        post_and_test: t_post,
    };
    report::write_results(&dir, &ck, &res, &backend.describe(), timing)?;
    report::write_manifest(&dir)?;
    println!("{}", report::table_text(&ck, &res));
    let b = report::best_evolution(&res);
    println!(
        "champion: evolution {} generation {} (post-evaluation cost {:.1}) -> {}",
        res[b].evolution,
        res[b].champion_generation,
        res[b].post_cost_mean,
        dir.join("champion.json").display()
    );
    println!(
        "time: scenarios {t_scen:.1} s, evolution {t_evo:.1} s ({:.1} M robot-steps/s), post-evaluation and test {t_post:.1} s, total {:.1} s",
        (ck.robot_steps - steps_before) as f64 / t_evo.max(1e-9) / 1e6,
        t_start.elapsed().as_secs_f64()
    );
    Ok(())
}
