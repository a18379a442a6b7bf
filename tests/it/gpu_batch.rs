//! Device-sized GPU batches: the GPU evaluator takes a batch larger than the
//! CPU's chunk in one call, splits a batch that exceeds a (lowered) storage
//! binding into sub-batches, packs scenarios into pages, numbers workgroups
//! over a 2-D grid past the per-dimension limit, and keeps a genome's
//! weights in workgroup or in private memory: none of it changes a result
//! (on the software adapter every result is also the CPU path's, bit for
//! bit; on hardware the robot parity tolerance of `robot_parity` applies).
//! A GPU failure during a generation leaves the checkpoint of the
//! generations before it.

use std::sync::OnceLock;

use gpuevo::config::{Preset, PresetKind};
use gpuevo::cost::RunResult;
use gpuevo::ctrnn::{random_genomes, Genome};
use gpuevo::eval::gpu::{GpuEvaluator, GpuOptions};
use gpuevo::eval::{
    cpu::CpuEvaluator, evaluate_in_chunks, EvalSetup, Evaluator, RunPlan, StartMode, CHUNK_RUNS,
};
use gpuevo::gpu::shaders::Weights;
use gpuevo::plume::{self, PlumeModel, Scenario};

use crate::common::gpu;
use crate::robot_parity::{assert_runs_agree, Tolerance};

/// The low preset shortened to 200 steps, and two of its scenarios
/// (generated once).
fn short() -> (Preset, Vec<Scenario>) {
    static S: OnceLock<(Preset, Vec<Scenario>)> = OnceLock::new();
    S.get_or_init(|| {
        let mut p = Preset::builtin(PresetKind::Low).unwrap();
        p.plume.frames = 200;
        p.robot.steps = 200;
        let s = [31u64, 32]
            .iter()
            .map(|&seed| plume::cpu::generate(&PlumeModel::new(&p, seed), |_| {}))
            .collect();
        (p, s)
    })
    .clone()
}

fn setup() -> EvalSetup {
    let (p, s) = short();
    EvalSetup::new(&p, s).unwrap()
}

/// Evaluates in the evaluator's own chunks and counts the calls.
fn chunked(
    ev: &mut dyn Evaluator,
    genomes: &[Genome],
    plan: &RunPlan,
    chunk: usize,
) -> (Vec<RunResult>, usize) {
    let mut calls = 0;
    let r = evaluate_in_chunks(ev, genomes, plan, chunk, &mut |_, _| {
        calls += 1;
        true
    })
    .unwrap()
    .unwrap();
    (r, calls)
}

/// A plan of more runs than the CPU's chunk goes to the GPU in one call
/// and one sub-batch (its `batch_runs` is a binding's worth of robots), and
/// gives what the same plan gives in CPU-sized chunks, on the GPU and on the
/// CPU.
#[test]
fn gpu_batch_larger_than_the_cpu_chunk_equals_chunked_evaluation() {
    let setup = setup();
    let ctx = gpu();
    let mut ev = GpuEvaluator::new(ctx.clone(), setup.clone()).unwrap();
    assert!(
        ev.batch_runs() > CHUNK_RUNS,
        "the GPU takes {} runs at once, no more than the CPU's chunk",
        ev.batch_runs()
    );
    // 1540 genomes, 6 runs each over two scenarios, from random starts
    let genomes = random_genomes(1540, 41);
    let plan = RunPlan::round_robin(5, 0..1540, &[0, 1], 6, StartMode::Random, &setup.robot);
    assert!(plan.len() > CHUNK_RUNS);
    let chunk = ev.batch_runs();
    let (whole, calls) = chunked(&mut ev, &genomes, &plan, chunk);
    assert_eq!(
        (calls, ev.last_batches()),
        (1, 1),
        "one call, one sub-batch"
    );
    let (parts, calls) = chunked(&mut ev, &genomes, &plan, CHUNK_RUNS);
    assert_eq!(calls, 2);
    assert_eq!(
        whole, parts,
        "the whole batch differs from its CPU-sized chunks"
    );
    assert!(whole.iter().any(|r| r.c_mean > 0.0), "no robot sensed odor");
    let mut cpu = CpuEvaluator::new(setup);
    assert_eq!(cpu.batch_runs(), CHUNK_RUNS);
    let (on_cpu, calls) = chunked(&mut cpu, &genomes, &plan, CHUNK_RUNS);
    assert_eq!(calls, 2);
    assert_runs_agree(
        Tolerance::of(ctx.info.device_type),
        &ctx.describe(),
        &on_cpu,
        &whole,
    );
}

/// A batch over a lowered binding limit (one that holds two workgroups of
/// robot states and `GENOME_SLOTS` genome rows) is split into sub-batches,
/// with the results of one batch, for both weight variants: robots that
/// share their genome 8 times (cut by robot states) and robots with a
/// genome each (cut by genome rows, a workgroup holding only
/// `GENOME_SLOTS` of them).
#[test]
fn gpu_splits_a_batch_over_a_lowered_binding_limit() {
    use gpuevo::gpu::shaders::{GENOME_SLOTS, WORKGROUP_SIZE};
    let setup = setup();
    let ctx = gpu();
    let limit = GENOME_SLOTS as u64 * 204 * 4;
    let per_batch = limit / 96 / WORKGROUP_SIZE as u64 * WORKGROUP_SIZE as u64;
    let genomes = random_genomes(100, 5);
    let shared = RunPlan::build(8, 40, &[0, 1], 4, StartMode::Random, &setup.robot);
    let own = RunPlan::build(9, 100, &[1, 0], 1, StartMode::Plume, &setup.robot);
    let cpu = |plan: &RunPlan| {
        CpuEvaluator::new(setup.clone())
            .evaluate(&genomes, plan)
            .unwrap()
    };
    for weights in [Weights::Private, Weights::Workgroup] {
        let opt = GpuOptions {
            weights: Some(weights),
            ..Default::default()
        };
        let mut one = GpuEvaluator::with_options(ctx.clone(), setup.clone(), opt).unwrap();
        let mut split = GpuEvaluator::with_options(ctx.clone(), setup.clone(), opt)
            .unwrap()
            .with_binding_limit(limit);
        assert_eq!(split.batch_runs() as u64, per_batch);
        // 320 robots, 8 genomes per workgroup: 5 workgroups, 2 a batch;
        // 200 robots, 2 per genome: 16 genomes (32 robots) a workgroup,
        // 7 workgroups, 1 a batch
        for (plan, batches) in [(&shared, 3), (&own, 7)] {
            let a = one.evaluate(&genomes, plan).unwrap();
            assert_eq!(one.last_batches(), 1);
            let b = split.evaluate(&genomes, plan).unwrap();
            assert_eq!(
                split.last_batches(),
                batches,
                "{weights:?}: sub-batches of {} runs",
                plan.len()
            );
            assert_eq!(a, b, "{weights:?}: the split changed results");
            assert_runs_agree(
                Tolerance::of(ctx.info.device_type),
                &ctx.describe(),
                &cpu(plan),
                &a,
            );
        }
    }
}

/// Weights in workgroup or private memory, all scenarios in one page or a
/// page each (one dispatch per page), and workgroups numbered over a 2-D
/// grid (a per-dimension limit of 3 workgroups, so 7 workgroups need a
/// 3 x 3 grid with 2 idle) give the same bits; the robots are advanced in
/// two calls of 130 and 70 steps (a chunk of steps ends inside a dispatch
/// and the states travel back and forth between them).
#[test]
fn gpu_kernel_variants_pages_and_grids_give_the_same_results() {
    let setup = setup();
    let ctx = gpu();
    let genomes = random_genomes(70, 8);
    let plan = RunPlan::build(12, 70, &[0, 1], 3, StartMode::Random, &setup.robot);
    let rc = CpuEvaluator::new(setup.clone())
        .evaluate(&genomes, &plan)
        .unwrap();
    let mut runs: Vec<(String, Vec<RunResult>)> = Vec::new();
    for weights in [Weights::Private, Weights::Workgroup] {
        for (pages, page_bytes) in [(1, None), (2, Some(1))] {
            for dim in [None, Some(3)] {
                let opt = GpuOptions {
                    weights: Some(weights),
                    page_bytes,
                    max_workgroups_per_dim: dim,
                };
                let mut ev = GpuEvaluator::with_options(ctx.clone(), setup.clone(), opt).unwrap();
                assert_eq!((ev.weights(), ev.pages()), (weights, pages));
                let mut st = setup.initial_states(&plan);
                ev.advance(&genomes, &plan, &mut st, 0, 130).unwrap();
                ev.advance(&genomes, &plan, &mut st, 130, 200).unwrap();
                let r: Vec<RunResult> = st
                    .iter()
                    .zip(&plan.runs)
                    .map(|(s, p)| setup.finalize(s, p))
                    .collect();
                runs.push((format!("{weights:?}, {pages} page(s), grid {dim:?}"), r));
            }
        }
    }
    for (name, r) in &runs {
        eprintln!("{name}");
        assert_runs_agree(Tolerance::of(ctx.info.device_type), &ctx.describe(), &rc, r);
    }
    // the same device, the same variant: the same bits whatever the pages and grid
    for w in runs.chunks(4) {
        for (name, r) in &w[1..] {
            assert_eq!(r, &w[0].1, "{name} differs from {}", w[0].0);
        }
    }
    assert!(rc.iter().any(|r| r.c_mean > 0.0), "no robot sensed odor");
}

/// An evaluator that fails like a lost GPU on its `fail_at`-th evaluation.
struct FailingGpu {
    inner: CpuEvaluator,
    calls: usize,
    fail_at: usize,
}

impl Evaluator for FailingGpu {
    fn describe(&self) -> String {
        "cpu that fails like a lost GPU".into()
    }
    fn setup(&self) -> &EvalSetup {
        self.inner.setup()
    }
    fn run_states(
        &mut self,
        genomes: &[Genome],
        plan: &RunPlan,
    ) -> gpuevo::Result<Vec<gpuevo::robot::RobotState>> {
        self.calls += 1;
        if self.calls == self.fail_at {
            return Err(gpuevo::Error::Gpu(
                "the GPU device was lost (Unknown): injected".into(),
            ));
        }
        self.inner.run_states(genomes, plan)
    }
}

/// A GPU failure inside a generation (here the second evaluation of the
/// pygmo GA's generation 3) ends the run with a GPU error naming the
/// generation; the checkpoint then holds the 3 generations before it, and
/// the run resumed from it ends as an uninterrupted one.
#[test]
fn a_gpu_failure_keeps_the_checkpoint_of_the_finished_generations() {
    use gpuevo::protocol::evolve::{initial_state, run_generations};
    use gpuevo::protocol::run_config::RunConfig;
    use std::sync::atomic::AtomicBool;
    let (p, s) = short();
    let o = gpuevo::protocol::run_config::Overrides {
        pop: Some(6),
        runs: Some(2),
        generations: Some(5),
        ..Default::default()
    };
    let mut cfg = RunConfig::resolve(None, &o).unwrap();
    cfg.preset = p.clone();
    let setup = EvalSetup::new(&p, s).unwrap();
    let stop = AtomicBool::new(false);
    let mut full = initial_state(&cfg);
    let mut ev = CpuEvaluator::new(setup.clone());
    assert!(run_generations(
        &mut full,
        &mut ev,
        &stop,
        &mut |_| Ok(()),
        &mut |_, _, _, _, _| {}
    )
    .unwrap());
    let mut failing = FailingGpu {
        inner: CpuEvaluator::new(setup.clone()),
        calls: 0,
        fail_at: 2 * 3 + 2,
    };
    let mut state = initial_state(&cfg);
    let mut saved = Vec::new();
    let err = run_generations(
        &mut state,
        &mut failing,
        &stop,
        &mut |st| {
            saved.push(st.clone());
            Ok(())
        },
        &mut |_, _, _, _, _| {},
    )
    .unwrap_err();
    let msg = err.to_string();
    assert!(
        matches!(err, gpuevo::Error::Gpu(_))
            && msg.contains("lost")
            && msg.contains("generation 3"),
        "{msg}"
    );
    let last = saved.last().expect("a checkpoint after the failure");
    assert_eq!(last.next_generation, 3);
    let mut resumed = last.clone();
    assert!(run_generations(
        &mut resumed,
        &mut ev,
        &stop,
        &mut |_| Ok(()),
        &mut |_, _, _, _, _| {}
    )
    .unwrap());
    assert_eq!(
        serde_json::to_string(&resumed.evolutions).unwrap(),
        serde_json::to_string(&full.evolutions).unwrap()
    );
}
