//! Hand-computed checks of the robot's formulas on synthetic scenarios
//! (uniform odor, uniform wind): sensors, filter, CTRNN step, kinematics,
//! toroid wrap, cost accumulators. The records come from the scalar runner
//! (`strategies::run_one`), which gives the batch backends' results.

use gpuevo::config::Preset;
use gpuevo::ctrnn::{self, Genome, N_GENES, N_HID};
use gpuevo::eval::{EvalSetup, RunPlan, RunSpec};
use gpuevo::plume::{PlumeModel, Scenario};
use gpuevo::robot::RobotState;
use gpuevo::strategies::{run_one, CtrnnController, Env};

/// One recorded step of a CTRNN run (state before moving; `h`: the hidden
/// activations tanh(y + theta) after the step).
struct Rec {
    x: f32,
    y: f32,
    psi: f32,
    c: f32,
    s: [f32; 4],
    h: [f32; N_HID],
    o: [f32; 4],
    v: f32,
    psi_dot: f32,
}

/// Every step of run `run` of `plan`.
fn trace(setup: &EvalSetup, genomes: &[Genome], plan: &RunPlan, run: usize) -> Vec<Rec> {
    let spec = &plan.runs[run];
    let mut c = CtrnnController::new(
        &genomes[spec.genome as usize],
        setup.robot_static(),
        setup.robot.cf_init,
    );
    run_one(setup, spec, &mut c, &Env::standard(), true)
        .1
        .into_iter()
        .map(|s| Rec {
            x: s.x,
            y: s.y,
            psi: s.psi,
            c: s.c,
            s: s.s.unwrap(),
            h: s.h.unwrap(),
            o: s.o.unwrap(),
            v: s.v,
            psi_dot: s.psi_dot,
        })
        .collect()
}

/// A scenario of `frames` frames with concentration `c` everywhere in the plume
/// area and wind (wx, wy) everywhere.
fn uniform(c: u8, wx: f32, wy: f32, frames: u32) -> Scenario {
    let mut p = Preset::builtin(gpuevo::config::PresetKind::Low).unwrap();
    p.plume.frames = frames;
    let m = PlumeModel::new(&p, 1);
    let info = m.info("synthetic");
    let conc = vec![c; (info.nx * info.ny * frames) as usize];
    let wind = vec![[wx, wy]; (info.wnx * info.wny * frames) as usize];
    Scenario { info, conc, wind }
}

fn setup(s: Scenario, steps: u32, c_thr: u8) -> EvalSetup {
    let mut p = Preset::builtin(gpuevo::config::PresetKind::Low).unwrap();
    p.robot.steps = steps;
    p.c_thr = c_thr;
    p.plume.frames = steps;
    EvalSetup::new(&p, vec![s]).unwrap()
}

fn one_run(x0: f32, y0: f32, psi0: f32) -> RunPlan {
    RunPlan {
        runs: vec![RunSpec {
            key: 77,
            genome: 0,
            scenario: 0,
            x0,
            y0,
            psi0,
            stream: 0,
        }],
    }
}

fn genome(f: impl Fn(&mut Vec<f32>)) -> Genome {
    let mut g = vec![0.0; N_GENES];
    f(&mut g);
    Genome::new(g).unwrap()
}

#[test]
fn sensors_by_hand() {
    // c = 100 everywhere, wind blowing toward +x at 1 m/s, robot heading +x (downwind).
    let st = setup(uniform(100, 1.0, 0.0, 4), 4, 0);
    let t = trace(&st, &[genome(|_| {})], &one_run(40.0, 40.0, 0.0), 0);
    let cf = 0.9f32 * 1.0 + 0.1 * 100.0; // updated right after c
    assert_eq!(t[0].c, 100.0);
    assert!(
        (t[0].s[0] - (100.0 - cf) / cf).abs() < 1e-5,
        "s1 {}",
        t[0].s[0]
    );
    assert!(
        (t[0].s[1] - (2.0 * cf / 255.0 - 1.0)).abs() < 1e-6,
        "s2 {}",
        t[0].s[1]
    );
    // heading downwind: angle to the upwind vector is pi -> s3 = 1; perpendicular -> s4 = 0
    assert!((t[0].s[2] - 1.0).abs() < 1e-5, "s3 {}", t[0].s[2]);
    assert!(t[0].s[3].abs() < 1e-5, "s4 {}", t[0].s[3]);
    let cf2 = 0.9 * cf + 0.1 * 100.0;
    assert!((t[1].s[0] - (100.0 - cf2) / cf2).abs() < 1e-5);

    // Robot heading +y (psi = pi/2): upwind vector (-1, 0) is 90 deg from the
    // heading (s3 = 0) and 0 deg from heading + 90 deg (s4 = -1).
    let t = trace(
        &st,
        &[genome(|_| {})],
        &one_run(40.0, 40.0, std::f32::consts::FRAC_PI_2),
        0,
    );
    assert!(
        t[0].s[2].abs() < 1e-5 && (t[0].s[3] + 1.0).abs() < 1e-5,
        "{:?}",
        t[0].s
    );

    // Heading 45 deg into the wind (psi = 135 deg: upwind is 180 deg): |diff| = 45 deg
    // -> s3 = 2 * (pi/4) / pi - 1 = -0.5; heading + 90 = 225 deg: |diff| = 45 deg -> s4 = -0.5.
    let t = trace(
        &st,
        &[genome(|_| {})],
        &one_run(40.0, 40.0, 0.75 * std::f32::consts::PI),
        0,
    );
    assert!(
        (t[0].s[2] + 0.5).abs() < 1e-5 && (t[0].s[3] + 0.5).abs() < 1e-5,
        "{:?}",
        t[0].s
    );

    // Threshold: c = 15 < C_thr = 20 reads 0, so c_f decays and s1 = -1.
    let st = setup(uniform(15, 1.0, 0.0, 3), 3, 20);
    let t = trace(&st, &[genome(|_| {})], &one_run(40.0, 40.0, 0.0), 0);
    assert_eq!(t[0].c, 0.0);
    assert!((t[0].s[0] + 1.0).abs() < 1e-6);
    assert!((t[0].s[1] - (2.0 * 0.9 / 255.0 - 1.0)).abs() < 1e-6);
    // Outside the plume area (border) the concentration is 0.
    let st = setup(uniform(100, 1.0, 0.0, 3), 3, 0);
    let t = trace(&st, &[genome(|_| {})], &one_run(-10.0, 40.0, 0.0), 0);
    assert_eq!(t[0].c, 0.0);
}

#[test]
fn ctrnn_step_and_kinematics_by_hand() {
    let st = setup(uniform(50, 1.0, 0.0, 2), 2, 0);
    // A small network: w_in[s1 -> h0] = 0.5, w_hh[h0 -> h0] = 1, theta_h[0] = 0.2,
    // 1/tau_0 = 0.8; w_ho[h0 -> o3] = 1.5 (speed), theta_o[o2] = 1 (turn left), theta_o[o1] = -1.
    let g = genome(|g| {
        g[ctrnn::W_IN] = 0.5;
        g[ctrnn::W_HH] = 1.0;
        g[ctrnn::THETA_H] = 0.2;
        g[ctrnn::INV_TAU] = 0.8;
        g[ctrnn::W_HO + 2] = 1.5;
        g[ctrnn::THETA_O] = -1.0;
        g[ctrnn::THETA_O + 1] = 1.0;
    });
    let t = trace(&st, std::slice::from_ref(&g), &one_run(30.0, 30.0, 0.0), 0);
    // by hand in f64
    let cf = 0.9 + 0.1 * 50.0;
    let s1: f64 = (50.0 - cf) / cf;
    let a0 = (0.0f64 + 0.2).tanh(); // activation of the initial state y = 0
    let y0 = 0.0 + 0.5 * 0.8 * (-0.0 + 1.0 * a0 + 0.5 * s1);
    let a_new = (y0 + 0.2).tanh();
    assert!(
        (t[0].h[0] as f64 - a_new).abs() < 1e-5,
        "tanh(y0 + theta) {} vs {a_new}",
        t[0].h[0]
    );
    for j in 1..10 {
        assert_eq!(
            t[0].h[j], 0.0,
            "neurons with 1/tau = 0 hold their state (0, theta 0)"
        );
    }
    let o = [(-1.0f64).tanh(), (1.0f64).tanh(), (1.5 * a_new).tanh(), 0.0];
    for (i, (got, want)) in t[0].o.iter().zip(o).enumerate() {
        assert!(
            (*got as f64 - want).abs() < 1e-5,
            "o{} {got} vs {want}",
            i + 1
        );
    }
    let v = (o[2] + 1.0) / 2.0 * 0.4;
    let w = (o[1] - o[0]) / 2.0 * 0.5;
    assert!((t[0].v as f64 - v).abs() < 1e-6 && (t[0].psi_dot as f64 - w).abs() < 1e-6);
    // the robot moved along its heading (+x) by v dt, then turned left by w dt
    assert!((t[1].x as f64 - (30.0 + v * 0.5)).abs() < 1e-5 && (t[1].y - 30.0).abs() < 1e-6);
    assert!(
        (t[1].psi as f64 - w * 0.5).abs() < 1e-6,
        "psi {} vs {}",
        t[1].psi,
        w * 0.5
    );
}

#[test]
fn toroid_wraps_with_random_reappearance() {
    let st = setup(uniform(0, 1.0, 0.0, 3), 3, 0);
    // full speed straight up from just below the top edge of the world (100 m)
    let g = genome(|g| g[ctrnn::THETA_O + 2] = 2.0);
    let plan = one_run(50.0, 99.9, std::f32::consts::FRAC_PI_2);
    let t = trace(&st, std::slice::from_ref(&g), &plan, 0);
    let v = ((2.0f64).tanh() + 1.0) / 2.0 * 0.4;
    let y_expect = 99.9 + v * 0.5 - 120.0;
    assert!(
        (t[1].y as f64 - y_expect).abs() < 1e-4,
        "wrapped y {} vs {y_expect}",
        t[1].y
    );
    let x_expect = -20.0 + 120.0 * gpuevo::rng::uniform(77, 0, 0, gpuevo::rng::purpose::TOROID_X);
    assert!(
        (t[1].x - x_expect).abs() < 1e-4,
        "x after wrap {} vs drawn {x_expect}",
        t[1].x
    );
    // sideways exit to the right: x wraps, y is drawn
    let plan = one_run(99.95, 40.0, 0.0);
    let t = trace(&st, &[g], &plan, 0);
    assert!(
        (t[1].x as f64 - (99.95 + v * 0.5 - 120.0)).abs() < 1e-4,
        "x {}",
        t[1].x
    );
    let y_expect = -20.0 + 120.0 * gpuevo::rng::uniform(77, 0, 0, gpuevo::rng::purpose::TOROID_Y);
    assert!((t[1].y - y_expect).abs() < 1e-4);
}

#[test]
fn accumulators_and_cost() {
    // A robot that does not move (v = 0: theta_o[o3] = -2 -> o3 = tanh(-2) ~ -0.96, not 0),
    // so use start inside the 6 m circle and O4 always on: Q = 1 and O4 = 1 every step.
    let st = setup(uniform(40, 1.0, 0.0, 10), 10, 0);
    let src = st.scenarios[0].info.source;
    let g = genome(|g| {
        g[ctrnn::THETA_O + 2] = -2.0;
        g[ctrnn::THETA_O + 3] = 1.0;
    });
    let plan = one_run(src[0] + 1.0, src[1], 0.0);
    let states: Vec<RobotState> = {
        let mut e = gpuevo::eval::cpu::CpuEvaluator::new(st.clone());
        use gpuevo::eval::Evaluator;
        e.run_states(std::slice::from_ref(&g), &plan).unwrap()
    };
    assert_eq!(states[0].n, [0, 0, 0, 10]);
    assert_eq!(states[0].c_sum, 400);
    let r = st.finalize(&states[0], &plan.runs[0]);
    assert!(r.passed && r.ended);
    assert_eq!(r.mi_norm, 0.0, "H(Q) = 0 gives 0");
    assert!((r.c_mean - 40.0).abs() < 1e-12);
    let expect = r.d_t - 2.0 * 40.0 - 50.0 - 50.0;
    assert!((r.cost - expect).abs() < 1e-9);
    assert!(r.d_t < 1.2, "the robot barely moved: {}", r.d_t);
}
