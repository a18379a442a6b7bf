//! What a controller is: the [`Controller`] trait (one instance drives one
//! run), what it observes ([`Obs`]) and does ([`Act`]) at a step, what a
//! CTRNN shows of itself for records ([`Internals`]), and the kinds of
//! strategy the tool runs ([`StrategyKind`]).

use serde::{Deserialize, Serialize};

use crate::config::PresetKind;
use crate::ctrnn::{N_HID, N_IN, N_OUT};

/// Every strategy the tool can run or compare.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
#[value(rename_all = "kebab-case")]
pub enum StrategyKind {
    /// An evolved CTRNN (a genome).
    Ctrnn,
    /// The silkworm moth (paper 2.5).
    Moth,
    /// The FSM re-implementation of the low-turbulence behaviour (paper Fig. 11).
    FsmLow,
    /// The FSM re-implementation of the high-turbulence behaviour (paper Fig. 22).
    FsmHigh,
}

impl StrategyKind {
    pub fn name(self) -> &'static str {
        match self {
            StrategyKind::Ctrnn => "ctrnn",
            StrategyKind::Moth => "moth",
            StrategyKind::FsmLow => "fsm-low",
            StrategyKind::FsmHigh => "fsm-high",
        }
    }

    /// The FSM that re-implements a preset's evolved behaviour: FSM-high for
    /// the high preset, FSM-low for every other.
    pub fn fsm_for(preset: Option<PresetKind>) -> StrategyKind {
        match preset {
            Some(PresetKind::High) => StrategyKind::FsmHigh,
            _ => StrategyKind::FsmLow,
        }
    }
}

impl std::fmt::Display for StrategyKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.name())
    }
}

/// What a controller observes at one step.
#[derive(Clone, Copy, Debug, Default)]
pub struct Obs {
    /// Time since the start of the run (s).
    pub t: f32,
    /// Chemical reading at the robot's centre (threshold applied).
    pub c: f32,
    /// Readings of two antennae at +-`SIDE_ANGLE` from the heading, `SIDE_DIST`
    /// from the centre (the moth's sensors; 0 unless `needs_sides`).
    pub c_left: f32,
    pub c_right: f32,
    /// Upwind vector -u at the robot.
    pub up: [f32; 2],
    /// Unit heading.
    pub hx: f32,
    pub hy: f32,
}

impl Obs {
    /// Signed angle from the heading to the upwind direction (rad, positive:
    /// upwind lies to the left).
    pub fn upwind_angle(&self) -> f32 {
        let dot = self.hx * self.up[0] + self.hy * self.up[1];
        let cr = self.hx * self.up[1] - self.hy * self.up[0];
        cr.atan2(dot)
    }

    /// [`Obs::upwind_angle`] by `fastmath::atan2_approx` (within 1e-6 rad):
    /// the moth's, the same expression its SIMD lanes evaluate.
    pub fn upwind_angle_approx(&self) -> f32 {
        let dot = self.hx * self.up[0] + self.hy * self.up[1];
        let cr = self.hx * self.up[1] - self.hy * self.up[0];
        crate::fastmath::atan2_approx(cr, dot)
    }
}

/// What a controller does.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Act {
    /// Forward speed (m/s).
    pub v: f32,
    /// Turn rate (rad/s, positive = left).
    pub psi_dot: f32,
    /// Source identification output (O4).
    pub o4: bool,
}

/// A strategy. One instance drives one run.
pub trait Controller: Send {
    fn step(&mut self, obs: &Obs, dt: f32) -> Act;
    /// Whether the two antennae must be read.
    fn needs_sides(&self) -> bool {
        false
    }
    /// Whether the controller turns before it moves within a step (the
    /// moth: it faces upwind on the spot). The runner then rotates the
    /// heading exactly by `psi_dot * dt` (any angle) and moves along the new
    /// heading; otherwise it moves, then turns, as the CTRNN robot does.
    fn turns_first(&self) -> bool {
        false
    }
    /// The network's inputs, hidden activations and outputs of the last
    /// step (the CTRNN; `None` for controllers without a network).
    fn internals(&self) -> Option<Internals> {
        None
    }
    /// A fresh CTRNN without replacements: its genome, initial c_f and
    /// step constants (the runner then may run it on the batch backend's
    /// fast path, `eval::cpu`, which gives the same bits); `None` for
    /// every other controller.
    fn plain_ctrnn(&self) -> Option<PlainCtrnn<'_>> {
        None
    }
    /// A fresh moth: its four parameters as genes (`MothParams::genes`:
    /// t_m, v, C_m, turn rate; the runner then may run it in SIMD lanes,
    /// `super::moth_lanes`, which gives the same bits); `None` for every
    /// other controller.
    fn fresh_moth(&self) -> Option<[f32; 4]> {
        None
    }
}

/// What [`Controller::plain_ctrnn`] returns.
#[derive(Clone, Copy, Debug)]
pub struct PlainCtrnn<'a> {
    pub genes: &'a [f32],
    pub cf_init: f32,
    pub k: crate::robot::step::StepConsts<f32>,
}

/// A CTRNN's inside after a step, for records.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Internals {
    /// The inputs s1..s4 as the driving network saw them.
    pub s: [f32; N_IN],
    /// Hidden activations tanh(y + theta) after the step.
    pub h: [f32; N_HID],
    /// Outputs o1..o4.
    pub o: [f32; N_OUT],
    /// The o4 that is scored: the shadow network's when inputs are
    /// replaced on a shadow copy, else o4 of `o`.
    pub o4_scored: f32,
}

/// Antennae of the moth (paper 2.5): +-30 degrees, 0.75 m from the centre.
pub const SIDE_ANGLE_DEG: f32 = 30.0;
pub const SIDE_DIST: f32 = 0.75;
