//! GPU driver of the `robots_step` kernel (`shaders/robots_step.wgsl` with
//! `shaders/common/robot_types.wgsl`, assembled by `gpu::shaders`): its
//! bind group layout and [`RobotsStepGpu`]. The kernel's CPU twin is
//! `super::cpu` ([`super::Lanes::robots_step`]); the structs both sides
//! share are `super::types`.
//!
//! Bindings (group 0): 0 `rs: RobotStatic` (uniform), 1 `dp: RobotDispatch`
//! (uniform, dynamic offset: one slot per chunk and page), 2 `genomes`
//! (genome rows, `N_GENES` f32 each, in workgroup order), 3 `plan` (u32:
//! per workgroup its first row and row count, then per robot slot its
//! scenario slot and row), 4 `robots: RobotState` (read-write), 5 `page`
//! (the u8 frames, packed 4 per u32, and the wind of up to
//! `PAGE_SCENARIOS` scenarios). One invocation per robot slot,
//! `WORKGROUP_SIZE` per workgroup, numbered over a 2-D grid where they
//! exceed `max_compute_workgroups_per_dimension`; the time loop is chunked
//! in `CHUNK_STEPS` steps per dispatch so no GPU watchdog fires.
//!
//! Layout for GPUs: a workgroup's robots share at most `GENOME_SLOTS`
//! genomes (robots are sorted by genome), whose weights the workgroup
//! stages once per dispatch (`Weights::Workgroup`) or each invocation keeps
//! in private memory (`Weights::Private`, the software adapters' choice);
//! the CTRNN is generated unrolled (`gpu::shaders::ctrnn_wgsl`). Every
//! scenario of a page is read through one binding, so all robots of a
//! page, whatever their scenario, are one dispatch.

use std::sync::Arc;

use super::types::{RobotDispatch, RobotState, RobotStatic, ScenarioSlot, CHUNK_STEPS};
use crate::ctrnn::N_GENES;
use crate::error::{Error, Result};
use crate::gpu::shaders::{self, Weights, PAGE_SCENARIOS};
use crate::gpu::{layout_entry, GpuContext, PassTimer, Readback};
use crate::plume::gpu::GpuScenario;
use crate::plume::{Scenario, ScenarioInfo};

/// A page: the frames and wind of up to `PAGE_SCENARIOS` scenarios in one
/// storage buffer (binding 5), u8 frames packed 4 per word, then the wind
/// as the f32 bits of (u, v) per node, each scenario at its slot's offsets.
struct Page {
    buf: wgpu::Buffer,
    slots: [ScenarioSlot; PAGE_SCENARIOS],
}

/// The bytes a scenario takes in a page: its frames (padded to a word) and
/// its wind.
fn page_bytes(info: &ScenarioInfo) -> (u64, u64) {
    let conc = (info.frames as u64 * info.nx as u64 * info.ny as u64).next_multiple_of(4);
    let wind = info.frames as u64 * info.wnx as u64 * info.wny as u64 * 8;
    (conc, wind)
}

/// Scenarios packed in order into pages of at most `target` bytes (a
/// larger scenario gets a page of its own, up to the device's `max`) and
/// `PAGE_SCENARIOS` scenarios: per page its scenarios and its bytes.
fn pack_pages(infos: &[ScenarioInfo], max: u64, target: u64) -> Result<Vec<(Vec<usize>, u64)>> {
    let mut pages: Vec<(Vec<usize>, u64)> = Vec::new();
    for (i, info) in infos.iter().enumerate() {
        let (c, w) = page_bytes(info);
        let b = c + w;
        if b > max {
            return Err(Error::Gpu(format!(
                "scenario seed {} needs a {b}-byte storage binding but the adapter binds at most {max}; use --backend cpu",
                info.seed
            )));
        }
        match pages.last_mut() {
            Some((sc, used)) if sc.len() < PAGE_SCENARIOS && *used + b <= target.min(max) => {
                sc.push(i);
                *used += b;
            }
            _ => pages.push((vec![i], b)),
        }
    }
    Ok(pages)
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
                layout_entry(3, Storage { read_only: true }, false),
                layout_entry(4, Storage { read_only: false }, false),
                layout_entry(5, Storage { read_only: true }, false),
            ],
        })
}

/// Bytes of a robot's state and of a genome row on the device.
const STATE_BYTES: u64 = std::mem::size_of::<RobotState>() as u64;
const ROW_BYTES: u64 = (N_GENES * 4) as u64;
const WG: usize = shaders::WORKGROUP_SIZE as usize;

/// One workgroup of a batch: robots (indices into the caller's arrays) of
/// one page, at most `WORKGROUP_SIZE`, of at most `GENOME_SLOTS` genomes
/// (`genomes`, the rows it stages), sorted by scenario.
struct Workgroup {
    page: usize,
    robots: Vec<usize>,
    genomes: Vec<u32>,
}

/// The buffers of a batch, made for a capacity and kept across
/// evaluations (grown when a batch needs more, never per evaluation).
struct BatchBuffers {
    /// Robot slots (a multiple of `WORKGROUP_SIZE`), genome rows, plan words.
    slots: u64,
    rows: u64,
    plan_words: u64,
    robots: wgpu::Buffer,
    genomes: wgpu::Buffer,
    plan: wgpu::Buffer,
    readback: Readback,
    /// One per page.
    binds: Vec<wgpu::BindGroup>,
}

/// What a sub-batch needs: its workgroups `wgs[range]`, genome rows.
struct SubBatch {
    wgs: std::ops::Range<usize>,
    rows: u64,
}

/// The GPU driver of `robots_step`: the compiled pipeline, the resident
/// scenario pages (uploaded once), and the batch buffers, uniforms and
/// timestamp queries it keeps across evaluations. An evaluation uploads
/// the genome rows, the plan (workgroup table, each robot's row and
/// scenario slot) and the robots' states, dispatches every chunk of steps
/// (one dispatch per page: all scenarios of a page in one), and downloads
/// the states once; a batch larger than a storage binding or than the
/// device's memory is split into sub-batches, which changes no result.
pub struct RobotsStepGpu {
    ctx: Arc<GpuContext>,
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::ComputePipeline,
    weights: Weights,
    pages: Vec<Page>,
    /// Per scenario: its page and slot.
    scen_page: Vec<(usize, u32)>,
    stat: wgpu::Buffer,
    stat_now: Option<RobotStatic>,
    /// Dispatch uniforms, one slot of `align` bytes per (chunk, page range).
    dispatch: wgpu::Buffer,
    dispatch_slots: u64,
    align: u64,
    bufs: Option<BatchBuffers>,
    timer: Option<PassTimer>,
    /// Largest storage binding a batch buffer may have (the device's, or a
    /// lower one set by `set_binding_limit`).
    max_binding: u64,
    /// Workgroups per grid dimension.
    max_dim: u32,
    /// Robot slots that fit the device's memory, once an allocation failed.
    mem_slots: Option<u64>,
    last_batches: usize,
    kernel_seconds: Option<f64>,
    /// Seconds to create the pipeline and run the warm-up dispatch.
    pipeline_seconds: f64,
}

/// Options of [`RobotsStepGpu`] (defaults: the device's limits, the
/// weights variant of the adapter's type).
#[derive(Clone, Copy, Debug, Default)]
pub struct StepOptions {
    /// Bytes pages of scenarios are packed to (a larger scenario gets a
    /// page of its own); tests lower it to get one page per scenario.
    pub page_bytes: Option<u64>,
    pub weights: Option<Weights>,
    /// Workgroups per grid dimension below the device's
    /// `max_compute_workgroups_per_dimension` (tests lower it to run the
    /// 2-D grid on any adapter).
    pub max_workgroups_per_dim: Option<u32>,
}

impl RobotsStepGpu {
    /// Compiles the kernel and uploads the scenarios into pages.
    pub fn new(ctx: Arc<GpuContext>, scenarios: &[Scenario], opt: StepOptions) -> Result<Self> {
        let infos: Vec<ScenarioInfo> = scenarios.iter().map(|s| s.info.clone()).collect();
        let (max, target) = page_limit(&ctx, opt);
        let packed = pack_pages(&infos, max, target)?;
        let mut pages = Vec::new();
        for (members, bytes) in &packed {
            let buf = ctx
                .try_alloc("uploading scenarios", || {
                    let buf = ctx.device.create_buffer(&wgpu::BufferDescriptor {
                        label: Some("scenario page"),
                        size: *bytes,
                        usage: wgpu::BufferUsages::STORAGE,
                        mapped_at_creation: true,
                    });
                    {
                        let mut view = buf
                            .slice(..)
                            .get_mapped_range_mut()
                            .map_err(|e| Error::Gpu(format!("writing a scenario page: {e}")))?;
                        let mut at = 0usize;
                        for &i in members {
                            let s = &scenarios[i];
                            let (c, w) = page_bytes(&s.info);
                            view.slice(at..at + s.conc.len()).copy_from_slice(&s.conc);
                            at += c as usize;
                            view.slice(at..at + w as usize)
                                .copy_from_slice(bytemuck::cast_slice(&s.wind));
                            at += w as usize;
                        }
                    }
                    buf.unmap();
                    Ok::<_, Error>(buf)
                })?
                .ok_or_else(|| scenarios_oom(*bytes))??;
            pages.push(buf);
        }
        Self::assemble(ctx, &infos, packed, pages, opt)
    }

    /// Adopts scenarios the plume kernels generated on this device: their
    /// frame and wind buffers are copied into pages on the device (no trip
    /// to the host), then released.
    pub fn from_resident(
        ctx: Arc<GpuContext>,
        scenarios: Vec<GpuScenario>,
        opt: StepOptions,
    ) -> Result<Self> {
        let infos: Vec<ScenarioInfo> = scenarios.iter().map(|s| s.info.clone()).collect();
        let (max, target) = page_limit(&ctx, opt);
        let packed = pack_pages(&infos, max, target)?;
        let mut pages = Vec::new();
        for (members, bytes) in &packed {
            let buf = ctx
                .try_alloc("copying scenarios into a page", || {
                    let buf = ctx.device.create_buffer(&wgpu::BufferDescriptor {
                        label: Some("scenario page"),
                        size: *bytes,
                        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                        mapped_at_creation: false,
                    });
                    let mut enc = ctx.device.create_command_encoder(&Default::default());
                    let mut at = 0u64;
                    for &i in members {
                        let s = &scenarios[i];
                        let (c, w) = page_bytes(&s.info);
                        enc.copy_buffer_to_buffer(&s.conc, 0, &buf, at, c.min(s.conc.size()));
                        at += c;
                        enc.copy_buffer_to_buffer(&s.wind, 0, &buf, at, w);
                        at += w;
                    }
                    ctx.queue.submit([enc.finish()]);
                    buf
                })?
                .ok_or_else(|| scenarios_oom(*bytes))?;
            pages.push(buf);
        }
        ctx.wait()?;
        drop(scenarios);
        Self::assemble(ctx, &infos, packed, pages, opt)
    }

    fn assemble(
        ctx: Arc<GpuContext>,
        infos: &[ScenarioInfo],
        packed: Vec<(Vec<usize>, u64)>,
        bufs: Vec<wgpu::Buffer>,
        opt: StepOptions,
    ) -> Result<Self> {
        let layout = bind_group_layout(&ctx);
        let mut weights = opt
            .weights
            .unwrap_or_else(|| Weights::for_adapter(ctx.is_software()));
        let staged = shaders::GENOME_SLOTS as u64 * ROW_BYTES;
        if weights == Weights::Workgroup
            && (ctx.limits.max_compute_workgroup_storage_size as u64) < staged
        {
            weights = Weights::Private;
        }
        let t0 = std::time::Instant::now();
        let k = shaders::robots_step(weights);
        let pipeline = ctx.pipeline(k.entry, &k.source, k.entry, &layout)?;
        let pipeline_seconds = t0.elapsed().as_secs_f64();
        let mut scen_page = vec![(0usize, 0u32); infos.len()];
        let mut pages = Vec::new();
        for (p, ((members, _), buf)) in packed.into_iter().zip(bufs).enumerate() {
            let mut slots = [ScenarioSlot::default(); PAGE_SCENARIOS];
            let mut at = 0u64;
            for (j, &i) in members.iter().enumerate() {
                let (c, w) = page_bytes(&infos[i]);
                slots[j] = ScenarioSlot {
                    src_x: infos[i].source[0],
                    src_y: infos[i].source[1],
                    conc_base: (at / 4) as u32,
                    wind_base: ((at + c) / 4) as u32,
                };
                at += c + w;
                scen_page[i] = (p, j as u32);
            }
            pages.push(Page { buf, slots });
        }
        let align = (ctx.limits.min_uniform_buffer_offset_alignment as u64)
            .max(std::mem::size_of::<RobotDispatch>() as u64);
        let (stat, dispatch) = ctx.scoped("allocating the robot kernel's uniforms", || {
            let u = |label, size| {
                ctx.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some(label),
                    size,
                    usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                })
            };
            (
                u("robot static", std::mem::size_of::<RobotStatic>() as u64),
                u("robot dispatches", align),
            )
        })?;
        let max_binding = ctx
            .limits
            .max_storage_buffer_binding_size
            .min(ctx.limits.max_buffer_size);
        let dev_dim = ctx.limits.max_compute_workgroups_per_dimension.max(1);
        let max_dim = opt
            .max_workgroups_per_dim
            .map_or(dev_dim, |d| d.clamp(1, dev_dim));
        let mut k = RobotsStepGpu {
            ctx,
            layout,
            pipeline,
            weights,
            pages,
            scen_page,
            stat,
            stat_now: None,
            dispatch,
            dispatch_slots: 1,
            align,
            bufs: None,
            timer: None,
            max_binding,
            max_dim,
            mem_slots: None,
            last_batches: 0,
            kernel_seconds: None,
            pipeline_seconds,
        };
        let t0 = std::time::Instant::now();
        k.warm_up()?;
        k.pipeline_seconds += t0.elapsed().as_secs_f64();
        Ok(k)
    }

    /// One dispatch that steps nothing (no workgroup in range), so drivers
    /// that compile a kernel at its first dispatch (llvmpipe's GL) do it
    /// here, not inside the first evaluation; it also makes the batch
    /// buffers for a first small batch.
    fn warm_up(&mut self) -> Result<()> {
        self.ensure_dispatch(1, 1)?;
        if !self.ensure_buffers(WG as u64, shaders::GENOME_SLOTS as u64)? {
            return Err(Error::Gpu(
                "the GPU is out of memory even for one workgroup of robots; use --backend cpu"
                    .into(),
            ));
        }
        let ctx = self.ctx.clone();
        let bufs = self.bufs.as_ref().expect("batch buffers");
        let idle = RobotDispatch::default();
        ctx.scoped("compiling robots_step", || {
            ctx.queue
                .write_buffer(&self.dispatch, 0, bytemuck::bytes_of(&idle));
            let mut enc = ctx.device.create_command_encoder(&Default::default());
            {
                let mut pass = enc.begin_compute_pass(&Default::default());
                pass.set_pipeline(&self.pipeline);
                pass.set_bind_group(0, &bufs.binds[0], &[0]);
                pass.dispatch_workgroups(1, 1, 1);
            }
            ctx.queue.submit([enc.finish()]);
        })?;
        ctx.wait()
    }

    /// Caps the bytes of each batch binding (robot states, genome rows,
    /// plan) below the device's limit: batches that need more are split
    /// (tests use it to exercise the split on any adapter).
    pub fn set_binding_limit(&mut self, bytes: u64) {
        self.max_binding = self.max_binding.min(bytes);
        self.bufs = None;
    }

    pub fn weights(&self) -> Weights {
        self.weights
    }

    /// Pages the scenarios were packed into (one dispatch each per chunk).
    pub fn pages(&self) -> usize {
        self.pages.len()
    }

    /// Seconds the kernel took to build: shader module, pipeline and the
    /// warm-up dispatch (where drivers that compile late compile).
    pub fn pipeline_seconds(&self) -> f64 {
        self.pipeline_seconds
    }

    /// Sub-batches the last `advance` was split into (1 when it fit).
    pub fn last_batches(&self) -> usize {
        self.last_batches
    }

    /// GPU seconds the last `advance` spent in `robots_step` passes, where
    /// the device has timestamp queries.
    pub fn kernel_seconds(&self) -> Option<f64> {
        self.kernel_seconds
    }

    /// Robots one sub-batch holds: what a storage binding of robot states
    /// and the device's memory allow.
    pub fn capacity(&self) -> usize {
        let by_binding = (self.max_binding / STATE_BYTES) / WG as u64 * WG as u64;
        by_binding.min(self.mem_slots.unwrap_or(u64::MAX)) as usize
    }

    /// The workgroups of a batch: per page, its robots sorted by genome (so
    /// a workgroup shares few genomes), cut into workgroups of at most
    /// `WORKGROUP_SIZE` robots and `GENOME_SLOTS` genomes, each sorted by
    /// scenario (so neighbouring robots read the same frame).
    fn workgroups(&self, scenarios: &[u32], robots: &[RobotState]) -> Vec<Workgroup> {
        let mut by_page: Vec<Vec<usize>> = vec![Vec::new(); self.pages.len()];
        for (i, &sc) in scenarios.iter().enumerate() {
            by_page[self.scen_page[sc as usize].0].push(i);
        }
        let mut out: Vec<Workgroup> = Vec::new();
        for (page, mut idx) in by_page.into_iter().enumerate() {
            idx.sort_by_key(|&i| (robots[i].genome, scenarios[i], i));
            let mut cur = Workgroup {
                page,
                robots: Vec::new(),
                genomes: Vec::new(),
            };
            for i in idx {
                let g = robots[i].genome;
                let new_genome = cur.genomes.last() != Some(&g);
                if cur.robots.len() == WG
                    || (new_genome && cur.genomes.len() == shaders::GENOME_SLOTS as usize)
                {
                    out.push(std::mem::replace(
                        &mut cur,
                        Workgroup {
                            page,
                            robots: Vec::new(),
                            genomes: Vec::new(),
                        },
                    ));
                }
                if cur.genomes.last() != Some(&g) {
                    cur.genomes.push(g);
                }
                cur.robots.push(i);
            }
            if !cur.robots.is_empty() {
                out.push(cur);
            }
        }
        for w in &mut out {
            w.robots.sort_by_key(|&i| (scenarios[i], i));
        }
        out
    }

    /// Cuts `wgs` into sub-batches of at most `slots` robot slots and
    /// `rows` genome rows each (and a dispatch grid the device allows).
    fn sub_batches(&self, wgs: &[Workgroup], slots: u64, rows: u64) -> Result<Vec<SubBatch>> {
        let max_dim = self.max_dim as u64;
        let max_wgs = (slots / WG as u64)
            .min((self.max_binding / 4) / (2 + WG as u64))
            .min(max_dim * max_dim);
        if max_wgs == 0 || rows < shaders::GENOME_SLOTS as u64 {
            return Err(Error::Gpu(format!(
                "a storage binding of {} bytes cannot hold one workgroup of robots ({} robot states, {} genome rows)",
                self.max_binding,
                WG,
                shaders::GENOME_SLOTS
            )));
        }
        let mut out = Vec::new();
        let mut start = 0;
        let mut used = 0u64;
        for (i, w) in wgs.iter().enumerate() {
            let n = w.genomes.len() as u64;
            if (i - start) as u64 == max_wgs || used + n > rows {
                out.push(SubBatch {
                    wgs: start..i,
                    rows: used,
                });
                start = i;
                used = 0;
            }
            used += n;
        }
        if start < wgs.len() {
            out.push(SubBatch {
                wgs: start..wgs.len(),
                rows: used,
            });
        }
        Ok(out)
    }

    /// Makes the batch buffers hold `slots` robot slots and `rows` genome
    /// rows (kept when they already do). `Ok(false)` when the device is out
    /// of memory for them.
    fn ensure_buffers(&mut self, slots: u64, rows: u64) -> Result<bool> {
        let plan_words = slots / WG as u64 * (2 + WG as u64);
        if let Some(b) = &self.bufs {
            if b.slots >= slots && b.rows >= rows && b.plan_words >= plan_words {
                return Ok(true);
            }
        }
        // grow to what is needed now and what was there (never shrink)
        let (slots, rows) = match &self.bufs {
            Some(b) => (slots.max(b.slots), rows.max(b.rows)),
            None => (slots, rows),
        };
        let plan_words = slots / WG as u64 * (2 + WG as u64);
        self.bufs = None;
        let ctx = self.ctx.clone();
        let storage = |label: &str, size: u64, extra: wgpu::BufferUsages| {
            ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size.max(16),
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST | extra,
                mapped_at_creation: false,
            })
        };
        let Some((robots, genomes, plan, readback)) =
            ctx.try_alloc("allocating the robot batch", || {
                (
                    storage("robots", slots * STATE_BYTES, wgpu::BufferUsages::COPY_SRC),
                    storage("genome rows", rows * ROW_BYTES, wgpu::BufferUsages::empty()),
                    storage("robot plan", plan_words * 4, wgpu::BufferUsages::empty()),
                    Readback::unscoped(&ctx, "robots staging", slots * STATE_BYTES),
                )
            })?
        else {
            return Ok(false);
        };
        let binds = ctx.scoped("binding the robot batch", || {
            let entry = |binding, resource| wgpu::BindGroupEntry { binding, resource };
            self.pages
                .iter()
                .map(|pg| {
                    ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                        label: Some("robots_step"),
                        layout: &self.layout,
                        entries: &[
                            entry(0, self.stat.as_entire_binding()),
                            entry(
                                1,
                                wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                                    buffer: &self.dispatch,
                                    offset: 0,
                                    size: std::num::NonZeroU64::new(
                                        std::mem::size_of::<RobotDispatch>() as u64,
                                    ),
                                }),
                            ),
                            entry(2, genomes.as_entire_binding()),
                            entry(3, plan.as_entire_binding()),
                            entry(4, robots.as_entire_binding()),
                            entry(5, pg.buf.as_entire_binding()),
                        ],
                    })
                })
                .collect()
        })?;
        self.bufs = Some(BatchBuffers {
            slots,
            rows,
            plan_words,
            robots,
            genomes,
            plan,
            readback,
            binds,
        });
        Ok(true)
    }

    /// Makes the dispatch uniform hold `n` slots and the timer `passes`
    /// passes (grown when needed; the bind groups follow the uniform).
    fn ensure_dispatch(&mut self, n: u64, passes: u32) -> Result<()> {
        if n > self.dispatch_slots {
            let ctx = self.ctx.clone();
            self.dispatch = ctx.scoped("allocating the robot kernel's uniforms", || {
                ctx.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("robot dispatches"),
                    size: n * self.align,
                    usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                })
            })?;
            self.dispatch_slots = n;
            // the bind groups name the old uniform buffer
            self.bufs = None;
        }
        if self.ctx.timestamps && self.timer.as_ref().is_none_or(|t| t.capacity() < passes) {
            self.timer = PassTimer::new(&self.ctx, passes);
        }
        Ok(())
    }

    /// Advances `robots` by steps `k0..k1`: robot i runs on scenario
    /// `scenarios[i]` with the weights `genomes[robots[i].genome]`.
    pub fn advance(
        &mut self,
        rs: &RobotStatic,
        genomes: &[&[f32]],
        scenarios: &[u32],
        robots: &mut [RobotState],
        k0: u32,
        k1: u32,
    ) -> Result<()> {
        self.last_batches = 0;
        self.kernel_seconds = None;
        if robots.is_empty() || k1 <= k0 {
            return Ok(());
        }
        let ctx = self.ctx.clone();
        if self.stat_now != Some(*rs) {
            ctx.queue
                .write_buffer(&self.stat, 0, bytemuck::bytes_of(rs));
            self.stat_now = Some(*rs);
        }
        let wgs = self.workgroups(scenarios, robots);
        let chunks: Vec<(u32, u32)> = (k0..k1)
            .step_by(CHUNK_STEPS as usize)
            .map(|a| (a, (a + CHUNK_STEPS).min(k1)))
            .collect();
        let rows_cap = self.max_binding / ROW_BYTES;
        // fit the batch buffers to the largest sub-batch, halving the robots
        // of a sub-batch while the device is out of memory
        let subs = loop {
            let subs = self.sub_batches(&wgs, self.capacity() as u64, rows_cap)?;
            let slots = subs.iter().map(|s| s.wgs.len() as u64).max().unwrap_or(1) * WG as u64;
            let rows = subs.iter().map(|s| s.rows).max().unwrap_or(1);
            // per sub-batch and chunk, one dispatch per page range
            let ranges = subs
                .iter()
                .map(|s| page_ranges(&wgs[s.wgs.clone()]).len() as u64)
                .max()
                .unwrap_or(1);
            self.ensure_dispatch(chunks.len() as u64 * ranges, chunks.len() as u32)?;
            if self.ensure_buffers(slots, rows)? {
                break subs;
            }
            if slots <= WG as u64 {
                return Err(Error::Gpu(
                    "the GPU is out of memory even for one workgroup of robots; use --backend cpu"
                        .into(),
                ));
            }
            self.mem_slots = Some((slots / 2).max(WG as u64) / WG as u64 * WG as u64);
        };
        self.last_batches = subs.len();
        let mut kernel = Some(0.0);
        for sub in &subs {
            let k = self.run_sub_batch(
                rs,
                genomes,
                scenarios,
                robots,
                &wgs[sub.wgs.clone()],
                &chunks,
            )?;
            kernel = kernel.zip(k).map(|(a, b)| a + b);
        }
        self.kernel_seconds = kernel;
        Ok(())
    }

    /// One sub-batch: upload, every chunk's dispatches, one download.
    fn run_sub_batch(
        &mut self,
        rs: &RobotStatic,
        genomes: &[&[f32]],
        scenarios: &[u32],
        robots: &mut [RobotState],
        wgs: &[Workgroup],
        chunks: &[(u32, u32)],
    ) -> Result<Option<f64>> {
        let _ = rs;
        let ctx = self.ctx.clone();
        let n_wg = wgs.len();
        let meta0 = 2 * n_wg;
        let mut genes: Vec<f32> = Vec::new();
        let mut plan = vec![shaders::NO_ROBOT; meta0 + n_wg * WG];
        let mut states = vec![RobotState::default(); n_wg * WG];
        for (w, wg) in wgs.iter().enumerate() {
            let row0 = (genes.len() / N_GENES) as u32;
            plan[2 * w] = row0;
            plan[2 * w + 1] = wg.genomes.len() as u32;
            for &g in &wg.genomes {
                genes.extend_from_slice(&genomes[g as usize][..N_GENES]);
            }
            for (lane, &i) in wg.robots.iter().enumerate() {
                let at = wg.genomes.iter().position(|&g| g == robots[i].genome);
                let row = row0 + at.unwrap_or(0) as u32;
                let slot = self.scen_page[scenarios[i] as usize].1;
                plan[meta0 + w * WG + lane] = (slot << shaders::ROW_BITS) | row;
                states[w * WG + lane] = robots[i];
            }
        }
        if genes.len() / N_GENES > shaders::ROW_MASK as usize {
            return Err(Error::Gpu("too many genome rows in one batch".into()));
        }
        // the dispatches: per chunk, one per page range of workgroups
        let ranges = page_ranges(wgs);
        let mut slot_bytes = vec![0u8; chunks.len() * ranges.len() * self.align as usize];
        for (ci, &(a, b)) in chunks.iter().enumerate() {
            for (ri, &(page, w0, w1)) in ranges.iter().enumerate() {
                let d = RobotDispatch {
                    k0: a,
                    k1: b,
                    wg0: w0 as u32,
                    wg_end: w1 as u32,
                    meta0: meta0 as u32,
                    slots: self.pages[page].slots,
                    ..Default::default()
                };
                let o = (ci * ranges.len() + ri) * self.align as usize;
                slot_bytes[o..o + std::mem::size_of::<RobotDispatch>()]
                    .copy_from_slice(bytemuck::bytes_of(&d));
            }
        }
        let grids = ranges
            .iter()
            .map(|&(_, w0, w1)| crate::gpu::grid_2d((w1 - w0) as u32, self.max_dim, "robots_step"))
            .collect::<Result<Vec<_>>>()?;
        let bufs = self.bufs.as_ref().expect("batch buffers");
        ctx.scoped("uploading the robot batch", || {
            ctx.queue
                .write_buffer(&bufs.genomes, 0, bytemuck::cast_slice(&genes));
            ctx.queue
                .write_buffer(&bufs.plan, 0, bytemuck::cast_slice(&plan));
            ctx.queue
                .write_buffer(&bufs.robots, 0, bytemuck::cast_slice(&states));
            ctx.queue.write_buffer(&self.dispatch, 0, &slot_bytes);
        })?;
        let timer = self.timer.as_ref();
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
                        timestamp_writes: timer.map(|t| t.writes(ci as u32)),
                    });
                    pass.set_pipeline(&self.pipeline);
                    for (ri, &(page, _, _)) in ranges.iter().enumerate() {
                        let off = [((ci * ranges.len() + ri) as u64 * self.align) as u32];
                        pass.set_bind_group(0, &bufs.binds[page], &off);
                        let (x, y) = grids[ri];
                        pass.dispatch_workgroups(x, y, 1);
                    }
                }
                ctx.queue.submit([enc.finish()]);
            })?;
        }
        let bytes = bufs
            .readback
            .read(&ctx, &bufs.robots, 0, (n_wg * WG) as u64 * STATE_BYTES)?;
        let done: &[RobotState] = bytemuck::cast_slice(&bytes);
        for (w, wg) in wgs.iter().enumerate() {
            for (lane, &i) in wg.robots.iter().enumerate() {
                robots[i] = done[w * WG + lane];
            }
        }
        Ok(match timer {
            Some(t) => Some(t.seconds_of(&ctx, chunks.len() as u32)?),
            None => None,
        })
    }
}

/// `(page, first workgroup, end)` of each run of one page's workgroups.
fn page_ranges(wgs: &[Workgroup]) -> Vec<(usize, usize, usize)> {
    let mut out: Vec<(usize, usize, usize)> = Vec::new();
    for (i, w) in wgs.iter().enumerate() {
        match out.last_mut() {
            Some((p, _, end)) if *p == w.page => *end = i + 1,
            _ => out.push((w.page, i, i + 1)),
        }
    }
    out
}

/// The largest page (the device's storage binding) and the size pages are
/// packed to (that, or the option's).
fn page_limit(ctx: &GpuContext, opt: StepOptions) -> (u64, u64) {
    let dev = ctx
        .limits
        .max_storage_buffer_binding_size
        .min(ctx.limits.max_buffer_size);
    (dev, opt.page_bytes.unwrap_or(dev))
}

fn scenarios_oom(bytes: u64) -> Error {
    Error::Gpu(format!(
        "the GPU is out of memory for a {bytes}-byte page of scenarios; use --backend cpu"
    ))
}
