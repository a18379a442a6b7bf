//! The scalar single-thread backend: every robot stepped on its own
//! (`Lanes::<1>::robots_step`, the same CPU twin of the `robots_step`
//! kernel), one after the other on one thread: no lanes, no cache blocking,
//! no parallelism. It is the baseline `gpuevo bench` measures every speed-up
//! against, in the same run, and a reference the vectorised CPU backend must
//! match bit for bit (tested).

use super::{EvalSetup, Evaluator, RunPlan};
use crate::ctrnn::Genome;
use crate::error::Result;
use crate::robot::{FrameView, Lanes, RobotChunk, RobotState};

pub struct ScalarEvaluator {
    setup: EvalSetup,
}

impl ScalarEvaluator {
    pub fn new(setup: EvalSetup) -> Self {
        ScalarEvaluator { setup }
    }
}

impl Evaluator for ScalarEvaluator {
    fn describe(&self) -> String {
        "cpu scalar (1 thread, 1 lane)".into()
    }

    fn setup(&self) -> &EvalSetup {
        &self.setup
    }

    fn run_states(&mut self, genomes: &[Genome], plan: &RunPlan) -> Result<Vec<RobotState>> {
        self.setup.check_plan(genomes, plan)?;
        super::count_robot_steps(plan.runs.len() as u64 * self.setup.robot.steps as u64);
        let mut states = self.setup.initial_states(plan);
        let rs = self.setup.robot_static();
        let steps = self.setup.robot.steps;
        for (st, spec) in states.iter_mut().zip(&plan.runs) {
            let scen = &self.setup.scenarios[spec.scenario as usize];
            let ch = RobotChunk::new(0, steps, 0, 1, scen);
            let mut lane = Lanes::<1>::load(
                std::slice::from_ref(st),
                &[genomes[st.genome as usize].genes()],
            );
            for k in 0..steps {
                let frame = FrameView {
                    conc: scen.frame(k),
                    wind: scen.wind_frame(k),
                };
                lane.robots_step(&rs, &ch, frame, k);
            }
            lane.store(std::slice::from_mut(st));
        }
        Ok(states)
    }
}
