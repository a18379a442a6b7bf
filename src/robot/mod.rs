//! Robots: the world every controller lives in (sensors, kinematics, the
//! random toroid, the cost accumulators) as scalar helpers, and the
//! `robots_step` kernel ([`robots_step`]: WGSL, its CPU twin, structs, driver)
//! that steps the CTRNN robots with them. The moth and the FSMs
//! (`strategies`) use the same helpers, so every strategy senses and moves
//! the same way.
//!
//! One step of one robot at step k (time k dt), in this order:
//! 1. **sense**: c = reading of frame k at (x, y) (0 outside the plume area,
//!    0 below C_thr); c_f <- alpha c_f + (1 - alpha) c (floored at 1e-30 so
//!    s1 stays finite in f32 after long odorless stretches: the paper's
//!    doubles never underflow there); s1 = (c - c_f) / c_f,
//!    s2 = 2 c_f / c_max - 1; with u the wind at (x, y) and h the unit
//!    heading, s3 = 2 angle(h, -u) / pi - 1 and s4 = 2 angle(h_perp, -u) / pi - 1,
//!    angle(a, b) = atan2(|a x b|, a . b) in [0, pi] (the wrapped |difference|
//!    of the paper's formula, without a wrap).
//! 2. **CTRNN**: y += dt / tau (-y + W_hh a + W_in s) with a = tanh(y + theta)
//!    of the state before the step; then a = tanh(y + theta) of the new state
//!    and o = tanh(W_ho a + theta_o).
//! 3. **accumulate**: Q = d <= 6 m at the sensing position; counts[Q, O4]
//!    (O4 = o4 >= 0), passed |= Q, c_sum += c.
//! 4. **act**: v = (o3 + 1) / 2 v_max, psi_dot = (o2 - o1) / 2 psi_dot_max;
//!    move along h by v dt, then rotate h by psi_dot dt.
//! 5. **random toroid**: leaving the world [-b, area + b] through the top or
//!    bottom wraps y and draws x uniformly; through left/right wraps x and
//!    draws y (shared counter-based RNG: `(run key, run index, step, TOROID_*)`).
//!
//! The CTRNN step is written once, over `L` lanes of robots
//! ([`robots_step::Lanes`]).

pub mod robots_step;

pub use robots_step::{
    FrameView, Lanes, RobotChunk, RobotState, RobotStatic, StepOut, CHUNK_STEPS,
};

use crate::fastmath::{atan2_approx, sincos_small, PI};
use crate::plume::wind_sample;
use crate::rng;

/// Floor of the filtered concentration c_f (see module docs).
pub const CF_FLOOR: f32 = 1e-30;

/// Raw u8 concentration at (x, y); 0 outside the plume area.
#[inline(always)]
pub fn conc_lookup(rs: &RobotStatic, conc: &[u8], x: f32, y: f32) -> u32 {
    if x >= 0.0 && y >= 0.0 && x < rs.area && y < rs.area {
        let cx = ((x / rs.cell) as u32).min(rs.nx - 1);
        let cy = ((y / rs.cell) as u32).min(rs.ny - 1);
        conc[(cy * rs.nx + cx) as usize] as u32
    } else {
        0
    }
}

/// Position and unit heading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    pub x: f32,
    pub y: f32,
    pub hx: f32,
    pub hy: f32,
}

/// The chemical reading at (x, y): the u8 concentration, 0 below C_thr or
/// outside the plume area.
#[inline(always)]
pub fn sense_reading(rs: &RobotStatic, conc: &[u8], x: f32, y: f32) -> u32 {
    let raw = conc_lookup(rs, conc, x, y);
    if raw >= rs.thr {
        raw
    } else {
        0
    }
}

/// The upwind vector -u at (x, y) (the wind sensor).
#[inline(always)]
pub fn sense_upwind(rs: &RobotStatic, wind: &[[f32; 2]], x: f32, y: f32) -> [f32; 2] {
    let u = wind_sample(wind, rs.wnx, rs.wny, rs.wx0, rs.wy0, rs.wdx, x, y);
    [-u[0], -u[1]]
}

/// Updates c_f with reading c and returns the CTRNN inputs s1..s4.
#[inline(always)]
pub fn ctrnn_inputs(
    rs: &RobotStatic,
    c: f32,
    cf: &mut f32,
    up: [f32; 2],
    hx: f32,
    hy: f32,
) -> [f32; 4] {
    let f = (rs.cf_alpha * *cf + (1.0 - rs.cf_alpha) * c).max(rs.cf_floor);
    *cf = f;
    let dot = hx * up[0] + hy * up[1];
    let cr = hx * up[1] - hy * up[0];
    [
        (c - f) / f,
        2.0 * f / rs.c_max - 1.0,
        2.0 * atan2_approx(cr.abs(), dot) / PI - 1.0,
        2.0 * atan2_approx(dot.abs(), cr) / PI - 1.0,
    ]
}

/// Counts (Q, O4) for lane `l` at the sensing position, Q = within the
/// near radius of `src`; returns Q.
#[inline(always)]
pub fn accumulate<const L: usize>(
    rs: &RobotStatic,
    src: [f32; 2],
    x: f32,
    y: f32,
    o4: bool,
    n: &mut [[u32; L]; 4],
    l: usize,
) -> u32 {
    let dx = x - src[0];
    let dy = y - src[1];
    let q = (dx * dx + dy * dy <= rs.near_r2) as usize;
    n[q * 2 + o4 as usize][l] += 1;
    q as u32
}

/// Moves along the heading by v dt, turns by psi_dot dt (small-angle
/// rotation, renormalised), then applies the random toroid.
#[inline(always)]
pub fn act(rs: &RobotStatic, p: &mut Pose, v: f32, psi_dot: f32, key: u32, entity: u32, k: u32) {
    p.x += v * p.hx * rs.dt;
    p.y += v * p.hy * rs.dt;
    let (ca, sa) = sincos_small(psi_dot * rs.dt);
    let nhx = p.hx * ca - p.hy * sa;
    let nhy = p.hx * sa + p.hy * ca;
    let f = (3.0 - (nhx * nhx + nhy * nhy)) * 0.5;
    p.hx = nhx * f;
    p.hy = nhy * f;
    toroid(rs, p, key, entity, k);
}

/// The random toroid (step 5): a robot that left the world through the top
/// or bottom wraps in y and draws a new x; through left/right wraps in x and
/// draws a new y.
#[inline(always)]
pub fn toroid(rs: &RobotStatic, p: &mut Pose, key: u32, entity: u32, k: u32) {
    let lo = -rs.border;
    let hi = rs.area + rs.border;
    let span = hi - lo;
    if p.y > hi || p.y < lo {
        p.y += if p.y > hi { -span } else { span };
        p.x = lo + span * rng::uniform(key, entity, k, rng::purpose::TOROID_X);
    }
    if p.x > hi || p.x < lo {
        p.x += if p.x > hi { -span } else { span };
        p.y = lo + span * rng::uniform(key, entity, k, rng::purpose::TOROID_Y);
    }
}
