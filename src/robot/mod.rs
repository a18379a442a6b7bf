//! Robots: sensors, CTRNN step, kinematics, the random toroid world and the
//! cost accumulators — the CPU twin of `shaders/robots_step.wgsl`.
//!
//! One step of one robot at step k (time k dt), in this order:
//! 1. **sense**: c = reading of frame k at (x, y) (0 outside the plume area,
//!    0 below C_thr); c_f <- alpha c_f + (1 - alpha) c (floored at 1e-30 so
//!    s1 stays finite in f32 after long odorless stretches: the paper's
//!    doubles never underflow there); s1 = (c - c_f) / c_f,
//!    s2 = 2 c_f / c_max - 1; with u the wind at (x, y) and h the unit
//!    heading, s3 = 2 angle(h, -u) / pi - 1 and s4 = 2 angle(h_perp, -u) / pi - 1,
//!    angle(a, b) = atan2(|a x b|, a . b) in [0, pi] (the wrapped |difference|
//!    of SPEC.md's formula, without a wrap).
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
//! The step is written once, over `L` lanes of robots: L = 1 for traces and
//! the reference, L = 8 for the vectorised CPU backend.

// Index loops mirror the WGSL kernel line for line (and vectorise over lanes).
#![allow(clippy::needless_range_loop, clippy::manual_memcpy)]

use bytemuck::{Pod, Zeroable};

use crate::ctrnn::{INV_TAU, N_GENES, N_HID, N_IN, N_OUT, THETA_H, THETA_O, W_HH, W_HO, W_IN};
use crate::fastmath::{atan2_approx, sincos_small, tanh_approx, PI};
use crate::plume::wind_sample;
use crate::rng;

/// Floor of the filtered concentration c_f (see module docs).
pub const CF_FLOOR: f32 = 1e-30;

/// Parameters every robot kernel reads (uniform binding 0); layout checked
/// against WGSL by naga reflection.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct RobotStatic {
    pub n_robots: u32,
    pub steps: u32,
    pub _pad1: u32,
    pub thr: u32,
    pub nx: u32,
    pub ny: u32,
    pub wnx: u32,
    pub wny: u32,
    pub cell: f32,
    pub area: f32,
    pub border: f32,
    pub dt: f32,
    pub wx0: f32,
    pub wy0: f32,
    pub wdx: f32,
    pub v_max: f32,
    pub psi_dot_max: f32,
    pub cf_alpha: f32,
    pub c_max: f32,
    pub near_r2: f32,
    pub src_x: f32,
    pub src_y: f32,
    pub cf_floor: f32,
    pub _pad0: u32,
}

/// One robot's state between dispatches (storage). `(key, entity)` name the
/// robot's RNG stream for its toroid draws.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq, Default)]
pub struct RobotState {
    pub x: f32,
    pub y: f32,
    pub hx: f32,
    pub hy: f32,
    pub cf: f32,
    pub c_sum: u32,
    pub genome: u32,
    pub passed: u32,
    /// Step counts of (Q, O4): index q * 2 + o.
    pub n: [u32; 4],
    pub h: [f32; N_HID],
    pub entity: u32,
    /// The run's RNG key (each run may carry its own, e.g. one per evolution).
    pub key: u32,
}

impl RobotState {
    pub fn start(
        x: f32,
        y: f32,
        psi: f32,
        genome: u32,
        key: u32,
        entity: u32,
        cf_init: f32,
    ) -> RobotState {
        RobotState {
            x,
            y,
            hx: (psi as f64).cos() as f32,
            hy: (psi as f64).sin() as f32,
            cf: cf_init,
            genome,
            entity,
            key,
            ..Default::default()
        }
    }

    /// Heading angle in [-pi, pi].
    pub fn psi(&self) -> f32 {
        self.hy.atan2(self.hx)
    }
}

/// A scenario frame as the robots see it.
#[derive(Clone, Copy)]
pub struct FrameView<'a> {
    pub conc: &'a [u8],
    pub wind: &'a [[f32; 2]],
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

/// Per-step outputs, for traces.
#[derive(Clone, Copy, Debug)]
pub struct StepOut<const L: usize> {
    pub c: [f32; L],
    pub s: [[f32; L]; N_IN],
    pub o: [[f32; L]; N_OUT],
    pub v: [f32; L],
    pub w: [f32; L],
}

/// `L` robots in structure-of-arrays form with their genomes transposed to
/// `[gene][lane]`, so every loop over lanes vectorises.
#[derive(Clone)]
pub struct Lanes<const L: usize> {
    pub x: [f32; L],
    pub y: [f32; L],
    pub hx: [f32; L],
    pub hy: [f32; L],
    pub cf: [f32; L],
    pub c_sum: [u32; L],
    pub passed: [u32; L],
    pub n: [[u32; L]; 4],
    pub h: [[f32; L]; N_HID],
    /// tanh(h + theta) of the current state (derived; recomputed on load).
    pub a: [[f32; L]; N_HID],
    pub entity: [u32; L],
    pub key: [u32; L],
    pub w: Box<[[f32; L]; N_GENES]>,
}

impl<const L: usize> Lanes<L> {
    /// Loads robots `states` (at most L; missing lanes repeat the first) with
    /// their genomes.
    pub fn load(states: &[RobotState], genomes: &[&[f32]]) -> Self {
        assert!(!states.is_empty() && states.len() <= L);
        let st = |l: usize| &states[l.min(states.len() - 1)];
        let mut w = Box::new([[0f32; L]; N_GENES]);
        for (l, _) in (0..L).enumerate() {
            let g = genomes[l.min(states.len() - 1)];
            for (i, wi) in w.iter_mut().enumerate() {
                wi[l] = g[i];
            }
        }
        let mut lanes = Lanes {
            x: std::array::from_fn(|l| st(l).x),
            y: std::array::from_fn(|l| st(l).y),
            hx: std::array::from_fn(|l| st(l).hx),
            hy: std::array::from_fn(|l| st(l).hy),
            cf: std::array::from_fn(|l| st(l).cf),
            c_sum: std::array::from_fn(|l| st(l).c_sum),
            passed: std::array::from_fn(|l| st(l).passed),
            n: std::array::from_fn(|q| std::array::from_fn(|l| st(l).n[q])),
            h: std::array::from_fn(|j| std::array::from_fn(|l| st(l).h[j])),
            a: [[0.0; L]; N_HID],
            entity: std::array::from_fn(|l| st(l).entity),
            key: std::array::from_fn(|l| st(l).key),
            w,
        };
        lanes.refresh_activations();
        lanes
    }

    /// a = tanh(h + theta): the WGSL kernel does the same at every dispatch start.
    #[inline(always)]
    pub fn refresh_activations(&mut self) {
        for j in 0..N_HID {
            for l in 0..L {
                self.a[j][l] = tanh_approx(self.h[j][l] + self.w[THETA_H + j][l]);
            }
        }
    }

    /// Writes lanes back into `states` (only the first `states.len()` lanes).
    pub fn store(&self, states: &mut [RobotState]) {
        for (l, s) in states.iter_mut().enumerate() {
            s.x = self.x[l];
            s.y = self.y[l];
            s.hx = self.hx[l];
            s.hy = self.hy[l];
            s.cf = self.cf[l];
            s.c_sum = self.c_sum[l];
            s.passed = self.passed[l];
            for q in 0..4 {
                s.n[q] = self.n[q][l];
            }
            for j in 0..N_HID {
                s.h[j] = self.h[j][l];
            }
        }
    }

    /// The CTRNN step from inputs `s`: Euler update of the hidden state, new
    /// activations, outputs o1..o4.
    #[inline(always)]
    pub fn think(&mut self, rs: &RobotStatic, s: &[[f32; L]; N_IN]) -> [[f32; L]; N_OUT] {
        let w = &*self.w;
        let mut acc = [[0f32; L]; N_HID];
        for i in 0..N_HID {
            for l in 0..L {
                acc[i][l] = -self.h[i][l];
            }
        }
        for j in 0..N_HID {
            for i in 0..N_HID {
                for l in 0..L {
                    acc[i][l] += w[W_HH + j * N_HID + i][l] * self.a[j][l];
                }
            }
        }
        for (kk, sk) in s.iter().enumerate() {
            for i in 0..N_HID {
                for l in 0..L {
                    acc[i][l] += w[W_IN + kk * N_HID + i][l] * sk[l];
                }
            }
        }
        for i in 0..N_HID {
            for l in 0..L {
                self.h[i][l] += (rs.dt * w[INV_TAU + i][l]) * acc[i][l];
                self.a[i][l] = tanh_approx(self.h[i][l] + w[THETA_H + i][l]);
            }
        }
        let mut o = [[0f32; L]; N_OUT];
        for i in 0..N_OUT {
            let mut z = [0f32; L];
            for l in 0..L {
                z[l] = w[THETA_O + i][l];
            }
            for j in 0..N_HID {
                for l in 0..L {
                    z[l] += w[W_HO + j * N_OUT + i][l] * self.a[j][l];
                }
            }
            for l in 0..L {
                o[i][l] = tanh_approx(z[l]);
            }
        }
        o
    }

    /// One step at step index `k` over `frame` (see the module docs).
    #[inline(always)]
    pub fn step(&mut self, rs: &RobotStatic, frame: FrameView<'_>, k: u32) -> StepOut<L> {
        // 1. sense
        let mut c = [0f32; L];
        let mut s = [[0f32; L]; N_IN];
        for l in 0..L {
            let r = sense_reading(rs, frame.conc, self.x[l], self.y[l]);
            self.c_sum[l] += r;
            c[l] = r as f32;
            let u = sense_upwind(rs, frame.wind, self.x[l], self.y[l]);
            let si = ctrnn_inputs(rs, c[l], &mut self.cf[l], u, self.hx[l], self.hy[l]);
            for (sj, v) in s.iter_mut().zip(si) {
                sj[l] = v;
            }
        }
        // 2. CTRNN
        let o = self.think(rs, &s);
        // 3. accumulate, 4. act, 5. toroid
        let mut v = [0f32; L];
        let mut wr = [0f32; L];
        for l in 0..L {
            let q = accumulate(rs, self.x[l], self.y[l], o[3][l] >= 0.0, &mut self.n, l);
            self.passed[l] |= q;
            v[l] = (o[2][l] + 1.0) * 0.5 * rs.v_max;
            wr[l] = (o[1][l] - o[0][l]) * 0.5 * rs.psi_dot_max;
            let mut p = Pose {
                x: self.x[l],
                y: self.y[l],
                hx: self.hx[l],
                hy: self.hy[l],
            };
            act(rs, &mut p, v[l], wr[l], self.key[l], self.entity[l], k);
            (self.x[l], self.y[l], self.hx[l], self.hy[l]) = (p.x, p.y, p.hx, p.hy);
        }
        StepOut { c, s, o, v, w: wr }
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

/// Counts (Q, O4) for lane `l` at the sensing position; returns Q.
#[inline(always)]
pub fn accumulate<const L: usize>(
    rs: &RobotStatic,
    x: f32,
    y: f32,
    o4: bool,
    n: &mut [[u32; L]; 4],
    l: usize,
) -> u32 {
    let dx = x - rs.src_x;
    let dy = y - rs.src_y;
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
