//! The paper's protocol on top of the evaluator and the GA: evolution with
//! checkpoints, post-evaluation of every generation's best, the test of the
//! champion, the island model (migration between evolutions, over MPI
//! ranks with `--features mpi`), the reports (CSV, JSON lines, JSON,
//! Markdown, PNG) and the merge of finished runs into one table: one
//! evolution run. What studies strategies and runs (the strategies'
//! optimisation, the comparison, calibration, reproduce) is in
//! the experiments module, which comes after this one.
//!
//! Files, in dependency order (each uses only those before it):
//! * [`migration`] — the island model's schedule and topology;
//! * [`restart`] — the optional restart of stalled evolutions;
//! * [`run_config`] — a run's resolved configuration (defaults, file, flags);
//! * [`state`] — the live state of a run between generations;
//! * [`checkpoint`] — its file format;
//! * [`transport`] — the collectives between ranks and their messages;
//! * [`islands`] — migration and the exchange of islands between ranks;
//! * [`evolve`] — generations, post-evaluation and test;
//! * [`report`] — the contents of a run's output files, its typed results;
//! * [`run_dir`] — a run folder: file names, create, resume, read, write;
//! * [`job`] — a run from its state to its results (the `evolve` command);
//! * [`merge`] — finished runs into one table.

pub mod checkpoint;
pub mod evolve;
pub mod islands;
pub mod job;
pub mod merge;
pub mod migration;
pub mod report;
pub mod restart;
pub mod run_config;
pub mod run_dir;
pub mod state;
pub mod transport;
