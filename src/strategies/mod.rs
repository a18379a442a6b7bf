//! Controllers: every strategy a robot can run — the evolved CTRNN, the
//! silkworm moth, FSM-low and FSM-high — behind one [`Controller`] trait,
//! and a generic runner that steps any controller through the same world as
//! the CTRNN backends (same sensing, cost accumulators, kinematics, random
//! toroid: `robot::{sense_reading, sense_upwind, accumulate, act}`).
//!
//! The runner is scalar and runs on all cores (one run per task). The
//! evolved CTRNN has fast paths (`eval::cpu`, `eval::gpu`); its controller
//! here runs the very same network code (`Lanes::<1>::think`), and a test
//! checks that both give identical results.

pub mod fsm;
pub mod moth;
pub mod params;

use glam::Vec2;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::config::PresetKind;
use crate::cost::RunResult;
use crate::ctrnn::Genome;
use crate::eval::{EvalSetup, RunPlan, RunSpec};
use crate::robot::{accumulate, act, sense_reading, sense_upwind, Lanes, Pose, RobotStatic};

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
}

/// Antennae of the moth (paper 2.5): +-30 degrees, 0.75 m from the centre.
pub const SIDE_ANGLE_DEG: f32 = 30.0;
pub const SIDE_DIST: f32 = 0.75;

/// The evolved CTRNN as a controller (same code as the batch backends).
pub struct CtrnnController {
    lanes: Lanes<1>,
    rs: RobotStatic,
}

impl CtrnnController {
    pub fn new(genome: &Genome, rs: RobotStatic, cf_init: f32) -> Self {
        let st = crate::robot::RobotState {
            cf: cf_init,
            hx: 1.0,
            ..Default::default()
        };
        CtrnnController {
            lanes: Lanes::<1>::load(&[st], &[genome.genes()]),
            rs,
        }
    }
}

impl Controller for CtrnnController {
    fn step(&mut self, o: &Obs, _dt: f32) -> Act {
        let rs = self.rs;
        let s = crate::robot::ctrnn_inputs(&rs, o.c, &mut self.lanes.cf[0], o.up, o.hx, o.hy);
        let out = self.lanes.think(&rs, &s.map(|v| [v]));
        Act {
            v: (out[2][0] + 1.0) * 0.5 * rs.v_max,
            psi_dot: (out[1][0] - out[0][0]) * 0.5 * rs.psi_dot_max,
            o4: out[3][0] >= 0.0,
        }
    }
}

/// One recorded step of a controller run (for traces and plots).
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct Sample {
    pub t: f32,
    pub x: f32,
    pub y: f32,
    pub c: f32,
    pub v: f32,
    pub psi_dot: f32,
    pub o4: bool,
}

/// Runs one run of `plan` with `ctrl`; returns its result and, when
/// `record`, every step.
pub fn run_one(
    setup: &EvalSetup,
    spec: &RunSpec,
    entity: u32,
    ctrl: &mut dyn Controller,
    record: bool,
) -> (RunResult, Vec<Sample>) {
    let scen = &setup.scenarios[spec.scenario as usize];
    let rs = setup.robot_static();
    let src = scen.info.source;
    let init = crate::robot::RobotState::start(
        spec.x0,
        spec.y0,
        spec.psi0,
        spec.genome,
        spec.key,
        entity,
        setup.robot.cf_init,
    );
    let mut p = Pose {
        x: init.x,
        y: init.y,
        hx: init.hx,
        hy: init.hy,
    };
    let mut st = init;
    let mut n = [[0u32; 1]; 4];
    // the antennae's directions as rotations of the heading
    let to_left = Vec2::from_angle(SIDE_ANGLE_DEG.to_radians());
    let to_right = Vec2::new(to_left.x, -to_left.y);
    let sides = ctrl.needs_sides();
    let turns_first = ctrl.turns_first();
    let mut trace = Vec::new();
    for k in 0..setup.robot.steps {
        let conc = scen.frame(k);
        let r = sense_reading(&rs, conc, p.x, p.y);
        st.c_sum += r;
        let mut o = Obs {
            t: k as f32 * rs.dt,
            c: r as f32,
            up: sense_upwind(&rs, scen.wind_frame(k), p.x, p.y),
            hx: p.hx,
            hy: p.hy,
            ..Default::default()
        };
        if sides {
            let (pos, h) = (Vec2::new(p.x, p.y), Vec2::new(p.hx, p.hy));
            let l = pos + SIDE_DIST * to_left.rotate(h);
            let r = pos + SIDE_DIST * to_right.rotate(h);
            o.c_left = sense_reading(&rs, conc, l.x, l.y) as f32;
            o.c_right = sense_reading(&rs, conc, r.x, r.y) as f32;
        }
        let a = ctrl.step(&o, rs.dt);
        if record {
            trace.push(Sample {
                t: o.t,
                x: p.x,
                y: p.y,
                c: o.c,
                v: a.v,
                psi_dot: a.psi_dot,
                o4: a.o4,
            });
        }
        st.passed |= accumulate(&rs, src, p.x, p.y, a.o4, &mut n, 0);
        if turns_first {
            let (s, c) = (a.psi_dot * rs.dt).sin_cos();
            (p.hx, p.hy) = (p.hx * c - p.hy * s, p.hx * s + p.hy * c);
            act(&rs, &mut p, a.v, 0.0, spec.key, entity, k);
        } else {
            act(&rs, &mut p, a.v, a.psi_dot, spec.key, entity, k);
        }
    }
    st.x = p.x;
    st.y = p.y;
    st.n = [n[0][0], n[1][0], n[2][0], n[3][0]];
    (setup.finalize(&st, spec), trace)
}

/// Runs every run of `plan` in parallel; `make` builds run i's controller.
pub fn run_plan(
    setup: &EvalSetup,
    plan: &RunPlan,
    make: &(dyn Fn(&RunSpec) -> Box<dyn Controller> + Sync),
) -> Vec<RunResult> {
    plan.runs
        .par_iter()
        .enumerate()
        .map(|(i, spec)| {
            let mut c = make(spec);
            run_one(
                setup,
                spec,
                spec.stream.unwrap_or(i as u32),
                c.as_mut(),
                false,
            )
            .0
        })
        .collect()
}
