//! Controllers: every strategy a robot can run — the evolved CTRNN, the
//! silkworm moth, FSM-low and FSM-high — behind one [`Controller`] trait,
//! and the one scalar runner ([`runner`]) that steps any controller through
//! the same world as the CTRNN backends (same sensing, cost accumulators,
//! kinematics, random toroid), with the switches and records the analyses
//! need.
//!
//! Words: a [`Strategy`] is a kind of controller with its parameters (what
//! a command runs); its [`StrategyKind`] names the kind; a [`Controller`] is
//! one running instance of it, driving one run.
//!
//! The runner is scalar and runs on all cores (one run per task). The
//! evolved CTRNN has fast paths (`eval::cpu`, `eval::gpu`), the moth its
//! SIMD lanes ([`moth_lanes`]); their controllers here run the same
//! arithmetic, and tests check that both give identical results.
//!
//! Files, in dependency order:
//! * [`controller`] — the trait, observations, actions, kinds;
//! * [`moth`], [`fsm`] — the hand-coded strategies;
//! * [`moth_lanes`] — the moth in SIMD lanes (batches of fresh moths);
//! * [`params`] — their parameter files;
//! * [`ctrnn`] — the CTRNN controller and its input replacements;
//! * [`strategy`] — a strategy with its parameters, the controller factory;
//! * [`runner`] — the runner.

pub mod controller;
pub mod ctrnn;
pub mod fsm;
pub mod moth;
pub mod moth_lanes;
pub mod params;
pub mod runner;
pub mod strategy;

pub use controller::{Act, Controller, Internals, Obs, StrategyKind, SIDE_ANGLE_DEG, SIDE_DIST};
pub use ctrnn::{CtrnnController, Replace, ReplaceOn};
pub use runner::{
    run_all, run_one, run_plan, Env, MakeController, Odor, PuffSchedule, Puffs, Step, World,
};
pub use strategy::Strategy;
