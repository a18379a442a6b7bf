//! The structs both sides of the `robots_step` kernel share: the batch's
//! uniform ([`RobotStatic`]), a dispatch's uniform ([`RobotDispatch`] with
//! its [`ScenarioSlot`]s) and a robot's state between dispatches
//! ([`RobotState`]); their layouts are checked against naga's reflection of
//! `shaders/common/robot_types.wgsl` in a test. Also the CPU twins' view of
//! a chunk of steps ([`RobotChunk`]) and a scenario frame as the robots see
//! it ([`FrameView`]).

use bytemuck::{Pod, Zeroable};

use crate::ctrnn::N_HID;
use crate::plume::{Scenario, ScenarioInfo};

/// Steps per dispatch (the WGSL time loop's constant bound).
pub use crate::gpu::shaders::CHUNK_STEPS;

/// Parameters of a whole batch (uniform binding 0).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct RobotStatic {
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
    pub cf_floor: f32,
    pub _pad0: u32,
    pub _pad1: u32,
}

/// Where a scenario of a page lies in the page buffer (u32 words), and its
/// source.
#[repr(C, align(16))]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq, Default)]
pub struct ScenarioSlot {
    pub src_x: f32,
    pub src_y: f32,
    /// First word of its u8 frames (4 cells a word).
    pub conc_base: u32,
    /// First word of its wind (the f32 bits of u and v per node).
    pub wind_base: u32,
}

/// Parameters of one `robots_step` dispatch (uniform binding 1, dynamic
/// offset): steps `k0..k1` (at most `CHUNK_STEPS`) of the robots of
/// workgroups `wg0..wg_end`, all of one page, whose scenarios are `slots`;
/// the robots' entries of the plan start at word `meta0`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq, Default)]
pub struct RobotDispatch {
    pub k0: u32,
    pub k1: u32,
    pub wg0: u32,
    pub wg_end: u32,
    pub meta0: u32,
    pub _pad0: u32,
    pub _pad1: u32,
    pub _pad2: u32,
    pub slots: [ScenarioSlot; crate::gpu::shaders::PAGE_SCENARIOS],
}

/// A chunk of steps as the CPU twins see it: steps `k0..k1` of robots
/// `robot0..robot0 + count`, all of one scenario, whose source is at
/// (`src_x`, `src_y`). (The GPU kernel takes a [`RobotDispatch`], whose
/// robots may belong to several scenarios.)
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq, Default)]
pub struct RobotChunk {
    pub k0: u32,
    pub k1: u32,
    pub robot0: u32,
    pub count: u32,
    pub src_x: f32,
    pub src_y: f32,
    pub _pad0: u32,
    pub _pad1: u32,
}

impl RobotChunk {
    /// A chunk over steps `k0..k1` of `count` robots of `scenario`.
    pub fn new(k0: u32, k1: u32, robot0: u32, count: u32, scenario: &Scenario) -> RobotChunk {
        Self::of(k0, k1, robot0, count, &scenario.info)
    }

    /// The same from the scenario's description only.
    pub fn of(k0: u32, k1: u32, robot0: u32, count: u32, info: &ScenarioInfo) -> RobotChunk {
        let [src_x, src_y] = info.source;
        RobotChunk {
            k0,
            k1,
            robot0,
            count,
            src_x,
            src_y,
            ..Default::default()
        }
    }

    pub fn source(&self) -> [f32; 2] {
        [self.src_x, self.src_y]
    }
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
}

/// A scenario frame as the robots see it.
#[derive(Clone, Copy)]
pub struct FrameView<'a> {
    pub conc: &'a [u8],
    pub wind: &'a [[f32; 2]],
}
