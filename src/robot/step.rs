//! The robot step's arithmetic, written once for the CPU and generic over
//! [`Real`]: `f32` for one robot (the twin `Lanes::robots_step`, the
//! scalar runner of `strategies`) and the fast path's vectors
//! (`eval::fast`), which therefore give the same bits. The WGSL kernel
//! (`shaders/robots_step.wgsl`) writes the same expressions in the same
//! order (tested bit for bit on the software adapter).
//!
//! Phases (see the module docs of `robot` for the whole step):
//! * [`inputs`] — c_f from the reading, then s1..s4;
//! * [`think`] — the CTRNN's Euler step and its outputs o1..o4;
//! * [`motors`] — v and psi_dot from the outputs;
//! * [`kinematics`] — move along the heading, then turn (small-angle
//!   rotation, renormalised);
//! * [`act`] — kinematics then the random toroid (`super::world::toroid`),
//!   for one robot.

// Index loops instead of iterator adaptors or `copy_from_slice`: this code
// is inlined into the fast path's `#[target_feature]` callers, where a call
// that is not inlined turns every vector operation behind it into a call
// (see `eval::fast`).
#![allow(clippy::needless_range_loop, clippy::manual_memcpy)]

use super::types::RobotStatic;
use super::world::{toroid, Pose};
use crate::ctrnn::{INV_TAU, N_GENES, N_HID, N_IN, N_OUT, THETA_H, THETA_O, W_HH, W_HO, W_IN};
use crate::fastmath::{atan2_approx, sincos_small, tanh_approx, Real, PI};

/// Hidden neurons whose sums `think` accumulates together (divides N_HID).
const HID_BLOCK: usize = 5;
const _: () = assert!(N_HID.is_multiple_of(HID_BLOCK));

/// The step's constants as values of `R` (splat once per batch).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepConsts<R: Real> {
    pub alpha: R,
    pub one_m_alpha: R,
    pub cf_floor: R,
    pub c_max: R,
    pub dt: R,
    pub v_max: R,
    pub psi_dot_max: R,
}

impl<R: Real> StepConsts<R> {
    #[inline(always)]
    pub fn new(rs: &RobotStatic) -> Self {
        let c = R::splat;
        StepConsts {
            alpha: c(rs.cf_alpha),
            one_m_alpha: c(1.0 - rs.cf_alpha),
            cf_floor: c(rs.cf_floor),
            c_max: c(rs.c_max),
            dt: c(rs.dt),
            v_max: c(rs.v_max),
            psi_dot_max: c(rs.psi_dot_max),
        }
    }
}

/// Updates c_f with reading `c` and returns the CTRNN inputs s1..s4 for
/// heading (`hx`, `hy`) and upwind vector `up`: s1 = (c - c_f) / c_f,
/// s2 = 2 c_f / c_max - 1, s3 = 2 angle(h, up) / pi - 1,
/// s4 = 2 angle(h_perp, up) / pi - 1 with angle(a, b) = atan2(|a x b|, a . b).
#[inline(always)]
pub fn inputs<R: Real>(k: &StepConsts<R>, c: R, cf: &mut R, up: [R; 2], hx: R, hy: R) -> [R; N_IN] {
    let f = (k.alpha * *cf + k.one_m_alpha * c).max(k.cf_floor);
    *cf = f;
    let dot = hx * up[0] + hy * up[1];
    let cr = hx * up[1] - hy * up[0];
    let two = R::splat(2.0);
    let one = R::splat(1.0);
    let pi = R::splat(PI);
    [
        (c - f) / f,
        two * f / k.c_max - one,
        two * atan2_approx(cr.abs(), dot) / pi - one,
        two * atan2_approx(dot.abs(), cr) / pi - one,
    ]
}

/// The CTRNN step from inputs `s` with weights `w` (the genome layout of
/// `ctrnn`): h += dt / tau (-h + W_hh a + W_in s) with a = tanh(h + theta)
/// of the state before the step; then `a` of the new state and the
/// outputs o = tanh(W_ho a + theta_o).
#[inline(always)]
pub fn think<R: Real>(
    k: &StepConsts<R>,
    w: &[R; N_GENES],
    h: &mut [R; N_HID],
    a: &mut [R; N_HID],
    s: &[R; N_IN],
) -> [R; N_OUT] {
    think_with(&dt_tau(k, w), w, h, a, s)
}

/// dt / tau_i = dt * (1 / tau_i) of every hidden neuron (the factor of its
/// Euler step; the same value at every step, so a caller may keep it).
#[inline(always)]
pub fn dt_tau<R: Real>(k: &StepConsts<R>, w: &[R; N_GENES]) -> [R; N_HID] {
    let mut d = [k.dt; N_HID];
    for i in 0..N_HID {
        d[i] = k.dt * w[INV_TAU + i];
    }
    d
}

/// [`think`] with its factors dt / tau (`dt_tau`) given.
#[inline(always)]
pub fn think_with<R: Real>(
    dt_tau: &[R; N_HID],
    w: &[R; N_GENES],
    h: &mut [R; N_HID],
    a: &mut [R; N_HID],
    s: &[R; N_IN],
) -> [R; N_OUT] {
    // NB neurons at a time, each neuron's sum in the order of the kernel's
    // (-h, then W_hh a over j, then W_in s over k): the same bits as summing
    // all neurons together. In vectors, N_HID accumulators do not fit the
    // registers (a spilled one puts a store and a load into every step of
    // its chain), and one neuron at a time loads every activation once per
    // neuron; NB accumulators share each load
    const NB: usize = HID_BLOCK;
    for i0 in (0..N_HID).step_by(NB) {
        let mut acc = [h[i0].neg(); NB];
        for b in 1..NB {
            acc[b] = h[i0 + b].neg();
        }
        for j in 0..N_HID {
            let aj = a[j];
            for b in 0..NB {
                acc[b] = w[W_HH + j * N_HID + i0 + b].mul_add(aj, acc[b]);
            }
        }
        for kk in 0..N_IN {
            let sk = s[kk];
            for b in 0..NB {
                acc[b] = w[W_IN + kk * N_HID + i0 + b].mul_add(sk, acc[b]);
            }
        }
        // (h[i] feeds only its own neuron's sum, so it can change now;
        // every sum reads the activations of the state before the step)
        for b in 0..NB {
            let i = i0 + b;
            h[i] = dt_tau[i].mul_add(acc[b], h[i]);
        }
    }
    for i in 0..N_HID {
        a[i] = tanh_approx(h[i] + w[THETA_H + i]);
    }
    let mut z = [w[THETA_O]; N_OUT];
    for i in 1..N_OUT {
        z[i] = w[THETA_O + i];
    }
    for j in 0..N_HID {
        let aj = a[j];
        for i in 0..N_OUT {
            z[i] = w[W_HO + j * N_OUT + i].mul_add(aj, z[i]);
        }
    }
    for v in z.iter_mut() {
        *v = tanh_approx(*v);
    }
    z
}

/// a = tanh(h + theta) of a state (a network's activations after a load;
/// the WGSL kernel does the same at every dispatch start).
#[inline(always)]
pub fn activations<R: Real>(w: &[R; N_GENES], h: &[R; N_HID]) -> [R; N_HID] {
    let mut a = [R::splat(0.0); N_HID];
    for j in 0..N_HID {
        a[j] = tanh_approx(h[j] + w[THETA_H + j]);
    }
    a
}

/// The motor mapping: v = (o3 + 1) / 2 v_max, psi_dot = (o2 - o1) / 2 psi_dot_max.
#[inline(always)]
pub fn motors<R: Real>(k: &StepConsts<R>, o: &[R; N_OUT]) -> (R, R) {
    let half = R::splat(0.5);
    let v = (o[2] + R::splat(1.0)) * half * k.v_max;
    let psi_dot = (o[1] - o[0]) * half * k.psi_dot_max;
    (v, psi_dot)
}

/// Moves (`x`, `y`) along the unit heading (`hx`, `hy`) by v dt, then turns
/// the heading by psi_dot dt (a small-angle rotation, renormalised to unit
/// length); returns the new (x, y, hx, hy).
#[inline(always)]
pub fn kinematics<R: Real>(k: &StepConsts<R>, [x, y, hx, hy]: [R; 4], v: R, psi_dot: R) -> [R; 4] {
    let nx = x + v * hx * k.dt;
    let ny = y + v * hy * k.dt;
    let (ca, sa) = sincos_small(psi_dot * k.dt);
    let nhx = hx * ca - hy * sa;
    let nhy = hx * sa + hy * ca;
    let g = (R::splat(3.0) - (nhx * nhx + nhy * nhy)) * R::splat(0.5);
    [nx, ny, nhx * g, nhy * g]
}

/// One robot's move: [`kinematics`], then the random toroid.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn act(
    rs: &RobotStatic,
    k: &StepConsts<f32>,
    p: &mut Pose,
    v: f32,
    psi_dot: f32,
    key: u32,
    entity: u32,
    step: u32,
) {
    [p.x, p.y, p.hx, p.hy] = kinematics(k, [p.x, p.y, p.hx, p.hy], v, psi_dot);
    toroid(rs, p, key, entity, step);
}
