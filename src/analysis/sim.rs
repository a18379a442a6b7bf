//! The probing runner: one run of any controller through the robots' world
//! (`robot::{sense_reading, sense_upwind, accumulate, act}`, the same order
//! as `strategies::run_one`), with switches the analyses need and a record
//! of everything per step (sensors, inputs, hidden activations, outputs).
//!
//! With [`Env::standard`] and no replaced input, a CTRNN run here gives
//! exactly the batch backends' result (a test checks it). The switches:
//! * odor: the scenario's plume, none (every reading 0: plume search), or
//!   artificial puffs ([`Puffs`]);
//! * wind: the scenario's field or a constant vector;
//! * world: the random toroid, or an infinite plane (no wrap; outside the
//!   plume area the reading is 0 and the wind field's edge values continue);
//! * a CTRNN input replaced by a constant or a recorded series ([`Replace`]).

use std::sync::Arc;

use rayon::prelude::*;
use serde::Serialize;

use crate::cost::RunResult;
use crate::ctrnn::{Genome, N_HID};
use crate::eval::{EvalSetup, RunSpec};
use crate::robot::{
    accumulate, act, ctrnn_inputs, sense_reading, sense_upwind, Lanes, Pose, RobotState,
};
use crate::strategies::{Controller, Obs, SIDE_ANGLE_DEG, SIDE_DIST};

/// Where robots live.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum World {
    /// The random toroid of the evolution (paper 2.4).
    Toroid,
    /// One plume in an unbounded plane: no wrap.
    Infinite,
}

/// Artificial odor (paper 4.2.3, Fig. 21): no plume; at `t_first` the
/// robot receives a puff and an artificial source is placed `offset` m
/// upwind of it, (x_s, y_s) = (x - offset, y); from then on, every time it
/// enters the band |y - y_s| <= `half_width` downwind of the source
/// (x > x_s) it receives a new puff. A puff is `level` for `duration_s`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Puffs {
    pub level: f32,
    pub duration_s: f32,
    pub t_first: f32,
    pub offset: f32,
    pub half_width: f32,
}

/// The puffs' state along one run.
#[derive(Clone, Copy, Debug, Default)]
struct PuffState {
    source: Option<[f32; 2]>,
    until: f32,
    in_band: bool,
}

impl PuffState {
    fn reading(&mut self, p: &Puffs, t: f32, x: f32, y: f32) -> u32 {
        match self.source {
            None if t >= p.t_first => {
                self.source = Some([x - p.offset, y]);
                self.until = t + p.duration_s;
                self.in_band = true;
            }
            Some(s) => {
                let band = x > s[0] && (y - s[1]).abs() <= p.half_width;
                if band && !self.in_band && t >= self.until {
                    self.until = t + p.duration_s;
                }
                self.in_band = band;
            }
            None => {}
        }
        if self.source.is_some() && t < self.until {
            p.level.round().max(0.0) as u32
        } else {
            0
        }
    }
}

/// What the robot smells.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Odor {
    Plume,
    Off,
    Puffs(Puffs),
}

/// The world a run sees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Env {
    pub odor: Odor,
    /// Constant wind vector u (m/s) instead of the scenario's field.
    pub wind: Option<[f32; 2]>,
    pub world: World,
}

impl Env {
    /// The evolution's world: plume, its wind, random toroid.
    pub fn standard() -> Env {
        Env {
            odor: Odor::Plume,
            wind: None,
            world: World::Toroid,
        }
    }
}

/// A CTRNN input replaced on a shadow copy of the network: the robot's
/// world is unchanged, the network sees `s[input]` from here instead.
#[derive(Clone, Debug)]
pub enum Replace {
    Const {
        input: usize,
        value: f32,
    },
    /// Step k sees `values[k]` (the last value after the end).
    Series {
        input: usize,
        values: Arc<Vec<f32>>,
    },
}

/// A controller the runner can probe.
pub enum Agent {
    /// The evolved CTRNN (inputs, hidden activations and outputs recorded).
    Ctrnn {
        lanes: Box<Lanes<1>>,
        replace: Option<Replace>,
    },
    /// Any other strategy (moth, FSMs, scripted test controllers).
    Other(Box<dyn Controller>),
}

impl Agent {
    pub fn ctrnn(genome: &Genome, setup: &EvalSetup, replace: Option<Replace>) -> Agent {
        let st = RobotState {
            cf: setup.robot.cf_init,
            hx: 1.0,
            ..Default::default()
        };
        Agent::Ctrnn {
            lanes: Box::new(Lanes::<1>::load(&[st], &[genome.genes()])),
            replace,
        }
    }
}

/// One recorded step (state before moving). Angles in radians.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Step {
    pub t: f32,
    pub x: f32,
    pub y: f32,
    pub psi: f32,
    /// Reading (threshold applied).
    pub c: f32,
    /// Filtered reading c_f after this step's update.
    pub c_f: f32,
    /// CTRNN inputs as the network saw them (after any replacement).
    pub s: Option<[f32; 4]>,
    /// Hidden activations tanh(y + theta) after the step.
    pub h: Option<[f32; N_HID]>,
    pub o: Option<[f32; 4]>,
    pub o4: bool,
    pub v: f32,
    pub psi_dot: f32,
    /// Distance to the scenario's source (m).
    pub d: f32,
    /// Upwind vector -u sensed.
    pub up: [f32; 2],
}

impl Step {
    /// Signed angle from the heading to the upwind direction (rad, in
    /// (-pi, pi], positive: upwind lies to the left): the paper's "wind
    /// direction with respect to the robot's heading" (Fig. 8).
    pub fn wind_angle(&self) -> f32 {
        let (hx, hy) = (self.psi.cos(), self.psi.sin());
        let dot = hx * self.up[0] + hy * self.up[1];
        let cr = hx * self.up[1] - hy * self.up[0];
        cr.atan2(dot)
    }
}

/// Runs `spec` with `agent` in `env`; returns the result and, when
/// `record`, every step.
pub fn simulate(
    setup: &EvalSetup,
    spec: &RunSpec,
    entity: u32,
    agent: &mut Agent,
    env: &Env,
    record: bool,
) -> (RunResult, Vec<Step>) {
    let scen = &setup.scenarios[spec.scenario as usize];
    let rs = setup.robot_static();
    let mut rs_move = rs;
    if env.world == World::Infinite {
        rs_move.border = 1e30;
    }
    let src = scen.info.source;
    let init = RobotState::start(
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
    let mut cf_probe = setup.robot.cf_init;
    let mut n = [[0u32; 1]; 4];
    let to_left = glam::Vec2::from_angle(SIDE_ANGLE_DEG.to_radians());
    let to_right = glam::Vec2::new(to_left.x, -to_left.y);
    let sides = matches!(agent, Agent::Other(c) if c.needs_sides());
    let mut out = Vec::new();
    let mut puff = PuffState::default();
    for k in 0..setup.robot.steps {
        let t = k as f32 * rs.dt;
        let conc = scen.frame(k);
        let read = |x: f32, y: f32| match env.odor {
            Odor::Plume => sense_reading(&rs, conc, x, y),
            Odor::Off | Odor::Puffs(_) => 0,
        };
        let r = match env.odor {
            Odor::Puffs(pf) => puff.reading(&pf, t, p.x, p.y),
            _ => read(p.x, p.y),
        };
        st.c_sum += r;
        let up = match env.wind {
            Some(u) => [-u[0], -u[1]],
            None => sense_upwind(&rs, scen.wind_frame(k), p.x, p.y),
        };
        let mut o = Obs {
            t,
            c: r as f32,
            up,
            hx: p.hx,
            hy: p.hy,
            ..Default::default()
        };
        if sides {
            let (pos, h) = (glam::Vec2::new(p.x, p.y), glam::Vec2::new(p.hx, p.hy));
            let l = pos + SIDE_DIST * to_left.rotate(h);
            let rr = pos + SIDE_DIST * to_right.rotate(h);
            o.c_left = read(l.x, l.y) as f32;
            o.c_right = read(rr.x, rr.y) as f32;
        }
        let (v, psi_dot, o4, s, hid, outs, cf) = match agent {
            Agent::Ctrnn { lanes, replace } => {
                let mut s = ctrnn_inputs(&rs, o.c, &mut lanes.cf[0], o.up, o.hx, o.hy);
                match replace {
                    Some(Replace::Const { input, value }) => s[*input] = *value,
                    Some(Replace::Series { input, values }) => {
                        s[*input] = values[(k as usize).min(values.len() - 1)]
                    }
                    None => {}
                }
                let y = lanes.think(&rs, &s.map(|v| [v]));
                let outs = [y[0][0], y[1][0], y[2][0], y[3][0]];
                (
                    (outs[2] + 1.0) * 0.5 * rs.v_max,
                    (outs[1] - outs[0]) * 0.5 * rs.psi_dot_max,
                    outs[3] >= 0.0,
                    Some(s),
                    Some(std::array::from_fn(|j| lanes.a[j][0])),
                    Some(outs),
                    lanes.cf[0],
                )
            }
            Agent::Other(c) => {
                let a = c.step(&o, rs.dt);
                cf_probe = (rs.cf_alpha * cf_probe + (1.0 - rs.cf_alpha) * o.c).max(rs.cf_floor);
                (a.v, a.psi_dot, a.o4, None, None, None, cf_probe)
            }
        };
        if record {
            let (dx, dy) = (p.x - src[0], p.y - src[1]);
            out.push(Step {
                t,
                x: p.x,
                y: p.y,
                psi: p.hy.atan2(p.hx),
                c: o.c,
                c_f: cf,
                s,
                h: hid,
                o: outs,
                o4,
                v,
                psi_dot,
                d: (dx * dx + dy * dy).sqrt(),
                up,
            });
        }
        st.passed |= accumulate(&rs, src, p.x, p.y, o4, &mut n, 0);
        act(&rs_move, &mut p, v, psi_dot, spec.key, entity, k);
    }
    st.x = p.x;
    st.y = p.y;
    st.n = [n[0][0], n[1][0], n[2][0], n[3][0]];
    (setup.finalize(&st, spec), out)
}

/// Builds run i's agent.
pub type MakeAgent<'a> = &'a (dyn Fn(usize) -> Agent + Sync);

/// Runs every spec in parallel (entity = its stream, else its index, as
/// `strategies::run_plan` and the batch backends).
pub fn simulate_all(
    setup: &EvalSetup,
    specs: &[RunSpec],
    make: MakeAgent,
    env: &Env,
    record: bool,
) -> Vec<(RunResult, Vec<Step>)> {
    specs
        .par_iter()
        .enumerate()
        .map(|(i, spec)| {
            let mut a = make(i);
            simulate(
                setup,
                spec,
                spec.stream.unwrap_or(i as u32),
                &mut a,
                env,
                record,
            )
        })
        .collect()
}
