//! `gpuevo reproduce`: the flags to `reproduce::Opts`, the reproduction
//! (`crate::experiments::reproduce::run`, the library call) with progress bars and
//! Ctrl-C, then `DIR/report.md` on stdout.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anyhow::Result;
use indicatif::ProgressBar;

use super::args::ReproduceArgs;
use super::common::{bar, FramesBars};
use crate::experiments::reproduce::EvolutionMode;
use crate::experiments::reproduce::{self, Observer, Opts};
use crate::protocol::job::GenerationDone;

/// Progress bars for the stages of a reproduction.
struct Bars {
    frames: FramesBars,
    generations: Option<ProgressBar>,
    post: Option<ProgressBar>,
    moth: Option<ProgressBar>,
}

impl Bars {
    fn clear(&mut self) {
        for pb in [&mut self.generations, &mut self.post, &mut self.moth] {
            if let Some(b) = pb.take() {
                b.finish_and_clear();
            }
        }
    }
}

impl Observer for Bars {
    fn stage(&mut self, text: &str) {
        self.clear();
        eprintln!("{text}");
    }
    fn frames(&mut self, seed: u64, done: u32, total: u32) {
        self.frames.update(seed, done, total)
    }
    fn generation(&mut self, g: GenerationDone) {
        let pb = self.generations.get_or_insert_with(|| {
            bar(
                g.total as u64,
                "gen {pos}/{len} [{bar:20}] {msg} eta {eta}",
                "",
            )
        });
        pb.set_position(g.done as u64);
        pb.set_message(format!(
            "best {:.1} mean {:.1} {:.1}M/s",
            g.best,
            g.mean,
            g.rate / 1e6
        ));
    }
    fn post(&mut self, done: usize, total: usize) {
        if let Some(b) = self.generations.take() {
            b.finish_and_clear();
        }
        let pb = self.post.get_or_insert_with(|| {
            bar(
                total as u64,
                "post-evaluation [{bar:20}] {pos}/{len} runs eta {eta}",
                "",
            )
        });
        pb.set_length(total as u64);
        pb.set_position(done as u64);
    }
    fn optimise(&mut self, generation: usize, total: u32, best_d_t: f64) {
        let pb = self.moth.get_or_insert_with(|| {
            bar(
                total as u64,
                "moth gen {pos}/{len} [{bar:20}] {msg} eta {eta}",
                "",
            )
        });
        pb.set_position(generation as u64);
        pb.set_message(format!("best d_T {best_d_t:.2} m"));
    }
}

pub fn run(a: ReproduceArgs) -> Result<()> {
    let o = Opts {
        presets: a.presets,
        evolutions: a.evolutions,
        seed: a.seed,
        generations: a.generations,
        test_runs: a.test_runs,
        out: a.out,
        backend: a.backend,
        cache: a.cache.unwrap_or_else(crate::plume::cache::default_dir),
        model: a.model,
        mode: match (a.independent, a.migrate_every, a.restart_stalled) {
            (true, _, r) => Some(EvolutionMode::Independent {
                restart_every: r.unwrap_or(0),
            }),
            (false, Some(m), _) => Some(EvolutionMode::Islands { migrate_every: m }),
            (false, None, Some(r)) => Some(EvolutionMode::Independent { restart_every: r }),
            (false, None, None) => None,
        },
    };
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        let _ = ctrlc::set_handler(move || {
            if stop.swap(true, Ordering::SeqCst) {
                eprintln!("\nsecond Ctrl-C: exiting without a checkpoint");
                std::process::exit(super::evolve_cmd::EXIT_INTERRUPTED);
            }
            eprintln!("\nCtrl-C: stopping at the next safe point ...");
        });
    }
    let mut bars = Bars {
        frames: FramesBars::new("scenario"),
        generations: None,
        post: None,
        moth: None,
    };
    if !a.seeds.is_empty() {
        let (report, md) = crate::experiments::robustness::run(&o, &a.seeds, &stop, &mut bars)?;
        bars.clear();
        outln!("{md}");
        eprintln!(
            "reproduction of {} seeds done in {:.0} s: {} and {}",
            report.seeds.len(),
            report.wall_s.values().sum::<f64>(),
            o.out.join("seeds.md").display(),
            o.out.join("seeds.json").display()
        );
        return Ok(());
    }
    let (report, md) = reproduce::run(&o, &stop, &mut bars)?;
    bars.clear();
    outln!("{md}");
    eprint!("{}", stages_text(&report.stages));
    eprintln!(
        "reproduction done in {:.0} s: {} and {}",
        report.wall_s,
        o.out.join("report.md").display(),
        o.out.join("report.json").display()
    );
    Ok(())
}

/// Each stage's wall time, robot-steps and end-to-end rate (stderr: the
/// times change from run to run).
fn stages_text(stages: &[crate::experiments::reproduce::Stage]) -> String {
    let mut s = format!(
        "{:<22} {:>9} {:>15} {:>17}\n",
        "stage", "seconds", "M robot-steps", "M robot-steps/s"
    );
    for st in stages {
        s += &format!(
            "{:<22} {:>9.2} {:>15.1} {:>17}{}\n",
            st.name,
            st.seconds,
            st.robot_steps as f64 / 1e6,
            if st.robot_steps > 0 {
                format!("{:.1}", st.robot_steps_per_s / 1e6)
            } else {
                "-".into()
            },
            if st.skipped { "  (done before)" } else { "" }
        );
    }
    s
}
