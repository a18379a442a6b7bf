//! The evaluator of a resolved backend: the CPU fast path or the WGSL
//! kernel on the GPU; and a setup's scenarios from the cache, generated on
//! a backend where missing ([`EvalSetup::from_cache`]).

use std::path::Path;

use super::{cpu, gpu, EvalSetup, Evaluator};
use crate::config::{Preset, ScenarioSet};
use crate::error::Result;
use crate::plume::cache;

/// Opens the evaluator for a resolved backend.
pub fn evaluator(backend: &crate::gpu::Backend, setup: EvalSetup) -> Result<Box<dyn Evaluator>> {
    Ok(match backend {
        crate::gpu::Backend::Cpu => Box::new(cpu::CpuEvaluator::new(setup)),
        crate::gpu::Backend::CpuFma => {
            Box::new(cpu::CpuEvaluator::with_math(setup, cpu::Math::Fused))
        }
        crate::gpu::Backend::Gpu(ctx) => Box::new(gpu::GpuEvaluator::new(ctx.clone(), setup)?),
    })
}

impl EvalSetup {
    /// The setup of `preset` on its scenarios of `set`, read from the
    /// scenario cache in `cache_dir` (`plume::cache::default_dir()` for
    /// the default), where a missing one is generated on `backend` (with a
    /// line on stderr).
    pub fn from_cache(
        preset: &Preset,
        set: ScenarioSet,
        cache_dir: &Path,
        backend: &crate::gpu::Backend,
    ) -> Result<EvalSetup> {
        let seeds = preset.seeds(set);
        let scenarios = cache::load_all(cache_dir, preset, &seeds, backend, &mut |_, _, _| {})?;
        EvalSetup::new(preset, scenarios)
    }
}
