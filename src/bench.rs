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
    pub frames: u32,
    pub seconds: f64,
    pub frames_per_s: f64,
    pub cell_updates_per_s: f64,
}

/// Generates `frames` frames (after the preset's spin-up) of `preset` on
/// `backend` and reports the rate. Spin-up steps are included in the time.
pub fn plume_generation(
    backend: &Backend,
    preset: &Preset,
    frames: u32,
    seed: u64,
) -> Result<BenchRow> {
    let mut p = preset.plume.clone();
    p.frames = frames;
    let model = PlumeModel::from_params(&preset.name, &p, seed);
    let t0 = Instant::now();
    match backend {
        Backend::Cpu => {
            let s = plume::cpu::generate(&model, |_| {});
            std::hint::black_box(&s.conc);
        }
        Backend::Gpu(ctx) => {
            let g = plume::gpu::generate(ctx, &model, |_| {})?;
            ctx.wait()?;
            std::hint::black_box(&g.conc);
        }
    }
    let secs = t0.elapsed().as_secs_f64();
    Ok(BenchRow {
        bench: "plume_generate".into(),
        backend: backend.name().into(),
        adapter: backend.describe(),
        preset: preset.name.clone(),
        frames,
        seconds: secs,
        frames_per_s: frames as f64 / secs,
        cell_updates_per_s: frames as f64 * model.cells_per_frame() as f64 / secs,
    })
}
