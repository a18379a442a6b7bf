//! Recorded trajectories: positions, heading, sensors, hidden and output
//! activations per step for chosen runs, for analysis and plots. A trace is
//! computed by the CPU twin (one lane) — bit-identical to the CPU backend's
//! run of the same robot, and the same maths as the GPU's.

use serde::Serialize;

use super::{EvalSetup, RunPlan};
use crate::ctrnn::{Genome, N_HID};
use crate::robot::{FrameView, Lanes, RobotChunk};

#[derive(Clone, Debug, Serialize)]
pub struct TraceStep {
    pub t: f32,
    pub x: f32,
    pub y: f32,
    pub psi: f32,
    pub c: f32,
    pub s: [f32; 4],
    pub h: [f32; N_HID],
    pub o: [f32; 4],
    pub v: f32,
    pub psi_dot: f32,
}

/// Steps run `run` of `plan` and records every step (state before moving).
pub fn trace(setup: &EvalSetup, genomes: &[Genome], plan: &RunPlan, run: usize) -> Vec<TraceStep> {
    let spec = plan.runs[run];
    let init = setup.initial_states(plan)[run];
    let scen = &setup.scenarios[spec.scenario as usize];
    let rs = setup.robot_static();
    let ch = RobotChunk::new(0, setup.robot.steps, 0, 1, scen);
    let mut lanes = Lanes::<1>::load(&[init], &[genomes[spec.genome as usize].genes()]);
    let mut out = Vec::with_capacity(setup.robot.steps as usize);
    for k in 0..setup.robot.steps {
        let (x, y, psi) = (lanes.x[0], lanes.y[0], lanes.hy[0].atan2(lanes.hx[0]));
        let so = lanes.robots_step(
            &rs,
            &ch,
            FrameView {
                conc: scen.frame(k),
                wind: scen.wind_frame(k),
            },
            k,
        );
        out.push(TraceStep {
            t: k as f32 * setup.robot.dt,
            x,
            y,
            psi,
            c: so.c[0],
            s: [so.s[0][0], so.s[1][0], so.s[2][0], so.s[3][0]],
            h: std::array::from_fn(|j| lanes.h[j][0]),
            o: [so.o[0][0], so.o[1][0], so.o[2][0], so.o[3][0]],
            v: so.v[0],
            psi_dot: so.w[0],
        });
    }
    out
}
