//! The `robots_step` kernel in one place: its WGSL (`shaders/robots_step.wgsl`
//! with `shaders/common/robot_types.wgsl`, assembled by `gpu::shaders`), its
//! CPU twin of the same name ([`Lanes::robots_step`], over `L` lanes: L = 1 for
//! traces and controllers, L = 8 for the vectorised CPU backend), the uniform
//! and storage structs both sides share ([`RobotStatic`], [`RobotChunk`],
//! [`RobotState`]; layouts checked against naga's reflection in a test), its
//! bind group layout and its GPU driver ([`RobotsStepGpu`]).
//!
//! Bindings (group 0): 0 `rs: RobotStatic` (uniform), 1 `ch: RobotChunk`
//! (uniform, dynamic offset: one slot per chunk and scenario), 2 `genomes`
//! (f32, `N_GENES` per genome), 3 `robots: RobotState` (read-write), 4 `conc`
//! (u8 frames packed 4 per u32), 5 `wind` (vec2 per node and frame).
//! One invocation per robot, `WORKGROUP_SIZE` per workgroup; the time loop is
//! chunked in `CHUNK_STEPS` steps per dispatch so no GPU watchdog fires.

// Index loops mirror the WGSL kernel line for line (and vectorise over lanes).
#![allow(clippy::needless_range_loop, clippy::manual_memcpy)]

use std::sync::Arc;

use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

use super::{accumulate, act, ctrnn_inputs, sense_reading, sense_upwind, Pose};
use crate::ctrnn::{INV_TAU, N_GENES, N_HID, N_IN, N_OUT, THETA_H, THETA_O, W_HH, W_HO, W_IN};
use crate::error::{Error, Result};
use crate::fastmath::tanh_approx;
use crate::gpu::{layout_entry, shaders, GpuContext, PassTimer};
use crate::plume::gpu::GpuScenario;
use crate::plume::{Scenario, ScenarioInfo};

/// Steps per dispatch.
pub const CHUNK_STEPS: u32 = 100;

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

/// Parameters of one dispatch (uniform binding 1, dynamic offset): steps
/// `k0..k1` of robots `robot0..robot0 + count`, all of one scenario, whose
/// source is at (`src_x`, `src_y`).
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

    /// The CPU twin of the `robots_step` kernel: one step, at step index `k`
    /// over `frame`, of every lane (the kernel runs this for k in
    /// `ch.k0..ch.k1`; see the module docs of `robot` for the order).
    #[inline(always)]
    pub fn robots_step(
        &mut self,
        rs: &RobotStatic,
        ch: &RobotChunk,
        frame: FrameView<'_>,
        k: u32,
    ) -> StepOut<L> {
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
            let q = accumulate(
                rs,
                ch.source(),
                self.x[l],
                self.y[l],
                o[3][l] >= 0.0,
                &mut self.n,
                l,
            );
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

/// Uploaded scenario frames of the robot kernel (bindings 4 and 5).
struct ScenarioBuffers {
    conc: wgpu::Buffer,
    wind: wgpu::Buffer,
}

/// The bind group layout of `robots_step` (see the module docs).
pub fn bind_group_layout(ctx: &GpuContext) -> wgpu::BindGroupLayout {
    use wgpu::BufferBindingType::{Storage, Uniform};
    ctx.device
        .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("robots_step"),
            entries: &[
                layout_entry(0, Uniform, false),
                layout_entry(1, Uniform, true),
                layout_entry(2, Storage { read_only: true }, false),
                layout_entry(3, Storage { read_only: false }, false),
                layout_entry(4, Storage { read_only: true }, false),
                layout_entry(5, Storage { read_only: true }, false),
            ],
        })
}

/// The GPU driver of `robots_step`: the compiled pipeline and the resident
/// scenarios (uploaded once: u8 frames packed in u32 words, wind grids).
pub struct RobotsStepGpu {
    ctx: Arc<GpuContext>,
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::ComputePipeline,
    scenarios: Vec<ScenarioBuffers>,
    infos: Vec<ScenarioInfo>,
    /// GPU time of the last `advance`'s passes (timestamp queries; `None`
    /// where the device has none).
    kernel_seconds: std::sync::Mutex<Option<f64>>,
}

impl RobotsStepGpu {
    pub fn new(ctx: Arc<GpuContext>, scenarios: Arc<Vec<Scenario>>) -> Result<Self> {
        let layout = bind_group_layout(&ctx);
        let k = shaders::robots_step();
        let pipeline = ctx.pipeline(k.entry, &k.source, k.entry, &layout)?;
        let max = ctx
            .limits
            .max_storage_buffer_binding_size
            .min(ctx.limits.max_buffer_size);
        let mut buffers = Vec::new();
        for s in scenarios.iter() {
            let conc_bytes = s.conc.len() as u64;
            if conc_bytes > max {
                return Err(Error::Gpu(format!(
                    "a scenario needs a {conc_bytes}-byte buffer but the adapter allows {max}; use --backend cpu"
                )));
            }
            let b = ctx.scoped("uploading scenarios", || {
                let mut padded = s.conc.clone();
                padded.resize(s.conc.len().div_ceil(4) * 4, 0);
                let conc = ctx
                    .device
                    .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some("scenario conc"),
                        contents: &padded,
                        usage: wgpu::BufferUsages::STORAGE,
                    });
                let wind = ctx
                    .device
                    .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some("scenario wind"),
                        contents: bytemuck::cast_slice(&s.wind),
                        usage: wgpu::BufferUsages::STORAGE,
                    });
                ScenarioBuffers { conc, wind }
            })?;
            buffers.push(b);
        }
        Ok(RobotsStepGpu {
            ctx,
            layout,
            pipeline,
            scenarios: buffers,
            infos: scenarios.iter().map(|s| s.info.clone()).collect(),
            kernel_seconds: Default::default(),
        })
    }

    /// GPU seconds the last `advance` spent in `robots_step` passes, where
    /// the device has timestamp queries.
    pub fn kernel_seconds(&self) -> Option<f64> {
        *self.kernel_seconds.lock().unwrap()
    }

    /// Adopts scenarios the plume kernels generated on this device: their
    /// frame buffers (already u8 cells packed 4 per u32, and vec2 wind) are
    /// bound as they are, with no copy to the host and back.
    pub fn from_resident(ctx: Arc<GpuContext>, scenarios: Vec<GpuScenario>) -> Result<Self> {
        let layout = bind_group_layout(&ctx);
        let k = shaders::robots_step();
        let pipeline = ctx.pipeline(k.entry, &k.source, k.entry, &layout)?;
        let infos = scenarios.iter().map(|s| s.info.clone()).collect();
        let buffers = scenarios
            .into_iter()
            .map(|s| ScenarioBuffers {
                conc: s.conc,
                wind: s.wind,
            })
            .collect();
        Ok(RobotsStepGpu {
            ctx,
            layout,
            pipeline,
            scenarios: buffers,
            infos,
            kernel_seconds: Default::default(),
        })
    }

    /// Advances `robots` by steps `k0..k1`. `ranges` lists `(scenario,
    /// first robot, count)`: the robots of each scenario are contiguous.
    /// `genes` holds `N_GENES` values per genome, indexed by `RobotState::genome`.
    /// Every chunk's parameters are written before the first dispatch; the
    /// states are downloaded once at the end.
    pub fn advance(
        &self,
        rs: &RobotStatic,
        genes: &[f32],
        robots: &mut [RobotState],
        ranges: &[(usize, u32, u32)],
        k0: u32,
        k1: u32,
    ) -> Result<()> {
        let ctx = &self.ctx;
        if robots.is_empty() || k1 <= k0 {
            return Ok(());
        }
        let align = ctx
            .limits
            .min_uniform_buffer_offset_alignment
            .max(std::mem::size_of::<RobotChunk>() as u32) as u64;
        let chunks: Vec<(u32, u32)> = (k0..k1)
            .step_by(CHUNK_STEPS as usize)
            .map(|a| (a, (a + CHUNK_STEPS).min(k1)))
            .collect();
        let slots = chunks.len() * ranges.len();
        let mut slot_bytes = vec![0u8; slots * align as usize];
        for (ci, &(a, b)) in chunks.iter().enumerate() {
            for (ri, &(sc, r0, cnt)) in ranges.iter().enumerate() {
                let c = RobotChunk::of(a, b, r0, cnt, &self.infos[sc]);
                let o = (ci * ranges.len() + ri) * align as usize;
                slot_bytes[o..o + std::mem::size_of::<RobotChunk>()]
                    .copy_from_slice(bytemuck::bytes_of(&c));
            }
        }
        let state_bytes = std::mem::size_of_val(robots) as u64;
        let (robot_buf, binds) = ctx.scoped("preparing the robot batch", || {
            let stat = ctx
                .device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("robot static"),
                    contents: bytemuck::bytes_of(rs),
                    usage: wgpu::BufferUsages::UNIFORM,
                });
            let chunk_buf = ctx
                .device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("robot chunks"),
                    contents: &slot_bytes,
                    usage: wgpu::BufferUsages::UNIFORM,
                });
            let gbuf = ctx
                .device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("genomes"),
                    contents: bytemuck::cast_slice(genes),
                    usage: wgpu::BufferUsages::STORAGE,
                });
            let robot_buf = ctx
                .device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("robots"),
                    contents: bytemuck::cast_slice(robots),
                    usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                });
            let chunk_binding = wgpu::BufferBinding {
                buffer: &chunk_buf,
                offset: 0,
                size: std::num::NonZeroU64::new(std::mem::size_of::<RobotChunk>() as u64),
            };
            fn entry(
                binding: u32,
                resource: wgpu::BindingResource<'_>,
            ) -> wgpu::BindGroupEntry<'_> {
                wgpu::BindGroupEntry { binding, resource }
            }
            let binds: Vec<wgpu::BindGroup> = self
                .scenarios
                .iter()
                .map(|sb| {
                    ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                        label: Some("robots_step"),
                        layout: &self.layout,
                        entries: &[
                            entry(0, stat.as_entire_binding()),
                            entry(1, wgpu::BindingResource::Buffer(chunk_binding.clone())),
                            entry(2, gbuf.as_entire_binding()),
                            entry(3, robot_buf.as_entire_binding()),
                            entry(4, sb.conc.as_entire_binding()),
                            entry(5, sb.wind.as_entire_binding()),
                        ],
                    })
                })
                .collect();
            (robot_buf, binds)
        })?;
        let timer = PassTimer::new(ctx, chunks.len() as u32);
        for ci in 0..chunks.len() {
            ctx.scoped("running robots_step", || {
                let mut enc = ctx
                    .device
                    .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                        label: Some("robot chunk"),
                    });
                {
                    let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                        label: Some("robots_step"),
                        timestamp_writes: timer.as_ref().map(|t| t.writes(ci as u32)),
                    });
                    pass.set_pipeline(&self.pipeline);
                    for (ri, &(sc, _, cnt)) in ranges.iter().enumerate() {
                        let off = [((ci * ranges.len() + ri) as u64 * align) as u32];
                        pass.set_bind_group(0, &binds[sc], &off);
                        pass.dispatch_workgroups(cnt.div_ceil(shaders::WORKGROUP_SIZE), 1, 1);
                    }
                }
                ctx.queue.submit([enc.finish()]);
            })?;
        }
        let bytes = ctx.download(&robot_buf, state_bytes)?;
        robots.copy_from_slice(bytemuck::cast_slice(&bytes));
        let kernel = match &timer {
            Some(t) => Some(t.seconds(ctx)?),
            None => None,
        };
        *self.kernel_seconds.lock().unwrap() = kernel;
        Ok(())
    }
}
