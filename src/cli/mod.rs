//! Command-line interface in two steps, as ripgrep does it: clap structs
//! that only parse (`args`), then `run` which resolves them (presets,
//! overrides, backend) and executes. Library errors come back typed; `main`
//! turns them into messages and exit codes.

pub mod args;
pub mod bench_cmd;
pub mod common;
pub mod compare_cmd;
pub mod eval_cmd;
pub mod evolve_cmd;
pub mod plume_cmd;
pub mod strategy_eval_cmd;

use anyhow::Result;

pub use args::{Cli, Command};

pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Plume(p) => plume_cmd::run(p),
        Command::Evolve(a) => evolve_cmd::run(a),
        Command::Eval(a) => eval_cmd::run(a),
        Command::Moth(args::MothCmd::Optimize(a)) => compare_cmd::moth_optimize(a),
        Command::Moth(args::MothCmd::Eval(a)) => strategy_eval_cmd::moth_eval(a),
        Command::Fsm(args::FsmCmd::Optimize(a)) => compare_cmd::fsm_optimize(a),
        Command::Fsm(args::FsmCmd::Eval(a)) => strategy_eval_cmd::fsm_eval(a),
        Command::Compare(a) => compare_cmd::compare(a),
        Command::Adapters => bench_cmd::adapters(),
        Command::Bench(b) => bench_cmd::bench(b),
    }
}
