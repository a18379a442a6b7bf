//! CPU backend: robots grouped by scenario into lane groups of 8; blocks of
//! up to 32 groups advance in lockstep, step by step (so the step's frame
//! stays in L1 cache; the backend is otherwise bound by the random reads of
//! concentration and wind), each group stepped with `robot::Lanes::<8>::robots_step`, the CPU twin of
//! the `robots_step` kernel (genomes transposed
//! to `[gene][lane]`, so LLVM vectorises every loop over lanes). Groups run in
//! parallel on all cores (rayon). On x86-64 with AVX2 the same code is
//! compiled a second time with AVX2 enabled and picked at run time; FMA is
//! deliberately not enabled, so results are bit-identical on every x86 CPU.

use rayon::prelude::*;

use super::{EvalSetup, Evaluator, RunPlan};
use crate::ctrnn::Genome;
use crate::error::Result;
use crate::plume::Scenario;
use crate::robot::{FrameView, Lanes, RobotChunk, RobotState, RobotStatic};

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
        let rs = self.setup.robot_static();
        // robots of one scenario, in lane groups, in blocks of up to
        // BLOCK_GROUPS groups that advance in lockstep, step by step, so each
        // step's frame stays in L1 while every group of the block reads it
        let (order, ranges) = plan.by_scenario();
        let mut groups: Vec<&[usize]> = Vec::new();
        let mut blocks: Vec<std::ops::Range<usize>> = Vec::new();
        for &(_, start, count) in &ranges {
            let g0 = groups.len();
            groups.extend(order[start..start + count].chunks(LANES));
            for b in (g0..groups.len()).step_by(BLOCK_GROUPS) {
                blocks.push(b..(b + BLOCK_GROUPS).min(groups.len()));
            }
        }
        let blocks: Vec<&[&[usize]]> = blocks.into_iter().map(|r| &groups[r]).collect();
        let scen = &self.setup.scenarios;
        let snapshot: &[RobotState] = states;
        let done: Vec<Vec<(usize, RobotState)>> = blocks
            .par_iter()
            .map(|block| {
                let scenario = &scen[plan.runs[block[0][0]].scenario as usize];
                let ch = RobotChunk::new(k0, k1, 0, LANES as u32, scenario);
                let mut st: Vec<Vec<RobotState>> = block
                    .iter()
                    .map(|idx| idx.iter().map(|&i| snapshot[i]).collect())
                    .collect();
                let gs: Vec<Vec<&[f32]>> = st
                    .iter()
                    .map(|g| {
                        g.iter()
                            .map(|s| genomes[s.genome as usize].genes())
                            .collect()
                    })
                    .collect();
                run_block(&rs, &ch, scenario, &mut st, &gs);
                block
                    .iter()
                    .zip(st)
                    .flat_map(|(idx, g)| idx.iter().copied().zip(g))
                    .collect()
            })
            .collect();
        for (i, s) in done.into_iter().flatten() {
            states[i] = s;
        }
    }
}

/// Lane groups per cache block.
const BLOCK_GROUPS: usize = 32;

type Block<'a> = (&'a RobotStatic, &'a RobotChunk, &'a Scenario);

fn run_block(
    rs: &RobotStatic,
    ch: &RobotChunk,
    s: &Scenario,
    st: &mut [Vec<RobotState>],
    gs: &[Vec<&[f32]>],
) {
    let b: Block = (rs, ch, s);
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            unsafe { run_block_avx2(b, st, gs) };
            return;
        }
    }
    run_block_body(b, st, gs);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn run_block_avx2(b: Block, st: &mut [Vec<RobotState>], gs: &[Vec<&[f32]>]) {
    run_block_body(b, st, gs)
}

#[inline(always)]
fn run_block_body((rs, ch, s): Block, st: &mut [Vec<RobotState>], gs: &[Vec<&[f32]>]) {
    let mut lanes: Vec<Lanes<LANES>> = st
        .iter()
        .zip(gs)
        .map(|(g, w)| Lanes::<LANES>::load(g, w))
        .collect();
    for k in ch.k0..ch.k1 {
        let frame = FrameView {
            conc: s.frame(k),
            wind: s.wind_frame(k),
        };
        for l in lanes.iter_mut() {
            l.robots_step(rs, ch, frame, k);
        }
    }
    for (l, g) in lanes.iter().zip(st.iter_mut()) {
        l.store(g);
    }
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
