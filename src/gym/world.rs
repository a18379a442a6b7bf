//! [`VecWorld`]: N robots in the plume world, stepped together (chunks of
//! envs run by an [`Exec`]: the caller's rayon pool by default), with the observations, rewards and results
//! of a Gymnasium vector environment in preallocated buffers.
//!
//! Per env and step (action `a` for the observation of step k):
//! 1. `Outputs` actions: each of o1..o4 clipped to [-1, 1] (NaN refused
//!    before anything moves); Q and O4 = (o4 >= 0) counted at the sensing
//!    position; v, psi_dot by the paper's motor mapping; move, then turn,
//!    then the toroid. `Motion` actions (v m/s, psi_dot rad/s, o4,
//!    turn-first flag; the moth and the FSMs): as the scalar runner of
//!    `strategies` moves a controller (turn-first: rotate exactly by
//!    psi_dot dt, then move straight).
//! 2. the reward of the step ([`RewardMode`]);
//! 3. after T steps the episode ends (truncated): its result is the run's
//!    `RunResult` (`EvalSetup::finalize`, the same d_T and cost as every
//!    evaluator), and the observation returned is sensed at the final
//!    position on frame min(T, frames - 1) (it belongs to no step);
//!    otherwise the robot senses frame k + 1 (reading summed into c).
//!
//! Dense reward (the sum over an episode telescopes to -C_r of Eq. 12):
//! `r_k = w_c c_k / T` (c_k the reading of step k)
//! `+ B1` on the first step whose sensing position is within the radius
//! (or, at the last step, if only the final position is)
//! `- w_d (d_{k+1} - d_k)` (d the distance to the source, d_0 the start's)
//! `- w_d d_0` on the first step,
//! and at the last step `+ B2 [d_T <= 6 m] + w_s I(Q;O4)/H(Q)`.
//! Sparse: 0, and -C_r at the last step.

use glam::Vec2;
use std::sync::Mutex;

use super::exec::{Exec, Rayon};
use crate::config::ScenarioSet;
use crate::cost::RunResult;
use crate::error::{Error, Result};
use crate::eval::plan::start_of;
use crate::eval::{EvalSetup, RunSpec, StartMode};
use crate::plume::Scenario;
use crate::robot::step::{self, StepConsts};
use crate::robot::{accumulate, sense_reading, sense_upwind, Pose, RobotState, RobotStatic};
use crate::strategies::{SIDE_ANGLE_DEG, SIDE_DIST};

mod lanes;

/// Observation columns: s1..s4, then with `readings` c, c_f and the wind angle.
pub const OBS_PAPER: usize = 4;
pub const OBS_READINGS: usize = 7;
/// Action columns (both modes).
pub const ACT_DIM: usize = 4;
/// The senses a moth or FSM policy reads (`GymOptions::senses`): t (s), c,
/// c_left, c_right (the antennae), upwind x, y, heading x, y.
pub const SENSES: usize = 8;
/// Upper bound of `Motion` speeds (m/s): the moth's bound.
pub const MOTION_V_MAX: f32 = 1.0;

/// What the action columns mean.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ActionMode {
    /// The paper's CTRNN outputs o1..o4 in [-1, 1].
    Outputs,
    /// v (m/s, [0, 1]), psi_dot (rad/s, |.| <= 2 pi / dt), o4 ([-1, 1],
    /// identification when >= 0), turn-first ([0, 1], turns first when
    /// >= 0.5): the moth's and the FSMs' actions.
    Motion,
}

/// How rewards are paid (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum RewardMode {
    Dense,
    Sparse,
}

/// Gymnasium 1.x autoreset modes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Autoreset {
    /// An ended env resets on the next step (its action ignored, reward 0).
    NextStep,
    /// An ended env resets in the same step: the step returns the new
    /// episode's first observation, the final one kept aside.
    SameStep,
    /// No autoreset: ended envs wait for a reset with a mask.
    Disabled,
}

/// Everything a [`VecWorld`] is made with besides its scenarios.
#[derive(Clone, Copy, Debug)]
pub struct GymOptions {
    pub num_envs: usize,
    pub set: ScenarioSet,
    pub start: StartMode,
    pub seed: u64,
    pub reward: RewardMode,
    pub action: ActionMode,
    /// Observations carry c, c_f and the wind angle after s1..s4.
    pub readings: bool,
    /// The moth's senses (antennae readings, upwind, heading) are computed.
    pub senses: bool,
    pub autoreset: Autoreset,
}

/// One env's state.
#[derive(Clone, Copy, Debug, Default)]
struct EnvState {
    key: u32,
    /// Episodes begun since the last seeded reset (the next one's number).
    next_episode: u32,
    spec: RunSpec,
    p: Pose,
    cf: f32,
    /// Steps taken in this episode.
    k: u32,
    /// Reading of the last sensing.
    c: u32,
    c_sum: u32,
    passed: u32,
    b1_paid: bool,
    n: [u32; 4],
    /// Distance to the source at the current position (m).
    d: f64,
    /// The episode ended (waits for its reset).
    done: bool,
    /// Whether the env has been reset at all.
    live: bool,
}

/// What a step reports per env besides the observation (kept small: the
/// Python side reads its columns every step).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EnvOut {
    pub reward: f64,
    /// Distance to the source now (m).
    pub d: f64,
    /// Step counts of (Q, O4), index q * 2 + o.
    pub n: [u32; 4],
    /// Summed readings of the episode so far.
    pub c_sum: u32,
    /// The episode ended at this step (time limit: truncation); its
    /// result is the env's entry of [`VecWorld::results`].
    pub truncated: bool,
    /// The env was reset in this step (NextStep autoreset, or a reset).
    pub reset: bool,
    /// Has passed within the radius (sensing positions so far, and the
    /// final position once the episode ended).
    pub passed: bool,
}

/// Where an env's episode is: its number m (since the last seeded
/// reset), its run index j = i + N m, scenario index and steps taken.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EpisodeOf {
    pub episode: u32,
    pub run: u32,
    pub scenario: u32,
    pub steps: u32,
}

/// N robots in the plume world (see the module docs).
pub struct VecWorld {
    setup: EvalSetup,
    opts: GymOptions,
    rs: RobotStatic,
    k: StepConsts<f32>,
    to_left: Vec2,
    to_right: Vec2,
    envs: Vec<EnvState>,
    obs: Vec<f32>,
    final_obs: Vec<f32>,
    senses: Vec<f32>,
    out: Vec<EnvOut>,
    results: Vec<RunResult>,
    /// Groups of envs step on SIMD lanes (`lanes`) where they can.
    lanes: bool,
}

/// Envs per parallel task (a multiple of `lanes::GROUP`).
const CHUNK: usize = 128;

/// A chunk of envs (from env `first` on) and their slices of every buffer.
struct Task<'a> {
    first: usize,
    es: &'a mut [EnvState],
    ob: &'a mut [f32],
    fo: &'a mut [f32],
    sn: &'a mut [f32],
    os: &'a mut [EnvOut],
    acts: &'a [f32],
    rs: &'a mut [RunResult],
}

impl VecWorld {
    /// The world of `opts` on `setup`'s scenarios (the test set: one; the
    /// training set: those three in turn).
    pub fn new(setup: EvalSetup, opts: GymOptions) -> Result<VecWorld> {
        if opts.num_envs == 0 {
            return Err(Error::Input("num_envs must be at least 1".into()));
        }
        if setup.scenarios.iter().any(|s| s.conc.is_empty()) {
            return Err(Error::Input(
                "the gym world needs its scenarios' frames in memory".into(),
            ));
        }
        let rs = setup.robot_static();
        let n = opts.num_envs;
        let dim = Self::obs_dim_of(&opts);
        let to_left = Vec2::from_angle(SIDE_ANGLE_DEG.to_radians());
        let key = crate::rng::key_from_seed(opts.seed);
        Ok(VecWorld {
            k: StepConsts::new(&rs),
            rs,
            to_left,
            to_right: Vec2::new(to_left.x, -to_left.y),
            envs: vec![
                EnvState {
                    key,
                    ..Default::default()
                };
                n
            ],
            obs: vec![0.0; n * dim],
            final_obs: vec![0.0; n * dim],
            senses: vec![0.0; if opts.senses { n * SENSES } else { 0 }],
            out: vec![EnvOut::default(); n],
            results: vec![RunResult::default(); n],
            lanes: true,
            setup,
            opts,
        })
    }

    fn obs_dim_of(o: &GymOptions) -> usize {
        if o.readings {
            OBS_READINGS
        } else {
            OBS_PAPER
        }
    }

    /// Steps groups of envs on SIMD lanes where they can (`on`, the
    /// default) or every env by the scalar step (the reference the lanes
    /// are tested against: the same values, bit for bit).
    pub fn set_lanes(&mut self, on: bool) {
        self.lanes = on;
    }

    pub fn num_envs(&self) -> usize {
        self.opts.num_envs
    }
    pub fn obs_dim(&self) -> usize {
        Self::obs_dim_of(&self.opts)
    }
    pub fn options(&self) -> &GymOptions {
        &self.opts
    }
    pub fn setup(&self) -> &EvalSetup {
        &self.setup
    }
    /// Steps of an episode (T / dt).
    pub fn steps(&self) -> u32 {
        self.setup.robot.steps
    }
    /// Observations of the last reset or step, `num_envs * obs_dim`.
    pub fn obs(&self) -> &[f32] {
        &self.obs
    }
    /// The final observations of the envs that ended in the last step
    /// (`SameStep` autoreset only; rows of other envs are stale).
    pub fn final_obs(&self) -> &[f32] {
        &self.final_obs
    }
    /// The senses of the last observation (`senses` only), `num_envs * SENSES`.
    pub fn senses(&self) -> &[f32] {
        &self.senses
    }
    pub fn out(&self) -> &[EnvOut] {
        &self.out
    }
    /// The results of the episodes that ended in the last step (the
    /// entries of envs whose `EnvOut::truncated` is set; others are stale).
    pub fn results(&self) -> &[RunResult] {
        &self.results
    }
    /// Where every env's episode is now.
    pub fn episodes(&self) -> Vec<EpisodeOf> {
        self.envs
            .iter()
            .map(|e| EpisodeOf {
                episode: e.next_episode.wrapping_sub(1),
                run: e.spec.stream,
                scenario: e.spec.scenario,
                steps: e.k,
            })
            .collect()
    }
    /// Poses (x, y, heading angle) and scenario of every env now.
    pub fn poses(&self) -> Vec<(f32, f32, f32, u32)> {
        self.envs
            .iter()
            .map(|e| (e.p.x, e.p.y, e.p.hy.atan2(e.p.hx), e.spec.scenario))
            .collect()
    }
    /// The step index of env `i`'s episode (its current frame is min(k, frames - 1)).
    pub fn step_of(&self, i: usize) -> u32 {
        self.envs[i].k
    }

    /// Resets the envs of `mask` (all when `None`); `seeds` (one for all,
    /// or one per env) restart their episode numbering under the seeds'
    /// keys, else each env goes on to its next episode.
    pub fn reset(&mut self, seeds: Option<&[u64]>, mask: Option<&[bool]>) -> Result<()> {
        let n = self.opts.num_envs;
        if let Some(s) = seeds {
            if s.len() != 1 && s.len() != n {
                return Err(Error::Input(format!(
                    "seed must be one integer or a list of {n} (one per env), got {}",
                    s.len()
                )));
            }
        }
        if let Some(m) = mask {
            if m.len() != n {
                return Err(Error::Input(format!(
                    "reset_mask must have {n} entries (one per env), got {}",
                    m.len()
                )));
            }
        }
        let mut envs = std::mem::take(&mut self.envs);
        let mut obs = std::mem::take(&mut self.obs);
        let mut senses = std::mem::take(&mut self.senses);
        let mut out = std::mem::take(&mut self.out);
        let w = &*self;
        let dim = w.obs_dim();
        for (i, e) in envs.iter_mut().enumerate() {
            if mask.is_some_and(|m| !m[i]) {
                out[i].reset = false;
                continue;
            }
            if let Some(s) = seeds {
                e.key = crate::rng::key_from_seed(s[if s.len() == 1 { 0 } else { i }]);
                e.next_episode = 0;
            }
            let sn = if w.opts.senses {
                &mut senses[i * SENSES..(i + 1) * SENSES]
            } else {
                &mut []
            };
            w.begin(i, e, &mut obs[i * dim..(i + 1) * dim], sn, &mut out[i]);
        }
        self.envs = envs;
        self.obs = obs;
        self.senses = senses;
        self.out = out;
        Ok(())
    }

    /// Starts env `i`'s next episode and senses its step 0.
    fn begin(&self, i: usize, e: &mut EnvState, obs: &mut [f32], sn: &mut [f32], o: &mut EnvOut) {
        let n = self.opts.num_envs as u32;
        let m = e.next_episode;
        e.next_episode = m.wrapping_add(1);
        let run = (i as u32).wrapping_add(n.wrapping_mul(m));
        let n_scen = self.setup.scenarios.len() as u32;
        let scenario = match self.opts.set {
            ScenarioSet::Test => 0,
            ScenarioSet::Train => run % n_scen,
        };
        let (x0, y0, psi0) = start_of(e.key, run, self.opts.start, &self.setup.robot);
        e.spec = RunSpec {
            key: e.key,
            genome: 0,
            scenario,
            x0,
            y0,
            psi0,
            stream: run,
        };
        let st = self.setup.start_state(&e.spec);
        e.p = Pose {
            x: st.x,
            y: st.y,
            hx: st.hx,
            hy: st.hy,
        };
        e.cf = st.cf;
        e.k = 0;
        e.c_sum = 0;
        e.passed = 0;
        e.b1_paid = false;
        e.n = [0; 4];
        e.done = false;
        e.live = true;
        e.d = self.dist(e);
        self.sense(e, obs, sn, true);
        *o = EnvOut {
            reset: true,
            ..self.report(e)
        };
    }

    fn scen(&self, e: &EnvState) -> &Scenario {
        &self.setup.scenarios[e.spec.scenario as usize]
    }

    /// Distance to the source as `EvalSetup::finalize` computes d_T.
    fn dist(&self, e: &EnvState) -> f64 {
        let src = self.scen(e).info.source;
        let dx = e.p.x as f64 - src[0] as f64;
        let dy = e.p.y as f64 - src[1] as f64;
        (dx * dx + dy * dy).sqrt()
    }

    /// Senses frame min(k, frames - 1) at the current pose into `obs` (and
    /// `sn`); `counted`: the reading is step k's (summed into c).
    fn sense(&self, e: &mut EnvState, obs: &mut [f32], sn: &mut [f32], counted: bool) {
        let scen = self.scen(e);
        let rs = &self.rs;
        let fk = e.k.min(scen.info.frames - 1);
        let conc = scen.frame(fk);
        let (x, y) = (e.p.x, e.p.y);
        let r = sense_reading(rs, conc, x, y);
        let up = sense_upwind(rs, scen.wind_frame(fk), x, y);
        let mut cf = e.cf;
        let s = step::inputs(&self.k, r as f32, &mut cf, up, e.p.hx, e.p.hy);
        if counted {
            e.c = r;
            e.c_sum += r;
            e.cf = cf;
        }
        obs[..4].copy_from_slice(&s);
        if self.opts.readings {
            let (hx, hy) = (e.p.hx, e.p.hy);
            let dot = hx * up[0] + hy * up[1];
            let cr = hx * up[1] - hy * up[0];
            obs[4] = r as f32;
            obs[5] = cf;
            obs[6] = cr.atan2(dot);
        }
        if self.opts.senses {
            // the antennae as the scalar runner places them
            let (pos, h) = (Vec2::new(x, y), Vec2::new(e.p.hx, e.p.hy));
            let l = pos + SIDE_DIST * self.to_left.rotate(h);
            let rr = pos + SIDE_DIST * self.to_right.rotate(h);
            sn.copy_from_slice(&[
                e.k as f32 * rs.dt,
                r as f32,
                sense_reading(rs, conc, l.x, l.y) as f32,
                sense_reading(rs, conc, rr.x, rr.y) as f32,
                up[0],
                up[1],
                e.p.hx,
                e.p.hy,
            ]);
        }
    }

    fn report(&self, e: &EnvState) -> EnvOut {
        EnvOut {
            d: e.d,
            passed: e.passed != 0,
            c_sum: e.c_sum,
            n: e.n,
            ..Default::default()
        }
    }

    /// Checks `actions` (`num_envs * 4`, row-major) for NaN in the rows of
    /// envs that will act (the rows of envs about to autoreset are ignored).
    fn check_actions(&self, actions: &[f32]) -> Result<()> {
        let n = self.opts.num_envs;
        if actions.len() != n * ACT_DIM {
            return Err(Error::Input(format!(
                "actions must have shape ({n}, {ACT_DIM}), got {} values",
                actions.len()
            )));
        }
        for (i, (a, e)) in actions.chunks_exact(ACT_DIM).zip(&self.envs).enumerate() {
            if !e.live {
                return Err(Error::Input(format!(
                    "env {i} was never reset: call reset() before step()"
                )));
            }
            let ignored = e.done && self.opts.autoreset == Autoreset::NextStep;
            if !ignored {
                if let Some(j) = a.iter().position(|v| v.is_nan()) {
                    return Err(Error::Input(format!(
                        "action of env {i} is NaN (column {j}); actions must be numbers"
                    )));
                }
                if e.done {
                    return Err(Error::Input(format!(
                        "env {i}'s episode has ended: reset it (autoreset is disabled) before stepping it"
                    )));
                }
            }
        }
        Ok(())
    }

    /// One step of every env with `actions` (`num_envs * 4`, row-major),
    /// chunks of envs in parallel in the current rayon pool.
    pub fn step(&mut self, actions: &[f32]) -> Result<()> {
        self.step_on(actions, &Rayon)
    }

    /// [`VecWorld::step`] with its chunks of envs run by `exec`: the same
    /// values whoever runs them.
    pub fn step_on(&mut self, actions: &[f32], exec: &dyn Exec) -> Result<()> {
        self.check_actions(actions)?;
        let dim = self.obs_dim();
        let sdim = if self.opts.senses { SENSES } else { 0 };
        let mut envs = std::mem::take(&mut self.envs);
        let mut obs = std::mem::take(&mut self.obs);
        let mut fin = std::mem::take(&mut self.final_obs);
        let mut senses = std::mem::take(&mut self.senses);
        let mut out = std::mem::take(&mut self.out);
        let mut results = std::mem::take(&mut self.results);
        {
            let w = &*self;
            let mut sn_chunks: Vec<&mut [f32]> = if sdim > 0 {
                senses.chunks_mut(CHUNK * sdim).collect()
            } else {
                Vec::new()
            };
            sn_chunks.resize_with(envs.len().div_ceil(CHUNK), || &mut []);
            let tasks: Vec<Task> = envs
                .chunks_mut(CHUNK)
                .zip(obs.chunks_mut(CHUNK * dim))
                .zip(fin.chunks_mut(CHUNK * dim))
                .zip(sn_chunks)
                .zip(out.chunks_mut(CHUNK))
                .zip(actions.chunks(CHUNK * ACT_DIM))
                .zip(results.chunks_mut(CHUNK))
                .enumerate()
                .map(|(c, ((((((es, ob), fo), sn), os), acts), rs))| Task {
                    first: c * CHUNK,
                    es,
                    ob,
                    fo,
                    sn,
                    os,
                    acts,
                    rs,
                })
                .collect();
            let tasks: Vec<Mutex<Option<Task>>> =
                tasks.into_iter().map(|t| Mutex::new(Some(t))).collect();
            exec.run(tasks.len(), &|i| {
                let t = tasks[i].lock().unwrap().take();
                w.run_task(t.expect("each chunk runs once"), dim, sdim);
            });
        }
        self.envs = envs;
        self.obs = obs;
        self.final_obs = fin;
        self.senses = senses;
        self.out = out;
        self.results = results;
        Ok(())
    }

    /// One chunk of a step: groups of envs on SIMD lanes where they can
    /// (`lanes`), the others one by one.
    fn run_task(&self, t: Task, dim: usize, sdim: usize) {
        let (first, es, ob, fo, sn, os, acts, rs) =
            (t.first, t.es, t.ob, t.fo, t.sn, t.os, t.acts, t.rs);
        let mut j0 = 0;
        while j0 < es.len() {
            let j1 = (j0 + lanes::GROUP).min(es.len());
            if self.lanes && self.lanes_ok(&es[j0..j1]) {
                self.step_lanes(
                    &mut es[j0..j1],
                    &acts[j0 * ACT_DIM..j1 * ACT_DIM],
                    &mut ob[j0 * dim..j1 * dim],
                    &mut os[j0..j1],
                );
                j0 = j1;
                continue;
            }
            for j in j0..j1 {
                let sn = if sdim > 0 {
                    &mut sn[j * sdim..(j + 1) * sdim]
                } else {
                    &mut []
                };
                self.step_env(
                    first + j,
                    &mut es[j],
                    &acts[j * ACT_DIM..(j + 1) * ACT_DIM],
                    &mut ob[j * dim..(j + 1) * dim],
                    &mut fo[j * dim..(j + 1) * dim],
                    sn,
                    &mut os[j],
                    &mut rs[j],
                );
            }
            j0 = j1;
        }
    }

    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn step_env(
        &self,
        i: usize,
        e: &mut EnvState,
        a: &[f32],
        obs: &mut [f32],
        fin: &mut [f32],
        sn: &mut [f32],
        o: &mut EnvOut,
        res_out: &mut RunResult,
    ) {
        if e.done {
            // (NextStep: validated in check_actions)
            self.begin(i, e, obs, sn, o);
            return;
        }
        let rs = &self.rs;
        let c = &self.setup.cost;
        let steps = self.setup.robot.steps;
        let src = self.scen(e).info.source;
        let (o4, v, psi_dot, turn_first) = match self.opts.action {
            ActionMode::Outputs => {
                let out = [
                    a[0].clamp(-1.0, 1.0),
                    a[1].clamp(-1.0, 1.0),
                    a[2].clamp(-1.0, 1.0),
                    a[3].clamp(-1.0, 1.0),
                ];
                let (v, psi_dot) = step::motors(&self.k, &out);
                (out[3] >= 0.0, v, psi_dot, false)
            }
            ActionMode::Motion => {
                let w_max = std::f32::consts::TAU / rs.dt;
                (
                    a[2].clamp(-1.0, 1.0) >= 0.0,
                    a[0].clamp(0.0, MOTION_V_MAX),
                    a[1].clamp(-w_max, w_max),
                    a[3].clamp(0.0, 1.0) >= 0.5,
                )
            }
        };
        let (x, y) = (e.p.x, e.p.y);
        let mut n1 = [[0u32; 1]; 4];
        let q = accumulate(rs, src, x, y, o4, &mut n1, 0);
        for (t, s) in e.n.iter_mut().zip(n1) {
            *t += s[0];
        }
        e.passed |= q;
        let mut r = 0.0;
        let dense = self.opts.reward == RewardMode::Dense;
        if dense {
            r += c.w_c as f64 * e.c as f64 / steps as f64;
            if q != 0 && !e.b1_paid {
                e.b1_paid = true;
                r += c.b1 as f64;
            }
            if e.k == 0 {
                r -= c.w_d as f64 * e.d;
            }
        }
        let (key, stream) = (e.spec.key, e.spec.stream);
        if turn_first {
            let (s, co) = (psi_dot * rs.dt).sin_cos();
            let p = &mut e.p;
            (p.hx, p.hy) = (p.hx * co - p.hy * s, p.hx * s + p.hy * co);
            step::act(rs, &self.k, &mut e.p, v, 0.0, key, stream, e.k);
        } else {
            step::act(rs, &self.k, &mut e.p, v, psi_dot, key, stream, e.k);
        }
        e.k += 1;
        let d = self.dist(e);
        if dense {
            r -= c.w_d as f64 * (d - e.d);
        }
        e.d = d;
        if e.k < steps {
            self.sense(e, obs, sn, true);
            *o = EnvOut {
                reward: r,
                ..self.report(e)
            };
            return;
        }
        // the end of the run: its result, the final observation
        let st = RobotState {
            x: e.p.x,
            y: e.p.y,
            c_sum: e.c_sum,
            passed: e.passed,
            n: e.n,
            ..Default::default()
        };
        let res = self.setup.finalize(&st, &e.spec);
        match self.opts.reward {
            RewardMode::Dense => {
                if res.passed && !e.b1_paid {
                    e.b1_paid = true;
                    r += c.b1 as f64;
                }
                if res.ended {
                    r += c.b2 as f64;
                }
                r += c.w_s as f64 * res.mi_norm;
            }
            RewardMode::Sparse => r = -res.cost,
        }
        e.done = true;
        *res_out = res;
        let rep = EnvOut {
            reward: r,
            truncated: true,
            passed: res.passed,
            ..self.report(e)
        };
        match self.opts.autoreset {
            Autoreset::SameStep => {
                // the final observation aside, the new episode's first in obs
                self.sense(e, fin, sn, false);
                self.begin(i, e, obs, sn, o);
                o.reward = rep.reward;
                o.truncated = true;
            }
            Autoreset::NextStep | Autoreset::Disabled => {
                self.sense(e, obs, sn, false);
                *o = rep;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_dims() {
        let o = GymOptions {
            num_envs: 3,
            set: ScenarioSet::Test,
            start: StartMode::Random,
            seed: 1,
            reward: RewardMode::Dense,
            action: ActionMode::Outputs,
            readings: true,
            senses: false,
            autoreset: Autoreset::NextStep,
        };
        assert_eq!(VecWorld::obs_dim_of(&o), OBS_READINGS);
        assert_eq!(
            VecWorld::obs_dim_of(&GymOptions {
                readings: false,
                ..o
            }),
            OBS_PAPER
        );
    }
}
