//! The paper's protocol on top of the evaluator and the GA: evolution with
//! checkpoints, post-evaluation of every generation's best, the test of the
//! champion, the island model (migration between evolutions, over MPI
//! ranks with `--features mpi`), the optimisation of the hand-coded
//! strategies, the comparison with them, the reports (CSV, JSON lines,
//! JSON, Markdown, PNG) and the merge of finished runs into one table.

pub mod calibrate;
pub mod checkpoint;
pub mod compare;
pub mod config;
pub mod evolve;
pub mod islands;
pub mod merge;
pub mod optimize;
pub mod report;
