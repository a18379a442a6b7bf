//! Per-part cost of one robot step on the CPU (criterion, one thread): each
//! part of `Lanes::robots_step` run on its own over the same block of lane
//! groups and the same frames the evaluator uses (a low-turbulence scenario,
//! robots spread over the world by 200 warm-up steps), so the parts can be
//! compared with the whole step. Throughput is in robot-steps; divide the
//! time per element by the clock to get cycles per robot-step (the closing
//! notes of issue 13 do, at the TSC's 2.6 GHz).
//!
//! Parts: `conc` (the u8 frame gather and threshold), `wind` (bilinear wind
//! sample), `inputs` (c_f filter, s1..s4 with two atan2), `ctrnn` (the CTRNN
//! update and outputs: 180 multiply-adds, 14 tanh), `act` (accumulators,
//! kinematics, toroid), `step` (the whole `robots_step`), `step_fast` (the
//! evaluator's fast path, `eval::cpu::step_block`).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use gpuevo::config::{Preset, PresetKind};
use gpuevo::ctrnn::{random_genomes, N_IN};
use gpuevo::eval::{cpu, EvalSetup, RunPlan, StartMode};
use gpuevo::plume::{self, PlumeModel, Scenario};
use gpuevo::robot::{
    accumulate, act, ctrnn_inputs, sense_reading, sense_upwind, FrameView, Lanes, Pose, RobotChunk,
    RobotState, RobotStatic,
};

const L: usize = cpu::LANES;
const GROUPS: usize = 32;
const WARM: u32 = 200;
const STEPS: u32 = 100;

struct Fixture {
    rs: RobotStatic,
    ch: RobotChunk,
    scen: Scenario,
    lanes: Vec<Lanes<L>>,
    genomes: Vec<gpuevo::ctrnn::Genome>,
    /// Genome of each robot, in lane order.
    genome_of: Vec<u32>,
}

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
    Fixture {
        rs,
        ch,
        scen,
        lanes,
        genome_of: states.iter().map(|s| s.genome).collect(),
        genomes,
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
    for k in WARM..WARM + STEPS {
        for lg in lanes.iter_mut() {
            for l in 0..L {
                let c = (k % 7) as f32;
                let up = [lg.hy[l], lg.hx[l] * 0.5];
                let s = ctrnn_inputs(&fx.rs, c, &mut lg.cf[l], up, lg.hx[l], lg.hy[l]);
                acc += s[0] + s[1] + s[2] + s[3];
            }
        }
    }
    acc
});

part!(ctrnn, |fx, lanes| {
    let mut acc = 0f32;
    for k in WARM..WARM + STEPS {
        let s = [[(k % 5) as f32 * 0.1; L]; N_IN];
        for lg in lanes.iter_mut() {
            let o = lg.think(&fx.rs, &s);
            acc += o[0][0] + o[3][L - 1];
        }
    }
    acc
});

part!(act_part, |fx, lanes| {
    let rs = &fx.rs;
    for k in WARM..WARM + STEPS {
        for lg in lanes.iter_mut() {
            for l in 0..L {
                let q = accumulate(
                    rs,
                    fx.ch.source(),
                    lg.x[l],
                    lg.y[l],
                    lg.h[0][l] >= 0.0,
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
                let v = lg.h[1][l].clamp(0.0, 1.0) * rs.v_max;
                let w = lg.h[2][l].clamp(-1.0, 1.0) * rs.psi_dot_max;
                act(rs, &mut p, v, w, lg.key[l], lg.entity[l], k);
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

/// The evaluator's fast path (`eval::fast`, AVX2 when present) over the
/// same robots, loads and stores included (once per 100 steps here; once
/// per run in the evaluator).
fn step_fast(fx: &Fixture, lanes: &mut [Lanes<L>]) -> f32 {
    let ch = RobotChunk::new(WARM, WARM + STEPS, 0, L as u32, &fx.scen);
    let mut st: Vec<Vec<RobotState>> = lanes
        .iter()
        .map(|lg| {
            let mut s = vec![RobotState::default(); L];
            lg.store(&mut s);
            for (l, r) in s.iter_mut().enumerate() {
                (r.entity, r.key) = (lg.entity[l], lg.key[l]);
            }
            s
        })
        .collect();
    let gs: Vec<Vec<&[f32]>> = fx
        .genome_of
        .chunks(L)
        .map(|c| c.iter().map(|&g| fx.genomes[g as usize].genes()).collect())
        .collect();
    cpu::run_block(&fx.rs, &ch, &fx.scen, &mut st, &gs);
    st[0][0].x
}

/// One measured part.
type Part = fn(&Fixture, &mut [Lanes<L>]) -> f32;

fn bench(c: &mut Criterion) {
    let fx = fixture();
    let mut g = c.benchmark_group("step_parts");
    g.sample_size(20);
    g.throughput(Throughput::Elements((GROUPS * L) as u64 * STEPS as u64));
    let parts: [(&str, Part); 7] = [
        ("conc", conc),
        ("wind", wind),
        ("inputs", inputs),
        ("ctrnn", ctrnn),
        ("act", act_part),
        ("step", step),
        ("step_fast", step_fast),
    ];
    for (name, f) in parts {
        let mut lanes = fx.lanes.clone();
        g.bench_function(name, |b| {
            b.iter(|| std::hint::black_box(f(&fx, &mut lanes)))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
