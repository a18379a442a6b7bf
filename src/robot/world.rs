//! The world every controller lives in, one robot at a time: the chemical
//! reading and the wind sensor at a position, the cost accumulators, and
//! the random toroid. The CPU fast path (`eval::fast`) has its own vector
//! gathers of the same readings; the toroid is this one everywhere on the
//! CPU (the fast path falls back to it for the lanes that left the world).

use super::types::RobotStatic;
use crate::plume::wind_sample;
use crate::rng;

/// Floor of the filtered concentration c_f (see the module docs of `robot`).
pub const CF_FLOOR: f32 = 1e-30;

/// Position and unit heading.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pose {
    pub x: f32,
    pub y: f32,
    pub hx: f32,
    pub hy: f32,
}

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

/// The random toroid: a robot that left the world through the top or
/// bottom wraps in y and draws a new x; through left/right wraps in x and
/// draws a new y (draws `(key, entity, step k, TOROID_*)`).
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
