//! Robot throughput (criterion): full 1200 s runs over three low-turbulence
//! scenarios, sensors and plume sampling included, at batch 180 (30 x 6) and
//! 4096, CPU backend and GPU (whatever adapter wgpu finds; the software one
//! without a GPU). The device wait is inside the timed part (evaluate
//! downloads the final states). `gpuevo bench` also measures batch 65536.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use gpuevo::config::Preset;
use gpuevo::ctrnn::random_genomes;
use gpuevo::eval::{
    cpu::CpuEvaluator, gpu::GpuEvaluator, EvalSetup, Evaluator, RunPlan, StartMode,
};
use gpuevo::gpu::GpuContext;
use gpuevo::plume::{self, PlumeModel};

fn bench(c: &mut Criterion) {
    // the adapter first: without one, one clear message and no panic trace
    // (the GPU rows are part of the bench; it never skips them)
    let ctx = std::sync::Arc::new(GpuContext::new(true).unwrap_or_else(|e| {
        eprintln!("the robot bench needs a wgpu adapter (a software one is enough): {e}");
        std::process::exit(1)
    }));
    let p = Preset::builtin(gpuevo::config::PresetKind::Low).unwrap();
    let scen = p
        .train_seeds
        .iter()
        .map(|&s| plume::cpu::generate(&PlumeModel::new(&p, s), |_| {}))
        .collect();
    let setup = EvalSetup::new(&p, scen).unwrap();
    let mut evals: Vec<(String, Box<dyn Evaluator>)> = vec![
        ("cpu".into(), Box::new(CpuEvaluator::new(setup.clone()))),
        (
            "cpu-scalar".into(),
            Box::new(gpuevo::eval::scalar::ScalarEvaluator::new(setup.clone())),
        ),
        (
            "gpu".into(),
            Box::new(GpuEvaluator::new(ctx.clone(), setup.clone()).unwrap()),
        ),
    ];
    eprintln!("GPU rows on {}", ctx.describe());
    let mut g = c.benchmark_group("robot_steps");
    g.sample_size(10);
    for batch in [180usize, 4096] {
        let genomes = random_genomes(batch.div_ceil(6), 1);
        let mut plan = RunPlan::build(
            9,
            genomes.len() as u32,
            &[0, 1, 2],
            2,
            StartMode::Random,
            &setup.robot,
        );
        plan.runs.truncate(batch);
        g.throughput(Throughput::Elements(
            batch as u64 * setup.robot.steps as u64,
        ));
        for (name, ev) in evals.iter_mut() {
            g.bench_function(format!("{name}/batch_{batch}"), |b| {
                b.iter(|| ev.evaluate(&genomes, &plan).unwrap())
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
