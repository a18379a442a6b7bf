//! The one scalar runner: a run of any [`Controller`] through the robots'
//! world (`robot::{sense_reading, sense_upwind, accumulate}`, the step's
//! kinematics `robot::step::act`, the random toroid), one robot at a time;
//! a batch runs in blocks of runs of one scenario stepped in lockstep (each
//! frame read by the whole block while it is in cache), blocks in parallel
//! on all cores. With the standard world ([`Env::standard`]) a CTRNN run here gives exactly the batch backends' result (tested); the
//! commands run the moth and the FSMs here, and the analyses run every
//! controller here with the switches they need:
//! * odor: the scenario's plume, none (every reading 0: plume search), or
//!   artificial puffs ([`Puffs`] around an artificial source, or
//!   [`PuffSchedule`] at fixed times);
//! * wind: the scenario's field or a constant vector;
//! * time: the scenario's frames in turn, or one frame held for the whole
//!   run (a static plume: `Env::frame`);
//! * world: the random toroid, or an infinite plane (no wrap; outside the
//!   plume area the reading is 0 and the wind field's edge values continue);
//! * a record of every step ([`Step`]: sensors, c_f, the network's inputs,
//!   hidden activations and outputs when it has them).
//!
//! A controller that turns first (`Controller::turns_first`, the moth) is
//! rotated by psi_dot dt (any angle, `fastmath::sincos_approx`) and then
//! moves along its new heading; every other moves, then turns, as the
//! CTRNN robot does. A batch of fresh moths runs in SIMD lanes
//! (`super::moth_lanes`, the same bits).

use glam::Vec2;
use rayon::prelude::*;
use serde::Serialize;

use super::controller::{Controller, Obs, SIDE_ANGLE_DEG, SIDE_DIST};
use crate::cost::RunResult;
use crate::ctrnn::Genome;
use crate::ctrnn::N_HID;
use crate::eval::simd::prefetch_t0;
use crate::eval::{EvalSetup, RunPlan, RunSpec};
use crate::plume::Scenario;
use crate::robot::step::{act, StepConsts};
use crate::robot::{accumulate, sense_reading, sense_upwind, Pose, RobotState, RobotStatic};

/// Where robots live.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum World {
    /// The random toroid of the evolution (paper 2.4).
    Toroid,
    /// One plume in an unbounded plane: no wrap.
    Infinite,
}

impl World {
    /// The batch constants `rs` for moving robots in this world: in the
    /// infinite world the border is out of reach, so no robot ever wraps.
    pub fn moving(self, rs: RobotStatic) -> RobotStatic {
        match self {
            World::Toroid => rs,
            World::Infinite => RobotStatic { border: 1e30, ..rs },
        }
    }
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

/// The most puffs a [`PuffSchedule`] holds.
pub const MAX_SCHEDULED_PUFFS: usize = 16;

/// Artificial puffs at fixed times (paper 4.2.2, Fig. 20: no plume, puffs
/// of c = 30 for 5 s at t = 200, 350, 380 and 456 s): the reading is
/// `level` while `onset <= t < onset + duration_s` for one of the onsets,
/// else 0.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PuffSchedule {
    pub level: f32,
    pub duration_s: f32,
    onsets: [f32; MAX_SCHEDULED_PUFFS],
    n: usize,
}

impl PuffSchedule {
    /// At most [`MAX_SCHEDULED_PUFFS`] onsets (s); `None` for more.
    pub fn new(level: f32, duration_s: f32, onsets: &[f32]) -> Option<PuffSchedule> {
        if onsets.len() > MAX_SCHEDULED_PUFFS {
            return None;
        }
        let mut o = [f32::INFINITY; MAX_SCHEDULED_PUFFS];
        o[..onsets.len()].copy_from_slice(onsets);
        Some(PuffSchedule {
            level,
            duration_s,
            onsets: o,
            n: onsets.len(),
        })
    }

    pub fn onsets(&self) -> &[f32] {
        &self.onsets[..self.n]
    }

    fn reading(&self, t: f32) -> u32 {
        if self
            .onsets()
            .iter()
            .any(|&a| t >= a && t < a + self.duration_s)
        {
            self.level.round().max(0.0) as u32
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
    Schedule(PuffSchedule),
}

/// The world a run sees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Env {
    pub odor: Odor,
    /// Constant wind vector u (m/s) instead of the scenario's field.
    pub wind: Option<[f32; 2]>,
    pub world: World,
    /// Every step reads this frame of the scenario (concentration and wind
    /// field) instead of frame `step`: a static plume.
    pub frame: Option<u32>,
}

impl Env {
    /// The evolution's world: plume, its wind, random toroid.
    pub fn standard() -> Env {
        Env {
            odor: Odor::Plume,
            wind: None,
            world: World::Toroid,
            frame: None,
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
    /// The scored o4 value (a shadow network's when one runs; `o4` is
    /// `o4_scored >= 0`); `None` for controllers without a network.
    pub o4_scored: Option<f32>,
    pub o4: bool,
    pub v: f32,
    pub psi_dot: f32,
    /// Distance to the scenario's source (m).
    pub d: f32,
    /// Upwind vector -u sensed.
    pub up: [f32; 2],
}

impl From<&Step> for super::ctrnn::Recorded {
    /// A CTRNN run's step (panics for a step without a network).
    fn from(s: &Step) -> Self {
        super::ctrnn::Recorded {
            s: s.s.expect("a record of a CTRNN run"),
            c: s.c,
            t: s.t,
            o: s.o.expect("a record of a CTRNN run"),
        }
    }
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

/// What every run of a batch shares: the world's constants and switches.
struct Ctx<'a> {
    setup: &'a EvalSetup,
    env: &'a Env,
    rs: RobotStatic,
    rs_move: RobotStatic,
    k: StepConsts<f32>,
    to_left: Vec2,
    to_right: Vec2,
    record: bool,
}

impl<'a> Ctx<'a> {
    fn new(setup: &'a EvalSetup, env: &'a Env, record: bool) -> Self {
        let rs = setup.robot_static();
        let rs_move = env.world.moving(rs);
        // the antennae's directions as rotations of the heading
        let to_left = Vec2::from_angle(SIDE_ANGLE_DEG.to_radians());
        let to_right = Vec2::new(to_left.x, -to_left.y);
        Ctx {
            setup,
            env,
            rs,
            rs_move,
            k: StepConsts::<f32>::new(&rs),
            to_left,
            to_right,
            record,
        }
    }
}

/// One run in progress: what `run_one` carries from step to step.
struct Run<'c> {
    spec: RunSpec,
    ctrl: &'c mut dyn Controller,
    st: RobotState,
    p: Pose,
    cf: f32,
    n: [[u32; 1]; 4],
    puff: PuffState,
    sides: bool,
    turns_first: bool,
    out: Vec<Step>,
}

impl<'c> Run<'c> {
    fn new(ctx: &Ctx, spec: &RunSpec, ctrl: &'c mut dyn Controller) -> Self {
        let st = ctx.setup.start_state(spec);
        let p = Pose {
            x: st.x,
            y: st.y,
            hx: st.hx,
            hy: st.hy,
        };
        Run {
            spec: *spec,
            sides: ctrl.needs_sides(),
            turns_first: ctrl.turns_first(),
            ctrl,
            st,
            p,
            cf: ctx.setup.robot.cf_init,
            n: [[0u32; 1]; 4],
            puff: PuffState::default(),
            out: Vec::new(),
        }
    }

    /// The antennae's positions at the current pose.
    #[inline(always)]
    fn antennae(&self, ctx: &Ctx) -> (Vec2, Vec2) {
        let (pos, h) = (
            Vec2::new(self.p.x, self.p.y),
            Vec2::new(self.p.hx, self.p.hy),
        );
        (
            pos + SIDE_DIST * ctx.to_left.rotate(h),
            pos + SIDE_DIST * ctx.to_right.rotate(h),
        )
    }

    /// Step `step` (time step dt), then a prefetch of what step + 1 reads.
    #[inline(always)]
    fn step(&mut self, ctx: &Ctx, scen: &Scenario, step: u32) {
        let (rs, env) = (&ctx.rs, ctx.env);
        let p = &mut self.p;
        let src = scen.info.source;
        let t = step as f32 * rs.dt;
        let fk = env.frame.unwrap_or(step);
        let conc = scen.frame(fk);
        let read = |x: f32, y: f32| match env.odor {
            Odor::Plume => sense_reading(rs, conc, x, y),
            Odor::Off | Odor::Puffs(_) | Odor::Schedule(_) => 0,
        };
        let r = match env.odor {
            Odor::Puffs(pf) => self.puff.reading(&pf, t, p.x, p.y),
            Odor::Schedule(s) => s.reading(t),
            _ => read(p.x, p.y),
        };
        self.st.c_sum += r;
        let up = match env.wind {
            Some(u) => [-u[0], -u[1]],
            None => sense_upwind(rs, scen.wind_frame(fk), p.x, p.y),
        };
        let mut o = Obs {
            t,
            c: r as f32,
            up,
            hx: p.hx,
            hy: p.hy,
            ..Default::default()
        };
        if self.sides {
            let (pos, h) = (Vec2::new(p.x, p.y), Vec2::new(p.hx, p.hy));
            let l = pos + SIDE_DIST * ctx.to_left.rotate(h);
            let rr = pos + SIDE_DIST * ctx.to_right.rotate(h);
            o.c_left = read(l.x, l.y) as f32;
            o.c_right = read(rr.x, rr.y) as f32;
        }
        let a = self.ctrl.step(&o, rs.dt);
        let k = &ctx.k;
        // c_f for the record: the CTRNN's own filter, the same for every controller
        self.cf = (k.alpha * self.cf + k.one_m_alpha * o.c).max(k.cf_floor);
        if ctx.record {
            let (dx, dy) = (p.x - src[0], p.y - src[1]);
            let inside = self.ctrl.internals();
            self.out.push(Step {
                t,
                x: p.x,
                y: p.y,
                psi: p.hy.atan2(p.hx),
                c: o.c,
                c_f: self.cf,
                s: inside.map(|i| i.s),
                h: inside.map(|i| i.h),
                o: inside.map(|i| i.o),
                o4_scored: inside.map(|i| i.o4_scored),
                o4: a.o4,
                v: a.v,
                psi_dot: a.psi_dot,
                d: (dx * dx + dy * dy).sqrt(),
                up,
            });
        }
        self.st.passed |= accumulate(rs, src, p.x, p.y, a.o4, &mut self.n, 0);
        let (key, stream) = (self.spec.key, self.spec.stream);
        if self.turns_first {
            let (c, s) = crate::fastmath::sincos_approx(a.psi_dot * rs.dt);
            (p.hx, p.hy) = (p.hx * c - p.hy * s, p.hx * s + p.hy * c);
            act(&ctx.rs_move, k, p, a.v, 0.0, key, stream, step);
        } else {
            act(&ctx.rs_move, k, p, a.v, a.psi_dot, key, stream, step);
        }
        // the next step's frame is read at (about) the new pose: ask for
        // its cells now, so the reads of the next step find them in cache
        // (a scenario is ~80 MB: its frames come from memory)
        if step + 1 < ctx.setup.robot.steps {
            let next = env.frame.unwrap_or(step + 1);
            let (x, y) = (self.p.x, self.p.y);
            if env.odor == Odor::Plume {
                let conc = scen.frame(next);
                prefetch_reading(rs, conc, x, y);
                if self.sides {
                    let (l, rr) = self.antennae(ctx);
                    prefetch_reading(rs, conc, l.x, l.y);
                    prefetch_reading(rs, conc, rr.x, rr.y);
                }
            }
            if env.wind.is_none() {
                prefetch_wind(rs, scen.wind_frame(next), x, y);
            }
        }
    }

    fn finish(mut self, setup: &EvalSetup) -> (RunResult, Vec<Step>) {
        self.st.x = self.p.x;
        self.st.y = self.p.y;
        let n = self.n;
        self.st.n = [n[0][0], n[1][0], n[2][0], n[3][0]];
        (setup.finalize(&self.st, &self.spec), self.out)
    }
}

/// Asks the cache for the concentration cell at (x, y) (no effect on any
/// value; nothing outside the plume area).
#[inline(always)]
fn prefetch_reading(rs: &RobotStatic, conc: &[u8], x: f32, y: f32) {
    if x >= 0.0 && y >= 0.0 && x < rs.area && y < rs.area {
        let cx = ((x / rs.cell) as u32).min(rs.nx - 1);
        let cy = ((y / rs.cell) as u32).min(rs.ny - 1);
        prefetch_t0(conc, cy * rs.nx + cx);
    }
}

/// Asks the cache for the two wind-grid rows the sensor reads at (x, y).
#[inline(always)]
fn prefetch_wind(rs: &RobotStatic, wind: &[[f32; 2]], x: f32, y: f32) {
    let gx = ((x - rs.wx0) / rs.wdx).clamp(0.0, (rs.wnx - 1) as f32);
    let gy = ((y - rs.wy0) / rs.wdx).clamp(0.0, (rs.wny - 1) as f32);
    let i0 = (gx as u32).min(rs.wnx - 2);
    let j0 = (gy as u32).min(rs.wny - 2);
    let n = j0 * rs.wnx + i0;
    prefetch_t0(wind, n);
    prefetch_t0(wind, n + rs.wnx);
}

/// How provenance names this runner: what runs the moth, the FSMs and
/// every analysis, on the CPU whatever backend evolved the controller.
pub const SCALAR_RUNNER: &str = "cpu runner (strategies::run_one)";

/// Runs `spec` with `ctrl` in `env`; returns the result and, when
/// `record`, every step. The toroid draws from the run's stream.
pub fn run_one(
    setup: &EvalSetup,
    spec: &RunSpec,
    ctrl: &mut dyn Controller,
    env: &Env,
    record: bool,
) -> (RunResult, Vec<Step>) {
    crate::eval::count_robot_steps(setup.robot.steps as u64);
    let ctx = Ctx::new(setup, env, record);
    let scen = &setup.scenarios[spec.scenario as usize];
    let mut run = Run::new(&ctx, spec, ctrl);
    for step in 0..setup.robot.steps {
        run.step(&ctx, scen, step);
    }
    run.finish(setup)
}

/// Steps every run of a lockstep block through `steps` steps, compiled a
/// second time with AVX2 and picked at run time where the CPU has it (the
/// same bits: Rust never fuses a multiply and an add, and `floor` becomes
/// one instruction instead of a libm call).
fn step_block(ctx: &Ctx, scen: &Scenario, runs: &mut [Run], steps: u32) {
    #[inline(always)]
    fn each(ctx: &Ctx, scen: &Scenario, runs: &mut [Run], steps: u32) {
        for step in 0..steps {
            for r in runs.iter_mut() {
                r.step(ctx, scen, step);
            }
        }
    }
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx2")]
        unsafe fn avx2(ctx: &Ctx, scen: &Scenario, runs: &mut [Run], steps: u32) {
            each(ctx, scen, runs, steps)
        }
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked just above).
            unsafe { avx2(ctx, scen, runs, steps) };
            return;
        }
    }
    each(ctx, scen, runs, steps)
}

/// Runs per block of [`run_all`]: the runs of one scenario that advance in
/// lockstep, step by step, so the frame of a step is read by all of them
/// while it is in cache (and their reads of memory overlap), instead of
/// each run sweeping the whole ~80 MB scenario on its own.
const BLOCK_RUNS: usize = 16;

/// A finished run: its result and its record.
type RunOut = (RunResult, Vec<Step>);

impl Env {
    /// The scenario's plume and wind at their own times (the world may be
    /// either): what the batch paths (`run_fast`, `run_moths`) can run.
    fn plays_the_scenario(&self) -> bool {
        self.odor == Odor::Plume && self.wind.is_none() && self.frame.is_none()
    }
}

/// Builds run i's controller.
pub type MakeController<'a> = &'a (dyn Fn(usize) -> Box<dyn Controller> + Sync);

/// Runs every spec in `env` (`make(i)`: spec i's controller): blocks of
/// runs of one scenario in parallel on all cores, each block stepped in
/// lockstep. Every run computes exactly what [`run_one`] computes.
pub fn run_all(
    setup: &EvalSetup,
    specs: &[RunSpec],
    make: MakeController,
    env: &Env,
    record: bool,
) -> Vec<(RunResult, Vec<Step>)> {
    crate::eval::count_robot_steps(specs.len() as u64 * setup.robot.steps as u64);
    if let Some(out) = run_fast(setup, specs, make, env, record) {
        return out;
    }
    if let Some(out) = run_moths(setup, specs, make, env, record) {
        return out;
    }
    let mut order: Vec<usize> = (0..specs.len()).collect();
    order.sort_by_key(|&i| specs[i].scenario);
    let blocks: Vec<&[usize]> = order
        .chunk_by(|&a, &b| specs[a].scenario == specs[b].scenario)
        .flat_map(|s| s.chunks(BLOCK_RUNS))
        .collect();
    let ctx = Ctx::new(setup, env, record);
    let done: Vec<Vec<(usize, RunOut)>> = blocks
        .par_iter()
        .map(|block| {
            let scen = &setup.scenarios[specs[block[0]].scenario as usize];
            let mut ctrls: Vec<Box<dyn Controller>> = block.iter().map(|&i| make(i)).collect();
            let mut runs: Vec<Run> = block
                .iter()
                .zip(ctrls.iter_mut())
                .map(|(&i, c)| Run::new(&ctx, &specs[i], c.as_mut()))
                .collect();
            step_block(&ctx, scen, &mut runs, setup.robot.steps);
            block
                .iter()
                .zip(runs)
                .map(|(&i, r)| (i, r.finish(setup)))
                .collect()
        })
        .collect();
    let mut out: Vec<Option<RunOut>> = (0..specs.len()).map(|_| None).collect();
    for (i, r) in done.into_iter().flatten() {
        out[i] = Some(r);
    }
    out.into_iter()
        .map(|r| r.expect("every run is in a block"))
        .collect()
}

/// [`run_all`] on the batch backend's fast path (`eval::cpu`: 16 robots in
/// vectors, the same bits as this runner's CTRNN, tested) where it can run
/// the batch: no record, the scenario's plume and wind at their own times,
/// and every controller a fresh CTRNN with the setup's constants
/// (`Controller::plain_ctrnn`), moving in the world's constants
/// ([`World::moving`]) as here. `None` where it cannot.
fn run_fast(
    setup: &EvalSetup,
    specs: &[RunSpec],
    make: MakeController,
    env: &Env,
    record: bool,
) -> Option<Vec<(RunResult, Vec<Step>)>> {
    if record || !env.plays_the_scenario() {
        return None;
    }
    if specs.is_empty() {
        return Some(Vec::new());
    }
    let rs = setup.robot_static();
    let k = StepConsts::<f32>::new(&rs);
    let cf = setup.robot.cf_init;
    let plain = |c: &dyn Controller| -> Option<Vec<f32>> {
        let p = c.plain_ctrnn()?;
        (p.k == k && p.cf_init.to_bits() == cf.to_bits()).then(|| p.genes.to_vec())
    };
    let mut genomes: Vec<Genome> = Vec::new();
    let mut index: std::collections::HashMap<Vec<u32>, u32> = Default::default();
    let mut plan = RunPlan {
        runs: specs.to_vec(),
    };
    // (a batch of other controllers stops at its first)
    for (i, spec) in plan.runs.iter_mut().enumerate() {
        let genes = plain(make(i).as_ref())?;
        let bits: Vec<u32> = genes.iter().map(|g| g.to_bits()).collect();
        let n = genomes.len() as u32;
        let g = *index.entry(bits).or_insert(n);
        if g == n {
            genomes.push(Genome::new(genes).ok()?);
        }
        spec.genome = g;
    }
    let rs = env.world.moving(rs);
    let mut states = setup.initial_states(&plan);
    let tiled = setup.tiled();
    crate::eval::cpu::advance(
        setup,
        &tiled,
        &rs,
        crate::eval::cpu::Math::Exact,
        &genomes,
        &plan,
        &mut states,
        0,
        setup.robot.steps,
    );
    Some(
        states
            .iter()
            .zip(&plan.runs)
            .map(|(st, spec)| (setup.finalize(st, spec), Vec::new()))
            .collect(),
    )
}

/// [`run_all`] in the moth's SIMD lanes (`super::moth_lanes`, the same
/// bits as this runner's moth, tested) where it can run the batch: no
/// record, the scenario's plume and wind at their own times, and every
/// controller a fresh moth (`Controller::fresh_moth`). `None` where it
/// cannot.
fn run_moths(
    setup: &EvalSetup,
    specs: &[RunSpec],
    make: MakeController,
    env: &Env,
    record: bool,
) -> Option<Vec<(RunResult, Vec<Step>)>> {
    if record || !env.plays_the_scenario() {
        return None;
    }
    let mut params = Vec::with_capacity(specs.len());
    // (a batch of other controllers stops at its first)
    for i in 0..specs.len() {
        params.push(super::moth::MothParams::from_genes(&make(i).fresh_moth()?));
    }
    let plan = RunPlan {
        runs: specs.to_vec(),
    };
    let rs = env.world.moving(setup.robot_static());
    let states = super::moth_lanes::run(setup, &rs, &plan, &params);
    Some(
        states
            .iter()
            .zip(specs)
            .map(|(st, spec)| (setup.finalize(st, spec), Vec::new()))
            .collect(),
    )
}

/// Every run of `plan` in the standard world, in lockstep blocks on all
/// cores ([`run_all`]); `make` builds a run's controller.
pub fn run_plan(
    setup: &EvalSetup,
    plan: &RunPlan,
    make: &(dyn Fn(&RunSpec) -> Box<dyn Controller> + Sync),
) -> Vec<RunResult> {
    run_all(
        setup,
        &plan.runs,
        &|i| make(&plan.runs[i]),
        &Env::standard(),
        false,
    )
    .into_iter()
    .map(|(r, _)| r)
    .collect()
}
