//! Times `gym::VecWorld::step` alone (no Python): robot-steps per second
//! of N envs with constant actions. `cargo run --release --example
//! gym_step_time -- [N] [STEPS] [THREADS]` (scenarios from the cache).
use std::time::Instant;

use gpuevo::config::{Preset, PresetKind, ScenarioSet};
use gpuevo::eval::{EvalSetup, StartMode};
use gpuevo::gym::world::{ActionMode, Autoreset, GymOptions, RewardMode, VecWorld};

fn main() -> anyhow::Result<()> {
    let arg = |i: usize, d: usize| {
        std::env::args()
            .nth(i)
            .and_then(|s| s.parse().ok())
            .unwrap_or(d)
    };
    let (n, steps, threads) = (arg(1, 4096), arg(2, 400), arg(3, 2));
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build_global()?;
    let p = Preset::builtin(PresetKind::Low)?;
    let setup = EvalSetup::from_cache(
        &p,
        ScenarioSet::Test,
        &gpuevo::plume::cache::default_dir(),
        &gpuevo::gpu::Backend::Cpu,
    )?;
    let mut w = VecWorld::new(
        setup,
        GymOptions {
            num_envs: n,
            set: ScenarioSet::Test,
            start: StartMode::Random,
            seed: 1,
            reward: RewardMode::Dense,
            action: ActionMode::Outputs,
            readings: false,
            senses: false,
            autoreset: Autoreset::NextStep,
        },
    )?;
    w.reset(None, None)?;
    let a = vec![0.1f32; n * 4];
    for _ in 0..10 {
        w.step(&a)?;
    }
    let t = Instant::now();
    for _ in 0..steps {
        w.step(&a)?;
    }
    let s = t.elapsed().as_secs_f64();
    println!(
        "{n} envs, {threads} threads: {:.1} us/step, {:.2} M robot-steps/s",
        s / steps as f64 * 1e6,
        (n * steps) as f64 / s / 1e6
    );
    Ok(())
}
