//! CPU backend: robots grouped by scenario into lane groups of 16; blocks of
//! up to 32 groups advance in lockstep, step by step (so the step's frame is
//! read by every group while it is in cache), each group stepped by the fast
//! path (`eval::fast::FastLanes`: explicit vectors, two 8-lane halves per
//! group, bit-identical to the kernel's CPU twin `robot::Lanes`). Blocks run
//! in parallel on all cores (rayon). On x86-64 with AVX2 the loop is compiled
//! with AVX2 intrinsics and picked at run time, elsewhere it runs the
//! portable 8-lane loops; FMA is deliberately not used, so results are
//! bit-identical on every CPU.

use rayon::prelude::*;

use super::fast::{step_groups, FastLanes};
use super::simd::{Pair, Portable, Simd};
use super::{EvalSetup, Evaluator, RunPlan};
use crate::ctrnn::Genome;
use crate::error::Result;
use crate::plume::Scenario;
use crate::robot::{RobotChunk, RobotState, RobotStatic};

/// Robots per lane group: two 8-lane vectors ([`Pair`]), so two groups' steps
/// overlap in the core.
pub const LANES: usize = 2 * super::simd::L;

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

/// Advances the robots `st` (lane groups of one scenario `s`; `gs` their
/// genomes) by steps `ch.k0..ch.k1` on the fast path (`eval::fast`), with
/// AVX2 when the CPU has it.
pub fn run_block(
    rs: &RobotStatic,
    ch: &RobotChunk,
    s: &Scenario,
    st: &mut [Vec<RobotState>],
    gs: &[Vec<&[f32]>],
) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            unsafe { run_block_avx2(rs, ch, s, st, gs) };
            return;
        }
    }
    run_block_v::<Pair<Portable>>(rs, ch, s, st, gs);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn run_block_avx2(
    rs: &RobotStatic,
    ch: &RobotChunk,
    s: &Scenario,
    st: &mut [Vec<RobotState>],
    gs: &[Vec<&[f32]>],
) {
    run_block_v::<Pair<super::simd::Avx2>>(rs, ch, s, st, gs)
}

/// `run_block` on lanes of type `V` (also used by the tests, with
/// [`Portable`] on any CPU).
#[inline(always)]
pub fn run_block_v<V: Simd>(
    rs: &RobotStatic,
    ch: &RobotChunk,
    s: &Scenario,
    st: &mut [Vec<RobotState>],
    gs: &[Vec<&[f32]>],
) {
    let mut lanes: Vec<FastLanes<V>> = st
        .iter()
        .zip(gs)
        .map(|(g, w)| FastLanes::load(g, w))
        .collect();
    step_groups(rs, ch.source(), s, &mut lanes, ch.k0, ch.k1);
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
