//! `gpuevo evolve`: the flags to a run configuration, the run folder
//! (`protocol::run_dir`: created, or resumed), the run (`protocol::job`)
//! with a progress bar or progress lines and Ctrl-C, then the paper's
//! Table 1 on stdout.
//!
//! Under an MPI launcher (`mpirun -np R`, a `--features mpi` build) rank 0
//! alone reads and writes the folder and sends the starting state to the
//! others (`protocol::transport::Start`); every rank then steps its block
//! of the islands, post-evaluates and tests its champions, and rank 0
//! writes the results. An error that every rank meets ends them all with
//! its exit code; one that a rank meets alone aborts the MPI job.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use anyhow::Result;

use super::args::EvolveArgs;
use super::common::{bar, FramesBars};
use crate::error::Error;
use crate::gpu::Backend;
use crate::protocol::job::{self, GenerationDone, Hooks};
use crate::protocol::report;
use crate::protocol::run_config::{Overrides, RunConfig};
use crate::protocol::run_dir::{self, ResumeOptions, Resumed, RunDir};
use crate::protocol::state::RunState;
use crate::protocol::transport::{self, Solo, Transport};

/// Exit code after Ctrl-C (checkpoint written).
pub const EXIT_INTERRUPTED: i32 = 130;

fn default_out(cfg: &RunConfig) -> PathBuf {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    PathBuf::from("runs").join(format!("{}-seed{}-{secs}", cfg.preset.name, cfg.seed))
}

/// How a rank's part of the run ended.
enum Outcome {
    Done,
    /// Stopped at a safe point (checkpoint written): exit 130.
    Interrupted,
    /// Rank 0 met an error before any work and reported it: exit quietly with its code.
    Quiet(i32),
    /// Rank 0's error before any work, which every rank has been told of:
    /// the job ends on every rank together (MPI finalised, no abort: OpenMPI
    /// 4.1's launcher can hang when rank 0 aborts while the others finalise).
    Failed(anyhow::Error),
}

/// The processes an MPI launcher started, from its environment (OpenMPI's
/// or PMI's size); `None` when there is no launcher.
fn launcher_size() -> Option<usize> {
    ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE"]
        .iter()
        .find_map(|v| std::env::var(v).ok()?.parse().ok())
}

fn exit_code(e: &anyhow::Error) -> i32 {
    e.chain()
        .find_map(|c| c.downcast_ref::<Error>())
        .map_or(1, |c| c.exit_code())
}

pub fn run(a: EvolveArgs) -> Result<()> {
    #[cfg(feature = "mpi")]
    if let Some(world) = crate::cluster::Mpi::from_env()? {
        let r = run_on(a, &world);
        return match r {
            Ok(o) => {
                // rank 0's error before any work: it reports it, and every
                // rank waits until it has before ending (the launcher ends
                // the job when the first rank exits with a non-zero code)
                if let Outcome::Failed(e) = &o {
                    super::output::print_error("error", e);
                }
                let code = match &o {
                    Outcome::Failed(e) => Some(exit_code(e)),
                    Outcome::Quiet(c) => Some(*c),
                    _ => None,
                };
                if code.is_some() {
                    use crate::protocol::transport::Transport;
                    world.broadcast(Vec::new())?;
                }
                drop(world);
                match code {
                    Some(c) => std::process::exit(c),
                    None => finish(o),
                }
            }
            // every rank meets the same errors before the work starts
            // (bad input: rank 0 reports, the others exit with its code);
            // an error on one rank alone ends the job
            Err(e) if world.size() > 1 => {
                super::output::print_error(&format!("error (MPI rank {})", world.rank()), &e);
                world.abort(exit_code(&e))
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
        Outcome::Failed(e) => Err(e),
    }
}

/// What rank 0 found before any work.
enum Start {
    /// Run (or resume) from this state in this folder.
    Run(RunDir, Box<RunState>),
    /// A finished run: nothing to do.
    Finished,
}

fn run_on(a: EvolveArgs, t: &dyn Transport) -> Result<Outcome> {
    let t_start = Instant::now();
    let root = t.rank() == 0;
    if !root {
        // one rank speaks for the job
        super::output::QUIET.store(true, std::sync::atomic::Ordering::Relaxed);
    }
    let start = if root {
        prepare(&a, t.size())
    } else {
        Ok(Start::Finished)
    };
    let (dir, mut state) = if t.size() > 1 {
        let msg = t.broadcast(if root {
            match &start {
                Ok(Start::Run(_, st)) => transport::Start::Run(st.clone()),
                Ok(Start::Finished) => transport::Start::Finished,
                Err(e) => transport::Start::Failed(exit_code(e)),
            }
            .encode()
        } else {
            Vec::new()
        })?;
        match start {
            Ok(Start::Run(dir, st)) if root => (Some(dir), *st),
            s if root => {
                // the other ranks got Failed(code) and end quietly
                return Ok(match s {
                    Err(e) => Outcome::Failed(e),
                    Ok(_) => Outcome::Done,
                });
            }
            _ => match transport::Start::decode(&msg)? {
                transport::Start::Run(st) => (None, *st),
                transport::Start::Finished => return Ok(Outcome::Done),
                transport::Start::Failed(code) => return Ok(Outcome::Quiet(code)),
            },
        }
    } else {
        match start? {
            Start::Run(dir, st) => (Some(dir), *st),
            Start::Finished => return Ok(Outcome::Done),
        }
    };
    let cfg = state.config.clone();
    let cache_dir = a
        .cache
        .clone()
        .unwrap_or_else(crate::plume::cache::default_dir);
    if !root {
        crate::io::check_dir_writable(&cache_dir)?;
    }
    if super::output::verbose() && root {
        eprintln!("resolved configuration:\n{}", cfg.to_toml());
    }
    let backend = Backend::resolve(cfg.backend)?;
    if root {
        eprintln!("backend: {}", backend.describe());
        if t.size() > 1 {
            let active = crate::protocol::islands::share(state.evolutions.len(), 0, t.size());
            eprintln!(
                "MPI: {} ranks share {} islands in blocks (rank 0 steps islands {}..{})",
                t.size(),
                state.evolutions.len(),
                active.start,
                active.end
            );
        }
        let shown = dir
            .as_ref()
            .map(|d| d.path().to_path_buf())
            .unwrap_or_default();
        eprintln!("output:  {}", shown.display());
    }
    run_steps(t, dir.as_ref(), &mut state, &cache_dir, &backend, t_start)
}

/// The run configuration the flags ask for (nothing is written).
fn configuration(a: &EvolveArgs) -> Result<(PathBuf, RunConfig)> {
    Ok(match &a.resume {
        Some(dir) => {
            let mut cfg = run_dir::read_config(dir)?;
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
    })
}

/// Rank 0 before any work: the configuration, the checks, the folder
/// (locked) and the state to start from.
fn prepare(a: &EvolveArgs, ranks: usize) -> Result<Start> {
    let (dir, cfg) = configuration(a)?;
    // refuse what cannot fit, and what cannot be written, before any work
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
    if a.resume.is_none() && !a.force && run_dir::has_files(&dir)? {
        return Err(Error::Input(format!(
            "{} is not empty: continue it with --resume {}, or overwrite it with --force",
            dir.display(),
            dir.display()
        ))
        .into());
    }
    let cache_dir = a
        .cache
        .clone()
        .unwrap_or_else(crate::plume::cache::default_dir);
    crate::io::check_dir_writable(&cache_dir)?;
    Ok(match &a.resume {
        Some(_) => match RunDir::resume(
            &dir,
            &cfg,
            ResumeOptions {
                backend_given: a.backend.is_some(),
                force: a.force,
            },
        )? {
            Resumed::Run(d, st) => Start::Run(d, st),
            Resumed::Finished => Start::Finished,
        },
        None => {
            let (d, st) = RunDir::create(&dir, &cfg, a.force)?;
            Start::Run(d, Box::new(st))
        }
    })
}

/// Every rank: the run with progress and Ctrl-C; rank 0 (the one with the
/// folder) prints the results.
fn run_steps(
    t: &dyn Transport,
    dir: Option<&RunDir>,
    state: &mut RunState,
    cache_dir: &Path,
    backend: &Backend,
    t_start: Instant,
) -> Result<Outcome> {
    let cfg = state.config.clone();
    let stop = ctrl_c_flag();
    let mut lines = GenerationLines::new(state, dir.is_some(), stop.clone());
    let post_bar = bar(
        0,
        "post-evaluation [{bar:20}] {pos}/{len} runs eta {eta}",
        "",
    );
    let mut frames = FramesBars::new(&format!("scenario {}", cfg.preset.name));
    let steps_before = state.robot_steps;
    let outcome = job::run(
        t,
        dir,
        state,
        cache_dir,
        backend,
        Hooks {
            stop: &stop,
            frames: &mut |s, f, n| frames.update(s, f, n),
            generation: &mut |p| lines.update(p),
            post: &mut |done, total| {
                post_bar.set_length(total as u64);
                post_bar.set_position(done as u64);
            },
        },
    );
    lines.pb.finish_and_clear();
    post_bar.finish_and_clear();
    let Some(res) = results_of(outcome, dir, state)? else {
        return Ok(Outcome::Interrupted);
    };
    if let Some(dir) = dir {
        print_results(&res, dir, state.robot_steps - steps_before, t_start);
    }
    Ok(Outcome::Done)
}

/// The flag Ctrl-C raises: the run stops at its next safe point; a second
/// Ctrl-C exits at once, without a checkpoint.
fn ctrl_c_flag() -> Arc<AtomicBool> {
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        let _ = ctrlc::set_handler(move || {
            if stop.swap(true, Ordering::SeqCst) {
                eprintln!("\nsecond Ctrl-C: exiting without a checkpoint");
                std::process::exit(EXIT_INTERRUPTED);
            }
            if !super::output::quiet() {
                eprintln!("\nCtrl-C: stopping at the next safe point (end of a generation or of a chunk of runs) ...");
            }
        });
    }
    stop
}

/// The generations' progress on rank 0: a bar on a terminal (fits 80
/// columns); off a terminal (nohup, a batch scheduler, `> log`) one plain
/// line every few seconds.
struct GenerationLines {
    root: bool,
    pb: indicatif::ProgressBar,
    total: u64,
    evolutions: u32,
    t1: Instant,
    plain: bool,
    last_line: Instant,
    best_so_far: f64,
    g_start: u32,
    /// For the kill-and-resume tests: after generation N, before its
    /// checkpoint, wait until killed or until Ctrl-C (which then
    /// checkpoints).
    pause_at: Option<u32>,
    stop: Arc<AtomicBool>,
}

impl GenerationLines {
    fn new(state: &RunState, root: bool, stop: Arc<AtomicBool>) -> Self {
        let cfg = &state.config;
        let total = cfg.ga.generations as u64;
        let pb = bar(total, "gen {pos}/{len} [{bar:20}] {msg} eta {eta}", "");
        pb.set_position(state.next_generation as u64);
        let t1 = Instant::now();
        GenerationLines {
            root,
            pb,
            total,
            evolutions: cfg.evolutions,
            t1,
            plain: !std::io::IsTerminal::is_terminal(&std::io::stderr()) && !super::output::quiet(),
            last_line: Instant::now(),
            best_so_far: state
                .evolutions
                .iter()
                .flat_map(|e| e.rows.iter().map(|r| r.best_cost))
                .fold(f64::INFINITY, f64::min),
            g_start: state.next_generation,
            pause_at: std::env::var("GPUEVO_TEST_PAUSE_AT_GENERATION")
                .ok()
                .and_then(|v| v.parse().ok()),
            stop,
        }
    }

    fn update(&mut self, p: GenerationDone) {
        if !self.root {
            return;
        }
        let (g, total, k) = (p.done, self.total, self.evolutions);
        if self.pause_at == Some(g - 1) {
            eprintln!("gpuevo-test: paused at generation {}", g - 1);
            while !self.stop.load(Ordering::SeqCst) {
                std::thread::sleep(std::time::Duration::from_millis(20));
            }
        }
        self.best_so_far = self.best_so_far.min(p.best);
        let best_so_far = self.best_so_far;
        self.pb.set_position(g as u64);
        self.pb.set_message(format!(
            "best {best_so_far:.1} mean {:.1} {:.1}M/s",
            p.mean,
            p.rate / 1e6
        ));
        if self.plain
            && (self.last_line.elapsed().as_secs_f64() >= 4.0 || g as usize == total as usize)
        {
            self.last_line = Instant::now();
            let per_gen = self.t1.elapsed().as_secs_f64() / (g - self.g_start).max(1) as f64;
            eprintln!(
                "generation {g}/{total}: best so far {best_so_far:.1}, mean {:.1} ({} evolution{}), {:.1} M robot-steps/s, eta {:.0} s",
                p.mean,
                k,
                if k > 1 { "s" } else { "" },
                p.rate / 1e6,
                per_gen * (total as f64 - g as f64)
            );
        }
        if g as u64 == total {
            self.pb.finish_and_clear();
        }
    }
}

/// The results of a finished run; `None` when it was interrupted (with
/// how to continue said on rank 0); a GPU error says that the folder keeps
/// its checkpoint.
fn results_of(
    outcome: crate::error::Result<job::Outcome>,
    dir: Option<&RunDir>,
    state: &RunState,
) -> Result<Option<Box<report::Results>>> {
    let cfg = &state.config;
    let shown = dir
        .map_or(Path::new("DIR"), |d| d.path())
        .display()
        .to_string();
    let outcome = match outcome {
        // out of GPU memory or a lost device: the checkpoint is intact
        Err(Error::Gpu(m)) if dir.is_some() => Err(Error::Gpu(format!(
            "{m}\nthe run folder keeps its checkpoint (generation {} of {}); continue with: gpuevo evolve --resume {shown} (--backend cpu to continue on the CPU)",
            state.next_generation, cfg.ga.generations
        ))),
        o => o,
    };
    Ok(match outcome? {
        job::Outcome::Done(res) => Some(res),
        job::Outcome::Stopped => {
            if dir.is_some() {
                eprintln!(
                    "interrupted: checkpoint written at generation {} of {}; continue with: gpuevo evolve --resume {shown}",
                    state.next_generation, cfg.ga.generations,
                );
            }
            None
        }
        job::Outcome::StoppedAfterEvolution => {
            eprintln!(
                "interrupted: Ctrl-C during post-evaluation; the evolution itself is complete and checkpointed: \
                 `gpuevo evolve --resume {shown}` post-evaluates and tests again"
            );
            None
        }
    })
}

/// Rank 0's results on stdout: Table 1, the champion and the times
/// (`steps`: the robot-steps this invocation ran).
fn print_results(res: &report::Results, dir: &RunDir, steps: u64, t_start: Instant) {
    outln!("{}", report::table_text(&res.evolutions));
    let b = res.best();
    outln!(
        "champion: evolution {} generation {} (post-evaluation cost {:.1}) -> {}",
        b.evolution,
        b.champion_generation,
        b.post_cost_mean,
        dir.path().join(run_dir::CHAMPION).display()
    );
    let tm = &res.timing_s;
    outln!(
        "time: scenarios {:.1} s, evolution {:.1} s ({:.1} M robot-steps/s), post-evaluation and test {:.1} s, total {:.1} s",
        tm.scenarios,
        tm.evolution,
        steps as f64 / tm.evolution.max(1e-9) / 1e6,
        tm.post_and_test,
        t_start.elapsed().as_secs_f64()
    );
}
