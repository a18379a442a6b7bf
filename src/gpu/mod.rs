//! GPU context: adapter selection (`--backend auto|gpu|cpu`), the device and
//! queue, WGSL assembly from `shaders/`, pipeline creation and error scopes
//! that turn validation errors into typed errors.
//!
//! Selection:
//! * `cpu`  — the native CPU path (all cores); no adapter is opened.
//! * `gpu`  — the best wgpu adapter, hardware first, software (llvmpipe,
//!   lavapipe) when nothing else exists; an error when there is none.
//! * `auto` — a hardware GPU if one exists, else the native CPU path (on a
//!   machine without a GPU the CPU path outruns a software rasteriser).
//!
//! `GPUEVO_BACKEND` sets the default choice; `GPUEVO_ADAPTER=substring`
//! restricts adapters by name; `WGPU_BACKEND=vulkan|gl|...` restricts wgpu's
//! backends (wgpu's own variable).

pub mod shaders;

use std::sync::Arc;

use crate::error::{Error, Result};

/// What to install where wgpu finds no adapter at all: Mesa's software
/// adapters, which run every kernel (and are what the GPU tests and
/// benches run on without a GPU).
pub const INSTALL_SOFTWARE_ADAPTER: &str = "Install a software adapter: \
    `apt-get install -y mesa-vulkan-drivers libvulkan1` (lavapipe, Vulkan) or \
    `apt-get install -y libegl1 libegl-mesa0 libgl1-mesa-dri` (llvmpipe, GL)";

/// What the user asked for.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum BackendChoice {
    /// The GPU when an adapter exists, else the CPU.
    Auto,
    /// The GPU (an error when no adapter is found).
    Gpu,
    /// The CPU fast path: the same bits as the WGSL kernel on a software
    /// adapter and on every CPU.
    Cpu,
    /// Opt-in: the CPU fast path with fused multiply-adds in the CTRNN
    /// (faster where the CPU has FMA; the same bits on every CPU, but not
    /// the exact path's: equal to it in distribution). Never the default.
    #[value(name = "cpu-fma")]
    #[serde(rename = "cpu-fma")]
    CpuFma,
}

/// What the choice resolved to.
#[derive(Clone)]
pub enum Backend {
    Cpu,
    /// The CPU with fused multiply-adds (`eval::cpu::Math::Fused`).
    CpuFma,
    Gpu(Arc<GpuContext>),
}

impl Backend {
    /// Resolves a choice to a backend (opens the device for GPU).
    pub fn resolve(choice: BackendChoice) -> Result<Backend> {
        match choice {
            BackendChoice::Cpu => Ok(Backend::Cpu),
            BackendChoice::CpuFma => Ok(Backend::CpuFma),
            BackendChoice::Gpu => Ok(Backend::Gpu(Arc::new(GpuContext::new(true)?))),
            BackendChoice::Auto => match GpuContext::new(false) {
                Ok(ctx) => Ok(Backend::Gpu(Arc::new(ctx))),
                Err(_) => Ok(Backend::Cpu),
            },
        }
    }

    /// One line naming the backend and adapter, for logs and reports.
    pub fn describe(&self) -> String {
        match self {
            Backend::Cpu => format!("cpu (native, {} threads)", rayon::current_num_threads()),
            Backend::CpuFma => format!(
                "cpu-fma (native, {} threads, fused multiply-adds)",
                rayon::current_num_threads()
            ),
            Backend::Gpu(ctx) => ctx.describe(),
        }
    }

    /// Short name for file headers and bench rows.
    pub fn name(&self) -> &'static str {
        match self {
            Backend::Cpu => "cpu",
            Backend::CpuFma => "cpu-fma",
            Backend::Gpu(_) => "gpu",
        }
    }
}

/// An open adapter, device and queue.
pub struct GpuContext {
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
    pub limits: wgpu::Limits,
    /// Whether the device records timestamps of compute passes
    /// (`wgpu::Features::TIMESTAMP_QUERY`, requested when the adapter has it).
    pub timestamps: bool,
    /// The first error the device reported outside an error scope, or its
    /// loss: every later wait returns it as `Error::Gpu` (wgpu's default
    /// handler would panic instead).
    failure: Arc<std::sync::Mutex<Option<String>>>,
}

fn instance() -> wgpu::Instance {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::all());
    wgpu::Instance::new(desc)
}

fn rank(t: wgpu::DeviceType) -> u32 {
    match t {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Other => 3,
        wgpu::DeviceType::Cpu => 4,
    }
}

fn backend_rank(b: wgpu::Backend) -> u32 {
    match b {
        wgpu::Backend::Vulkan | wgpu::Backend::Metal | wgpu::Backend::Dx12 => 0,
        _ => 1,
    }
}

/// An adapter as `gpuevo adapters` shows it: its description, the limits
/// that size a robot batch, and whether it has timestamp queries.
#[derive(Clone, Debug)]
pub struct AdapterSummary {
    pub info: wgpu::AdapterInfo,
    pub limits: wgpu::Limits,
    pub timestamps: bool,
}

impl AdapterSummary {
    /// The limits that bound a batch, one `name value` pair each.
    pub fn limit_lines(&self) -> Vec<(&'static str, String)> {
        let l = &self.limits;
        let mib = |b: u64| format!("{b} ({:.0} MiB)", b as f64 / (1u64 << 20) as f64);
        vec![
            (
                "max_storage_buffer_binding_size",
                mib(l.max_storage_buffer_binding_size),
            ),
            ("max_buffer_size", mib(l.max_buffer_size)),
            (
                "max_compute_workgroups_per_dimension",
                l.max_compute_workgroups_per_dimension.to_string(),
            ),
            (
                "max_compute_workgroup_storage_size",
                l.max_compute_workgroup_storage_size.to_string(),
            ),
            (
                "max_compute_invocations_per_workgroup",
                l.max_compute_invocations_per_workgroup.to_string(),
            ),
            (
                "max_storage_buffers_per_shader_stage",
                l.max_storage_buffers_per_shader_stage.to_string(),
            ),
            (
                "timestamp_query",
                if self.timestamps { "yes" } else { "no" }.to_string(),
            ),
        ]
    }
}

/// Every adapter wgpu can see (after `WGPU_BACKEND` and `GPUEVO_ADAPTER`).
pub fn list_adapters() -> Vec<AdapterSummary> {
    let inst = instance();
    let filter = std::env::var("GPUEVO_ADAPTER")
        .ok()
        .map(|s| s.to_lowercase());
    pollster::block_on(inst.enumerate_adapters(wgpu::Backends::all()))
        .into_iter()
        .map(|a| AdapterSummary {
            info: a.get_info(),
            limits: a.limits(),
            timestamps: a.features().contains(wgpu::Features::TIMESTAMP_QUERY),
        })
        .filter(|s| {
            filter
                .as_ref()
                .is_none_or(|f| s.info.name.to_lowercase().contains(f))
        })
        .collect()
}

impl GpuContext {
    /// Opens the best adapter. With `allow_software` false, CPU-type
    /// adapters (llvmpipe, lavapipe, WARP) are refused.
    pub fn new(allow_software: bool) -> Result<GpuContext> {
        let inst = instance();
        let filter = std::env::var("GPUEVO_ADAPTER")
            .ok()
            .map(|s| s.to_lowercase());
        let mut adapters: Vec<wgpu::Adapter> =
            pollster::block_on(inst.enumerate_adapters(wgpu::Backends::all()))
                .into_iter()
                .filter(|a| {
                    let i = a.get_info();
                    filter
                        .as_ref()
                        .is_none_or(|f| i.name.to_lowercase().contains(f))
                        && (allow_software || i.device_type != wgpu::DeviceType::Cpu)
                })
                .collect();
        adapters.sort_by_key(|a| {
            let i = a.get_info();
            (rank(i.device_type), backend_rank(i.backend))
        });
        let adapter = adapters.into_iter().next().ok_or_else(|| {
            if let Some(f) = &filter {
                let seen: Vec<String> =
                    pollster::block_on(inst.enumerate_adapters(wgpu::Backends::all()))
                        .into_iter()
                        .map(|a| {
                            let i = a.get_info();
                            format!("{} ({:?}, {:?})", i.name, i.backend, i.device_type)
                        })
                        .collect();
                return Error::Gpu(format!(
                    "no {}adapter's name contains GPUEVO_ADAPTER={f:?}; wgpu sees: {}. Unset GPUEVO_ADAPTER, change it, or use --backend cpu",
                    if allow_software { "" } else { "hardware " },
                    if seen.is_empty() { "none".to_string() } else { seen.join(", ") }
                ));
            }
            Error::Gpu(if allow_software {
                format!("no GPU adapter found (not even a software one). {INSTALL_SOFTWARE_ADAPTER}, or use --backend cpu")
            } else {
                "no hardware GPU adapter found".to_string()
            })
        })?;
        let info = adapter.get_info();
        let limits = adapter.limits();
        let features = adapter.features() & wgpu::Features::TIMESTAMP_QUERY;
        let desc = wgpu::DeviceDescriptor {
            label: Some("gpuevo"),
            required_features: features,
            required_limits: limits.clone(),
            ..Default::default()
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&desc))
            .map_err(|e| Error::Gpu(format!("could not open device on {}: {e}", info.name)))?;
        let failure: Arc<std::sync::Mutex<Option<String>>> = Default::default();
        let f = failure.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            let what = match &e {
                wgpu::Error::OutOfMemory { .. } => "the GPU ran out of memory",
                _ => "the GPU reported an error",
            };
            f.lock()
                .unwrap_or_else(|p| p.into_inner())
                .get_or_insert(format!("{what}: {e}"));
        }));
        let f = failure.clone();
        device.set_device_lost_callback(move |reason, msg| {
            // a device dropped at the end of a run is not a failure
            if reason != wgpu::DeviceLostReason::Destroyed {
                f.lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .get_or_insert(format!("the GPU device was lost ({reason:?}): {msg}"));
            }
        });
        Ok(GpuContext {
            adapter,
            device,
            queue,
            info,
            limits,
            timestamps: !features.is_empty(),
            failure,
        })
    }

    /// `Err` once the device was lost or reported an error outside an
    /// error scope (out of memory in a submission, say).
    pub fn check_alive(&self) -> Result<()> {
        match self
            .failure
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .as_ref()
        {
            Some(m) => Err(Error::Gpu(m.clone())),
            None => Ok(()),
        }
    }

    /// The workgroup counts `(x, y)` of a 1-D range of `groups` workgroups
    /// within the device's `max_compute_workgroups_per_dimension` (see
    /// [`grid_2d`]).
    pub fn workgroups_2d(&self, groups: u32, what: &str) -> Result<(u32, u32)> {
        grid_2d(
            groups,
            self.limits.max_compute_workgroups_per_dimension,
            what,
        )
    }

    /// `groups` workgroups of a kernel that numbers them in x only, checked
    /// against `max_compute_workgroups_per_dimension`.
    pub fn workgroups_1d(&self, groups: u64, what: &str) -> Result<u32> {
        let max = self.limits.max_compute_workgroups_per_dimension as u64;
        if groups > max {
            return Err(Error::Gpu(format!(
                "{what}: {groups} workgroups exceed the adapter's limit of {max} per dimension"
            )));
        }
        Ok(groups as u32)
    }

    pub fn describe(&self) -> String {
        format!(
            "gpu: {} ({:?}, {:?})",
            self.info.name, self.info.backend, self.info.device_type
        )
    }

    pub fn is_software(&self) -> bool {
        self.info.device_type == wgpu::DeviceType::Cpu
    }

    /// Runs `f` inside validation and out-of-memory error scopes; any error
    /// the device reports becomes `Error::Gpu` naming `what`.
    pub fn scoped<T>(&self, what: &str, f: impl FnOnce() -> T) -> Result<T> {
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let val = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let out = f();
        let v = pollster::block_on(val.pop());
        let o = pollster::block_on(oom.pop());
        if let Some(e) = v {
            return Err(Error::Gpu(format!("{what}: {e}")));
        }
        if let Some(e) = o {
            return Err(Error::Gpu(format!(
                "{what}: the GPU ran out of memory: {e}"
            )));
        }
        self.check_alive()?;
        Ok(out)
    }

    /// [`GpuContext::scoped`] for allocations: `Ok(None)` when the device
    /// is out of memory (the caller may try a smaller size), `Err` for any
    /// other error.
    pub fn try_alloc<T>(&self, what: &str, f: impl FnOnce() -> T) -> Result<Option<T>> {
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let val = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let out = f();
        let v = pollster::block_on(val.pop());
        let o = pollster::block_on(oom.pop());
        if let Some(e) = v {
            return Err(Error::Gpu(format!("{what}: {e}")));
        }
        self.check_alive()?;
        Ok(if o.is_some() { None } else { Some(out) })
    }

    /// Compiles a kernel assembled from WGSL parts into a compute pipeline
    /// with an explicit bind group layout.
    pub fn pipeline(
        &self,
        label: &str,
        source: &str,
        entry: &str,
        layout: &wgpu::BindGroupLayout,
    ) -> Result<wgpu::ComputePipeline> {
        self.pipeline_groups(label, source, entry, &[layout])
    }

    /// [`GpuContext::pipeline`] with one bind group layout per group.
    pub fn pipeline_groups(
        &self,
        label: &str,
        source: &str,
        entry: &str,
        layouts: &[&wgpu::BindGroupLayout],
    ) -> Result<wgpu::ComputePipeline> {
        let layouts: Vec<Option<&wgpu::BindGroupLayout>> =
            layouts.iter().map(|l| Some(*l)).collect();
        self.scoped(&format!("compiling kernel {label}"), || {
            let desc = wgpu::ShaderModuleDescriptor {
                label: Some(label),
                source: wgpu::ShaderSource::Wgsl(source.into()),
            };
            let module = if force_loop_bounding() {
                self.device.create_shader_module(desc)
            } else {
                // SAFETY: every loop of every kernel is bounded (a `for`
                // over a constant or a uniform count with a constant
                // positive step, checked for every kernel by the test
                // `every_kernel_loop_is_bounded`), which is the one
                // obligation of turning off naga's forced loop bounding;
                // bounds checks and every other runtime check stay on.
                unsafe {
                    self.device.create_shader_module_trusted(
                        desc,
                        wgpu::ShaderRuntimeChecks {
                            force_loop_bounding: false,
                            ..wgpu::ShaderRuntimeChecks::checked()
                        },
                    )
                }
            };
            let pl = self
                .device
                .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                    label: Some(label),
                    bind_group_layouts: &layouts,
                    immediate_size: 0,
                });
            self.device
                .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(label),
                    layout: Some(&pl),
                    module: &module,
                    entry_point: Some(entry),
                    compilation_options: Default::default(),
                    cache: None,
                })
        })
    }

    /// Waits for all submitted work.
    pub fn wait(&self) -> Result<()> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(|e| Error::Gpu(format!("waiting for the device: {e}")))?;
        self.check_alive()
    }

    /// Copies `size` bytes of `src` to the host (one staging buffer, one wait).
    pub fn download(&self, src: &wgpu::Buffer, size: u64) -> Result<Vec<u8>> {
        Readback::new(self, "staging", size)?.read(self, src, 0, size)
    }
}

/// The workgroup counts `(x, y)` of a 1-D range of `groups` workgroups with
/// at most `max` per dimension: `(groups, 1)` when it fits, else a 2-D grid
/// of at least `groups` workgroups (the kernel numbers them `y * x_count +
/// x` and skips the excess). An error names `what` when even a square grid
/// cannot hold it.
pub fn grid_2d(groups: u32, max: u32, what: &str) -> Result<(u32, u32)> {
    let max = max.max(1);
    if groups <= max {
        return Ok((groups.max(1), 1));
    }
    let y = groups.div_ceil(max);
    if y > max {
        return Err(Error::Gpu(format!(
            "{what}: {groups} workgroups exceed a {max} x {max} grid"
        )));
    }
    Ok((max, y))
}

/// Whether kernels are compiled with naga's forced loop bounding (wgpu's
/// safe `create_shader_module`): only when `GPUEVO_FORCE_LOOP_BOUNDING=1`,
/// to measure what it costs (`docs/PERFORMANCE.md`). By default the
/// modules are created with `create_shader_module_trusted`, every check
/// but the loop bounding on: on llvmpipe the robot kernel's unrolled
/// CTRNN then compiles faster (the loops of every kernel are bounded).
pub fn force_loop_bounding() -> bool {
    std::env::var("GPUEVO_FORCE_LOOP_BOUNDING").is_ok_and(|v| v == "1")
}

/// A staging buffer for downloads, made once and reused (mapped, read,
/// unmapped per download).
pub struct Readback {
    buf: wgpu::Buffer,
    size: u64,
}

impl Readback {
    pub fn new(ctx: &GpuContext, label: &str, size: u64) -> Result<Readback> {
        ctx.scoped("allocating a download buffer", || {
            Readback::unscoped(ctx, label, size)
        })
    }

    /// [`Readback::new`] inside the caller's error scope (an allocation
    /// that may fail for memory: see [`GpuContext::try_alloc`]).
    pub fn unscoped(ctx: &GpuContext, label: &str, size: u64) -> Readback {
        let size = size.max(4).next_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT);
        let buf = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Readback { buf, size }
    }

    pub fn size(&self) -> u64 {
        self.size
    }

    /// Copies bytes `offset..offset + size` of `src` to the host: one
    /// copy, one wait.
    pub fn read(
        &self,
        ctx: &GpuContext,
        src: &wgpu::Buffer,
        offset: u64,
        size: u64,
    ) -> Result<Vec<u8>> {
        if offset + size > src.size() || size > self.size {
            return Err(Error::Gpu(format!(
                "internal: a download of {size} bytes at {offset} from a {}-byte buffer through a {}-byte staging buffer",
                src.size(),
                self.size
            )));
        }
        if size == 0 {
            return Ok(Vec::new());
        }
        let copy = size
            .next_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT)
            .min(self.size);
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        enc.copy_buffer_to_buffer(src, offset, &self.buf, 0, copy);
        ctx.queue.submit([enc.finish()]);
        let slice = self.buf.slice(..copy);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        ctx.wait()?;
        rx.recv()
            .map_err(|_| Error::Gpu("map callback lost".into()))?
            .map_err(|e| Error::Gpu(format!("mapping a buffer for download: {e}")))?;
        let view = slice
            .get_mapped_range()
            .map_err(|e| Error::Gpu(format!("reading a mapped buffer: {e}")))?;
        let out = view[..size as usize].to_vec();
        drop(view);
        self.buf.unmap();
        Ok(out)
    }
}

/// GPU time of up to `n` compute passes, from timestamp queries: give each
/// pass `writes(i)`, then `seconds` resolves all of them with one download
/// after the work (never inside a step loop). `PassTimer::new` is `None`
/// where the device has no timestamp queries.
pub struct PassTimer {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    readback: Readback,
    n: u32,
}

impl PassTimer {
    pub fn new(ctx: &GpuContext, n: u32) -> Option<PassTimer> {
        // wgpu caps a query set at 4096 queries
        if !ctx.timestamps || n == 0 || 2 * n > 4096 {
            return None;
        }
        let set = ctx.device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("pass timestamps"),
            ty: wgpu::QueryType::Timestamp,
            count: 2 * n,
        });
        let resolve = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("timestamps"),
            size: 16 * n as u64,
            usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let readback = Readback::new(ctx, "timestamps staging", 16 * n as u64).ok()?;
        Some(PassTimer {
            set,
            resolve,
            readback,
            n,
        })
    }

    /// How many passes it can time.
    pub fn capacity(&self) -> u32 {
        self.n
    }

    /// The timestamp writes of pass `i` (begin and end).
    pub fn writes(&self, i: u32) -> wgpu::ComputePassTimestampWrites<'_> {
        wgpu::ComputePassTimestampWrites {
            query_set: &self.set,
            beginning_of_pass_write_index: Some(2 * i),
            end_of_pass_write_index: Some(2 * i + 1),
        }
    }

    /// Total GPU seconds of the `n` passes (after they were submitted).
    pub fn seconds(&self, ctx: &GpuContext) -> Result<f64> {
        self.seconds_of(ctx, self.n)
    }

    /// Total GPU seconds of passes `0..used` (after they were submitted);
    /// the timer is reused for the next batch of passes.
    pub fn seconds_of(&self, ctx: &GpuContext, used: u32) -> Result<f64> {
        let used = used.min(self.n);
        if used == 0 {
            return Ok(0.0);
        }
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        enc.resolve_query_set(&self.set, 0..2 * used, &self.resolve, 0);
        ctx.queue.submit([enc.finish()]);
        let raw = self
            .readback
            .read(ctx, &self.resolve, 0, 16 * used as u64)?;
        let ticks: &[u64] = bytemuck::cast_slice(&raw);
        let period = ctx.queue.get_timestamp_period() as f64;
        Ok(ticks
            .chunks(2)
            .map(|p| p[1].saturating_sub(p[0]) as f64 * period * 1e-9)
            .sum())
    }
}

/// Storage/uniform binding layout entry for compute shaders.
pub fn layout_entry(
    binding: u32,
    ty: wgpu::BufferBindingType,
    dynamic: bool,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: dynamic,
            min_binding_size: None,
        },
        count: None,
    }
}
