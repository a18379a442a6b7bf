//! CPU backend: robots grouped by scenario into lane groups of 8, each group
//! stepped through the whole run with `robot::Lanes::<8>` (genomes transposed
//! to `[gene][lane]`, so LLVM vectorises every loop over lanes). Groups run in
//! parallel on all cores (rayon). On x86-64 with AVX2 the same code is
//! compiled a second time with AVX2 enabled and picked at run time; FMA is
//! deliberately not enabled, so results are bit-identical on every x86 CPU.

use rayon::prelude::*;

use super::{EvalSetup, Evaluator, RunPlan};
use crate::ctrnn::Genome;
use crate::error::Result;
use crate::robot::{FrameView, Lanes, RobotState, RobotStatic};

pub const LANES: usize = 8;

pub struct CpuEvaluator {
    setup: EvalSetup,
}

impl CpuEvaluator {
    pub fn new(setup: EvalSetup) -> Self {
        CpuEvaluator { setup }
    }

    /// Advances `states` (robots of `plan`, in plan order) by steps `k0..k1`.
    pub fn advance(
        &self,
        genomes: &[Genome],
        plan: &RunPlan,
        states: &mut [RobotState],
        k0: u32,
        k1: u32,
    ) {
        let rs = self.setup.robot_static(states.len() as u32, plan.key);
        // group robot indices by scenario, then into lane groups
        let mut order: Vec<usize> = (0..states.len()).collect();
        order.sort_by_key(|&i| plan.runs[i].scenario);
        let mut groups: Vec<&[usize]> = Vec::new();
        let mut start = 0;
        while start < order.len() {
            let s = plan.runs[order[start]].scenario;
            let mut end = start;
            while end < order.len() && end - start < LANES && plan.runs[order[end]].scenario == s {
                end += 1;
            }
            groups.push(&order[start..end]);
            start = end;
        }
        let scen = &self.setup.scenarios;
        let snapshot: &[RobotState] = states;
        let done: Vec<(usize, Vec<RobotState>)> = groups
            .par_iter()
            .enumerate()
            .map(|(gi, idx)| {
                let mut st: Vec<RobotState> = idx.iter().map(|&i| snapshot[i]).collect();
                let gs: Vec<&[f32]> = st
                    .iter()
                    .map(|s| genomes[s.genome as usize].genes())
                    .collect();
                let scenario = &scen[plan.runs[idx[0]].scenario as usize];
                let mut rs_g = rs;
                rs_g.src_x = scenario.info.source[0];
                rs_g.src_y = scenario.info.source[1];
                run_group(&rs_g, scenario, &mut st, &gs, k0, k1);
                (gi, st)
            })
            .collect();
        for (gi, st) in done {
            for (&i, s) in groups[gi].iter().zip(st) {
                states[i] = s;
            }
        }
    }
}

fn run_group(
    rs: &RobotStatic,
    s: &crate::plume::Scenario,
    st: &mut [RobotState],
    gs: &[&[f32]],
    k0: u32,
    k1: u32,
) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            unsafe { run_group_avx2(rs, s, st, gs, k0, k1) };
            return;
        }
    }
    run_group_body(rs, s, st, gs, k0, k1);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn run_group_avx2(
    rs: &RobotStatic,
    s: &crate::plume::Scenario,
    st: &mut [RobotState],
    gs: &[&[f32]],
    k0: u32,
    k1: u32,
) {
    run_group_body(rs, s, st, gs, k0, k1)
}

#[inline(always)]
fn run_group_body(
    rs: &RobotStatic,
    s: &crate::plume::Scenario,
    st: &mut [RobotState],
    gs: &[&[f32]],
    k0: u32,
    k1: u32,
) {
    let mut lanes = Lanes::<LANES>::load(st, gs);
    for k in k0..k1 {
        let frame = FrameView {
            conc: s.frame(k),
            wind: s.wind_frame(k),
        };
        lanes.step(rs, frame, k);
    }
    lanes.store(st);
}

impl Evaluator for CpuEvaluator {
    fn describe(&self) -> String {
        format!(
            "cpu (native, {} threads, {LANES} lanes)",
            rayon::current_num_threads()
        )
    }

    fn setup(&self) -> &EvalSetup {
        &self.setup
    }

    fn run_states(&mut self, genomes: &[Genome], plan: &RunPlan) -> Result<Vec<RobotState>> {
        self.setup.check_plan(genomes, plan)?;
        let mut states = self.setup.initial_states(plan);
        self.advance(genomes, plan, &mut states, 0, self.setup.robot.steps);
        Ok(states)
    }
}
