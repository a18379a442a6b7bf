//! Command-line interface in two steps, as ripgrep does it: clap structs
//! that only parse (`args`), then `run` which resolves them (presets,
//! overrides, backend) and executes. Library errors come back typed; `main`
//! turns them into messages and exit codes.

pub mod analyze_cmd;
pub mod args;
pub mod bench_cmd;
pub mod common;
pub mod compare_cmd;
pub mod eval_cmd;
pub mod evolve_cmd;
pub mod optimize_cmd;
pub mod plume_cmd;

use anyhow::Result;

pub use args::{Cli, Command};

pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Plume(p) => plume_cmd::run(p),
        Command::Evolve(a) => evolve_cmd::run(a),
        Command::Eval(a) => eval_cmd::run(a),
        Command::Moth(args::MothCmd::Optimize(a)) => optimize_cmd::moth(a),
        Command::Fsm(args::FsmCmd::Optimize(a)) => optimize_cmd::fsm(a),
        Command::Compare(a) => compare_cmd::compare(a),
        Command::Adapters => bench_cmd::adapters(),
        Command::Bench(b) => bench_cmd::bench(b),
        Command::Trace(a) => analyze_cmd::trace(a),
        Command::Analyze(a) => analyze_cmd::analyze(a),
    }
}
