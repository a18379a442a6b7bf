//! The silkworm moth (`super::moth`) in SIMD lanes: 16 moths of one
//! scenario per lane group (two 8-lane vectors, AVX2 where the CPU has
//! it), their state machines as lane masks and selects, stepped on the
//! CPU backend's tiled frames in lockstep blocks on all cores, as the
//! CTRNN's fast path (`eval::fast`, `eval::cpu`) steps its robots. Every
//! value is what the scalar runner computes for a [`Moth`] in the standard
//! world (`super::runner::run_one`: the same readings at the centre and
//! the antennae, the same wind sensor, the same accumulators and toroid,
//! `fastmath::atan2_approx` for the angle to upwind and
//! `fastmath::sincos_approx` for the turn), bit for bit (tested); the
//! runner uses it for batches of fresh moths ([`super::runner::run_all`]).
//!
//! [`Moth`]: super::moth::Moth

// index loops: see `eval::fast` (a call out of the `#[target_feature]`
// caller turns every vector operation behind it into a call)
#![allow(clippy::needless_range_loop)]

use glam::Vec2;

use super::controller::{SIDE_ANGLE_DEG, SIDE_DIST};
use super::moth::{MothParams, ZIGZAG_SLACK_RAD};
use crate::eval::cpu::for_blocks;
use crate::eval::fast::{check_tiled, reading_at, upwind_at, Consts};
use crate::eval::frames::{TiledFrames, TILE};
use crate::eval::simd::{Pair, Portable, Simd, MAX_L};
use crate::eval::{EvalSetup, RunPlan};
use crate::fastmath::{atan2_approx, sincos_approx};
use crate::robot::step::kinematics;
use crate::robot::{toroid, Pose, RobotState, RobotStatic};

/// The moth's states as lane values (exact small floats).
const LOOP: f32 = 0.0;
const SURGE: f32 = 1.0;
const ZIGZAG: f32 = 2.0;

/// `V::L` moths in vectors.
#[derive(Clone)]
pub struct MothLanes<V: Simd> {
    x: V,
    y: V,
    hx: V,
    hy: V,
    c_sum: V::I,
    passed: V::I,
    n: [V::I; 4],
    /// The state machine: `LOOP`, `SURGE` or `ZIGZAG`; the stimulated side
    /// (1: left); the surge's remaining time; the zigzag's stage.
    mode: V,
    left: V,
    remaining: V,
    stage: V,
    /// The parameters: t_m, speed, the detection threshold
    /// (`C_m.max(f32::MIN_POSITIVE)`) and the turn rate in rad/s.
    t_m: V,
    v: V,
    thr: V,
    w: V,
    entity: [u32; MAX_L],
    key: [u32; MAX_L],
}

fn f32s<F: Fn(usize) -> f32>(f: F) -> [f32; MAX_L] {
    std::array::from_fn(f)
}

/// The antennae's directions as rotations of the heading (as the scalar
/// runner makes them).
fn antenna_turns() -> (Vec2, Vec2) {
    let to_left = Vec2::from_angle(SIDE_ANGLE_DEG.to_radians());
    (to_left, Vec2::new(to_left.x, -to_left.y))
}

impl<V: Simd> MothLanes<V> {
    /// Fresh moths (state `Loop { left: true }`) of parameters `params` at
    /// the starts `states` (1 to `V::L`; missing lanes repeat the first).
    #[inline(always)]
    pub fn load(states: &[RobotState], params: &[MothParams]) -> Self {
        assert!(!states.is_empty() && states.len() <= V::L && params.len() == states.len());
        let last = states.len() - 1;
        let st = |l: usize| &states[l.min(last)];
        let p = |l: usize| &params[l.min(last)];
        let f = |g: &dyn Fn(usize) -> f32| V::load(&f32s(g));
        let u = |g: &dyn Fn(usize) -> u32| V::iload(&std::array::from_fn::<u32, MAX_L, _>(g));
        MothLanes {
            x: f(&|l| st(l).x),
            y: f(&|l| st(l).y),
            hx: f(&|l| st(l).hx),
            hy: f(&|l| st(l).hy),
            c_sum: u(&|l| st(l).c_sum),
            passed: u(&|l| st(l).passed),
            n: std::array::from_fn(|q| u(&|l| st(l).n[q])),
            mode: V::splat(LOOP),
            left: V::splat(1.0),
            remaining: V::splat(0.0),
            stage: V::splat(0.0),
            t_m: f(&|l| p(l).t_m),
            v: f(&|l| p(l).v),
            thr: f(&|l| p(l).c_m.max(f32::MIN_POSITIVE)),
            w: f(&|l| p(l).turn_deg_s.to_radians()),
            entity: std::array::from_fn(|l| st(l).entity),
            key: std::array::from_fn(|l| st(l).key),
        }
    }

    /// Writes position and accumulators back into `states` (the first
    /// `states.len()` lanes).
    pub fn store(&self, states: &mut [RobotState]) {
        let f = |v: V| {
            let mut a = [0f32; MAX_L];
            v.store(&mut a);
            a
        };
        let u = |v: V::I| {
            let mut a = [0u32; MAX_L];
            V::istore(v, &mut a);
            a
        };
        let (x, y, hx, hy) = (f(self.x), f(self.y), f(self.hx), f(self.hy));
        let (c_sum, passed, n) = (u(self.c_sum), u(self.passed), self.n.map(u));
        for (l, s) in states.iter_mut().enumerate() {
            (s.x, s.y, s.hx, s.hy) = (x[l], y[l], hx[l], hy[l]);
            (s.c_sum, s.passed) = (c_sum[l], passed[l]);
            for q in 0..4 {
                s.n[q] = n[q][l];
            }
        }
    }

    /// One step at step index `k` (`runner::Run::step` for a moth): the
    /// readings at the centre and the antennae and the wind, the state
    /// machine (`Moth::step`), the accumulators, the turn, the move.
    #[inline(always)]
    pub fn step(
        &mut self,
        rs: &RobotStatic,
        c: &Consts<V>,
        m: &Turns<V>,
        tf: &TiledFrames,
        k: u32,
    ) {
        let (x, y, hx, hy) = (self.x, self.y, self.hx, self.hy);
        self.c_sum = V::iadd(self.c_sum, reading_at(c, tf, k, x, y));
        let up = upwind_at(c, tf, k, x, y);
        let (lx, ly) = antenna(m, m.to_left, x, y, hx, hy);
        let (rx, ry) = antenna(m, m.to_right, x, y, hx, hy);
        let c_left = V::from_u32(reading_at(c, tf, k, lx, ly));
        let c_right = V::from_u32(reading_at(c, tf, k, rx, ry));
        let psi_dot = self.think(m, c_left, c_right, up);
        let q = c.near(m.src, x, y);
        self.n[0] = V::iinc(self.n[0], V::not(q));
        self.n[2] = V::iinc(self.n[2], q);
        self.passed = V::ior1(self.passed, q);
        // turn first (exactly by psi_dot dt), then move straight on
        let (ca, sa) = sincos_approx(psi_dot * m.dt);
        let (thx, thy) = (hx * ca - hy * sa, hx * sa + hy * ca);
        let [nx, ny, nhx, nhy] = kinematics(c.step(), [x, y, thx, thy], self.v, m.zero);
        (self.x, self.y, self.hx, self.hy) = (nx, ny, nhx, nhy);
        if V::any(c.outside(nx, ny)) {
            self.toroid(rs, k);
        }
    }

    /// `Moth::step` on every lane: the detection, then the state's turn
    /// rate and next state.
    #[inline(always)]
    fn think(&mut self, m: &Turns<V>, c_left: V, c_right: V, up: [V; 2]) -> V {
        let c = V::splat;
        let (one, zero) = (c(1.0), m.zero);
        let det = V::or(c_left.ge(self.thr), c_right.ge(self.thr));
        self.mode = V::select(det, c(SURGE), self.mode);
        self.left = V::select(det, V::select(c_left.ge(c_right), one, zero), self.left);
        self.remaining = V::select(det, self.t_m, self.remaining);
        let (hx, hy) = (self.hx, self.hy);
        let dot = hx * up[0] + hy * up[1];
        let cr = hx * up[1] - hy * up[0];
        let a = atan2_approx(cr, dot);
        let is_loop = self.mode.lt(c(0.5));
        let is_surge = V::and(V::not(is_loop), self.mode.lt(c(1.5)));
        let left = self.left.gt(c(0.5));
        let w = self.w;
        // Loop { left }: circle toward the side
        let pd_loop = V::select(left, w, w.neg());
        // Surge: face upwind; then zigzag (or loop without a turn rate)
        let r = self.remaining - m.dt;
        let stays = r.gt(zero);
        let after = V::select(w.gt(zero), c(ZIGZAG), c(LOOP));
        let surge_mode = V::select(stays, c(SURGE), after);
        let pd_surge = a / m.dt;
        // Zigzag { stage, left }: turn until 90 deg from upwind
        let stage1 = V::and(self.stage.gt(c(0.5)), self.stage.lt(c(1.5)));
        let tl = V::select(stage1, one - self.left, self.left).gt(c(0.5));
        let rem = V::select(tl, wrap_pos(a + m.quarter, m), wrap_pos(m.quarter - a, m));
        let step = w * m.dt;
        let lands = rem.le(step * c(1.0 + 1e-3) + c(1e-6));
        let reached = V::or(lands, rem.ge(m.tau - m.slack.max(step)));
        let turn = V::select(lands, rem, V::select(reached, zero, step));
        let last = self.stage.gt(c(1.5));
        let zig_mode = V::select(V::and(reached, last), c(LOOP), c(ZIGZAG));
        let zig_stage = V::select(V::and(reached, V::not(last)), self.stage + one, self.stage);
        let pd_zig = V::select(tl, turn / m.dt, turn.neg() / m.dt);
        // the state's values
        let is_zig = V::not(V::or(is_loop, is_surge));
        self.mode = V::select(is_surge, surge_mode, V::select(is_zig, zig_mode, self.mode));
        self.remaining = V::select(is_surge, r, self.remaining);
        let enter = V::and(is_surge, V::not(stays));
        self.stage = V::select(enter, zero, V::select(is_zig, zig_stage, self.stage));
        V::select(is_loop, pd_loop, V::select(is_surge, pd_surge, pd_zig))
    }

    /// The scalar toroid on every lane (a no-op for lanes inside the world).
    #[cold]
    #[inline(never)]
    fn toroid(&mut self, rs: &RobotStatic, k: u32) {
        let mut a = [[0f32; MAX_L]; 4];
        self.x.store(&mut a[0]);
        self.y.store(&mut a[1]);
        self.hx.store(&mut a[2]);
        self.hy.store(&mut a[3]);
        for l in 0..V::L {
            let mut p = Pose {
                x: a[0][l],
                y: a[1][l],
                hx: a[2][l],
                hy: a[3][l],
            };
            toroid(rs, &mut p, self.key[l], self.entity[l], k);
            (a[0][l], a[1][l]) = (p.x, p.y);
        }
        self.x = V::load(&a[0]);
        self.y = V::load(&a[1]);
    }
}

/// An antenna's position: pos + SIDE_DIST * to_side.rotate(h), in glam's
/// order of operations (as the scalar runner computes it).
#[inline(always)]
fn antenna<V: Simd>(m: &Turns<V>, t: [V; 2], x: V, y: V, hx: V, hy: V) -> (V, V) {
    let rx = t[0] * hx - t[1] * hy;
    let ry = t[1] * hx + t[0] * hy;
    (x + m.side_dist * rx, y + m.side_dist * ry)
}

/// `wrap_pos` of `super::moth` (`a.rem_euclid(TAU)`, TAU itself to 0) for
/// |a| < TAU, where `rem_euclid` is `a + TAU` below 0 and `a` otherwise.
#[inline(always)]
fn wrap_pos<V: Simd>(a: V, m: &Turns<V>) -> V {
    let r = V::select(a.lt(m.zero), a + m.tau, a);
    V::select(r.ge(m.tau), m.zero, r)
}

/// Per-batch constants of the moth's step.
pub struct Turns<V: Simd> {
    zero: V,
    dt: V,
    quarter: V,
    tau: V,
    slack: V,
    side_dist: V,
    to_left: [V; 2],
    to_right: [V; 2],
    src: [f32; 2],
}

impl<V: Simd> Turns<V> {
    pub fn new(rs: &RobotStatic, src: [f32; 2]) -> Self {
        let c = V::splat;
        let (l, r) = antenna_turns();
        Turns {
            zero: c(0.0),
            dt: c(rs.dt),
            quarter: c(std::f32::consts::FRAC_PI_2),
            tau: c(std::f32::consts::TAU),
            slack: c(ZIGZAG_SLACK_RAD),
            side_dist: c(SIDE_DIST),
            to_left: [c(l.x), c(l.y)],
            to_right: [c(r.x), c(r.y)],
            src,
        }
    }
}

/// Steps `groups` (moths of one scenario, frames `tf`, source `src`)
/// through steps `0..steps`, tile by tile: each group steps a whole tile
/// of frames (its reads stay on a few lines) before the next.
#[inline(always)]
pub fn step_groups<V: Simd>(
    rs: &RobotStatic,
    src: [f32; 2],
    tf: &TiledFrames,
    groups: &mut [MothLanes<V>],
    steps: u32,
) {
    check_tiled(rs, tf, steps);
    let c = Consts::<V>::new(rs);
    let m = Turns::<V>::new(rs, src);
    let mut k = 0;
    while k < steps {
        let end = ((k as usize / TILE + 1) * TILE).min(steps as usize) as u32;
        for g in groups.iter_mut() {
            for kk in k..end {
                g.step(rs, &c, &m, tf, kk);
            }
        }
        k = end;
    }
}

/// [`step_groups`] of lane groups `st` (parameters `ps`) with AVX2 where
/// the CPU has it (the same bits as the portable lanes: no FMA).
pub fn run_block(
    rs: &RobotStatic,
    src: [f32; 2],
    tf: &TiledFrames,
    st: &mut [Vec<RobotState>],
    ps: &[Vec<MothParams>],
    steps: u32,
) {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx2")]
        unsafe fn avx2(
            rs: &RobotStatic,
            src: [f32; 2],
            tf: &TiledFrames,
            st: &mut [Vec<RobotState>],
            ps: &[Vec<MothParams>],
            steps: u32,
        ) {
            run_block_v::<Pair<crate::eval::simd::Avx2>>(rs, src, tf, st, ps, steps)
        }
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked just above).
            unsafe { avx2(rs, src, tf, st, ps, steps) };
            return;
        }
    }
    run_block_v::<Pair<Portable>>(rs, src, tf, st, ps, steps)
}

/// `run_block` on lanes of type `V` (the tests use [`Portable`] too).
#[inline(always)]
pub fn run_block_v<V: Simd>(
    rs: &RobotStatic,
    src: [f32; 2],
    tf: &TiledFrames,
    st: &mut [Vec<RobotState>],
    ps: &[Vec<MothParams>],
    steps: u32,
) {
    let mut lanes: Vec<MothLanes<V>> = st
        .iter()
        .zip(ps)
        .map(|(g, p)| MothLanes::load(g, p))
        .collect();
    step_groups(rs, src, tf, &mut lanes, steps);
    for (l, g) in lanes.iter().zip(st.iter_mut()) {
        l.store(g);
    }
}

/// The final states of every run of `plan`, run `i` a fresh moth of
/// `params[i]`, moving in the constants `rs` (`World::moving` of the
/// setup's): blocks of lane groups of one scenario in parallel on all
/// cores. The states `setup.finalize` turns into results, exactly as the
/// scalar runner's.
pub fn run(
    setup: &EvalSetup,
    rs: &RobotStatic,
    plan: &RunPlan,
    params: &[MothParams],
) -> Vec<RobotState> {
    assert_eq!(plan.len(), params.len(), "one moth per run");
    let tiled = setup.tiled();
    let mut states = setup.initial_states(plan);
    let steps = setup.robot.steps;
    for_blocks(plan, &mut states, |si, block, st| {
        let src = setup.scenarios[si].info.source;
        let ps: Vec<Vec<MothParams>> = block
            .iter()
            .map(|idx| idx.iter().map(|&i| params[i]).collect())
            .collect();
        run_block(rs, src, &tiled[si], st, &ps, steps);
    });
    states
}
