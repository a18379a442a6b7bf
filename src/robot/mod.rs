//! Robots: the world every controller lives in and the `robots_step` kernel
//! that steps the CTRNN robots through it. The moth and the FSMs
//! (`strategies`) use the same world and kinematics, so every strategy
//! senses and moves the same way.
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
//!    draws y (shared counter-based RNG: `(run key, run stream, step, TOROID_*)`).
//!
//! On the CPU the arithmetic of steps 1, 2 and 4 is written once
//! ([`step`], generic over `fastmath::Real`), for one robot and for the
//! fast path's vectors alike; the WGSL kernel writes the same expressions.
//!
//! Files, in dependency order:
//! * [`types`] — the structs the kernel and its twin share;
//! * [`world`] — readings, wind sensor, accumulators, toroid (one robot);
//! * [`step`] — the step's phases, generic over `Real`;
//! * [`cpu`] — the kernel's CPU twin ([`Lanes::robots_step`], beside
//!   `shaders/robots_step.wgsl`);
//! * [`gpu`] — the kernel's bind layout and GPU driver ([`RobotsStepGpu`]).
//!
//! As in `plume`, `cpu.rs` holds the twin and `gpu.rs` the driver.

pub mod cpu;
pub mod gpu;
pub mod step;
pub mod types;
pub mod world;

pub use cpu::Lanes;
pub use gpu::{RobotsStepGpu, StepOptions};
pub use step::StepConsts;
pub use types::{
    FrameView, RobotChunk, RobotDispatch, RobotState, RobotStatic, ScenarioSlot, CHUNK_STEPS,
};
pub use world::{accumulate, conc_lookup, sense_reading, sense_upwind, toroid, Pose, CF_FLOOR};
