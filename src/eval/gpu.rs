//! GPU backend: an [`Evaluator`] over the `robots_step` kernel's driver
//! (`robot::gpu::RobotsStepGpu`). The scenarios are uploaded once
//! into pages and stay resident, and so do the batch buffers: an
//! evaluation uploads the genomes and the plan (each robot's genome row,
//! scenario and initial state), runs the whole time loop in bounded chunks
//! (one dispatch per page and chunk) and downloads the final states once;
//! costs are finished on the host (`EvalSetup::finalize`). It takes a whole
//! generation, post-evaluation or test at once ([`Evaluator::batch_runs`]:
//! what one storage binding of robot states holds) and splits a batch that
//! does not fit a binding or the device's memory.

use std::sync::Arc;

use super::{EvalSetup, Evaluator, RunPlan};
use crate::ctrnn::Genome;
use crate::error::Result;
use crate::gpu::shaders::Weights;
use crate::gpu::GpuContext;
use crate::robot::gpu::{RobotsStepGpu, StepOptions};
use crate::robot::RobotState;

pub use crate::robot::gpu::StepOptions as GpuOptions;

pub struct GpuEvaluator {
    ctx: Arc<GpuContext>,
    setup: EvalSetup,
    kernel: RobotsStepGpu,
}

impl GpuEvaluator {
    pub fn new(ctx: Arc<GpuContext>, setup: EvalSetup) -> Result<Self> {
        Self::with_options(ctx, setup, GpuOptions::default())
    }

    /// An evaluator with the kernel's options (the weights variant, a
    /// smaller scenario page) instead of the adapter's defaults.
    pub fn with_options(ctx: Arc<GpuContext>, setup: EvalSetup, opt: StepOptions) -> Result<Self> {
        let kernel = RobotsStepGpu::new(ctx.clone(), &setup.scenarios, opt)?;
        Ok(GpuEvaluator { ctx, setup, kernel })
    }

    /// An evaluator over scenarios generated on this device and still
    /// resident there (`plume::gpu::generate`): their frames are copied into
    /// the kernel's pages on the device, never travelling to the host and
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
        let kernel = RobotsStepGpu::from_resident(ctx.clone(), resident, GpuOptions::default())?;
        Ok(GpuEvaluator { ctx, setup, kernel })
    }

    /// Caps the bytes of each batch binding (robot states, genome rows,
    /// plan) below the device's limit: batches that need more are split
    /// (used by tests to exercise the split on any adapter).
    pub fn with_binding_limit(mut self, bytes: u64) -> Self {
        self.kernel.set_binding_limit(bytes);
        self
    }

    /// Sub-batches the last evaluation was split into (1 when it fit).
    pub fn last_batches(&self) -> usize {
        self.kernel.last_batches()
    }

    /// Where the kernel keeps the weights.
    pub fn weights(&self) -> Weights {
        self.kernel.weights()
    }

    /// Pages the scenarios occupy (dispatches per chunk of steps).
    pub fn pages(&self) -> usize {
        self.kernel.pages()
    }

    /// Advances `states` (plan order) by steps `k0..k1` on the GPU; robots
    /// are independent, so how the kernel groups and splits them changes no
    /// result (tested).
    pub fn advance(
        &mut self,
        genomes: &[Genome],
        plan: &RunPlan,
        states: &mut [RobotState],
        k0: u32,
        k1: u32,
    ) -> Result<()> {
        let rs = self.setup.robot_static();
        let genes: Vec<&[f32]> = genomes.iter().map(|g| g.genes()).collect();
        let scenarios: Vec<u32> = plan.runs.iter().map(|r| r.scenario).collect();
        self.kernel.advance(&rs, &genes, &scenarios, states, k0, k1)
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
        self.kernel.kernel_seconds()
    }

    fn batch_runs(&self) -> usize {
        self.kernel.capacity()
    }

    fn kernel_info(&self) -> Option<super::KernelInfo> {
        Some(super::KernelInfo {
            weights: self.kernel.weights().name().into(),
            loop_bounding: crate::gpu::force_loop_bounding(),
            pipeline_seconds: self.kernel.pipeline_seconds(),
        })
    }

    fn run_states(&mut self, genomes: &[Genome], plan: &RunPlan) -> Result<Vec<RobotState>> {
        self.setup.check_plan(genomes, plan)?;
        super::count_robot_steps(plan.runs.len() as u64 * self.setup.robot.steps as u64);
        let mut states = self.setup.initial_states(plan);
        self.advance(genomes, plan, &mut states, 0, self.setup.robot.steps)?;
        Ok(states)
    }
}
