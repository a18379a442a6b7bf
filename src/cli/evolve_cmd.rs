//! `gpuevo evolve`: resolves the run configuration, prepares the output
//! folder (or resumes one), loads scenarios, runs the protocol with a
//! progress bar and checkpoints, and prints the paper's Table 1.
//!
//! Under an MPI launcher (`mpirun -np R`, a `--features mpi` build) rank 0
//! does all of that with the folder (it alone reads and writes it) and
//! sends the starting state to the others; every rank then steps its
//! block of the islands (`protocol::islands`), post-evaluates and tests
//! its champions, and rank 0 writes the results. An error that every rank
//! meets ends them all with its exit code; one that a rank meets alone
//! aborts the MPI job.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use anyhow::Result;

use super::args::EvolveArgs;
use super::common::{bar, scenarios};
use crate::error::Error;
use crate::gpu::Backend;
use crate::protocol::checkpoint;
use crate::protocol::islands;
use crate::protocol::run_config::{Overrides, RunConfig};
use crate::protocol::state::RunState;
use crate::protocol::transport::{self, Solo, Transport};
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

/// Whether `name` is a file `evolve` writes into its folder.
fn is_output(name: &str) -> bool {
    const FILES: [&str; 10] = [
        "config.toml",
        report::GENERATIONS_CSV,
        report::BESTS_JSONL,
        "champion.json",
        "results.json",
        "results.md",
        report::RESULTS_CSV,
        "fitness.png",
        checkpoint::FILE,
        report::MANIFEST,
    ];
    FILES.contains(&name) || (name.starts_with("champion_e") && name.ends_with(".json"))
}

/// Whether `dir` holds anything besides its lock file.
fn has_files(dir: &Path) -> Result<bool> {
    if !dir.exists() {
        return Ok(false);
    }
    if !dir.is_dir() {
        return Err(Error::Input(format!("{} exists and is not a folder", dir.display())).into());
    }
    Ok(std::fs::read_dir(dir)
        .map_err(|e| Error::io(dir, e))?
        .filter_map(|e| e.ok())
        .any(|e| e.file_name() != crate::io::DIR_LOCK))
}

fn not_empty(dir: &Path) -> anyhow::Error {
    Error::Input(format!(
        "{} is not empty: continue it with --resume {}, or overwrite it with --force",
        dir.display(),
        dir.display()
    ))
    .into()
}

/// How a rank's part of the run ended.
enum Outcome {
    Done,
    /// Stopped at a safe point (checkpoint written): exit 130.
    Interrupted,
    /// Rank 0 met an error before any work and reported it: exit quietly with its code.
    Quiet(i32),
}

/// The processes an MPI launcher started, from its environment (OpenMPI's
/// or PMI's size); `None` when there is no launcher.
fn launcher_size() -> Option<usize> {
    ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE"]
        .iter()
        .find_map(|v| std::env::var(v).ok()?.parse().ok())
}

pub fn run(a: EvolveArgs) -> Result<()> {
    #[cfg(feature = "mpi")]
    if let Some(world) = crate::cluster::Mpi::from_env()? {
        let r = run_on(a, &world);
        return match r {
            Ok(o) => {
                drop(world);
                finish(o)
            }
            // every rank meets the same errors before the work starts
            // (bad input: rank 0 reports, the others exit with its code);
            // an error on one rank alone ends the job
            Err(e) if world.size() > 1 => {
                eprintln!("error (MPI rank {}): {e}", world.rank());
                for cause in e.chain().skip(1) {
                    eprintln!("  caused by: {cause}");
                }
                let code = e
                    .chain()
                    .find_map(|c| c.downcast_ref::<Error>())
                    .map_or(1, |c| c.exit_code());
                world.abort(code)
            }
            Err(e) => Err(e),
        };
    }
    if launcher_size().is_some_and(|n| n > 1) {
        return Err(Error::Input(
            "started by an MPI launcher with several processes, but this gpuevo was built without MPI: build it with `cargo build --release --features mpi` (each process would otherwise run the whole job on its own)".into(),
        )
        .into());
    }
    finish(run_on(a, &Solo)?)
}

fn finish(o: Outcome) -> Result<()> {
    match o {
        Outcome::Done => Ok(()),
        Outcome::Interrupted => std::process::exit(EXIT_INTERRUPTED),
        Outcome::Quiet(code) => std::process::exit(code),
    }
}

/// What rank 0 found before any work.
enum Start {
    /// Run (or resume) from this state, writing into `dir` (locked).
    Run {
        dir: PathBuf,
        ck: Box<RunState>,
        _lock: crate::io::Lock,
    },
    /// A finished run: nothing to do.
    Finished,
}

/// The first message of rank 0 to the others: the state to run from, or
/// "finished", or the exit code of the error it met.
fn start_message(s: &Result<Start>) -> Vec<u8> {
    match s {
        Ok(Start::Run { ck, .. }) => transport::Start::Run(ck.clone()),
        Ok(Start::Finished) => transport::Start::Finished,
        Err(e) => transport::Start::Failed(
            e.chain()
                .find_map(|c| c.downcast_ref::<Error>())
                .map_or(1, |c| c.exit_code()),
        ),
    }
    .encode()
}

fn run_on(a: EvolveArgs, t: &dyn Transport) -> Result<Outcome> {
    let t_start = Instant::now();
    let root = t.rank() == 0;
    if !root {
        // one rank speaks for the job
        super::QUIET.store(true, std::sync::atomic::Ordering::Relaxed);
    }
    let start = if root {
        prepare(&a, t.size())
    } else {
        Ok(Start::Finished)
    };
    let (dir, mut ck, _lock) = if t.size() > 1 {
        let msg = t.broadcast(if root {
            start_message(&start)
        } else {
            Vec::new()
        })?;
        match (start, msg.first()) {
            (Ok(Start::Run { dir, ck, _lock }), _) if root => (Some(dir), *ck, Some(_lock)),
            (s, _) if root => {
                s?;
                return Ok(Outcome::Done);
            }
            _ => match transport::Start::decode(&msg)? {
                transport::Start::Run(ck) => (None, *ck, None),
                transport::Start::Finished => return Ok(Outcome::Done),
                transport::Start::Failed(code) => return Ok(Outcome::Quiet(code)),
            },
        }
    } else {
        match start? {
            Start::Run { dir, ck, _lock } => (Some(dir), *ck, Some(_lock)),
            Start::Finished => return Ok(Outcome::Done),
        }
    };
    let cfg = ck.config.clone();
    let cache_dir = a
        .cache
        .clone()
        .unwrap_or_else(crate::plume::cache::default_dir);
    if !root {
        crate::io::check_dir_writable(&cache_dir)?;
    }
    let shown = dir.clone().unwrap_or_default();
    let dir = dir.as_deref();
    if super::verbose() && root {
        eprintln!("resolved configuration:\n{}", cfg.to_toml());
    }
    let backend = Backend::resolve(cfg.backend)?;
    let active = islands::share(ck.evolutions.len(), t.rank(), t.size());
    if root {
        eprintln!("backend: {}", backend.describe());
        if t.size() > 1 {
            eprintln!(
                "MPI: {} ranks share {} islands in blocks (rank 0 steps islands {}..{})",
                t.size(),
                ck.evolutions.len(),
                active.start,
                active.end
            );
        }
        eprintln!("output:  {}", shown.display());
    }
    run_steps(t, dir, &mut ck, cfg, cache_dir, backend, active, t_start)
}

/// Rank 0 before any work: the configuration, the checks, the folder
/// (locked) and the state to start from.
fn prepare(a: &EvolveArgs, ranks: usize) -> Result<Start> {
    // 1. the configuration (nothing is written yet)
    let (dir, cfg) = match &a.resume {
        Some(dir) => {
            let path = dir.join("config.toml");
            if !path.exists() {
                return Err(Error::Input(format!(
                    "{} has no config.toml: not an evolve output folder",
                    dir.display()
                ))
                .into());
            }
            let file = RunConfig::from_run_file(&path)?;
            let mut cfg = RunConfig::resolve(Some(file), &Overrides::default())?;
            if let Some(b) = a.backend {
                if b != cfg.backend {
                    eprintln!("note: resuming with --backend {b:?} (the run used {:?}); results match an uninterrupted run only on the same backend", cfg.backend);
                }
                cfg.backend = b;
            }
            (dir.clone(), cfg)
        }
        None => {
            let file = a.config.as_deref().map(RunConfig::from_file).transpose()?;
            let flags = Overrides {
                backend: a.backend,
                ..a.run.clone()
            };
            let cfg = RunConfig::resolve(file, &flags).map_err(|e| match &a.config {
                Some(p) => Error::Config(format!("{} with the flags given: {e}", p.display())),
                None => e,
            })?;
            let dir = a.out.clone().unwrap_or_else(|| default_out(&cfg));
            (dir, cfg)
        }
    };
    // 2. refuse what cannot fit, and what cannot be written, before any work
    crate::resources::check("this run", cfg.memory_estimate())?;
    if ranks > cfg.evolutions as usize {
        return Err(Error::Input(format!(
            "{ranks} MPI ranks for {} island{}: every rank needs at least one (use at most {} ranks, or more --islands)",
            cfg.evolutions,
            if cfg.evolutions == 1 { "" } else { "s" },
            cfg.evolutions
        ))
        .into());
    }
    if a.resume.is_none() && !a.force && has_files(&dir)? {
        return Err(not_empty(&dir));
    }
    let cache_dir = a
        .cache
        .clone()
        .unwrap_or_else(crate::plume::cache::default_dir);
    crate::io::check_dir_writable(&cache_dir)?;
    crate::io::check_dir_writable(&dir)?;
    // 3. the folder is this process's until it exits (a second writer is refused)
    let lock = crate::io::lock_dir(&dir)?;
    crate::io::remove_stale_temps(&dir, None);
    let ck = match &a.resume {
        Some(_) => {
            let ck = if dir.join(checkpoint::FILE).exists() {
                let mut ck = checkpoint::load(&dir)?;
                ck.config.backend = cfg.backend;
                if ck.config != cfg {
                    return Err(Error::Input(format!(
                        "{} does not match the checkpoint (was it edited?)",
                        dir.join("config.toml").display()
                    ))
                    .into());
                }
                // files the checkpoint regenerates may lag the manifest after
                // a crash between two writes; anything else must match it
                let csv = report::generations_csv(&ck);
                let jsonl = report::bests_jsonl(&ck);
                report::verify_manifest(&dir, &|name, bytes| match name {
                    checkpoint::FILE => true,
                    report::GENERATIONS_CSV => bytes == csv.as_bytes(),
                    report::BESTS_JSONL => bytes == jsonl.as_bytes(),
                    "config.toml" => a.backend.is_some(),
                    _ => false,
                })?;
                ck
            } else {
                eprintln!(
                    "no checkpoint yet in {}: starting from generation 0",
                    dir.display()
                );
                evolve::initial_state(&cfg)
            };
            let finished = ck.next_generation as usize == cfg.ga.generations
                && dir.join("results.json").exists();
            if finished && !a.force {
                eprintln!(
                    "{} is a finished run: nothing to do (its results are in results.json; add --force to post-evaluate and test again)",
                    dir.display()
                );
                return Ok(Start::Finished);
            }
            // the configuration on disk names the backend the run continues on
            crate::io::write_atomic(&dir.join("config.toml"), cfg.to_toml().as_bytes())?;
            eprintln!(
                "resuming {} at generation {}",
                dir.display(),
                ck.next_generation
            );
            ck
        }
        None => {
            // checked again under the lock: another run may have just finished here
            if has_files(&dir)? {
                if !a.force {
                    return Err(not_empty(&dir));
                }
                for e in std::fs::read_dir(&dir)
                    .map_err(|e| Error::io(&dir, e))?
                    .flatten()
                {
                    let name = e.file_name().to_string_lossy().to_string();
                    if is_output(&name) {
                        std::fs::remove_file(e.path()).map_err(|err| Error::io(e.path(), err))?;
                    }
                }
            }
            crate::io::write_atomic(&dir.join("config.toml"), cfg.to_toml().as_bytes())?;
            evolve::initial_state(&cfg)
        }
    };
    Ok(Start::Run {
        dir,
        ck: Box::new(ck),
        _lock: lock,
    })
}

/// Every rank: scenarios, evolution of its islands, post-evaluation and
/// test; rank 0 (the one with `dir`) writes the files and prints.
#[allow(clippy::too_many_arguments)]
fn run_steps(
    t: &dyn Transport,
    dir: Option<&Path>,
    ck: &mut RunState,
    cfg: RunConfig,
    cache_dir: PathBuf,
    backend: Backend,
    active: std::ops::Range<usize>,
    t_start: Instant,
) -> Result<Outcome> {
    let root = dir.is_some();
    let t0 = Instant::now();
    let p = &cfg.preset;
    let train = scenarios(p, &p.train_seeds, Some(&cache_dir), &backend)?;
    let test = scenarios(p, &[p.test_seed], Some(&cache_dir), &backend)?.remove(0);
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
            if !super::quiet() {
                eprintln!("\nCtrl-C: stopping at the next safe point (end of a generation or of a chunk of runs) ...");
            }
        });
    }
    let total = cfg.ga.generations as u64;
    // a bar on a terminal (fits 80 columns); off a terminal (nohup, a
    // batch scheduler, `> log`) one plain line every few seconds
    let pb = bar(total, "gen {pos}/{len} [{bar:20}] {msg} eta {eta}", "");
    pb.set_position(ck.next_generation as u64);
    let t1 = Instant::now();
    let k = cfg.evolutions;
    let plain = !std::io::IsTerminal::is_terminal(&std::io::stderr()) && !super::quiet();
    let mut last_line = Instant::now();
    let mut best_so_far = ck
        .evolutions
        .iter()
        .flat_map(|e| e.rows.iter().map(|r| r.best_cost))
        .fold(f64::INFINITY, f64::min);
    let g_start = ck.next_generation;
    // For the kill-and-resume tests: after generation N, before its
    // checkpoint, wait until killed or until Ctrl-C (which then checkpoints).
    let pause_at: Option<u32> = std::env::var("GPUEVO_TEST_PAUSE_AT_GENERATION")
        .ok()
        .and_then(|v| v.parse().ok());
    let stop_flag = stop.clone();
    let mut progress = |g: u32, _t: u32, best: f64, mean: f64, rate: f64| {
        if !root {
            return;
        }
        if pause_at == Some(g - 1) {
            eprintln!("gpuevo-test: paused at generation {}", g - 1);
            while !stop_flag.load(Ordering::SeqCst) {
                std::thread::sleep(std::time::Duration::from_millis(20));
            }
        }
        best_so_far = best_so_far.min(best);
        pb.set_position(g as u64);
        pb.set_message(format!(
            "best {best_so_far:.1} mean {mean:.1} {:.1}M/s",
            rate / 1e6
        ));
        if plain && (last_line.elapsed().as_secs_f64() >= 4.0 || g as usize == total as usize) {
            last_line = Instant::now();
            let per_gen = t1.elapsed().as_secs_f64() / (g - g_start).max(1) as f64;
            eprintln!(
                "generation {g}/{total}: best so far {best_so_far:.1}, mean {mean:.1} ({} evolution{}), {:.1} M robot-steps/s, eta {:.0} s",
                k,
                if k > 1 { "s" } else { "" },
                rate / 1e6,
                per_gen * (total as f64 - g as f64)
            );
        }
    };
    let mut save = |c: &RunState| -> crate::error::Result<()> {
        match dir {
            Some(dir) => {
                checkpoint::save(dir, c)?;
                report::write_progress_files(dir, c)
            }
            None => Ok(()),
        }
    };
    let steps_before = ck.robot_steps;
    let done = evolve::run_generations_on(ck, ev.as_mut(), &stop, &mut save, &mut progress, t)?;
    pb.finish_and_clear();
    let t_evo = t1.elapsed().as_secs_f64();
    if !done {
        if let Some(dir) = dir {
            eprintln!(
                "interrupted: checkpoint written at generation {} of {}; continue with: gpuevo evolve --resume {}",
                ck.next_generation,
                cfg.ga.generations,
                dir.display()
            );
        }
        return Ok(Outcome::Interrupted);
    }
    if let Some(dir) = dir {
        report::write_fitness_png(dir, ck)?;
        eprintln!("evolution done in {t_evo:.1} s; post-evaluating {} bests per evolution and testing the champions ...", cfg.ga.generations);
    }
    let t2 = Instant::now();
    let pb = bar(
        0,
        "post-evaluation [{bar:20}] {pos}/{len} runs eta {eta}",
        "",
    );
    // ranks are not stopped inside the post-evaluation (they would wait
    // for each other); one process is
    let never = AtomicBool::new(false);
    let post_stop = if t.size() > 1 { &never } else { &*stop };
    let res = evolve::post_and_test_of(
        ck,
        active,
        ev.as_mut(),
        tev.as_mut(),
        post_stop,
        &mut |done, total| {
            pb.set_length(total as u64);
            pb.set_position(done as u64);
        },
    );
    pb.finish_and_clear();
    let res = match res {
        Err(crate::error::Error::Interrupted(m)) => {
            eprintln!(
                "interrupted: {}",
                m.replace(
                    "DIR",
                    &dir.unwrap_or(Path::new("DIR")).display().to_string()
                )
            );
            return Ok(Outcome::Interrupted);
        }
        r => r?,
    };
    // every rank's champions, in island order, with their genes
    let mut res = transport::gather_json(t, res)?;
    for r in res.iter_mut() {
        let st = &ck.evolutions[r.evolution as usize];
        r.genes = st.bests[r.champion_generation as usize].genes.clone();
    }
    let Some(dir) = dir else {
        return Ok(Outcome::Done);
    };
    let t_post = t2.elapsed().as_secs_f64();
    let timing = report::Timing {
        scenarios: t_scen,
        evolution: t_evo,
        post_and_test: t_post,
    };
    let prov = crate::provenance::Provenance::now(backend.name(), &backend.describe());
    report::write_results(dir, ck, &res, &backend.describe(), prov, timing)?;
    report::write_manifest(dir)?;
    outln!("{}", report::table_text(&res));
    let b = report::best_evolution(&res);
    outln!(
        "champion: evolution {} generation {} (post-evaluation cost {:.1}) -> {}",
        res[b].evolution,
        res[b].champion_generation,
        res[b].post_cost_mean,
        dir.join("champion.json").display()
    );
    outln!(
        "time: scenarios {t_scen:.1} s, evolution {t_evo:.1} s ({:.1} M robot-steps/s), post-evaluation and test {t_post:.1} s, total {:.1} s",
        (ck.robot_steps - steps_before) as f64 / t_evo.max(1e-9) / 1e6,
        t_start.elapsed().as_secs_f64()
    );
    Ok(Outcome::Done)
}
