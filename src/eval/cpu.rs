//! CPU backend: robots grouped by scenario into lane groups of 16; blocks of
//! up to 32 groups advance in lockstep, step by step (so the step's frame is
//! read by every group while it is in cache), each group stepped by the fast
//! path (`eval::fast::FastLanes`: explicit vectors, two 8-lane halves per
//! group, bit-identical to the kernel's CPU twin `robot::Lanes`). Blocks run
//! in parallel on all cores (rayon). On x86-64 with AVX2 the loop is compiled
//! with AVX2 intrinsics and picked at run time, elsewhere it runs the
//! portable 8-lane loops; FMA is not used ([`Math::Exact`]), so results
//! are bit-identical on every CPU and to the CPU twin and the WGSL kernel.
//! The opt-in [`Math::Fused`] (`--backend cpu-fma`) fuses the CTRNN's
//! multiply-adds (one rounding each: `vfmadd` where the CPU has AVX2 and
//! FMA, `f32::mul_add` elsewhere, the same bits on every CPU); its results
//! are statistically the exact path's, not bit for bit
//! (`tests/it/robot_parity.rs::fused_runs_agree_statistically`).

use rayon::prelude::*;

use super::fast::{step_groups, FastLanes};
use super::frames::TiledFrames;
use super::simd::{Fused, Pair, Portable, Simd};
use super::{EvalSetup, Evaluator, RunPlan};
use crate::ctrnn::Genome;
use crate::error::Result;
use crate::robot::{RobotChunk, RobotState, RobotStatic};

/// Robots per lane group: two 8-lane vectors ([`Pair`]), so two groups' steps
/// overlap in the core.
pub const LANES: usize = 2 * super::simd::L;

/// How the CPU fast path rounds the CTRNN's multiply-adds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Math {
    /// A product, then a sum, each rounded: the bits of the CPU twin
    /// (`robot::Lanes`) and of the WGSL kernel on a software adapter.
    Exact,
    /// Fused multiply-adds in the CTRNN's sums and tanh (one rounding):
    /// faster where the CPU has FMA; equal to the exact path in
    /// distribution, not bit for bit.
    Fused,
}

pub struct CpuEvaluator {
    setup: EvalSetup,
    math: Math,
    /// The scenarios' frames tiled for the fast path (`eval::frames`,
    /// `EvalSetup::tiled`), made on the first evaluation.
    tiled: std::sync::OnceLock<std::sync::Arc<Vec<TiledFrames>>>,
}

impl CpuEvaluator {
    /// The evaluator of `setup`; tiles its scenarios' frames now (as the
    /// GPU evaluator uploads them when it is made).
    pub fn new(setup: EvalSetup) -> Self {
        Self::with_math(setup, Math::Exact)
    }

    /// [`CpuEvaluator::new`] with the multiply-adds rounded as `math` says.
    pub fn with_math(setup: EvalSetup, math: Math) -> Self {
        let ev = CpuEvaluator {
            setup,
            math,
            tiled: std::sync::OnceLock::new(),
        };
        if ev.setup.scenarios.iter().all(|s| !s.conc.is_empty()) {
            ev.tiled();
        }
        ev
    }

    /// The tiled frames of every scenario.
    pub fn tiled(&self) -> &[TiledFrames] {
        self.tiled.get_or_init(|| self.setup.tiled())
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
        let (setup, tiled) = (&self.setup, self.tiled());
        advance(setup, tiled, &rs, self.math, genomes, plan, states, k0, k1);
    }
}

/// [`CpuEvaluator::advance`] with the frames `tiled` of `setup`'s scenarios
/// and the batch constants `rs` (the setup's, or with another border: the
/// runner's infinite world), its multiply-adds rounded as `math` says.
#[allow(clippy::too_many_arguments)]
pub fn advance(
    setup: &EvalSetup,
    tiled: &[TiledFrames],
    rs: &RobotStatic,
    math: Math,
    genomes: &[Genome],
    plan: &RunPlan,
    states: &mut [RobotState],
    k0: u32,
    k1: u32,
) {
    let rs = *rs;
    for_blocks(plan, states, |si, _, st| {
        let ch = RobotChunk::new(k0, k1, 0, LANES as u32, &setup.scenarios[si]);
        let gs = group_genes(genomes, st);
        run_block(&rs, &ch, &tiled[si], math, st, &gs);
    });
}

/// The genes of every robot of the lane groups `st` (each robot's
/// `genome` indexes `genomes`), as [`run_block`] takes them.
pub fn group_genes<'a>(genomes: &'a [Genome], st: &[Vec<RobotState>]) -> Vec<Vec<&'a [f32]>> {
    st.iter()
        .map(|g| {
            g.iter()
                .map(|s| genomes[s.genome as usize].genes())
                .collect()
        })
        .collect()
}

/// Runs `f` on every lane block of `plan`'s runs ([`lane_blocks`]) in
/// parallel on all cores: `f(scenario, groups, states)` gets the block's
/// scenario index, its groups' run indices (into `plan.runs` and
/// `states`) and their states, gathered from `states` before and
/// scattered back into it after.
pub fn for_blocks<F>(plan: &RunPlan, states: &mut [RobotState], f: F)
where
    F: Fn(usize, &[&[usize]], &mut [Vec<RobotState>]) + Sync,
{
    let (order, ranges) = plan.by_scenario();
    let blocks = lane_blocks(&order, &ranges, rayon::current_num_threads());
    let snapshot: &[RobotState] = states;
    let done: Vec<Vec<(usize, RobotState)>> = blocks
        .par_iter()
        .with_max_len(1)
        .map(|block| {
            let si = plan.runs[block[0][0]].scenario as usize;
            let mut st: Vec<Vec<RobotState>> = block
                .iter()
                .map(|idx| idx.iter().map(|&i| snapshot[i]).collect())
                .collect();
            f(si, block, &mut st);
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

/// The runs `order` (by scenario: `ranges` holds each scenario's
/// `(scenario, start, count)` in it, as `RunPlan::by_scenario` gives them)
/// in lane groups of [`LANES`] runs of one scenario, in blocks of up to
/// [`BLOCK_GROUPS`] groups that advance in lockstep, step by step (so each
/// step's frame is read by every group of the block while it is in
/// cache): as many blocks as keep `threads` threads busy to the end
/// ([`block_counts`]).
pub fn lane_blocks<'a>(
    order: &'a [usize],
    ranges: &[(u32, usize, usize)],
    threads: usize,
) -> Vec<Vec<&'a [usize]>> {
    let mut groups: Vec<&[usize]> = Vec::new();
    let mut per_scenario = Vec::with_capacity(ranges.len());
    for &(_, start, count) in ranges {
        let g0 = groups.len();
        groups.extend(order[start..start + count].chunks(LANES));
        per_scenario.push(g0..groups.len());
    }
    let counts: Vec<usize> = per_scenario.iter().map(|r| r.len()).collect();
    let splits = block_counts(&counts, threads);
    let mut blocks = Vec::new();
    for (r, k) in per_scenario.iter().zip(splits) {
        // k blocks of near-equal size
        let (n, k) = (r.len(), k.max(1));
        for b in 0..k {
            let (a, e) = (r.start + b * n / k, r.start + (b + 1) * n / k);
            if a < e {
                blocks.push(groups[a..e].to_vec());
            }
        }
    }
    blocks
}

/// Lane groups per cache block, at most.
const BLOCK_GROUPS: usize = 32;

/// How many blocks each scenario's lane groups (`groups[s]` of them) are
/// split into (near-equal blocks) for `threads` threads: blocks of the
/// largest size up to [`BLOCK_GROUPS`] groups (large blocks share each frame
/// among many robots) whose number is a multiple of the thread count, so
/// that every thread has the same work to the end (the evolution's batch of
/// 1080 robots is 3 blocks otherwise, 2 on one thread and 1 on the other);
/// where no size gives such a number, the largest size that gives two
/// blocks per thread. Blocks change no result, only the order in which
/// robots run.
pub fn block_counts(groups: &[usize], threads: usize) -> Vec<usize> {
    let threads = threads.max(1);
    let split = |b: usize| -> Vec<usize> { groups.iter().map(|&g| g.div_ceil(b).max(1)).collect() };
    let sizes = (1..=BLOCK_GROUPS).rev();
    for b in sizes.clone() {
        let k = split(b);
        if k.iter().sum::<usize>() % threads == 0 {
            return k;
        }
    }
    for b in sizes {
        let k = split(b);
        if k.iter().sum::<usize>() >= 2 * threads {
            return k;
        }
    }
    split(1)
}

/// Advances the robots `st` (lane groups of one scenario whose frames `s`
/// holds, tiled; `gs` their genomes) by steps `ch.k0..ch.k1` on the fast
/// path (`eval::fast`), with AVX2 (and FMA, for [`Math::Fused`]) when the
/// CPU has it.
pub fn run_block(
    rs: &RobotStatic,
    ch: &RobotChunk,
    s: &TiledFrames,
    math: Math,
    st: &mut [Vec<RobotState>],
    gs: &[Vec<&[f32]>],
) {
    #[cfg(target_arch = "x86_64")]
    {
        let avx2 = std::is_x86_feature_detected!("avx2");
        match math {
            Math::Exact if avx2 => {
                // SAFETY: the CPU supports AVX2 (checked just above).
                unsafe { run_block_avx2(rs, ch, s, st, gs) };
                return;
            }
            Math::Fused if avx2 && std::is_x86_feature_detected!("fma") => {
                // SAFETY: the CPU supports AVX2 and FMA (checked just above).
                unsafe { run_block_fma(rs, ch, s, st, gs) };
                return;
            }
            _ => {}
        }
    }
    match math {
        Math::Exact => run_block_v::<Pair<Portable>>(rs, ch, s, st, gs),
        Math::Fused => run_block_v::<Fused<Portable>>(rs, ch, s, st, gs),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn run_block_avx2(
    rs: &RobotStatic,
    ch: &RobotChunk,
    s: &TiledFrames,
    st: &mut [Vec<RobotState>],
    gs: &[Vec<&[f32]>],
) {
    run_block_v::<Pair<super::simd::Avx2>>(rs, ch, s, st, gs)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn run_block_fma(
    rs: &RobotStatic,
    ch: &RobotChunk,
    s: &TiledFrames,
    st: &mut [Vec<RobotState>],
    gs: &[Vec<&[f32]>],
) {
    run_block_v::<Fused<super::simd::Avx2>>(rs, ch, s, st, gs)
}

/// `run_block` on lanes of type `V` (also used by the tests, with
/// [`Portable`] on any CPU).
#[inline(always)]
pub fn run_block_v<V: Simd>(
    rs: &RobotStatic,
    ch: &RobotChunk,
    s: &TiledFrames,
    st: &mut [Vec<RobotState>],
    gs: &[Vec<&[f32]>],
) {
    let mut lanes: Vec<FastLanes<V>> = st
        .iter()
        .zip(gs)
        .map(|(g, w)| FastLanes::load(rs, g, w))
        .collect();
    step_groups(rs, ch.source(), s, &mut lanes, ch.k0, ch.k1);
    for (l, g) in lanes.iter().zip(st.iter_mut()) {
        l.store(g);
    }
}

impl Evaluator for CpuEvaluator {
    fn describe(&self) -> String {
        let math = match self.math {
            Math::Exact => "",
            Math::Fused => ", fused multiply-adds",
        };
        format!(
            "cpu (native, {} threads, {LANES} lanes{math})",
            rayon::current_num_threads()
        )
    }

    fn setup(&self) -> &EvalSetup {
        &self.setup
    }

    fn run_states(&mut self, genomes: &[Genome], plan: &RunPlan) -> Result<Vec<RobotState>> {
        self.setup.check_plan(genomes, plan)?;
        super::count_robot_steps(plan.runs.len() as u64 * self.setup.robot.steps as u64);
        let mut states = self.setup.initial_states(plan);
        self.advance(genomes, plan, &mut states, 0, self.setup.robot.steps);
        Ok(states)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Blocks: at most `BLOCK_GROUPS` groups, their number a multiple of the
    /// threads where the groups allow it, every group in one.
    #[test]
    fn blocks_keep_every_thread_busy() {
        // (groups per scenario, threads, blocks per scenario)
        let cases: &[(&[usize], usize, &[usize])] = &[
            (&[4, 4, 4], 2, &[2, 2, 2]),    // evolve --pop 30 --runs 6
            (&[23, 23, 23], 2, &[2, 2, 2]), // 6 evolutions at once
            (&[86, 86, 86], 2, &[4, 4, 4]), // the bench's batch of 4096
            (&[63], 2, &[2]),               // a test of 1000 runs
            (&[171, 171, 171], 2, &[6, 6, 6]),
            (&[1], 4, &[1]),       // one group cannot be split
            (&[2, 1], 4, &[2, 1]), // nor three into four
            (&[40, 10], 1, &[2, 1]),
            (&[5, 5, 5], 4, &[3, 3, 3]), // 9 blocks: two per thread at least
        ];
        for &(g, t, want) in cases {
            let k = block_counts(g, t);
            assert_eq!(k, want, "groups {g:?}, {t} threads");
            for (gs, ks) in g.iter().zip(&k) {
                assert!(*ks >= 1 && *ks <= *gs && gs.div_ceil(*ks) <= BLOCK_GROUPS);
            }
        }
    }
}
