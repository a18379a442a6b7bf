//! The mechanistic analyses of issue 25 (`analyze interval-replace`,
//! `correlations`, `static-plume`, `o4-histogram`, the timed puffs, the grid
//! classes, the gradient over the entire run, the wind angle's spread, the
//! typical run and the animation), each on a scripted controller or a
//! constructed genome whose answer is known.

use gpuevo::analysis::{
    correlations, gradient, grid, interval_replace, o4_hist, puffs, replace, static_plume,
    wind_angle,
};
use gpuevo::config::{Preset, PresetKind};
use gpuevo::ctrnn::{random_genomes, Genome, N_HID, N_IN, N_OUT, W_IN};
use gpuevo::eval::{EvalSetup, RunPlan, RunSpec, StartMode};
use gpuevo::plume::{self, PlumeModel};
use gpuevo::robot::step::{self, StepConsts};
use gpuevo::strategies::{
    run_all, run_one, Act, Controller, CtrnnController, Env, Internals, Obs, Odor, PuffSchedule,
    Replace, ReplaceOn, StrategyKind, World,
};

use crate::common::gpuevo;

/// A 200 s low scenario (400 frames), `plume_box` around the source when
/// `near` (so Q takes both values along a run).
fn setup(near: bool) -> EvalSetup {
    let mut p = Preset::builtin(PresetKind::Low).unwrap();
    p.plume.frames = 400;
    p.robot.steps = 400;
    if near {
        let [sx, sy] = p.plume.source;
        p.robot.plume_box = [sx - 4.0, sx + 4.0, sy - 4.0, sy + 4.0];
    }
    let s = plume::cpu::generate(&PlumeModel::new(&p, 5), |_| {});
    EvalSetup::new(&p, vec![s]).unwrap()
}

fn wrap(a: f32) -> f32 {
    gpuevo::analysis::wrap_pi(a as f64) as f32
}

/// A genome with every weight from input `input` to the hidden layer zero:
/// the network cannot see that input.
fn blind_to(input: usize, seed: u32) -> Genome {
    let mut genes = random_genomes(1, seed)[0].genes().to_vec();
    for i in 0..N_HID {
        genes[W_IN + input * N_HID + i] = 0.0;
    }
    Genome::new(genes).unwrap()
}

/// The paper's test on a network that ignores s1: replacing s1 (for the
/// whole run or for any interval) never moves its o4, while replacing s2,
/// which it sees, does.
#[test]
fn a_controller_that_ignores_s1_keeps_its_o4_under_s1_replacement() {
    let setup = setup(true);
    let plan = RunPlan::single(4, 8, StartMode::Plume, &setup.robot);
    let mut checked = 0;
    for seed in [23, 24, 25, 26] {
        let genome = blind_to(0, seed);
        // the whole run: the shadow copy's I/H with s1-baseline is the normal one
        let r = replace::replace(
            &setup,
            &genome,
            &replace::ReplaceOpts {
                runs: 8,
                key: 4,
                start: StartMode::Plume,
                scenarios: vec![0],
                inputs: vec![],
                with: replace::With::Papers,
                on: ReplaceOn::Shadow,
                specs: Some(plan.runs.clone()),
            },
        );
        assert_eq!(r.rows.len(), 4);
        assert_eq!(r.rows[1].input, replace::PaperTest::S1Baseline.label());
        assert_eq!(r.rows[1].mi_norm_mean, r.rows[0].mi_norm_mean);
        // intervals
        let o = interval_replace::IntervalOpts {
            tests: vec![replace::PaperTest::S1Baseline, replace::PaperTest::S2Low],
            durations_s: vec![0.5, 2.5, 10.0, 60.0],
            onsets_per_run: 3,
            spacing_s: 10.0,
            after_s: 5.0,
        };
        let s = interval_replace::sample(&setup, &genome, &plan.runs, &o);
        let cells = |t: &str| -> Vec<&interval_replace::Cell> {
            s.cells.iter().filter(|c| c.test == t).collect()
        };
        if cells("s1-baseline")[0].onsets == 0 {
            continue; // this genome never identifies the source: no onset
        }
        checked += 1;
        for c in cells("s1-baseline") {
            assert_eq!(c.flipped_fraction, Some(0.0), "{c:?}");
            assert_eq!(c.mean_peak_change, Some(0.0), "{c:?}");
        }
        assert_eq!(s.shortest_effective_s[0], ("s1-baseline".to_string(), None));
        // s2 is seen: a long s2 = -1 moves o4 away from its source state
        let moved = cells("s2-low")
            .iter()
            .any(|c| c.mean_peak_change.unwrap() != 0.0);
        assert!(moved, "s2-low never moved o4: {:?}", cells("s2-low"));
    }
    assert!(checked >= 2, "too few genomes had onsets ({checked})");
}

/// A replacement inside `Replace::Window` acts in its interval only.
#[test]
fn a_window_replacement_acts_only_in_its_interval() {
    let setup = setup(false);
    let g = &random_genomes(1, 31)[0];
    let (rs, cf) = (setup.robot_static(), setup.robot.cf_init);
    let spec = RunPlan::single(2, 1, StartMode::Plume, &setup.robot).runs[0];
    let rep = Replace::Window {
        inner: Box::new(Replace::Const {
            input: 2,
            value: 0.25,
        }),
        from_s: 50.0,
        to_s: 60.0,
    };
    let mut c = CtrnnController::new(g, rs, cf).replacing(rep, ReplaceOn::Driving);
    let (_, st) = run_one(&setup, &spec, &mut c, &Env::standard(), true);
    let mut plain = CtrnnController::new(g, rs, cf);
    let (_, base) = run_one(&setup, &spec, &mut plain, &Env::standard(), true);
    for (a, b) in st.iter().zip(&base) {
        if a.t < 50.0 {
            assert_eq!(a.s, b.s, "before the window at t = {}", a.t);
        } else if a.t < 60.0 {
            assert_eq!(a.s.unwrap()[2], 0.25, "in the window at t = {}", a.t);
        }
    }
    // after the window the network sees its own s3 again
    assert!(st
        .iter()
        .filter(|s| s.t >= 60.0)
        .all(|s| s.s.unwrap()[2] != 0.25));
}

/// c_f held at 0 (its floor): s2 = -1 always, s1 = -1 without odor and
/// huge with it.
#[test]
fn c_f_held_at_zero_gives_the_floor_inputs() {
    let setup = setup(false);
    let g = &random_genomes(1, 32)[0];
    let (rs, cf) = (setup.robot_static(), setup.robot.cf_init);
    let spec = RunPlan::single(2, 1, StartMode::Plume, &setup.robot).runs[0];
    let mut c = CtrnnController::new(g, rs, cf).replacing(Replace::CfZero, ReplaceOn::Driving);
    let (_, st) = run_one(&setup, &spec, &mut c, &Env::standard(), true);
    let (mut odor, mut clean) = (0, 0);
    for s in &st {
        let si = s.s.unwrap();
        assert_eq!(si[1], -1.0);
        if s.c > 0.0 {
            assert!(si[0] > 1e20, "s1 {} at c {}", si[0], s.c);
            odor += 1;
        } else {
            assert_eq!(si[0], -1.0);
            clean += 1;
        }
    }
    assert!(
        odor > 10 && clean > 0,
        "{odor} steps in odor, {clean} without"
    );
}

/// Turns at a constant rate (rad/s) at a constant speed.
struct ConstantTurn(f32);
impl Controller for ConstantTurn {
    fn step(&mut self, _: &Obs, _: f32) -> Act {
        Act {
            v: 0.2,
            psi_dot: self.0,
            o4: false,
        }
    }
}

/// Keeps the wind at theta0 + a sin(2 pi t / period) from the heading.
struct SwingWindAngle {
    theta0: f32,
    a: f32,
    period: f32,
}
impl Controller for SwingWindAngle {
    fn step(&mut self, o: &Obs, dt: f32) -> Act {
        // the target of the next step's heading
        let t = o.t + dt;
        let target = self.theta0 + self.a * (std::f32::consts::TAU * t / self.period).sin();
        Act {
            v: 0.3,
            psi_dot: -wrap(target - o.upwind_angle()) / dt,
            o4: false,
        }
    }
}

/// Bessel J0 by its series.
fn bessel_j0(x: f64) -> f64 {
    let (mut term, mut sum) = (1.0, 1.0);
    for k in 1..40 {
        term *= -(x / 2.0).powi(2) / (k as f64 * k as f64);
        sum += term;
    }
    sum
}

/// A robot turning at a constant rate sees the wind from every side
/// equally: the histogram is flat and the circular spread has no mean
/// direction (R ~ 0); a robot swinging its wind angle by +-a around
/// theta0 has circular mean theta0 and circular sd sqrt(-2 ln J0(a)).
#[test]
fn wind_angle_and_spread_of_a_constant_turn_and_a_swing() {
    let setup = setup(false);
    let o = wind_angle::WindAngleOpts {
        runs: 4,
        key: 3,
        t_min: 50.0,
        wind: 1.0,
        bins: 12,
    };
    // 299 samples at t in (50, 199.5]: exactly 3 turns
    let w = std::f32::consts::TAU * 3.0 / (299.0 * 0.5);
    let make = move |_: usize| Box::new(ConstantTurn(w)) as Box<dyn Controller>;
    let r = wind_angle::wind_angle(&setup, &make, &o);
    assert_eq!(r.samples, 4 * 299);
    let sd = r.std_deg.unwrap().to_radians();
    let big_r = (-sd * sd / 2.0).exp();
    assert!(
        big_r < 0.02,
        "resultant length {big_r} (sd {} deg)",
        r.std_deg.unwrap()
    );
    let mean = r.counts.iter().sum::<f64>() / 12.0;
    for c in &r.counts {
        assert!((c - mean).abs() <= 0.1 * mean, "{:?}", r.counts);
    }
    for (theta0, a) in [(-50.0f32, 0.5f32), (70.0, 0.3)] {
        let make = move |_: usize| {
            Box::new(SwingWindAngle {
                theta0: theta0.to_radians(),
                a,
                period: 149.5 / 10.0,
            }) as Box<dyn Controller>
        };
        let r = wind_angle::wind_angle(&setup, &make, &o);
        let want_sd = (-2.0 * bessel_j0(a as f64).ln()).sqrt().to_degrees();
        let (m, sd) = (r.mean_deg.unwrap(), r.std_deg.unwrap());
        assert!((m - theta0 as f64).abs() < 1.0, "mean {m} for {theta0}");
        assert!((sd - want_sd).abs() < 1.0, "sd {sd}, theory {want_sd}");
    }
}

/// A linear controller: o1 = 0.5 s2 - 0.2, o2 = -0.3 s1, o3 = 0, o4 = s3 + 2 s4.
struct Linear {
    k: StepConsts<f32>,
    cf: f32,
    psi_dot_max: f32,
    v_max: f32,
    last: Option<Internals>,
}
impl Controller for Linear {
    fn step(&mut self, o: &Obs, _: f32) -> Act {
        let s: [f32; N_IN] = step::inputs(&self.k, o.c, &mut self.cf, o.up, o.hx, o.hy);
        let out: [f32; N_OUT] = [0.5 * s[1] - 0.2, -0.3 * s[0], 0.0, s[2] + 2.0 * s[3]];
        self.last = Some(Internals {
            s,
            h: [0.0; N_HID],
            o: out,
            o4_scored: out[3],
        });
        Act {
            v: (out[2] + 1.0) * 0.5 * self.v_max,
            psi_dot: (out[1] - out[0]) * 0.5 * self.psi_dot_max,
            o4: out[3] >= 0.0,
        }
    }
    fn internals(&self) -> Option<Internals> {
        self.last
    }
}

fn pearson_direct(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let cov: f64 = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - ma) * (y - mb))
        .sum::<f64>()
        / n;
    let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum::<f64>() / n;
    let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum::<f64>() / n;
    cov / (va * vb).sqrt()
}

#[test]
fn correlations_of_a_known_linear_controller() {
    let setup = setup(false);
    let rs = setup.robot_static();
    let make = |_: usize| {
        Box::new(Linear {
            k: StepConsts::new(&rs),
            cf: setup.robot.cf_init,
            psi_dot_max: rs.psi_dot_max,
            v_max: rs.v_max,
            last: None,
        }) as Box<dyn Controller>
    };
    let plan = RunPlan::single(6, 6, StartMode::Plume, &setup.robot);
    let c = correlations::correlations(&setup, &make, &plan.runs[..1], &plan.runs, true);
    let close = |x: Option<f64>, want: f64| x.is_some_and(|v| (v - want).abs() < 1e-6);
    // exact linear relations
    let p = c.pair(1, 0);
    assert!(
        close(p.r_typical, 1.0) && close(p.r_pooled, 1.0) && close(p.r_median, 1.0),
        "{p:?}"
    );
    let p = c.pair(0, 1);
    assert!(close(p.r_typical, -1.0) && close(p.r_pooled, -1.0), "{p:?}");
    // a constant output has no correlation
    assert_eq!(c.pair(0, 2).r_typical, None);
    assert_eq!(c.pair(3, 2).r_pooled, None);
    // a mixed one equals the textbook formula on the same steps
    let runs = run_all(&setup, &plan.runs[..1], &make, &Env::standard(), true);
    let st = &runs[0].1;
    let s3: Vec<f64> = st.iter().map(|s| s.s.unwrap()[2] as f64).collect();
    let o4: Vec<f64> = st.iter().map(|s| s.o.unwrap()[3] as f64).collect();
    let want = pearson_direct(&s3, &o4);
    assert!(
        want.abs() > 0.1 && want.abs() < 0.999,
        "a mixed relation: {want}"
    );
    assert!(
        close(c.pair(2, 3).r_typical, want),
        "{:?} vs {want}",
        c.pair(2, 3)
    );
    // psi_dot = 0.25 (-0.3 s1 - 0.5 s2 + 0.2): the same as o2 - o1
    let o21: Vec<f64> = st
        .iter()
        .map(|s| (s.o.unwrap()[1] - s.o.unwrap()[0]) as f64)
        .collect();
    let s1: Vec<f64> = st.iter().map(|s| s.s.unwrap()[0] as f64).collect();
    assert!(close(c.pair(0, 4).r_typical, pearson_direct(&s1, &o21)));
    assert_eq!(c.pair(0, 1).paper, Some(-0.52));
}

/// FSM-low on a static artificial plume from above it: it follows a low
/// isoline to the source without losing the odor, its readings in a
/// narrow band, while the concentration on the plume's axis rises
/// fourfold over the same stretch.
#[test]
fn a_static_plume_isoline_is_followed_by_fsm_low() {
    let setup = setup(false);
    let fsm = gpuevo::strategies::Strategy::fsm(StrategyKind::FsmLow, None);
    let make = |_: usize| fsm.controller(&setup);
    let p = static_plume::plume_runs(&setup, &make, static_plume::PlumeKind::Artificial, 0, 10, 7);
    let high = &p.high_low[0];
    assert!(high.ended, "{high:?}");
    assert_eq!(high.odor_fraction, Some(1.0), "{high:?}");
    let (q25, q75) = (high.level_q25.unwrap(), high.level_q75.unwrap());
    assert!(q75 - q25 <= 5.0, "readings {q25}..{q75} while following");
    // while the plume's axis rises fourfold along the way to the source
    let f = static_plume::artificial_frame(&setup.scenarios[0]);
    let info = &setup.scenarios[0].info;
    let at =
        |x: f32, y: f32| f[((y / info.cell) as u32 * info.nx + (x / info.cell) as u32) as usize];
    assert!(at(50.0, 40.0) < 60 && at(13.0, 40.0) > 200);
}

/// o4 >= 0 unless the reading is above 50; no network, so no o4 value.
struct O4ByReading;
impl Controller for O4ByReading {
    fn step(&mut self, o: &Obs, _: f32) -> Act {
        Act {
            v: 0.3,
            psi_dot: 0.05,
            o4: o.c <= 50.0,
        }
    }
}

/// o4 = -1 where the reading is above 50, +1 elsewhere (as a network's
/// value), circling with a 6 m radius.
struct O4Valued(f32);
impl Controller for O4Valued {
    fn step(&mut self, o: &Obs, _: f32) -> Act {
        self.0 = if o.c > 50.0 { -1.0 } else { 1.0 };
        Act {
            v: 0.3,
            psi_dot: 0.05,
            o4: self.0 >= 0.0,
        }
    }
    fn internals(&self) -> Option<Internals> {
        Some(Internals {
            s: [0.0; N_IN],
            h: [0.0; N_HID],
            o: [0.0, 0.0, 0.0, self.0],
            o4_scored: self.0,
        })
    }
}

#[test]
fn o4_histograms_count_the_steps_inside_and_outside_6_m() {
    let setup = setup(true);
    let plan = RunPlan::single(8, 6, StartMode::Plume, &setup.robot);
    let make = |_: usize| Box::new(O4Valued(0.0)) as Box<dyn Controller>;
    let h = o4_hist::o4_hist(&setup, &make, &plan.runs[..1], &plan.runs);
    let runs = run_all(&setup, &plan.runs, &make, &Env::standard(), true);
    let (mut inside, mut inside_low, mut outside, mut outside_low) = (0, 0, 0, 0);
    for s in runs.iter().flat_map(|r| r.1.iter()) {
        let low = s.c > 50.0;
        if s.d <= 6.0 {
            inside += 1;
            inside_low += low as usize;
        } else {
            outside += 1;
            outside_low += low as usize;
        }
    }
    let p = &h.pool;
    assert_eq!((p.inside.steps, p.outside.steps), (inside, outside));
    assert!(
        inside > 100 && outside > 100,
        "{inside} inside, {outside} outside"
    );
    // every o4 is -1 (bin 0) or +1 (the last bin)
    assert_eq!(p.inside.counts[0] as usize, inside_low);
    assert_eq!(
        p.inside.counts[o4_hist::BINS - 1] as usize,
        inside - inside_low
    );
    assert_eq!(p.outside.counts[0] as usize, outside_low);
    let mean_in = (inside - 2 * inside_low) as f64 / inside as f64;
    assert!((p.inside.mean.unwrap() - mean_in).abs() < 1e-12);
    // readings are higher near the source: o4 is lower there
    assert!(p.mean_gap.unwrap() > 0.0, "{:?}", p.mean_gap);
    // a controller without a network has no o4 values to histogram
    let make = |_: usize| Box::new(O4ByReading) as Box<dyn Controller>;
    let none = o4_hist::o4_hist(&setup, &make, &plan.runs[..1], &plan.runs);
    assert_eq!(none.pool.inside.steps + none.pool.outside.steps, 0);
}

/// Turns left at 0.2 rad/s while it smells odor, else goes straight.
struct TurnWhileOdor;
impl Controller for TurnWhileOdor {
    fn step(&mut self, o: &Obs, _: f32) -> Act {
        Act {
            v: 0.2,
            psi_dot: if o.c > 0.0 { 0.2 } else { 0.0 },
            o4: false,
        }
    }
}

/// The timed puffs read `level` exactly in [onset, onset + 5 s), and the
/// numbers of a robot that turns only while it smells are known: its
/// largest turn rate, its net rotation, and that its search heading comes
/// back at once.
#[test]
fn timed_puffs_and_their_numbers() {
    let setup = setup(false);
    let sched = PuffSchedule::new(30.0, 5.0, &[50.0, 120.0]).unwrap();
    let env = Env {
        odor: Odor::Schedule(sched),
        wind: Some([1.0, 0.0]),
        world: World::Infinite,
        frame: None,
    };
    let spec = RunSpec {
        key: 1,
        genome: 0,
        scenario: 0,
        x0: 40.0,
        y0: 40.0,
        psi0: 1.0,
        stream: 0,
    };
    let (_, st) = run_one(&setup, &spec, &mut TurnWhileOdor, &env, true);
    for s in &st {
        let on = (50.0..55.0).contains(&s.t) || (120.0..125.0).contains(&s.t);
        assert_eq!(s.c, if on { 30.0 } else { 0.0 }, "t = {}", s.t);
    }
    let n: puffs::TimedNumbers = puffs::timed_numbers(&st, 50.0, 120.0);
    assert!((n.turn_max.unwrap() - 0.2).abs() < 1e-6);
    assert_eq!(n.turn_min, Some(0.0));
    // 10 steps at 0.2 rad/s: 1 rad
    let loops = n.loops.unwrap();
    assert!(
        (loops - 1.0 / std::f64::consts::TAU).abs() < 1e-3,
        "{loops}"
    );
    assert_eq!(n.moving, Some(1.0));
    // the search heading is 1 rad off after the puff: it does not come back
    assert_eq!(n.effect_s, None);
    // the whole test with the scripted controller: no variants without a genome
    let make = |_: usize| Box::new(TurnWhileOdor) as Box<dyn Controller>;
    let pool = RunPlan::single(3, 5, StartMode::Random, &setup.robot);
    let r = puffs::puffs(
        &setup,
        &make,
        &puffs::PuffOpts {
            levels: vec![30.0],
            spec,
            pool: pool.runs.clone(),
            wind: 1.0,
            t_first: 50.0,
            onsets: vec![50.0, 120.0],
            onset_level: 30.0,
            genome: None,
        },
    );
    assert_eq!(r.timed.len(), 1);
    assert_eq!(r.timed[0].pool_runs, 5);
    assert!((r.timed[0].loops_median.unwrap() - 1.0 / std::f64::consts::TAU).abs() < 1e-3);
    assert_eq!(r.source_pool[0].runs, 5);
}

/// The grid's classes: a robot driving straight upwind in a constant wind
/// passes within 6 m of the source exactly where its straight path comes
/// that close, and ends there where its end point does.
#[test]
fn grid_classes_follow_the_geometry_of_an_upwind_drive() {
    struct Upwind;
    impl Controller for Upwind {
        fn step(&mut self, o: &Obs, dt: f32) -> Act {
            let e = o.upwind_angle();
            Act {
                v: if e.abs() > 0.01 { 0.0 } else { 0.1 },
                psi_dot: e / dt,
                o4: true,
            }
        }
    }
    let setup = setup(false);
    let make = |_: usize| Box::new(Upwind) as Box<dyn Controller>;
    let g = grid::grid(
        &setup,
        &make,
        &grid::GridOpts {
            cell: 4.0,
            runs_per_cell: 1,
            key: 5,
            world: World::Infinite,
            wind: Some([1.0, 0.0]),
            scenario: 0,
        },
    )
    .unwrap();
    let [sx, sy] = setup.scenarios[0].info.source;
    let travel = 0.1 * 0.5 * 399.0f32;
    let (mut ends, mut passes) = (0, 0);
    for c in &g.cells {
        let dy = (c.y - sy).abs();
        let end = ((c.x - travel - sx).powi(2) + dy * dy).sqrt();
        // nearest point of the segment [x - travel, x] at height y
        let nx = sx.clamp(c.x - travel, c.x);
        let near = ((nx - sx).powi(2) + dy * dy).sqrt();
        if (end - 6.0).abs() < 0.5 || (near - 6.0).abs() < 0.5 {
            continue;
        }
        assert_eq!(c.p_within_6m == 1.0, end < 6.0, "end of ({}, {})", c.x, c.y);
        assert_eq!(c.p_passed == 1.0, near < 6.0, "path of ({}, {})", c.x, c.y);
        let want = if end < 6.0 {
            1.0
        } else if near < 6.0 {
            0.5
        } else {
            0.0
        };
        assert_eq!(c.class(), want);
        ends += (end < 6.0) as usize;
        passes += (near < 6.0 && end >= 6.0) as usize;
    }
    assert!(ends >= 4 && passes >= 4, "{ends} end, {passes} pass only");
    assert_eq!(g.ends + g.passes_only + g.never, 400);
    let max = g.cells.iter().map(|c| c.d_t_max).fold(0.0, f64::max);
    assert_eq!(g.d_t_max, max);
}

/// Over the entire run the gradient is sampled where the raw frame has
/// one, whether the robot senses odor or not: with the threshold above
/// every reading, no step is in odor and the entire run still gives the
/// ramp's up-gradient direction.
#[test]
fn the_gradient_over_the_entire_run_needs_no_reading() {
    let mut setup = setup(false);
    let mut scen = setup.scenarios[0].clone();
    let (nx, cells) = (scen.info.nx as usize, scen.cells());
    for (k, v) in scen.conc.iter_mut().enumerate() {
        *v = (254 - ((k % cells) % nx).min(254)) as u8;
    }
    setup.scenarios = std::sync::Arc::new(vec![scen]);
    setup.c_thr = 255;
    struct Heading(f32);
    impl Controller for Heading {
        fn step(&mut self, o: &Obs, dt: f32) -> Act {
            let e = wrap(self.0 - o.hy.atan2(o.hx));
            Act {
                v: if e.abs() > 0.01 { 0.0 } else { 0.05 },
                psi_dot: e / dt,
                o4: false,
            }
        }
    }
    let make = |_: usize| Box::new(Heading(std::f32::consts::FRAC_PI_2)) as Box<dyn Controller>;
    let g = gradient::gradient(
        &setup,
        &make,
        &gradient::GradientOpts {
            runs: 3,
            key: 2,
            start: StartMode::Plume,
            h: 1.0,
            bins: 36,
            scenarios: vec![0],
        },
    );
    assert_eq!(g.in_odor.samples, 0);
    assert!(g.entire_run.samples > 1000);
    // up-gradient is -x; heading +y: psi_c = +90 deg
    assert!((g.entire_run.mean_deg.unwrap() - 90.0).abs() < 1.0);
    // 90 deg is the edge of two 10 deg bins
    let peak = g.entire_run.peak_abs_deg.unwrap();
    assert!(peak == 85.0 || peak == 95.0, "{peak}");
    assert!(g.entire_run.resultant_length.unwrap() > 0.99);
}

/// `trace --typical --animate`: the run the rule picks, and its animation
/// frame by frame (one every --every steps and the last, held 2 s).
#[test]
fn trace_typical_writes_the_rules_run_and_its_animation() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t");
    let cache = dir.path().join("c");
    let gif = dir.path().join("a/run.gif");
    let o = gpuevo(&[
        "trace",
        "--fsm",
        "low",
        "--typical",
        "--animate",
        gif.to_str().unwrap(),
        "--every",
        "100",
        "--fps",
        "10",
        "--out",
        out.to_str().unwrap(),
        "--cache",
        cache.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let t: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("trace.json")).unwrap()).unwrap();
    assert_eq!(t["result"]["ended"], true, "{t}");
    let typ = &t["typical"];
    assert!(typ["rule"]
        .as_str()
        .unwrap()
        .contains("closest to the median"));
    let median = typ["median_d_T"].as_f64().unwrap();
    // it is the success closest to the median: within the successes' spread
    assert!(
        (t["result"]["d_t"].as_f64().unwrap() - median).abs() < 0.5,
        "{t}"
    );
    assert!(typ["successes"].as_u64().unwrap() > 100);
    let f = std::fs::File::open(&gif).unwrap();
    let mut dec = gif::DecodeOptions::new().read_info(f).unwrap();
    let (w, h) = (dec.width(), dec.height());
    assert!(w == 320 || w == 480, "{w}");
    assert_eq!(h, w + 62);
    let mut delays = Vec::new();
    while let Some(fr) = dec.read_next_frame().unwrap() {
        delays.push(fr.delay);
    }
    assert_eq!(
        delays.len(),
        25,
        "2400 steps, a frame every 100, and the last"
    );
    assert!(delays[..24].iter().all(|&d| d == 10));
    assert_eq!(delays[24], 200);
    let mb = std::fs::metadata(&gif).unwrap().len() as f64 / 1e6;
    assert!(mb < 1.0, "{mb} MB for 25 frames");
    // a bad file name is refused before any work
    let o = gpuevo(&[
        "trace",
        "--fsm",
        "low",
        "--animate",
        "x.png",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("must end in .gif"));
}
