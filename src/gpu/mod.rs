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
    Auto,
    Gpu,
    Cpu,
}

/// What the choice resolved to.
#[derive(Clone)]
pub enum Backend {
    Cpu,
    Gpu(Arc<GpuContext>),
}

impl Backend {
    /// Resolves a choice to a backend (opens the device for GPU).
    pub fn resolve(choice: BackendChoice) -> Result<Backend> {
        match choice {
            BackendChoice::Cpu => Ok(Backend::Cpu),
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
            Backend::Gpu(ctx) => ctx.describe(),
        }
    }

    /// Short name for file headers and bench rows.
    pub fn name(&self) -> &'static str {
        match self {
            Backend::Cpu => "cpu",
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

/// Every adapter wgpu can see (after `WGPU_BACKEND` and `GPUEVO_ADAPTER`).
pub fn list_adapters() -> Vec<wgpu::AdapterInfo> {
    let inst = instance();
    let filter = std::env::var("GPUEVO_ADAPTER")
        .ok()
        .map(|s| s.to_lowercase());
    pollster::block_on(inst.enumerate_adapters(wgpu::Backends::all()))
        .into_iter()
        .map(|a| a.get_info())
        .filter(|i| {
            filter
                .as_ref()
                .is_none_or(|f| i.name.to_lowercase().contains(f))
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
        Ok(GpuContext {
            adapter,
            device,
            queue,
            info,
            limits,
            timestamps: !features.is_empty(),
        })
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
        if let Some(e) = v.or(o) {
            return Err(Error::Gpu(format!("{what}: {e}")));
        }
        Ok(out)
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
            let module = self
                .device
                .create_shader_module(wgpu::ShaderModuleDescriptor {
                    label: Some(label),
                    source: wgpu::ShaderSource::Wgsl(source.into()),
                });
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
            .map_err(|e| Error::Gpu(format!("waiting for the device: {e}")))
    }

    /// Copies `size` bytes of `src` to the host (one staging buffer, one wait).
    pub fn download(&self, src: &wgpu::Buffer, size: u64) -> Result<Vec<u8>> {
        let staging = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("staging"),
            size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut enc = self.device.create_command_encoder(&Default::default());
        enc.copy_buffer_to_buffer(src, 0, &staging, 0, size);
        self.queue.submit([enc.finish()]);
        let (tx, rx) = std::sync::mpsc::channel();
        staging.slice(..).map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.wait()?;
        rx.recv()
            .map_err(|_| Error::Gpu("map callback lost".into()))?
            .map_err(|e| Error::Gpu(format!("mapping a buffer for download: {e}")))?;
        let view = staging
            .slice(..)
            .get_mapped_range()
            .map_err(|e| Error::Gpu(format!("reading a mapped buffer: {e}")))?;
        let out = view.to_vec();
        drop(view);
        staging.unmap();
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
        Some(PassTimer { set, resolve, n })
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
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        enc.resolve_query_set(&self.set, 0..2 * self.n, &self.resolve, 0);
        ctx.queue.submit([enc.finish()]);
        let raw = ctx.download(&self.resolve, 16 * self.n as u64)?;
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
