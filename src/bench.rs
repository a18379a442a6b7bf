//! Throughput measurements behind `gpuevo bench` (criterion benches in
//! `benches/` measure the same work): plume generation in frames/s and
//! cell-updates/s per backend. Times include the device wait.

use std::time::Instant;

use serde::Serialize;

use crate::config::Preset;
use crate::error::Result;
use crate::gpu::Backend;
use crate::plume::{self, PlumeModel};

#[derive(Clone, Debug, Serialize)]
pub struct BenchRow {
    pub bench: String,
    pub backend: String,
    pub adapter: String,
    pub preset: String,
    /// The plume model (`filaments` or `field`).
    pub model: String,
    pub frames: u32,
    pub seconds: f64,
    pub frames_per_s: f64,
    pub cell_updates_per_s: f64,
    /// CPU seconds (user + system, all threads) of this process during the
    /// measurement (Linux; null elsewhere): on a shared machine, frames per
    /// CPU-second vary much less with the load than frames per second.
    pub cpu_seconds: Option<f64>,
    /// Device seconds in the plume kernels' passes (GPU timestamp queries;
    /// null on the CPU or without timestamps).
    pub kernel_seconds: Option<f64>,
    /// The GPU raster kernel of the filament model: "all" (every slot per
    /// word) or "tile-cull"; null on the CPU (whose raster always bins
    /// filaments by tile) and for the field model.
    pub raster: Option<String>,
}

impl BenchRow {
    /// The row as `gpuevo bench` prints it.
    pub fn text(&self) -> String {
        let kernel = self
            .kernel_seconds
            .map(|k| format!("; kernels {k:.2} s"))
            .unwrap_or_default();
        format!(
            "plume   {:<9} {:<6} {:<55} {:>8.1} frames/s {:>10.3e} cell-updates/s ({} frames in {:.2} s, {} CPU-s{kernel}{})",
            self.model,
            self.backend,
            self.adapter,
            self.frames_per_s,
            self.cell_updates_per_s,
            self.frames,
            self.seconds,
            self.cpu_seconds.map_or("-".into(), |c| format!("{c:.2}")),
            self.raster.as_ref().map(|r| format!(", raster {r}")).unwrap_or_default()
        )
    }
}

/// Generates `frames` frames (after the preset's spin-up) of `preset` on
/// `backend` and reports the rate. Spin-up steps are included in the time.
pub fn plume_generation(
    backend: &Backend,
    preset: &Preset,
    frames: u32,
    seed: u64,
    raster: plume::gpu::Raster,
) -> Result<BenchRow> {
    let mut p = preset.plume.clone();
    p.frames = frames;
    let model = PlumeModel::from_params(&preset.name, &p, seed);
    let c0 = cpu_time();
    let t0 = Instant::now();
    let kernel_seconds = match backend {
        Backend::Cpu | Backend::CpuFma => {
            let s = plume::cpu::generate(&model, |_| {});
            std::hint::black_box(&s.conc);
            None
        }
        Backend::Gpu(ctx) => {
            let g = plume::gpu::generate_with(ctx, &model, raster, |_| {})?;
            ctx.wait()?;
            std::hint::black_box(&g.conc);
            g.kernel_seconds
        }
    };
    let secs = t0.elapsed().as_secs_f64();
    let cpu_seconds = cpu_since(c0);
    Ok(BenchRow {
        bench: "plume_generate".into(),
        backend: backend.name().into(),
        adapter: backend.describe(),
        preset: preset.name.clone(),
        model: preset.plume.model.to_string(),
        frames,
        seconds: secs,
        frames_per_s: frames as f64 / secs,
        cell_updates_per_s: frames as f64 * model.cells_per_frame() as f64 / secs,
        cpu_seconds,
        kernel_seconds,
        raster: match backend {
            _ if model.field.is_some() => None,
            Backend::Cpu | Backend::CpuFma => None,
            Backend::Gpu(_) => Some(
                match raster {
                    plume::gpu::Raster::All => "all",
                    plume::gpu::Raster::TileCull => "tile-cull",
                }
                .into(),
            ),
        },
    })
}

/// One row of the robot throughput bench (`gpuevo bench --json`).
#[derive(Clone, Debug, Serialize)]
pub struct RobotBenchRow {
    pub bench: String,
    pub backend: String,
    pub adapter: String,
    pub batch: usize,
    pub steps: u32,
    pub seconds: f64,
    pub robot_steps_per_s: f64,
    /// CPU seconds of this process during the measurement (all threads;
    /// Linux, null elsewhere) and the robot-steps per CPU-second they give
    /// (per core: on a shared machine it varies much less with the load).
    pub cpu_seconds: Option<f64>,
    pub robot_steps_per_cpu_s: Option<f64>,
    /// Device seconds inside the `robots_step` passes (GPU timestamp
    /// queries; null where the backend has none), and the rate they give.
    pub kernel_seconds: Option<f64>,
    pub kernel_robot_steps_per_s: Option<f64>,
    /// How the GPU kernel was built (weights variant, loop bounding,
    /// pipeline creation seconds); null on the CPU.
    pub kernel: Option<crate::eval::KernelInfo>,
}

impl RobotBenchRow {
    /// The row as `gpuevo bench` prints it (the scalar baseline's backend
    /// name is wider than the others').
    pub fn text(&self) -> String {
        let kernel = match (self.kernel_seconds, self.kernel_robot_steps_per_s) {
            (Some(k), Some(r)) => format!("; robots_step kernel {k:.3} s, {:.2} M/s", r / 1e6),
            _ => String::new(),
        };
        let per_cpu_s = self
            .robot_steps_per_cpu_s
            .map(|r| format!("; {:.2} M per CPU-second", r / 1e6))
            .unwrap_or_default();
        let (bw, aw) = if self.backend == "cpu-scalar" {
            (10, 51)
        } else {
            (6, 55)
        };
        format!(
            "robots  {:<bw$} {:<aw$} batch {:>7} {:>8.2} M robot-steps/s ({:.2} s{per_cpu_s}{kernel})",
            self.backend,
            self.adapter,
            self.batch,
            self.robot_steps_per_s / 1e6,
            self.seconds,
        )
    }
}

/// Robot-steps per second of `eval` on a batch of `batch` full-length runs:
/// random genomes, 2 runs per genome on each of the setup's scenarios (the
/// 30 x 6 pattern of evolution), random starts; the time includes the device
/// wait (evaluate downloads the final states).
pub fn robot_throughput(
    eval: &mut dyn crate::eval::Evaluator,
    backend: &str,
    batch: usize,
) -> Result<RobotBenchRow> {
    use crate::eval::{RunPlan, StartMode};
    let setup = eval.setup().clone();
    let ns = setup.scenarios.len() as u32;
    let per = (batch as u32).div_ceil(ns * 2).max(1);
    let genomes = crate::ctrnn::random_genomes(per as usize, 99);
    let scen: Vec<u32> = (0..ns).collect();
    let mut plan = RunPlan::build(7, per, &scen, 2, StartMode::Random, &setup.robot);
    plan.runs.truncate(batch);
    let c0 = cpu_time();
    let t0 = Instant::now();
    let res = eval.evaluate(&genomes, &plan)?;
    let secs = t0.elapsed().as_secs_f64();
    let cpu_seconds = cpu_since(c0);
    std::hint::black_box(res);
    let steps = setup.robot.steps;
    Ok(RobotBenchRow {
        bench: "robot_steps".into(),
        backend: backend.into(),
        adapter: eval.describe(),
        batch,
        steps,
        seconds: secs,
        robot_steps_per_s: batch as f64 * steps as f64 / secs,
        cpu_seconds,
        robot_steps_per_cpu_s: cpu_seconds
            .filter(|&c| c > 0.0)
            .map(|c| batch as f64 * steps as f64 / c),
        kernel_seconds: eval.kernel_seconds(),
        kernel_robot_steps_per_s: eval
            .kernel_seconds()
            .filter(|&k| k > 0.0)
            .map(|k| batch as f64 * steps as f64 / k),
        kernel: eval.kernel_info(),
    })
}

/// The CPU time (user + system, all threads) of this process so far, in
/// seconds (Linux; `None` elsewhere).
pub fn cpu_time() -> Option<f64> {
    #[cfg(target_os = "linux")]
    {
        let mut u = std::mem::MaybeUninit::<libc::rusage>::zeroed();
        // SAFETY: getrusage writes the struct it is given.
        let r = unsafe { libc::getrusage(libc::RUSAGE_SELF, u.as_mut_ptr()) };
        if r == 0 {
            // SAFETY: initialised by the successful call above.
            let u = unsafe { u.assume_init() };
            let t = |v: libc::timeval| v.tv_sec as f64 + v.tv_usec as f64 * 1e-6;
            return Some(t(u.ru_utime) + t(u.ru_stime));
        }
    }
    None
}

/// CPU seconds since `c0` (a [`cpu_time`]).
fn cpu_since(c0: Option<f64>) -> Option<f64> {
    Some(cpu_time()? - c0?)
}
