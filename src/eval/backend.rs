//! The evaluator of a resolved backend: the CPU fast path or the WGSL
//! kernel on the GPU.

use super::{cpu, gpu, EvalSetup, Evaluator};
use crate::error::Result;

/// Opens the evaluator for a resolved backend.
pub fn evaluator(backend: &crate::gpu::Backend, setup: EvalSetup) -> Result<Box<dyn Evaluator>> {
    Ok(match backend {
        crate::gpu::Backend::Cpu => Box::new(cpu::CpuEvaluator::new(setup)),
        crate::gpu::Backend::Gpu(ctx) => Box::new(gpu::GpuEvaluator::new(ctx.clone(), setup)?),
    })
}
