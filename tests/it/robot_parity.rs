//! CPU backend vs WGSL robot kernel on the software adapter.
//!
//! Short horizon: both paths evaluate the same expressions (fastmath, no
//! libm/GPU intrinsics), but GPU compilers may fuse multiply-adds, so floats
//! agree to rounding, not bit for bit. For 100 steps every robot's float
//! state must agree within 1e-3 (position in m, heading, c_f relative, hidden
//! state) and its integer accumulators exactly; a robot whose path crossed a
//! cell or radius boundary at a rounding distance could legitimately differ,
//! so up to 1% of robots may deviate (none did when this was written).
//!
//! Long horizon: a CTRNN robot is a chaotic system — rounding differences
//! grow until trajectories are unrelated — so over full 1200 s runs only the
//! statistics are compared: for >= 1000 runs, the mean of every cost
//! component agrees within max(3% of scale, 4 standard errors of the paired
//! difference), and the final-distance distributions agree (two-sample
//! Kolmogorov-Smirnov distance within its 0.1% critical value).
//!
//! Which of these hold is chosen by the adapter's device type
//! ([`Tolerance::of`], beside the tests): a software adapter (llvmpipe,
//! lavapipe: `DeviceType::Cpu`) compiles without fused multiply-adds and
//! must agree bit for bit everywhere; a hardware adapter is held to the
//! tolerances above. No test is skipped on either.

use std::sync::OnceLock;

use gpuevo::config::Preset;
use gpuevo::ctrnn::random_genomes;
use gpuevo::eval::{
    cpu::CpuEvaluator, gpu::GpuEvaluator, EvalSetup, Evaluator, RunPlan, StartMode,
};
use gpuevo::plume::{self, PlumeModel, Scenario};

use gpuevo::cost::RunResult;
use gpuevo::eval::frames::TiledFrames;
use gpuevo::eval::simd::Simd;
use gpuevo::robot::{RobotChunk, RobotState};

use crate::common::gpu;

/// What a CPU/GPU comparison of robots must meet on an adapter, by its
/// device type.
#[derive(Clone, Copy, Debug)]
pub struct Tolerance {
    /// Every state and result bit-identical to the CPU path.
    pub exact: bool,
    /// Largest share of robots whose state over 100 steps deviates (a float
    /// by more than 1e-3, or any integer accumulator).
    pub deviating_100_steps: f64,
    /// Critical value c(alpha) of the two-sample Kolmogorov-Smirnov
    /// distance of final distances: D <= c sqrt(2 / n) for n paired runs.
    pub ks_c: f64,
}

impl Tolerance {
    /// Software adapters (`DeviceType::Cpu`: llvmpipe, lavapipe): exact.
    /// Hardware adapters (discrete, integrated, virtual, other): a GPU
    /// compiler may fuse multiply-adds, so 1% of robots may deviate within
    /// 100 steps (none did on the software adapters) and full runs are
    /// compared by their statistics, the final-distance distributions at
    /// alpha = 0.001 (c = 1.95; the paired runs start alike, so their
    /// distributions are closer than independent samples').
    pub fn of(t: wgpu::DeviceType) -> Tolerance {
        match t {
            wgpu::DeviceType::Cpu => Tolerance {
                exact: true,
                deviating_100_steps: 0.0,
                ks_c: 0.0,
            },
            wgpu::DeviceType::DiscreteGpu
            | wgpu::DeviceType::IntegratedGpu
            | wgpu::DeviceType::VirtualGpu
            | wgpu::DeviceType::Other => Tolerance {
                exact: false,
                deviating_100_steps: 0.01,
                ks_c: 1.95,
            },
        }
    }
}

/// Two-sample Kolmogorov-Smirnov distance of two samples.
pub fn ks_distance(a: &[f64], b: &[f64]) -> f64 {
    let mut a = a.to_vec();
    let mut b = b.to_vec();
    a.sort_by(f64::total_cmp);
    b.sort_by(f64::total_cmp);
    let (mut i, mut j, mut d) = (0usize, 0usize, 0f64);
    while i < a.len() && j < b.len() {
        let x = a[i].min(b[j]);
        while i < a.len() && a[i] <= x {
            i += 1;
        }
        while j < b.len() && b[j] <= x {
            j += 1;
        }
        d = d.max((i as f64 / a.len() as f64 - j as f64 / b.len() as f64).abs());
    }
    d
}

/// The runs of a GPU evaluation agree with the CPU path's as `tol` asks:
/// bit for bit, or (hardware) every cost component's mean within max(3% of
/// its scale, 4 standard errors of the paired difference) and the
/// final-distance distributions within the Kolmogorov-Smirnov bound.
pub fn assert_runs_agree(tol: Tolerance, adapter: &str, rc: &[RunResult], rg: &[RunResult]) {
    assert_eq!(rc.len(), rg.len());
    let identical = rc.iter().zip(rg).filter(|(a, b)| a == b).count();
    eprintln!(
        "runs with bit-identical results: {identical} of {} ({adapter})",
        rc.len()
    );
    if tol.exact {
        assert_eq!(
            identical,
            rc.len(),
            "the software adapter {adapter} must agree bit for bit"
        );
        return;
    }
    type Component = (&'static str, fn(&RunResult) -> f64, f64);
    let comps: [Component; 6] = [
        ("cost", |r| r.cost, 100.0),
        ("d_T", |r| r.d_t, 40.0),
        ("c_mean", |r| r.c_mean, 20.0),
        ("passed", |r| r.passed as u8 as f64, 1.0),
        ("ended", |r| r.ended as u8 as f64, 1.0),
        ("mi_norm", |r| r.mi_norm, 1.0),
    ];
    let n = rc.len() as f64;
    for (name, f, scale) in comps {
        let mc = rc.iter().map(f).sum::<f64>() / n;
        let mg = rg.iter().map(f).sum::<f64>() / n;
        let d: Vec<f64> = rc.iter().zip(rg).map(|(a, b)| f(a) - f(b)).collect();
        let md = d.iter().sum::<f64>() / n;
        let sd = (d.iter().map(|x| (x - md).powi(2)).sum::<f64>() / (n - 1.0).max(1.0)).sqrt();
        let tol_m = (0.03 * scale).max(4.0 * sd / n.sqrt());
        eprintln!(
            "{name:8} cpu {mc:10.4} gpu {mg:10.4} diff {:.4} tol {tol_m:.4}",
            mc - mg
        );
        assert!(
            (mc - mg).abs() <= tol_m,
            "{name}: CPU mean {mc} vs GPU mean {mg} (tolerance {tol_m}) on {adapter}"
        );
    }
    let dc: Vec<f64> = rc.iter().map(|r| r.d_t).collect();
    let dg: Vec<f64> = rg.iter().map(|r| r.d_t).collect();
    let ks = ks_distance(&dc, &dg);
    let bound = tol.ks_c * (2.0 / n).sqrt();
    eprintln!("d_T Kolmogorov-Smirnov distance {ks:.4} (bound {bound:.4})");
    assert!(
        ks <= bound,
        "final-distance distributions differ on {adapter}: KS {ks} > {bound}"
    );
}

/// Two full-length low-turbulence scenarios, generated once.
fn scenarios() -> Vec<Scenario> {
    static S: OnceLock<Vec<Scenario>> = OnceLock::new();
    S.get_or_init(|| {
        let p = Preset::builtin(gpuevo::config::PresetKind::Low).unwrap();
        [11u64, 12]
            .iter()
            .map(|&seed| plume::cpu::generate(&PlumeModel::new(&p, seed), |_| {}))
            .collect()
    })
    .clone()
}

fn setup() -> EvalSetup {
    EvalSetup::new(
        &Preset::builtin(gpuevo::config::PresetKind::Low).unwrap(),
        scenarios(),
    )
    .unwrap()
}

#[test]
fn states_agree_for_100_steps() {
    let setup = setup();
    let ctx = gpu();
    let cpu = CpuEvaluator::new(setup.clone());
    let mut gpu = GpuEvaluator::new(ctx.clone(), setup.clone()).unwrap();
    let genomes = random_genomes(64, 3);
    // start inside the plume so sensors see odor from the first step
    let plan = RunPlan::build(21, 64, &[0, 1], 2, StartMode::Plume, &setup.robot);
    let mut a = setup.initial_states(&plan);
    let mut b = a.clone();
    let mut deviating = std::collections::BTreeSet::new();
    let mut worst = 0f32;
    let mut sensed = 0u32;
    for k in 0..100 {
        cpu.advance(&genomes, &plan, &mut a, k, k + 1);
        gpu.advance(&genomes, &plan, &mut b, k, k + 1).unwrap();
        for (i, (x, y)) in a.iter().zip(&b).enumerate() {
            let mut d = (x.x - y.x)
                .abs()
                .max((x.y - y.y).abs())
                .max((x.hx - y.hx).abs())
                .max((x.hy - y.hy).abs());
            d = d.max((x.cf - y.cf).abs() / x.cf.abs().max(1.0));
            for j in 0..10 {
                d = d.max((x.h[j] - y.h[j]).abs());
            }
            worst = worst.max(d);
            let ints_equal =
                x.c_sum == y.c_sum && x.n == y.n && x.passed == y.passed && x.genome == y.genome;
            if d > 1e-3 || !ints_equal {
                deviating.insert(i);
            }
        }
    }
    for s in &a {
        sensed += (s.c_sum > 0) as u32;
    }
    eprintln!(
        "100 steps, {} robots: max float difference {worst:.2e}, deviating robots {}",
        a.len(),
        deviating.len()
    );
    assert!(
        sensed as usize > a.len() / 4,
        "too few robots sensed odor ({sensed}): the test would prove little"
    );
    let tol = Tolerance::of(ctx.info.device_type);
    if tol.exact {
        assert_eq!(
            a,
            b,
            "the software adapter {} must agree bit for bit",
            ctx.describe()
        );
    }
    assert!(
        deviating.len() as f64 <= tol.deviating_100_steps * a.len() as f64,
        "{} of {} robots deviate on {}",
        deviating.len(),
        a.len(),
        ctx.describe()
    );
}

#[test]
fn full_runs_agree_statistically() {
    let setup = setup();
    let ctx = gpu();
    let mut cpu = CpuEvaluator::new(setup.clone());
    let mut gpu = GpuEvaluator::new(ctx.clone(), setup.clone()).unwrap();
    let genomes = random_genomes(256, 5);
    let plan = RunPlan::build(33, 256, &[0, 1], 2, StartMode::Plume, &setup.robot);
    assert!(plan.len() >= 1000);
    let rc = cpu.evaluate(&genomes, &plan).unwrap();
    let rg = gpu.evaluate(&genomes, &plan).unwrap();
    // the statistics are printed (and, on hardware, asserted) on every adapter
    let hardware = Tolerance {
        exact: false,
        ..Tolerance::of(wgpu::DeviceType::DiscreteGpu)
    };
    assert_runs_agree(hardware, &ctx.describe(), &rc, &rg);
    assert_runs_agree(
        Tolerance::of(ctx.info.device_type),
        &ctx.describe(),
        &rc,
        &rg,
    );
}

/// `states` (a partial last group among them) advanced on the fast path
/// with lanes of type `V` by the steps of `ch`, in two chunks, the first
/// ending inside a tile of the tiled frames `scen`.
fn run_lanes<V: Simd>(
    rs: &gpuevo::robot::RobotStatic,
    ch: &RobotChunk,
    scen: &TiledFrames,
    states: &[RobotState],
    genomes: &[gpuevo::ctrnn::Genome],
) -> Vec<RobotState> {
    let mut st: Vec<Vec<RobotState>> = states.chunks(V::L).map(|c| c.to_vec()).collect();
    assert!(
        st.last().unwrap().len() < V::L,
        "the test needs a partial group"
    );
    let gs = gpuevo::eval::cpu::group_genes(genomes, &st);
    // in two chunks, the first ending inside a tile of frames
    let mut first = *ch;
    first.k1 = 293;
    let mut second = *ch;
    second.k0 = 293;
    gpuevo::eval::cpu::run_block_v::<V>(rs, &first, scen, &mut st, &gs);
    gpuevo::eval::cpu::run_block_v::<V>(rs, &second, scen, &mut st, &gs);
    st.concat()
}

/// The CPU fast path (`eval::fast`) gives the CPU twin's bits with every
/// vector type it can run on: 8-lane portable loops, AVX2, and both doubled
/// (`Pair`, the evaluator's choice), for full groups and for a partial one
/// (missing lanes repeat the first), over 600 steps from random starts in
/// the world (so robots cross the toroid and leave and enter the plume),
/// in two chunks whose boundary is inside a tile of the tiled frames.
#[test]
fn fast_path_equals_twin_for_every_vector_type() {
    use gpuevo::eval::simd::{Pair, Portable};
    use gpuevo::robot::{FrameView, Lanes};
    let setup = setup();
    let rs = setup.robot_static();
    let genomes = random_genomes(45, 17);
    let plan = RunPlan::build(31, 45, &[1], 1, StartMode::Random, &setup.robot);
    let states = setup.initial_states(&plan);
    let scen = &setup.scenarios[1];
    let ch = RobotChunk::new(0, 600, 0, 1, scen);
    // the twin, one robot at a time
    let twin: Vec<RobotState> = states
        .iter()
        .map(|s| {
            let mut l = Lanes::<1>::load(&[*s], &[genomes[s.genome as usize].genes()]);
            for k in 0..600 {
                let f = FrameView {
                    conc: scen.frame(k),
                    wind: scen.wind_frame(k),
                };
                l.robots_step(&rs, &ch, f, k);
            }
            let mut out = [*s];
            l.store(&mut out);
            out[0]
        })
        .collect();
    let wrapped = twin
        .iter()
        .zip(&states)
        .filter(|(a, b)| (a.x - b.x).abs() > 30.0 || (a.y - b.y).abs() > 30.0)
        .count();
    assert!(
        wrapped > 0,
        "no robot moved far: the test would not see the toroid"
    );
    let tiled = TiledFrames::new(scen);
    let check = |name: &str, got: Vec<RobotState>| {
        assert_eq!(got.len(), twin.len());
        for (i, (g, t)) in got.iter().zip(&twin).enumerate() {
            assert_eq!(
                bytemuck::bytes_of(g),
                bytemuck::bytes_of(t),
                "{name}: robot {i} differs from the twin"
            );
        }
    };
    check(
        "portable",
        run_lanes::<Portable>(&rs, &ch, &tiled, &states, &genomes),
    );
    check(
        "pair<portable>",
        run_lanes::<Pair<Portable>>(&rs, &ch, &tiled, &states, &genomes),
    );
    #[cfg(target_arch = "x86_64")]
    {
        use gpuevo::eval::simd::Avx2;
        assert!(
            std::is_x86_feature_detected!("avx2"),
            "this machine has no AVX2: the AVX2 fast path cannot be checked here"
        );
        #[target_feature(enable = "avx2")]
        unsafe fn avx2<V: Simd>(
            rs: &gpuevo::robot::RobotStatic,
            ch: &RobotChunk,
            scen: &TiledFrames,
            states: &[RobotState],
            genomes: &[gpuevo::ctrnn::Genome],
        ) -> Vec<RobotState> {
            run_lanes::<V>(rs, ch, scen, states, genomes)
        }
        // SAFETY: AVX2 is present (asserted above).
        check("avx2", unsafe {
            avx2::<Avx2>(&rs, &ch, &tiled, &states, &genomes)
        });
        check("pair<avx2>", unsafe {
            avx2::<Pair<Avx2>>(&rs, &ch, &tiled, &states, &genomes)
        });
    }
}

/// Scenarios generated on the GPU and adopted where they are
/// (`GpuEvaluator::from_resident`, no host round trip) give the results of
/// the same scenarios downloaded and uploaded again, and of the CPU backend
/// on the downloaded copies (bit for bit on the software adapter).
#[test]
fn gpu_resident_scenarios_equal_the_round_trip() {
    let ctx = gpu();
    let mut p = Preset::builtin(gpuevo::config::PresetKind::Low).unwrap();
    // a short spin-up (see `common::parity_model`): the plume crosses the
    // plume-start box before the runs start
    p.plume.spinup_s = 40.0;
    p.plume.frames = 160;
    p.robot.steps = 160;
    let resident: Vec<_> = [21u64, 22]
        .iter()
        .map(|&seed| plume::gpu::generate(&ctx, &PlumeModel::new(&p, seed), |_| {}).unwrap())
        .collect();
    let host: Vec<Scenario> = resident.iter().map(|s| s.download(&ctx).unwrap()).collect();
    assert!(host.iter().all(|s| s.conc.iter().any(|&c| c > 0)));
    let setup = EvalSetup::new(&p, host).unwrap();
    let genomes = random_genomes(24, 9);
    let plan = RunPlan::build(3, 24, &[0, 1], 2, StartMode::Plume, &setup.robot);
    let mut adopted = GpuEvaluator::from_resident(ctx.clone(), &p, resident).unwrap();
    let a = adopted.evaluate(&genomes, &plan).unwrap();
    let b = GpuEvaluator::new(ctx.clone(), setup.clone())
        .unwrap()
        .evaluate(&genomes, &plan)
        .unwrap();
    assert_eq!(a, b);
    assert!(a.iter().any(|r| r.c_mean > 0.0), "no robot sensed odor");
    let c = CpuEvaluator::new(setup).evaluate(&genomes, &plan).unwrap();
    assert_runs_agree(Tolerance::of(ctx.info.device_type), &ctx.describe(), &c, &a);
}

/// The opt-in fused path (`--backend cpu-fma`, `Math::Fused`) against the
/// exact one, as a hardware GPU is held to (its own row of the parity
/// table): over 1024 full low-turbulence runs of 256 random networks from
/// plume starts, every cost component's mean within max(3% of its scale,
/// 4 standard errors of the paired difference) and the final-distance
/// distributions within the Kolmogorov-Smirnov bound at alpha = 0.001. The
/// runs must differ somewhere (else the fused path would not be fused).
#[test]
fn fused_runs_agree_statistically() {
    use gpuevo::eval::cpu::Math;
    let setup = setup();
    let genomes = random_genomes(256, 5);
    let plan = RunPlan::build(33, 256, &[0, 1], 2, StartMode::Plume, &setup.robot);
    assert!(plan.len() >= 1000);
    let exact = CpuEvaluator::new(setup.clone())
        .evaluate(&genomes, &plan)
        .unwrap();
    let mut fused_ev = CpuEvaluator::with_math(setup, Math::Fused);
    assert!(fused_ev.describe().contains("fused"));
    let fused = fused_ev.evaluate(&genomes, &plan).unwrap();
    let differ = exact.iter().zip(&fused).filter(|(a, b)| a != b).count();
    assert!(
        differ > 0,
        "no run changed: the multiply-adds were not fused"
    );
    let hardware = Tolerance {
        exact: false,
        ..Tolerance::of(wgpu::DeviceType::DiscreteGpu)
    };
    assert_runs_agree(hardware, "cpu-fma against cpu", &exact, &fused);
}

/// The fused lanes round once per multiply-add on every vector type, so
/// they give the same bits with AVX2+FMA (`vfmadd`) as with the portable
/// loops (`f32::mul_add`): a `cpu-fma` result is the same on every CPU.
/// And they are not the exact path's bits (the fusion is on).
#[test]
fn fused_lanes_are_the_same_bits_on_every_vector_type() {
    use gpuevo::eval::simd::{Fused, Pair, Portable};
    let setup = setup();
    let rs = setup.robot_static();
    let genomes = random_genomes(45, 17);
    let plan = RunPlan::build(31, 45, &[1], 1, StartMode::Random, &setup.robot);
    let states = setup.initial_states(&plan);
    let scen = &setup.scenarios[1];
    let ch = RobotChunk::new(0, 600, 0, 1, scen);
    let tiled = TiledFrames::new(scen);
    let portable = run_lanes::<Fused<Portable>>(&rs, &ch, &tiled, &states, &genomes);
    let exact = run_lanes::<Pair<Portable>>(&rs, &ch, &tiled, &states, &genomes);
    let bits = |v: &[RobotState]| bytemuck::cast_slice::<RobotState, u8>(v).to_vec();
    assert_ne!(
        bits(&portable),
        bits(&exact),
        "fused lanes gave the exact bits"
    );
    #[cfg(target_arch = "x86_64")]
    {
        use gpuevo::eval::simd::Avx2;
        assert!(
            std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma"),
            "this machine has no AVX2+FMA: the hardware fused path cannot be checked here"
        );
        #[target_feature(enable = "avx2,fma")]
        unsafe fn fma(
            rs: &gpuevo::robot::RobotStatic,
            ch: &RobotChunk,
            scen: &TiledFrames,
            states: &[RobotState],
            genomes: &[gpuevo::ctrnn::Genome],
        ) -> Vec<RobotState> {
            run_lanes::<Fused<Avx2>>(rs, ch, scen, states, genomes)
        }
        // SAFETY: AVX2 and FMA are present (asserted above).
        let hw = unsafe { fma(&rs, &ch, &tiled, &states, &genomes) };
        for (i, (a, b)) in hw.iter().zip(&portable).enumerate() {
            assert_eq!(
                bytemuck::bytes_of(a),
                bytemuck::bytes_of(b),
                "robot {i}: AVX2+FMA differs from the portable fused lanes"
            );
        }
    }
}
