//! Per-part cost of one robot step on the CPU (criterion, one thread): each
//! part of the step run on its own over the same block of lane groups and
//! the same frames the evaluator uses (a low-turbulence scenario, robots
//! spread over the world by 200 warm-up steps), so the parts can be
//! compared with the whole step. Throughput is in robot-steps; divide the
//! time per element by the clock to get cycles per robot-step.
//!
//! Parts: `conc` (the u8 frame gather and threshold), `wind` (bilinear wind
//! sample), `inputs` (c_f filter, s1..s4 with two atan2), `ctrnn` (the CTRNN
//! update and outputs: 180 multiply-adds, 14 tanh), `act` (accumulators,
//! kinematics, toroid), `step` (the whole step). `twin/*` times the CPU
//! twin (`robot::Lanes<16>`: the phases of `robot::step` on `f32`, one
//! robot after the other), `fast/*` the phases of the evaluator's fast path
//! (`eval::fast::FastLanes` on `Pair<Avx2>`, 16 lanes: the same phases on
//! vectors), on the same robots. `fused/ctrnn` and `fused/step` time the
//! opt-in fused path (`--backend cpu-fma`: `Fused<Avx2>`, compiled with
//! AVX2 and FMA) on the same robots.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use gpuevo::config::{Preset, PresetKind};
use gpuevo::ctrnn::{random_genomes, N_IN};
use gpuevo::eval::fast::{Consts, FastLanes};
use gpuevo::eval::frames::TiledFrames;
use gpuevo::eval::simd::{Avx2, Fused, Pair, Real, Simd};
use gpuevo::eval::{cpu, EvalSetup, RunPlan, StartMode};
use gpuevo::plume::{self, PlumeModel, Scenario};
use gpuevo::robot::step::{self, StepConsts};
use gpuevo::robot::{
    accumulate, sense_reading, sense_upwind, FrameView, Lanes, Pose, RobotChunk, RobotState,
    RobotStatic,
};

const L: usize = cpu::LANES;
const GROUPS: usize = 32;
const WARM: u32 = 200;
const STEPS: u32 = 100;

struct Fixture {
    rs: RobotStatic,
    ch: RobotChunk,
    scen: Scenario,
    /// Its frames tiled for the fast path.
    tiled: TiledFrames,
    lanes: Vec<Lanes<L>>,
    /// The same robots in the fast path's 16-lane groups.
    fast: Vec<FastLanes<Fast>>,
    /// And in the fused path's.
    fused: Vec<FastLanes<Fma>>,
}

/// The evaluator's vector type on this CPU kind.
type Fast = Pair<Avx2>;
/// The opt-in fused path's.
type Fma = Fused<Avx2>;

fn fixture() -> Fixture {
    let mut p = Preset::builtin(PresetKind::Low).unwrap();
    p.plume.frames = WARM + STEPS;
    p.robot.steps = WARM + STEPS;
    let scen = plume::cpu::generate(&PlumeModel::new(&p, p.train_seeds[0]), |_| {});
    let setup = EvalSetup::new(&p, vec![scen.clone()]).unwrap();
    let n = GROUPS * L;
    let genomes = random_genomes(n, 3);
    let plan = RunPlan::build(5, n as u32, &[0], 1, StartMode::Random, &setup.robot);
    let states = setup.initial_states(&plan);
    let rs = setup.robot_static();
    let ch = RobotChunk::new(0, WARM + STEPS, 0, L as u32, &scen);
    let mut lanes: Vec<Lanes<L>> = states
        .chunks(L)
        .map(|c| {
            let g: Vec<&[f32]> = c
                .iter()
                .map(|s| genomes[s.genome as usize].genes())
                .collect();
            Lanes::load(c, &g)
        })
        .collect();
    for k in 0..WARM {
        let f = FrameView {
            conc: scen.frame(k),
            wind: scen.wind_frame(k),
        };
        for l in lanes.iter_mut() {
            l.robots_step(&rs, &ch, f, k);
        }
    }
    assert!(
        std::is_x86_feature_detected!("avx2"),
        "the per-part bench measures the AVX2 fast path; this CPU has no AVX2"
    );
    let warm: Vec<RobotState> = lanes
        .iter()
        .flat_map(|lg| {
            let mut s = vec![RobotState::default(); L];
            lg.store(&mut s);
            for (l, r) in s.iter_mut().enumerate() {
                (r.entity, r.key) = (lg.entity[l], lg.key[l]);
            }
            s
        })
        .collect();
    let genes = |s0: &[RobotState]| -> Vec<&[f32]> {
        s0.iter()
            .map(|s| genomes[s.genome as usize].genes())
            .collect()
    };
    let fast = warm
        .chunks(Fast::L)
        .zip(states.chunks(Fast::L))
        .map(|(w, s0)| FastLanes::load(&rs, w, &genes(s0)))
        .collect();
    let fused = warm
        .chunks(Fma::L)
        .zip(states.chunks(Fma::L))
        .map(|(w, s0)| FastLanes::load(&rs, w, &genes(s0)))
        .collect();
    Fixture {
        fast,
        fused,
        rs,
        ch,
        tiled: TiledFrames::new(&scen),
        scen,
        lanes,
    }
}

fn frame(s: &Scenario, k: u32) -> FrameView<'_> {
    FrameView {
        conc: s.frame(k),
        wind: s.wind_frame(k),
    }
}

/// Defines `$name(fx, lanes) -> f32`, compiled a second time with AVX2 and
/// picked at run time, as the evaluator does (`eval::cpu`).
macro_rules! part {
    ($name:ident, |$fx:ident, $lanes:ident| $body:block) => {
        fn $name(fx: &Fixture, lanes: &mut [Lanes<L>]) -> f32 {
            #[inline(always)]
            fn body($fx: &Fixture, $lanes: &mut [Lanes<L>]) -> f32 $body
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2")]
                unsafe fn avx2(fx: &Fixture, lanes: &mut [Lanes<L>]) -> f32 {
                    body(fx, lanes)
                }
                if std::is_x86_feature_detected!("avx2") {
                    // SAFETY: the CPU has AVX2 (checked just above).
                    return unsafe { avx2(fx, lanes) };
                }
            }
            body(fx, lanes)
        }
    };
}

part!(conc, |fx, lanes| {
    let mut acc = 0u32;
    for k in WARM..WARM + STEPS {
        let f = frame(&fx.scen, k);
        for lg in lanes.iter() {
            for l in 0..L {
                acc = acc.wrapping_add(sense_reading(&fx.rs, f.conc, lg.x[l], lg.y[l]));
            }
        }
    }
    acc as f32
});

part!(wind, |fx, lanes| {
    let mut acc = 0f32;
    for k in WARM..WARM + STEPS {
        let f = frame(&fx.scen, k);
        for lg in lanes.iter() {
            for l in 0..L {
                let u = sense_upwind(&fx.rs, f.wind, lg.x[l], lg.y[l]);
                acc += u[0] + u[1];
            }
        }
    }
    acc
});

part!(inputs, |fx, lanes| {
    let mut acc = 0f32;
    let sc = StepConsts::<f32>::new(&fx.rs);
    for k in WARM..WARM + STEPS {
        for lg in lanes.iter_mut() {
            for l in 0..L {
                let c = (k % 7) as f32;
                let up = [lg.hy[l], lg.hx[l] * 0.5];
                let s = step::inputs(&sc, c, &mut lg.cf[l], up, lg.hx[l], lg.hy[l]);
                acc += s[0] + s[1] + s[2] + s[3];
            }
        }
    }
    acc
});

part!(ctrnn, |fx, lanes| {
    let mut acc = 0f32;
    let sc = StepConsts::<f32>::new(&fx.rs);
    for k in WARM..WARM + STEPS {
        let s = [(k % 5) as f32 * 0.1; N_IN];
        for lg in lanes.iter_mut() {
            for l in 0..L {
                let o = step::think(&sc, &lg.w[l], &mut lg.h[l], &mut lg.a[l], &s);
                acc += o[0] + o[3];
            }
        }
    }
    acc
});

part!(act_part, |fx, lanes| {
    let rs = &fx.rs;
    let sc = StepConsts::<f32>::new(rs);
    for k in WARM..WARM + STEPS {
        for lg in lanes.iter_mut() {
            for l in 0..L {
                let q = accumulate(
                    rs,
                    fx.ch.source(),
                    lg.x[l],
                    lg.y[l],
                    lg.h[l][0] >= 0.0,
                    &mut lg.n,
                    l,
                );
                lg.passed[l] |= q;
                let mut p = Pose {
                    x: lg.x[l],
                    y: lg.y[l],
                    hx: lg.hx[l],
                    hy: lg.hy[l],
                };
                let v = lg.h[l][1].clamp(0.0, 1.0) * rs.v_max;
                let w = lg.h[l][2].clamp(-1.0, 1.0) * rs.psi_dot_max;
                step::act(rs, &sc, &mut p, v, w, lg.key[l], lg.entity[l], k);
                (lg.x[l], lg.y[l], lg.hx[l], lg.hy[l]) = (p.x, p.y, p.hx, p.hy);
            }
        }
    }
    lanes[0].x[0]
});

part!(step, |fx, lanes| {
    for k in WARM..WARM + STEPS {
        let f = frame(&fx.scen, k);
        for lg in lanes.iter_mut() {
            lg.robots_step(&fx.rs, &fx.ch, f, k);
        }
    }
    lanes[0].x[0]
});

/// Like `part!`, over the fast path's groups.
macro_rules! fast_part {
    ($name:ident, |$fx:ident, $lanes:ident, $c:ident| $body:block) => {
        fn $name(fx: &Fixture, lanes: &mut [FastLanes<Fast>]) -> f32 {
            #[inline(always)]
            fn body($fx: &Fixture, $lanes: &mut [FastLanes<Fast>]) -> f32 {
                let $c = Consts::<Fast>::new(&$fx.rs);
                $body
            }
            #[target_feature(enable = "avx2")]
            unsafe fn avx2(fx: &Fixture, lanes: &mut [FastLanes<Fast>]) -> f32 {
                body(fx, lanes)
            }
            // SAFETY: the fixture asserted AVX2.
            unsafe { avx2(fx, lanes) }
        }
    };
}

fn first<V: Simd>(v: V) -> f32 {
    let mut a = [0f32; 16];
    v.store(&mut a);
    a[0]
}

/// The CTRNN part on lanes of type `V` (the exact and the fused path's).
#[inline(always)]
fn ctrnn_lanes<V: Simd>(lanes: &mut [FastLanes<V>]) -> f32 {
    let mut acc = V::splat(0.0);
    for k in WARM..WARM + STEPS {
        let s = [V::splat((k % 5) as f32 * 0.1); N_IN];
        for g in lanes.iter_mut() {
            let o = g.think(&s);
            acc = acc + o[0] + o[3];
        }
    }
    first(acc)
}

/// The whole step on lanes of type `V`, as the evaluator steps them
/// (`eval::fast::step_groups`).
#[inline(always)]
fn step_lanes<V: Simd>(fx: &Fixture, lanes: &mut [FastLanes<V>]) -> f32 {
    gpuevo::eval::fast::step_groups(&fx.rs, fx.ch.source(), &fx.tiled, lanes, WARM, WARM + STEPS);
    0.0
}

fast_part!(fast_conc, |fx, lanes, c| {
    let mut acc = Fast::splat(0.0);
    for k in WARM..WARM + STEPS {
        for g in lanes.iter_mut() {
            acc = acc + g.reading(&c, &fx.tiled, k);
        }
    }
    first(acc)
});

fast_part!(fast_wind, |fx, lanes, c| {
    let mut acc = Fast::splat(0.0);
    for k in WARM..WARM + STEPS {
        for g in lanes.iter() {
            let u = g.upwind(&c, &fx.tiled, k);
            acc = acc + u[0] + u[1];
        }
    }
    first(acc)
});

fast_part!(fast_inputs, |fx, lanes, c| {
    let mut acc = Fast::splat(0.0);
    for k in WARM..WARM + STEPS {
        let cr = Fast::splat((k % 7) as f32);
        for g in lanes.iter_mut() {
            let s = g.inputs(&c, cr, [Fast::splat(0.3), Fast::splat(-0.2)]);
            acc = acc + s[0] + s[1] + s[2] + s[3];
        }
    }
    first(acc)
});

fast_part!(fast_ctrnn, |fx, lanes, _c| { ctrnn_lanes(lanes) });

fast_part!(fast_act, |fx, lanes, c| {
    let o = [
        Fast::splat(0.3),
        Fast::splat(-0.1),
        Fast::splat(0.2),
        Fast::splat(0.5),
    ];
    for k in WARM..WARM + STEPS {
        for g in lanes.iter_mut() {
            g.act(&fx.rs, &c, fx.ch.source(), &o, k);
        }
    }
    0.0
});

fast_part!(fast_step, |fx, lanes, _c| { step_lanes(fx, lanes) });

/// `fast_ctrnn` on the fused path.
fn fused_ctrnn(_fx: &Fixture, lanes: &mut [FastLanes<Fma>]) -> f32 {
    #[target_feature(enable = "avx2,fma")]
    unsafe fn fma(lanes: &mut [FastLanes<Fma>]) -> f32 {
        ctrnn_lanes(lanes)
    }
    assert!(std::is_x86_feature_detected!("fma"), "this CPU has no FMA");
    // SAFETY: the fixture asserted AVX2, FMA is checked just above.
    unsafe { fma(lanes) }
}

/// `fast_step` on the fused path.
fn fused_step(fx: &Fixture, lanes: &mut [FastLanes<Fma>]) -> f32 {
    #[target_feature(enable = "avx2,fma")]
    unsafe fn fma(fx: &Fixture, lanes: &mut [FastLanes<Fma>]) -> f32 {
        step_lanes(fx, lanes)
    }
    assert!(std::is_x86_feature_detected!("fma"), "this CPU has no FMA");
    // SAFETY: the fixture asserted AVX2, FMA is checked just above.
    unsafe { fma(fx, lanes) }
}

/// One measured part of the twin.
type Part = fn(&Fixture, &mut [Lanes<L>]) -> f32;

/// One measured part of the fast path.
type FastPart = fn(&Fixture, &mut [FastLanes<Fast>]) -> f32;

fn bench(c: &mut Criterion) {
    let fx = fixture();
    let mut g = c.benchmark_group("step_parts");
    g.sample_size(20);
    g.throughput(Throughput::Elements((GROUPS * L) as u64 * STEPS as u64));
    let parts: [(&str, Part); 6] = [
        ("conc", conc),
        ("wind", wind),
        ("inputs", inputs),
        ("ctrnn", ctrnn),
        ("act", act_part),
        ("step", step),
    ];
    for (name, f) in parts {
        let mut lanes = fx.lanes.clone();
        g.bench_function(format!("twin/{name}"), |b| {
            b.iter(|| std::hint::black_box(f(&fx, &mut lanes)))
        });
    }
    let fast: [(&str, FastPart); 6] = [
        ("conc", fast_conc),
        ("wind", fast_wind),
        ("inputs", fast_inputs),
        ("ctrnn", fast_ctrnn),
        ("act", fast_act),
        ("step", fast_step),
    ];
    for (name, f) in fast {
        let mut lanes = fx.fast.clone();
        g.bench_function(format!("fast/{name}"), |b| {
            b.iter(|| std::hint::black_box(f(&fx, &mut lanes)))
        });
    }
    type FusedPart = fn(&Fixture, &mut [FastLanes<Fma>]) -> f32;
    let fused: [(&str, FusedPart); 2] = [("ctrnn", fused_ctrnn), ("step", fused_step)];
    for (name, f) in fused {
        let mut lanes = fx.fused.clone();
        g.bench_function(format!("fused/{name}"), |b| {
            b.iter(|| std::hint::black_box(f(&fx, &mut lanes)))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
