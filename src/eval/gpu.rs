//! GPU backend: the scenarios are uploaded once (u8 frames packed in u32
//! words, wind grids) and stay resident; each evaluation uploads genomes and
//! initial states, sorts robots by scenario so each scenario's robots are
//! contiguous, and records `robots_step` dispatches in chunks of
//! `CHUNK_STEPS` steps (bounded dispatch time: no watchdog fires). Chunk and
//! scenario select their parameters by a dynamic uniform offset; all chunk
//! parameters are written before the first dispatch, so nothing is read back
//! or rewritten inside the time loop. One download of the final states ends
//! the batch; costs are finished on the host (`EvalSetup::finalize`).

use std::sync::Arc;

use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

use super::{EvalSetup, Evaluator, RunPlan};
use crate::ctrnn::{self, Genome};
use crate::error::{Error, Result};
use crate::gpu::{layout_entry, shaders, GpuContext};
use crate::robot::RobotState;

/// Steps per dispatch.
pub const CHUNK_STEPS: u32 = 100;
pub const WORKGROUP: u32 = 64;

/// Per-dispatch parameters (uniform binding 1, dynamic offset).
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

struct ScenarioBuffers {
    conc: wgpu::Buffer,
    wind: wgpu::Buffer,
}

pub struct GpuEvaluator {
    ctx: Arc<GpuContext>,
    setup: EvalSetup,
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::ComputePipeline,
    scenarios: Vec<ScenarioBuffers>,
}

/// The assembled source of the robot kernel (genome constants generated from Rust).
pub fn kernel_source() -> String {
    shaders::assemble(&[
        &ctrnn::wgsl_constants(),
        shaders::RNG,
        shaders::MATH,
        shaders::ROBOT_TYPES,
        shaders::ROBOTS_STEP,
    ])
}

impl GpuEvaluator {
    pub fn new(ctx: Arc<GpuContext>, setup: EvalSetup) -> Result<Self> {
        use wgpu::BufferBindingType::{Storage, Uniform};
        let layout = ctx
            .device
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("robots"),
                entries: &[
                    layout_entry(0, Uniform, false),
                    layout_entry(1, Uniform, true),
                    layout_entry(2, Storage { read_only: true }, false),
                    layout_entry(3, Storage { read_only: false }, false),
                    layout_entry(4, Storage { read_only: true }, false),
                    layout_entry(5, Storage { read_only: true }, false),
                ],
            });
        let src = kernel_source();
        let pipeline = ctx.pipeline("robots_step", &src, "robots_step", &layout)?;
        let max = ctx
            .limits
            .max_storage_buffer_binding_size
            .min(ctx.limits.max_buffer_size);
        let mut scenarios = Vec::new();
        for s in setup.scenarios.iter() {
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
            scenarios.push(b);
        }
        Ok(GpuEvaluator {
            ctx,
            setup,
            layout,
            pipeline,
            scenarios,
        })
    }

    /// Advances `states` (plan order) by steps `k0..k1` on the GPU.
    pub fn advance(
        &self,
        genomes: &[Genome],
        plan: &RunPlan,
        states: &mut [RobotState],
        k0: u32,
        k1: u32,
    ) -> Result<()> {
        let ctx = &self.ctx;
        let n = states.len();
        if n == 0 || k1 <= k0 {
            return Ok(());
        }
        // permutation: robots of each scenario contiguous
        let (order, by) = plan.by_scenario();
        let sorted: Vec<RobotState> = order.iter().map(|&i| states[i]).collect();
        let ranges: Vec<(usize, u32, u32)> = by
            .iter()
            .map(|&(sc, s0, c)| (sc as usize, s0 as u32, c as u32))
            .collect();
        let rs = self.setup.robot_static(n as u32);
        let genes: Vec<f32> = genomes
            .iter()
            .flat_map(|g| g.genes().iter().copied())
            .collect();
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
                let src = self.setup.scenarios[sc].info.source;
                let c = RobotChunk {
                    k0: a,
                    k1: b,
                    robot0: r0,
                    count: cnt,
                    src_x: src[0],
                    src_y: src[1],
                    ..Default::default()
                };
                let o = (ci * ranges.len() + ri) * align as usize;
                slot_bytes[o..o + std::mem::size_of::<RobotChunk>()]
                    .copy_from_slice(bytemuck::bytes_of(&c));
            }
        }
        let state_bytes = std::mem::size_of_val(states) as u64;
        let (robots, binds) = ctx.scoped("preparing the robot batch", || {
            let stat = ctx
                .device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("robot static"),
                    contents: bytemuck::bytes_of(&rs),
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
                    contents: bytemuck::cast_slice(&genes),
                    usage: wgpu::BufferUsages::STORAGE,
                });
            let robots = ctx
                .device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("robots"),
                    contents: bytemuck::cast_slice(&sorted),
                    usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                });
            let chunk_binding = wgpu::BufferBinding {
                buffer: &chunk_buf,
                offset: 0,
                size: Some(
                    std::num::NonZeroU64::new(std::mem::size_of::<RobotChunk>() as u64).unwrap(),
                ),
            };
            let binds: Vec<wgpu::BindGroup> = self
                .scenarios
                .iter()
                .map(|sb| {
                    ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                        label: Some("robots"),
                        layout: &self.layout,
                        entries: &[
                            wgpu::BindGroupEntry {
                                binding: 0,
                                resource: stat.as_entire_binding(),
                            },
                            wgpu::BindGroupEntry {
                                binding: 1,
                                resource: wgpu::BindingResource::Buffer(chunk_binding.clone()),
                            },
                            wgpu::BindGroupEntry {
                                binding: 2,
                                resource: gbuf.as_entire_binding(),
                            },
                            wgpu::BindGroupEntry {
                                binding: 3,
                                resource: robots.as_entire_binding(),
                            },
                            wgpu::BindGroupEntry {
                                binding: 4,
                                resource: sb.conc.as_entire_binding(),
                            },
                            wgpu::BindGroupEntry {
                                binding: 5,
                                resource: sb.wind.as_entire_binding(),
                            },
                        ],
                    })
                })
                .collect();
            (robots, binds)
        })?;
        for ci in 0..chunks.len() {
            ctx.scoped("running robots_step", || {
                let mut enc = ctx
                    .device
                    .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                        label: Some("robot chunk"),
                    });
                {
                    let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                        label: Some("robots"),
                        timestamp_writes: None,
                    });
                    pass.set_pipeline(&self.pipeline);
                    for (ri, &(sc, _, cnt)) in ranges.iter().enumerate() {
                        let off = [((ci * ranges.len() + ri) as u64 * align) as u32];
                        pass.set_bind_group(0, &binds[sc], &off);
                        pass.dispatch_workgroups(cnt.div_ceil(WORKGROUP), 1, 1);
                    }
                }
                ctx.queue.submit([enc.finish()]);
            })?;
        }
        let bytes = ctx.download(&robots, state_bytes)?;
        let out: &[RobotState] = bytemuck::cast_slice(&bytes);
        for (pos, &i) in order.iter().enumerate() {
            states[i] = out[pos];
        }
        Ok(())
    }

    /// Bytes of GPU memory a batch of `n` robots with `g` genomes needs (beyond
    /// the resident scenarios).
    pub fn batch_bytes(n: usize, g: usize) -> u64 {
        (n * std::mem::size_of::<RobotState>() * 2 + g * ctrnn::N_GENES * 4) as u64
    }

    /// Bytes of the resident scenarios.
    pub fn scenario_bytes(&self) -> u64 {
        self.setup
            .scenarios
            .iter()
            .map(|s| s.conc.len() as u64 + s.wind.len() as u64 * 8)
            .sum()
    }
}

impl Evaluator for GpuEvaluator {
    fn describe(&self) -> String {
        self.ctx.describe()
    }

    fn setup(&self) -> &EvalSetup {
        &self.setup
    }

    fn run_states(&mut self, genomes: &[Genome], plan: &RunPlan) -> Result<Vec<RobotState>> {
        self.setup.check_plan(genomes, plan)?;
        let mut states = self.setup.initial_states(plan);
        self.advance(genomes, plan, &mut states, 0, self.setup.robot.steps)?;
        Ok(states)
    }
}
