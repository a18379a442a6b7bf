//! Command-line interface in two steps, as ripgrep does it: clap structs
//! that only parse (`args`), then `run` which resolves them (presets,
//! overrides, backend) and executes. Library errors come back typed; `main`
//! turns them into messages and exit codes.

/// `println!` for a command's results on stdout: when stdout is a closed
/// pipe (`gpuevo compare ... | head -1`) the process ends quietly with exit
/// 0, as `head` expects (ripgrep does the same), instead of panicking.
macro_rules! outln {
    ($($t:tt)*) => {
        $crate::cli::output::out(&format!("{}\n", format_args!($($t)*)))
    };
}

pub mod analyze_cmd;
pub mod args;
pub mod bench_cmd;
pub mod common;
pub mod compare_cmd;
pub mod eval_cmd;
pub mod evolve_cmd;
pub mod merge_cmd;
pub mod optimize_cmd;
pub mod output;
pub mod plume_cmd;
pub mod reproduce_cmd;
pub mod strategy_eval_cmd;

use anyhow::Result;

pub use args::{Cli, Command};

pub fn run(cli: Cli) -> Result<()> {
    use std::sync::atomic::Ordering::Relaxed;
    output::QUIET.store(cli.quiet, Relaxed);
    output::VERBOSE.store(cli.verbose, Relaxed);
    if let Some(n) = cli.threads {
        // the first call sets the pool; a later one (reproduce's stages) keeps it
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(n as usize)
            .build_global();
    }
    match cli.command {
        Command::Plume(p) => plume_cmd::run(p),
        Command::Evolve(a) => evolve_cmd::run(a),
        Command::Merge(a) => merge_cmd::run(a),
        Command::Eval(a) => eval_cmd::run(a),
        Command::Moth(args::MothCmd::Optimize(a)) => optimize_cmd::moth(a),
        Command::Moth(args::MothCmd::Eval(a)) => strategy_eval_cmd::moth_eval(a),
        Command::Fsm(args::FsmCmd::Optimize(a)) => optimize_cmd::fsm(a),
        Command::Fsm(args::FsmCmd::Eval(a)) => strategy_eval_cmd::fsm_eval(a),
        Command::Compare(a) => compare_cmd::compare(a),
        Command::Reproduce(a) => reproduce_cmd::run(a),
        Command::Adapters => bench_cmd::adapters(),
        Command::Bench(b) => bench_cmd::bench(b),
        Command::Trace(a) => analyze_cmd::trace(a),
        Command::Analyze(a) => analyze_cmd::analyze(a),
    }
}
