//! GPU driver of the plume kernels. Uploads the model (static parameters,
//! noise series, shear rows), then records the time loop in bounded chunks
//! (`CHUNK` steps per submission, so no desktop watchdog fires): per step
//! `plume_wind`, `plume_filaments` and, for recorded steps, `plume_raster`,
//! each selecting its step's parameters by a dynamic uniform offset. All
//! frames stay in GPU buffers (`GpuScenario`) for later kernels; nothing is
//! read back inside the loop. `download` copies them to the host once.

use wgpu::util::DeviceExt;

use super::field_model::FieldModel;
use super::{Filament, PlumeModel, PlumeStatic, PlumeStep, Scenario};
use crate::error::{Error, Result};
use crate::gpu::{layout_entry, shaders, GpuContext};

/// Steps per submission.
pub const CHUNK: u32 = 64;

/// A scenario resident on the GPU.
pub struct GpuScenario {
    /// `frames * nx * ny / 4` u32 words (4 u8 cells each, little-endian).
    pub conc: wgpu::Buffer,
    /// `frames * wnx * wny` vec2<f32>.
    pub wind: wgpu::Buffer,
    pub info: super::ScenarioInfo,
    /// Device seconds of the plume passes (timestamp queries; `None` where
    /// the device has none).
    pub kernel_seconds: Option<f64>,
}

impl GpuScenario {
    pub fn conc_bytes(&self) -> u64 {
        self.info.frames as u64 * self.info.nx as u64 * self.info.ny as u64
    }
    pub fn wind_bytes(&self) -> u64 {
        self.info.frames as u64 * self.info.wnx as u64 * self.info.wny as u64 * 8
    }

    /// Copies the scenario to the host.
    pub fn download(&self, ctx: &GpuContext) -> Result<Scenario> {
        let conc = ctx.download(&self.conc, self.conc_bytes())?;
        let wind_raw = ctx.download(&self.wind, self.wind_bytes())?;
        let wind = bytemuck::cast_slice::<u8, [f32; 2]>(&wind_raw).to_vec();
        Ok(Scenario {
            info: self.info.clone(),
            conc,
            wind,
        })
    }
}

fn storage(ctx: &GpuContext, label: &str, size: u64, extra: wgpu::BufferUsages) -> wgpu::Buffer {
    ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size.max(16),
        usage: wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_SRC
            | wgpu::BufferUsages::COPY_DST
            | extra,
        mapped_at_creation: false,
    })
}

/// The plume kernels' pipelines and their bind group layout.
pub struct PlumePipelines {
    pub layout: wgpu::BindGroupLayout,
    pub wind: wgpu::ComputePipeline,
    pub filaments: wgpu::ComputePipeline,
    pub raster: wgpu::ComputePipeline,
    pub raster_tiled: wgpu::ComputePipeline,
}

/// How the raster kernel finds the filaments of a word.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Raster {
    /// Every word visits every filament slot (`plume_raster`).
    #[default]
    All,
    /// A workgroup per tile culls the slots first (`plume_raster_tiled`);
    /// the same bits, fewer visits where filaments are sparse.
    TileCull,
}

/// Words per tile row of `plume_raster_tiled` (WGSL `TILE_W`).
pub const TILE_W: u32 = 4;

impl PlumePipelines {
    pub fn new(ctx: &GpuContext) -> Result<Self> {
        use wgpu::BufferBindingType::{Storage, Uniform};
        let layout = ctx
            .device
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("plume"),
                entries: &[
                    layout_entry(0, Uniform, false),
                    layout_entry(1, Uniform, true),
                    layout_entry(2, Storage { read_only: true }, false),
                    layout_entry(3, Storage { read_only: true }, false),
                    layout_entry(4, Storage { read_only: false }, false),
                    layout_entry(5, Storage { read_only: false }, false),
                    layout_entry(6, Storage { read_only: false }, false),
                    layout_entry(7, Storage { read_only: false }, false),
                ],
            });
        let k = shaders::plume_kernels();
        let p = |i: usize| ctx.pipeline(k[i].entry, &k[i].source, k[i].entry, &layout);
        Ok(PlumePipelines {
            wind: p(0)?,
            filaments: p(1)?,
            raster: p(2)?,
            raster_tiled: p(3)?,
            layout,
        })
    }
}

/// The buffers every plume model's time loop uses: the static and per-step
/// uniforms, the wind model's noise and shear rows, the wind grid, the
/// filament slots (empty for the field model), and the recorded frames;
/// with the bind group of the plume kernels' layout (group 0).
struct PlumeBuffers {
    stat: wgpu::Buffer,
    steps: wgpu::Buffer,
    wind_cur: wgpu::Buffer,
    wind: wgpu::Buffer,
    conc: wgpu::Buffer,
    bind: wgpu::BindGroup,
}

impl PlumeBuffers {
    fn new(
        ctx: &GpuContext,
        model: &PlumeModel,
        layout: &wgpu::BindGroupLayout,
        filament_slots: usize,
        align: u64,
    ) -> Result<PlumeBuffers> {
        let s = &model.stat;
        let frames = model.frames() as u64;
        let conc_bytes = frames * s.nx as u64 * s.ny as u64;
        let wind_bytes = frames * model.wind_nodes() as u64 * 8;
        let max = ctx
            .limits
            .max_storage_buffer_binding_size
            .min(ctx.limits.max_buffer_size);
        if conc_bytes > max || wind_bytes > max {
            return Err(Error::Gpu(format!(
                "scenario needs a {conc_bytes}-byte buffer but the adapter allows {max} bytes; use fewer frames or --backend cpu"
            )));
        }
        ctx.scoped("allocating plume buffers", || {
            let stat = ctx
                .device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("plume static"),
                    contents: bytemuck::bytes_of::<PlumeStatic>(s),
                    usage: wgpu::BufferUsages::UNIFORM,
                });
            let steps_buf = ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("plume steps"),
                size: align * CHUNK as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let ou = ctx
                .device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("wind noise"),
                    contents: bytemuck::cast_slice(&model.ou),
                    usage: wgpu::BufferUsages::STORAGE,
                });
            let shear = ctx
                .device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("shear rows"),
                    contents: bytemuck::cast_slice(&model.shear_rows),
                    usage: wgpu::BufferUsages::STORAGE,
                });
            let wind_cur = storage(
                ctx,
                "wind now",
                model.wind_nodes() as u64 * 16,
                wgpu::BufferUsages::empty(),
            );
            let fils = ctx
                .device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("filaments"),
                    contents: bytemuck::cast_slice(&vec![
                        Filament::default();
                        filament_slots.max(1)
                    ]),
                    usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                });
            let wind = storage(ctx, "wind frames", wind_bytes, wgpu::BufferUsages::empty());
            let conc = storage(ctx, "conc frames", conc_bytes, wgpu::BufferUsages::empty());
            let step_binding = wgpu::BufferBinding {
                buffer: &steps_buf,
                offset: 0,
                size: Some(
                    std::num::NonZeroU64::new(std::mem::size_of::<PlumeStep>() as u64).unwrap(),
                ),
            };
            let bind = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("plume"),
                layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: stat.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::Buffer(step_binding),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: ou.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 3,
                        resource: shear.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 4,
                        resource: wind_cur.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 5,
                        resource: wind.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 6,
                        resource: fils.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 7,
                        resource: conc.as_entire_binding(),
                    },
                ],
            });
            PlumeBuffers {
                stat,
                steps: steps_buf,
                wind_cur,
                wind,
                conc,
                bind,
            }
        })
    }
}

/// The stride of the per-step parameter slots (the device's uniform offset
/// alignment, at least one `PlumeStep`).
fn step_slot_align(ctx: &GpuContext, _model: &PlumeModel) -> Result<u64> {
    Ok(ctx
        .limits
        .min_uniform_buffer_offset_alignment
        .max(std::mem::size_of::<PlumeStep>() as u32) as u64)
}

/// Writes the parameters of steps `step..step + n` into the slots of `slot_bytes`.
fn fill_step_slots(model: &PlumeModel, step: u32, n: u32, align: u64, slot_bytes: &mut [u8]) {
    for k in 0..n {
        let sp = model.step_params(step + k);
        let o = (k as u64 * align) as usize;
        slot_bytes[o..o + std::mem::size_of::<PlumeStep>()]
            .copy_from_slice(bytemuck::bytes_of(&sp));
    }
}

/// Generates a scenario on the GPU; frames stay resident. `progress(frames)`
/// is called after each chunk completes.
pub fn generate(
    ctx: &GpuContext,
    model: &PlumeModel,
    progress: impl FnMut(u32),
) -> Result<GpuScenario> {
    generate_with(ctx, model, Raster::All, progress)
}

/// [`generate`] with a choice of raster kernel.
pub fn generate_with(
    ctx: &GpuContext,
    model: &PlumeModel,
    raster: Raster,
    mut progress: impl FnMut(u32),
) -> Result<GpuScenario> {
    if model.field.is_some() {
        return generate_field(ctx, model, progress);
    }
    let pipes = PlumePipelines::new(ctx)?;
    let s = &model.stat;
    let align = step_slot_align(ctx, model)?;
    let bufs = PlumeBuffers::new(ctx, model, &pipes.layout, s.n_slots as usize, align)?;
    let (bind, steps_buf) = (&bufs.bind, &bufs.steps);
    // every dispatch's workgroups, checked against the device's limit
    let groups =
        |n: u64, what: &str| ctx.workgroups_1d(n.div_ceil(shaders::WORKGROUP_SIZE as u64), what);
    let g_wind = groups(model.wind_nodes() as u64, "plume_wind")?;
    let g_fil = groups(s.n_slots as u64, "plume_filaments")?;
    let (raster_pipe, g_raster) = match raster {
        Raster::All => (
            &pipes.raster,
            groups((s.nx / 4 * s.ny) as u64, "plume_raster")?,
        ),
        Raster::TileCull => {
            let tile_h = shaders::WORKGROUP_SIZE / TILE_W;
            let tiles = (s.nx / 4).div_ceil(TILE_W) as u64 * s.ny.div_ceil(tile_h) as u64;
            (
                &pipes.raster_tiled,
                ctx.workgroups_1d(tiles, "plume_raster_tiled")?,
            )
        }
    };
    let total = model.total_steps();
    let mut step = 0;
    let mut slot_bytes = vec![0u8; (align * CHUNK as u64) as usize];
    let timer = crate::gpu::PassTimer::new(ctx, total.div_ceil(CHUNK));
    let mut chunk = 0u32;
    while step < total {
        let n = CHUNK.min(total - step);
        fill_step_slots(model, step, n, align, &mut slot_bytes);
        let last = model.step_params(step + n - 1);
        ctx.scoped("running plume kernels", || {
            ctx.queue.write_buffer(steps_buf, 0, &slot_bytes);
            let mut enc = ctx
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("plume chunk"),
                });
            {
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("plume"),
                    timestamp_writes: timer.as_ref().map(|t| t.writes(chunk)),
                });
                for k in 0..n {
                    let off = [(k as u64 * align) as u32];
                    let sp = model.step_params(step + k);
                    pass.set_bind_group(0, bind, &off);
                    pass.set_pipeline(&pipes.wind);
                    pass.dispatch_workgroups(g_wind, 1, 1);
                    pass.set_pipeline(&pipes.filaments);
                    pass.dispatch_workgroups(g_fil, 1, 1);
                    if sp.record == 1 {
                        pass.set_pipeline(raster_pipe);
                        pass.dispatch_workgroups(g_raster, 1, 1);
                    }
                }
            }
            ctx.queue.submit([enc.finish()]);
        })?;
        // Bounded queue depth: wait for this chunk before recording the next,
        // which also rewrites the step-parameter slots.
        ctx.wait()?;
        step += n;
        chunk += 1;
        if last.record == 1 {
            progress(last.frame + 1);
        }
    }
    let kernel_seconds = match &timer {
        Some(t) => Some(t.seconds(ctx)?),
        None => None,
    };
    Ok(GpuScenario {
        conc: bufs.conc,
        wind: bufs.wind,
        info: model.info(&ctx.describe()),
        kernel_seconds,
    })
}

/// The field model's kernels (`shaders/plume_field.wgsl`): group 0 holds
/// the plume uniforms, the wind grid and the frames (the bindings of the
/// plume kernels' group that the field kernels read), group 1 the field's
/// constants, release stamp, velocities and the two concentration buffers
/// (`cur`, `nxt`: two bind groups swap them after every sub-step).
pub struct FieldPipelines {
    pub layout0: wgpu::BindGroupLayout,
    pub layout1: wgpu::BindGroupLayout,
    pub velocity: wgpu::ComputePipeline,
    pub release: wgpu::ComputePipeline,
    pub step: wgpu::ComputePipeline,
    pub record: wgpu::ComputePipeline,
}

impl FieldPipelines {
    pub fn new(ctx: &GpuContext) -> Result<Self> {
        use wgpu::BufferBindingType::{Storage, Uniform};
        let layout0 = ctx
            .device
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("field group 0"),
                entries: &[
                    layout_entry(0, Uniform, false),
                    layout_entry(1, Uniform, true),
                    layout_entry(4, Storage { read_only: false }, false),
                    layout_entry(7, Storage { read_only: false }, false),
                ],
            });
        let layout1 = ctx
            .device
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("field group 1"),
                entries: &[
                    layout_entry(0, Uniform, false),
                    layout_entry(1, Storage { read_only: true }, false),
                    layout_entry(2, Storage { read_only: false }, false),
                    layout_entry(3, Storage { read_only: false }, false),
                    layout_entry(4, Storage { read_only: false }, false),
                ],
            });
        let k = shaders::field_kernels();
        let p = |i: usize| {
            ctx.pipeline_groups(k[i].entry, &k[i].source, k[i].entry, &[&layout0, &layout1])
        };
        Ok(FieldPipelines {
            velocity: p(0)?,
            release: p(1)?,
            step: p(2)?,
            record: p(3)?,
            layout0,
            layout1,
        })
    }
}

fn entry(binding: u32, buf: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: buf.as_entire_binding(),
    }
}

/// Generates a field-model scenario on the GPU (the wind kernel, then per
/// step the field kernels, in bounded chunks of `CHUNK` steps, no read-back
/// inside the loop); frames stay resident.
pub fn generate_field(
    ctx: &GpuContext,
    model: &PlumeModel,
    mut progress: impl FnMut(u32),
) -> Result<GpuScenario> {
    let fm = model
        .field
        .as_ref()
        .ok_or_else(|| Error::Gpu("generate_field needs a field-model scenario".into()))?;
    let plume = PlumePipelines::new(ctx)?;
    let pipes = FieldPipelines::new(ctx)?;
    let align = step_slot_align(ctx, model)?;
    let bufs = PlumeBuffers::new(ctx, model, &plume.layout, 0, align)?;
    let d = FieldDispatch::new(ctx, model, fm, &plume, &pipes, &bufs, align)?;
    let total = model.total_steps();
    let mut step = 0;
    let mut slot_bytes = vec![0u8; (align * CHUNK as u64) as usize];
    let timer = crate::gpu::PassTimer::new(ctx, total.div_ceil(CHUNK));
    let mut chunk = 0u32;
    // which of the two buffers holds the current field: binds1[cur]
    let mut cur = 0usize;
    while step < total {
        let n = CHUNK.min(total - step);
        fill_step_slots(model, step, n, align, &mut slot_bytes);
        let last = model.step_params(step + n - 1);
        ctx.scoped("running field kernels", || {
            ctx.queue.write_buffer(&bufs.steps, 0, &slot_bytes);
            let mut enc = ctx
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("field chunk"),
                });
            {
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("field"),
                    timestamp_writes: timer.as_ref().map(|t| t.writes(chunk)),
                });
                d.record(&mut pass, model, step, n, &mut cur);
            }
            ctx.queue.submit([enc.finish()]);
        })?;
        // bounded queue depth; the step slots are rewritten next chunk
        ctx.wait()?;
        step += n;
        chunk += 1;
        if last.record == 1 {
            progress(last.frame + 1);
        }
    }
    let kernel_seconds = match &timer {
        Some(t) => Some(t.seconds(ctx)?),
        None => None,
    };
    Ok(GpuScenario {
        conc: bufs.conc,
        wind: bufs.wind,
        info: model.info(&ctx.describe()),
        kernel_seconds,
    })
}

/// What the field model's passes bind (group 0: the plume's parameters,
/// this step's slot, the wind and the frames; group 1 per parity: the
/// field's parameters, the release stamp, the velocity and the two field
/// buffers, current then next) and every dispatch's workgroups, checked
/// against the device's limit.
struct FieldDispatch<'a> {
    plume: &'a PlumePipelines,
    pipes: &'a FieldPipelines,
    bufs: &'a PlumeBuffers,
    bind0: wgpu::BindGroup,
    binds1: [wgpu::BindGroup; 2],
    align: u64,
    substeps: u32,
    /// Workgroups of `plume_wind`, `field_velocity`/`field_step`,
    /// `field_release` and `field_record`.
    g_wind: u32,
    g_cells: u32,
    g_stamp: u32,
    g_words: u32,
}

impl<'a> FieldDispatch<'a> {
    fn new(
        ctx: &GpuContext,
        model: &PlumeModel,
        fm: &FieldModel,
        plume: &'a PlumePipelines,
        pipes: &'a FieldPipelines,
        bufs: &'a PlumeBuffers,
        align: u64,
    ) -> Result<Self> {
        let cells = fm.cells() as u64;
        let (bind0, binds1) = ctx.scoped("allocating field buffers", || {
            let fstat = ctx
                .device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("field static"),
                    contents: bytemuck::bytes_of(&fm.stat),
                    usage: wgpu::BufferUsages::UNIFORM,
                });
            let stamp = ctx
                .device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("release stamp"),
                    contents: bytemuck::cast_slice(&fm.stamp),
                    usage: wgpu::BufferUsages::STORAGE,
                });
            let vel = storage(
                ctx,
                "field velocity",
                cells * 8,
                wgpu::BufferUsages::empty(),
            );
            // zero-initialised (wgpu clears new buffers)
            let c_a = storage(ctx, "field a", cells * 4, wgpu::BufferUsages::empty());
            let c_b = storage(ctx, "field b", cells * 4, wgpu::BufferUsages::empty());
            let step_binding = wgpu::BufferBinding {
                buffer: &bufs.steps,
                offset: 0,
                size: Some(
                    std::num::NonZeroU64::new(std::mem::size_of::<PlumeStep>() as u64).unwrap(),
                ),
            };
            let bind0 = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("field group 0"),
                layout: &pipes.layout0,
                entries: &[
                    entry(0, &bufs.stat),
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::Buffer(step_binding),
                    },
                    entry(4, &bufs.wind_cur),
                    entry(7, &bufs.conc),
                ],
            });
            let group1 = |cur: &wgpu::Buffer, nxt: &wgpu::Buffer| {
                ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("field group 1"),
                    layout: &pipes.layout1,
                    entries: &[
                        entry(0, &fstat),
                        entry(1, &stamp),
                        entry(2, &vel),
                        entry(3, cur),
                        entry(4, nxt),
                    ],
                })
            };
            (bind0, [group1(&c_a, &c_b), group1(&c_b, &c_a)])
        })?;
        let groups = |n: u64, what: &str| {
            ctx.workgroups_1d(n.div_ceil(shaders::WORKGROUP_SIZE as u64), what)
        };
        let s = &model.stat;
        Ok(FieldDispatch {
            plume,
            pipes,
            bufs,
            bind0,
            binds1,
            align,
            substeps: fm.stat.substeps,
            g_wind: groups(model.wind_nodes() as u64, "plume_wind")?,
            g_cells: groups(cells, "field_velocity/field_step")?,
            g_stamp: groups(fm.stamp.len() as u64, "field_release")?,
            g_words: groups((s.nx / 4 * s.ny) as u64, "field_record")?,
        })
    }

    /// Records steps `step..step + n` into `pass` (slot k of the step
    /// uniform holds step `step + k`): per step `plume_wind`,
    /// `field_velocity`, on release steps `field_release`, `substeps` times
    /// `field_step` (flipping `cur`, the buffer that holds the current
    /// field) and on recorded steps `field_record`.
    fn record(
        &self,
        pass: &mut wgpu::ComputePass<'_>,
        model: &PlumeModel,
        step: u32,
        n: u32,
        cur: &mut usize,
    ) {
        let (pipes, binds1) = (self.pipes, &self.binds1);
        for k in 0..n {
            let off = [(k as u64 * self.align) as u32];
            let sp = model.step_params(step + k);
            pass.set_bind_group(0, &self.bufs.bind, &off);
            pass.set_pipeline(&self.plume.wind);
            pass.dispatch_workgroups(self.g_wind, 1, 1);
            pass.set_bind_group(0, &self.bind0, &off);
            pass.set_bind_group(1, &binds1[*cur], &[]);
            pass.set_pipeline(&pipes.velocity);
            pass.dispatch_workgroups(self.g_cells, 1, 1);
            if sp.release == 1 {
                pass.set_pipeline(&pipes.release);
                pass.dispatch_workgroups(self.g_stamp, 1, 1);
            }
            pass.set_pipeline(&pipes.step);
            for _ in 0..self.substeps {
                pass.set_bind_group(1, &binds1[*cur], &[]);
                pass.dispatch_workgroups(self.g_cells, 1, 1);
                *cur ^= 1;
            }
            if sp.record == 1 {
                pass.set_bind_group(1, &binds1[*cur], &[]);
                pass.set_pipeline(&pipes.record);
                pass.dispatch_workgroups(self.g_words, 1, 1);
            }
        }
    }
}
