//! GPU backend: an [`Evaluator`] over the `robots_step` kernel's driver
//! (`robot::robots_step::RobotsStepGpu`). The scenarios are uploaded once
//! and stay resident; each evaluation sorts the robots by scenario (so each
//! scenario's robots are contiguous), uploads genomes and initial states,
//! runs the whole time loop in bounded chunks and downloads the final states
//! once; costs are finished on the host (`EvalSetup::finalize`).

use std::sync::Arc;

use super::{EvalSetup, Evaluator, RunPlan};
use crate::ctrnn::Genome;
use crate::error::Result;
use crate::gpu::GpuContext;
use crate::robot::robots_step::RobotsStepGpu;
use crate::robot::RobotState;

pub struct GpuEvaluator {
    ctx: Arc<GpuContext>,
    setup: EvalSetup,
    kernel: RobotsStepGpu,
}

impl GpuEvaluator {
    pub fn new(ctx: Arc<GpuContext>, setup: EvalSetup) -> Result<Self> {
        let kernel = RobotsStepGpu::new(ctx.clone(), setup.scenarios.clone())?;
        Ok(GpuEvaluator { ctx, setup, kernel })
    }

    /// Advances `states` (plan order) by steps `k0..k1` on the GPU.
    pub fn advance(
        &self,
        genomes: &[Genome],
        plan: &RunPlan,
        states: &mut [RobotState],
        k0: u32,
        k1: u32,
    ) -> Result<()> {
        let (order, by) = plan.by_scenario();
        let mut sorted: Vec<RobotState> = order.iter().map(|&i| states[i]).collect();
        let ranges: Vec<(usize, u32, u32)> = by
            .iter()
            .map(|&(sc, s0, c)| (sc as usize, s0 as u32, c as u32))
            .collect();
        let genes: Vec<f32> = genomes
            .iter()
            .flat_map(|g| g.genes().iter().copied())
            .collect();
        let rs = self.setup.robot_static();
        self.kernel
            .advance(&rs, &genes, &mut sorted, &ranges, k0, k1)?;
        for (pos, &i) in order.iter().enumerate() {
            states[i] = sorted[pos];
        }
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

    fn run_states(&mut self, genomes: &[Genome], plan: &RunPlan) -> Result<Vec<RobotState>> {
        self.setup.check_plan(genomes, plan)?;
        let mut states = self.setup.initial_states(plan);
        self.advance(genomes, plan, &mut states, 0, self.setup.robot.steps)?;
        Ok(states)
    }
}
