//! The paper's experiments, above a single evolution run (`protocol`): they
//! study strategies and runs rather than being one. Files, in dependency
//! order (each uses only those before it):
//! * [`optimize`] — the hand-coded strategies' parameters by the GA;
//! * [`compare`] — the champion against the moth and the FSM (same starts,
//!   single-sided bootstrap);
//! * [`calibrate`] — a plume preset measured against the paper's
//!   strategies over fresh seeds (`plume calibrate`);
//! * [`report`] — the typed results of a reproduction (`report.json`)
//!   and the paper check's rows, read back by the golden tests;
//! * [`paper_check`] — every quantitative result of the paper beside ours,
//!   with its tolerance and verdict;
//! * [`reproduce`] — the paper's whole protocol per preset, as one call;
//! * [`robustness`] — the protocol once per master seed and one table over
//!   the seeds (`reproduce --seeds`).
//!
//! The paper's numbers themselves (`crate::paper`) stay below `protocol`:
//! a run's report (`protocol::report`) and the analyses' figures print them
//! beside ours, so moving them up here would make those import upwards.

pub mod calibrate;
pub mod compare;
pub mod optimize;
pub mod paper_check;
pub mod report;
pub mod reproduce;
pub mod robustness;
