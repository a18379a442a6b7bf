//! The gym world's SIMD groups (`gym::world::lanes`, run by the spin
//! pool) against its scalar step on the calling thread: the same
//! observations, rewards, counts, poses and run results, bit for bit, over
//! episodes that end, autoreset and drift apart.

use gpuevo::config::{Preset, PresetKind, ScenarioSet};
use gpuevo::eval::{EvalSetup, StartMode};
use gpuevo::gym::exec::{Inline, SpinPool};
use gpuevo::gym::world::{ActionMode, Autoreset, GymOptions, RewardMode, VecWorld};
use gpuevo::plume::{self, PlumeModel};
use gpuevo::rng;

/// Two short scenarios of `preset` (400 frames) with runs of 150 steps.
fn short_setup(preset: PresetKind) -> EvalSetup {
    let mut p = Preset::builtin(preset).unwrap();
    p.plume.frames = 400;
    p.robot.steps = 150;
    let s: Vec<_> = [5u64, 6]
        .iter()
        .map(|&seed| plume::cpu::generate(&PlumeModel::new(&p, seed), |_| {}))
        .collect();
    EvalSetup::new(&p, s).unwrap()
}

fn world(setup: &EvalSetup, opts: GymOptions, lanes: bool) -> VecWorld {
    let mut w = VecWorld::new(setup.clone(), opts).unwrap();
    w.set_lanes(lanes);
    w.reset(Some(&[opts.seed]), None).unwrap();
    w
}

/// Actions in [-1.5, 1.5] (some clipped): even envs steer upwind from
/// their observation (s4) at full speed, so that some reach the source;
/// odd ones drive at random and leave the world.
fn actions(w: &VecWorld, t: u32) -> Vec<f32> {
    let (n, dim) = (w.num_envs(), w.obs_dim());
    let obs = w.obs();
    (0..n * 4)
        .map(|j| {
            let (i, col) = (j / 4, j % 4);
            let u = (rng::uniform(7, j as u32, t, 3) - 0.5) * 3.0;
            if i % 2 == 1 {
                return u;
            }
            let turn = (-3.0 * obs[i * dim + 3]).clamp(-1.0, 1.0);
            match col {
                0 => -turn + 0.1 * u,
                1 => turn,
                2 => 1.5,
                _ => u,
            }
        })
        .collect()
}

fn assert_same(a: &VecWorld, b: &VecWorld, t: u32) {
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(
        bits(a.obs()),
        bits(b.obs()),
        "observations differ at step {t}"
    );
    assert_eq!(a.poses(), b.poses(), "poses differ at step {t}");
    for (i, (x, y)) in a.out().iter().zip(b.out()).enumerate() {
        assert_eq!(
            x.reward.to_bits(),
            y.reward.to_bits(),
            "reward of env {i} at step {t}"
        );
        assert_eq!(x, y, "outputs of env {i} at step {t}");
    }
    for (i, (x, y)) in a.results().iter().zip(b.results()).enumerate() {
        assert_eq!(
            format!("{x:?}"),
            format!("{y:?}"),
            "run result of env {i} at step {t}"
        );
    }
}

#[test]
fn simd_groups_step_as_the_scalar_world() {
    let (mut near, mut sensed) = (0, 0);
    // the lanes run by the spin pool, the reference by the calling thread
    let pool = SpinPool::new(2).unwrap();
    for (preset, start, readings, reward) in [
        (PresetKind::Low, StartMode::Plume, false, RewardMode::Dense),
        (
            PresetKind::High,
            StartMode::Random,
            true,
            RewardMode::Sparse,
        ),
    ] {
        let setup = short_setup(preset);
        // 150 envs: nine groups of 16 and a scalar tail of 6 per 128-env chunk
        let opts = GymOptions {
            num_envs: 150,
            set: ScenarioSet::Train,
            start,
            seed: 11,
            reward,
            action: ActionMode::Outputs,
            readings,
            senses: false,
            autoreset: Autoreset::NextStep,
        };
        let (mut a, mut b) = (world(&setup, opts, true), world(&setup, opts, false));
        let mask: Vec<bool> = (0..150).map(|i| i % 5 == 0).collect();
        let mut ended = 0;
        for t in 0..400u32 {
            if t == 60 {
                // a fifth of the envs restart: groups then mix envs of
                // different steps, and some groups go scalar at every end
                a.reset(None, Some(&mask)).unwrap();
                b.reset(None, Some(&mask)).unwrap();
            }
            let act = actions(&a, t);
            a.step_on(&act, &pool).unwrap();
            b.step_on(&act, &Inline).unwrap();
            assert_same(&a, &b, t);
            ended += a.out().iter().filter(|o| o.truncated).count();
            near += a.out().iter().filter(|o| o.passed).count();
            sensed += a.out().iter().filter(|o| o.c_sum > 0).count();
        }
        // not vacuous: episodes ended (twice for most envs)
        assert!(ended >= 300, "{ended} episode ends");
    }
    // and robots sensed odor and passed near the source
    assert!(sensed > 0 && near > 0, "sensed {sensed}, near {near}");
}
