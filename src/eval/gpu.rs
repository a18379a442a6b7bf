//! GPU backend: an [`Evaluator`] over the `robots_step` kernel's driver
//! (`robot::robots_step::RobotsStepGpu`). The scenarios are uploaded once
//! and stay resident; each evaluation sorts the robots by scenario (so each
//! scenario's robots are contiguous), uploads genomes and initial states,
//! runs the whole time loop in bounded chunks and downloads the final states
//! once; costs are finished on the host (`EvalSetup::finalize`).

use std::sync::Arc;

use super::{EvalSetup, Evaluator, RunPlan};
use crate::ctrnn::{Genome, N_GENES};
use crate::error::Result;
use crate::gpu::GpuContext;
use crate::robot::robots_step::RobotsStepGpu;
use crate::robot::RobotState;

pub struct GpuEvaluator {
    ctx: Arc<GpuContext>,
    setup: EvalSetup,
    kernel: RobotsStepGpu,
    /// Largest storage binding a batch may use (the device's limit, or a
    /// smaller one set by [`GpuEvaluator::with_binding_limit`]).
    max_binding: u64,
    /// Sub-batches the last `advance` needed.
    last_batches: usize,
    /// Kernel seconds of the last `advance` (all sub-batches).
    last_kernel: Option<f64>,
}

impl GpuEvaluator {
    pub fn new(ctx: Arc<GpuContext>, setup: EvalSetup) -> Result<Self> {
        let kernel = RobotsStepGpu::new(ctx.clone(), setup.scenarios.clone())?;
        Ok(Self::with_kernel(ctx, setup, kernel))
    }

    /// An evaluator over scenarios generated on this device and still
    /// resident there (`plume::gpu::generate`): the robot kernel binds their
    /// frame buffers directly, so the frames never travel to the host and
    /// back. Its `setup()` describes the scenarios but holds no frames (a CPU
    /// evaluator needs `GpuScenario::download`).
    pub fn from_resident(
        ctx: Arc<GpuContext>,
        preset: &crate::config::Preset,
        resident: Vec<crate::plume::gpu::GpuScenario>,
    ) -> Result<Self> {
        let described = resident
            .iter()
            .map(|s| crate::plume::Scenario::described(s.info.clone()))
            .collect();
        let setup = EvalSetup::new(preset, described)?;
        let kernel = RobotsStepGpu::from_resident(ctx.clone(), resident)?;
        Ok(Self::with_kernel(ctx, setup, kernel))
    }

    fn with_kernel(ctx: Arc<GpuContext>, setup: EvalSetup, kernel: RobotsStepGpu) -> Self {
        let max_binding = ctx
            .limits
            .max_storage_buffer_binding_size
            .min(ctx.limits.max_buffer_size);
        GpuEvaluator {
            ctx,
            setup,
            kernel,
            max_binding,
            last_batches: 0,
            last_kernel: None,
        }
    }

    /// Caps the bytes of each storage binding (robot states, genomes) below
    /// the device's limit: batches that need more are split (used by tests
    /// to exercise the split on any adapter).
    pub fn with_binding_limit(mut self, bytes: u64) -> Self {
        self.max_binding = self.max_binding.min(bytes);
        self
    }

    /// Sub-batches the last evaluation was split into (1 when it fit).
    pub fn last_batches(&self) -> usize {
        self.last_batches
    }

    /// Advances `states` (plan order) by steps `k0..k1` on the GPU. Robots
    /// are sorted by scenario and cut into sub-batches whose robot states and
    /// genomes each fit one storage binding (a million robots with their own
    /// genomes need ~230 MB, more than many devices bind at once); robots are
    /// independent, so the split changes no result (tested).
    pub fn advance(
        &mut self,
        genomes: &[Genome],
        plan: &RunPlan,
        states: &mut [RobotState],
        k0: u32,
        k1: u32,
    ) -> Result<()> {
        let (order, by) = plan.by_scenario();
        let state_bytes = std::mem::size_of::<RobotState>() as u64;
        let genome_bytes = (N_GENES * 4) as u64;
        let per_batch = (self.max_binding / state_bytes.max(genome_bytes)).max(1) as usize;
        let rs = self.setup.robot_static();
        // cut each scenario's range into pieces of at most per_batch robots,
        // then pack pieces into batches of at most per_batch robots
        let mut batches: Vec<Vec<(usize, usize, usize)>> = vec![Vec::new()];
        let mut fill = 0usize;
        for &(sc, s0, c) in &by {
            let mut start = s0;
            while start < s0 + c {
                if fill == per_batch {
                    batches.push(Vec::new());
                    fill = 0;
                }
                let n = (s0 + c - start).min(per_batch - fill);
                batches.last_mut().unwrap().push((sc as usize, start, n));
                fill += n;
                start += n;
            }
        }
        self.last_batches = batches.len();
        let mut kernel = Some(0.0);
        for pieces in batches.iter().filter(|b| !b.is_empty()) {
            // this batch's robots, their genomes renumbered compactly
            let mut local: Vec<RobotState> = Vec::new();
            let mut ranges: Vec<(usize, u32, u32)> = Vec::new();
            let mut remap = std::collections::HashMap::new();
            let mut genes: Vec<f32> = Vec::new();
            let mut originals: Vec<u32> = Vec::new();
            for &(sc, start, n) in pieces {
                ranges.push((sc, local.len() as u32, n as u32));
                for &i in &order[start..start + n] {
                    let mut s = states[i];
                    originals.push(s.genome);
                    let next = remap.len() as u32;
                    let g = *remap.entry(s.genome).or_insert_with(|| {
                        genes.extend_from_slice(genomes[s.genome as usize].genes());
                        next
                    });
                    s.genome = g;
                    local.push(s);
                }
            }
            self.kernel
                .advance(&rs, &genes, &mut local, &ranges, k0, k1)?;
            kernel = kernel.zip(self.kernel.kernel_seconds()).map(|(a, b)| a + b);
            let mut pos = 0;
            for &(_, start, n) in pieces {
                for &i in &order[start..start + n] {
                    states[i] = local[pos];
                    states[i].genome = originals[pos];
                    pos += 1;
                }
            }
        }
        self.last_kernel = kernel;
        Ok(())
    }
}

impl Evaluator for GpuEvaluator {
    fn describe(&self) -> String {
        self.ctx.describe()
    }

    fn setup(&self) -> &EvalSetup {
        &self.setup
    }

    fn kernel_seconds(&self) -> Option<f64> {
        self.last_kernel
    }

    fn run_states(&mut self, genomes: &[Genome], plan: &RunPlan) -> Result<Vec<RobotState>> {
        self.setup.check_plan(genomes, plan)?;
        let mut states = self.setup.initial_states(plan);
        self.advance(genomes, plan, &mut states, 0, self.setup.robot.steps)?;
        Ok(states)
    }
}
