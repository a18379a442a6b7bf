//! The `robots_step` kernel: its WGSL (`shaders/robots_step.wgsl` with
//! `shaders/common/robot_types.wgsl`, assembled by `gpu::shaders`), its CPU
//! twin of the same name ([`Lanes::robots_step`], over `L` robots stepped
//! one after the other with the phases of `super::step`: L = 1 for the
//! scalar backend, L = `eval::cpu::LANES` (16) in the per-part bench), its
//! bind group layout and its GPU driver ([`RobotsStepGpu`]). The structs
//! both sides share are `super::types`.
//!
//! Bindings (group 0): 0 `rs: RobotStatic` (uniform), 1 `ch: RobotChunk`
//! (uniform, dynamic offset: one slot per chunk and scenario), 2 `genomes`
//! (f32, `N_GENES` per genome), 3 `robots: RobotState` (read-write), 4 `conc`
//! (u8 frames packed 4 per u32), 5 `wind` (vec2 per node and frame).
//! One invocation per robot, `WORKGROUP_SIZE` per workgroup; the time loop is
//! chunked in `CHUNK_STEPS` steps per dispatch so no GPU watchdog fires.

use std::sync::Arc;

use wgpu::util::DeviceExt;

use super::step::{self, StepConsts};
use super::types::{FrameView, RobotChunk, RobotState, RobotStatic, CHUNK_STEPS};
use super::world::{accumulate, sense_reading, sense_upwind, Pose};
use crate::ctrnn::{N_GENES, N_HID};
use crate::error::{Error, Result};
use crate::gpu::{layout_entry, shaders, GpuContext, PassTimer};
use crate::plume::gpu::GpuScenario;
use crate::plume::{Scenario, ScenarioInfo};

/// `L` robots with their genomes, each lane a robot of its own.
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
    pub h: [[f32; N_HID]; L],
    /// tanh(h + theta) of the current state (derived; recomputed on load).
    pub a: [[f32; N_HID]; L],
    pub entity: [u32; L],
    pub key: [u32; L],
    pub w: Box<[[f32; N_GENES]; L]>,
}

impl<const L: usize> Lanes<L> {
    /// Loads robots `states` (at most L; missing lanes repeat the first) with
    /// their genomes.
    pub fn load(states: &[RobotState], genomes: &[&[f32]]) -> Self {
        assert!(!states.is_empty() && states.len() <= L);
        let last = states.len() - 1;
        let st = |l: usize| &states[l.min(last)];
        let mut w = Box::new([[0f32; N_GENES]; L]);
        for (l, wl) in w.iter_mut().enumerate() {
            wl.copy_from_slice(&genomes[l.min(last)][..N_GENES]);
        }
        let h: [[f32; N_HID]; L] = std::array::from_fn(|l| st(l).h);
        let a = std::array::from_fn(|l| step::activations(&w[l], &h[l]));
        Lanes {
            x: std::array::from_fn(|l| st(l).x),
            y: std::array::from_fn(|l| st(l).y),
            hx: std::array::from_fn(|l| st(l).hx),
            hy: std::array::from_fn(|l| st(l).hy),
            cf: std::array::from_fn(|l| st(l).cf),
            c_sum: std::array::from_fn(|l| st(l).c_sum),
            passed: std::array::from_fn(|l| st(l).passed),
            n: std::array::from_fn(|q| std::array::from_fn(|l| st(l).n[q])),
            h,
            a,
            entity: std::array::from_fn(|l| st(l).entity),
            key: std::array::from_fn(|l| st(l).key),
            w,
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
            s.h = self.h[l];
        }
    }

    /// The CPU twin of the `robots_step` kernel: one step, at step index `k`
    /// over `frame`, of every lane (the kernel runs this for k in
    /// `ch.k0..ch.k1`; see the module docs of `robot` for the order).
    #[inline(always)]
    pub fn robots_step(&mut self, rs: &RobotStatic, ch: &RobotChunk, frame: FrameView<'_>, k: u32) {
        let c = StepConsts::<f32>::new(rs);
        for l in 0..L {
            // 1. sense
            let (x, y) = (self.x[l], self.y[l]);
            let r = sense_reading(rs, frame.conc, x, y);
            self.c_sum[l] += r;
            let up = sense_upwind(rs, frame.wind, x, y);
            let s = step::inputs(&c, r as f32, &mut self.cf[l], up, self.hx[l], self.hy[l]);
            // 2. CTRNN
            let o = step::think(&c, &self.w[l], &mut self.h[l], &mut self.a[l], &s);
            // 3. accumulate, 4. act, 5. toroid
            let q = accumulate(rs, ch.source(), x, y, o[3] >= 0.0, &mut self.n, l);
            self.passed[l] |= q;
            let (v, psi_dot) = step::motors(&c, &o);
            let mut p = Pose {
                x,
                y,
                hx: self.hx[l],
                hy: self.hy[l],
            };
            step::act(rs, &c, &mut p, v, psi_dot, self.key[l], self.entity[l], k);
            (self.x[l], self.y[l], self.hx[l], self.hy[l]) = (p.x, p.y, p.hx, p.hy);
        }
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
