//! The analyses (`gpuevo::analysis`) on short configurations, checking
//! numbers with scripted controllers whose answer is known.

use gpuevo::analysis::{self, gradient, grid, replace, trace, wind_angle};
use gpuevo::config::{Preset, PresetKind};
use gpuevo::ctrnn::{random_genomes, Genome, N_HID, W_IN};
use gpuevo::eval::{cpu::CpuEvaluator, EvalSetup, Evaluator, RunPlan, StartMode};
use gpuevo::plume::{self, PlumeModel};
use gpuevo::strategies::{run_all, Act, Controller, CtrnnController, Env, Obs, ReplaceOn, World};

use crate::common::{assert_user_error, gpuevo};

/// One 200 s low scenario (400 frames), with `edit` applied to it.
fn setup_with(edit: impl Fn(&mut plume::Scenario)) -> EvalSetup {
    let mut p = Preset::builtin(PresetKind::Low).unwrap();
    p.plume.frames = 400;
    p.robot.steps = 400;
    let mut s = plume::cpu::generate(&PlumeModel::new(&p, 5), |_| {});
    edit(&mut s);
    EvalSetup::new(&p, vec![s]).unwrap()
}

/// `setup_with` unedited, with plume starts within 4 m of the source.
fn near_source_setup() -> EvalSetup {
    let mut p = Preset::builtin(PresetKind::Low).unwrap();
    p.plume.frames = 400;
    p.robot.steps = 400;
    let [sx, sy] = p.plume.source;
    p.robot.plume_box = [sx - 4.0, sx + 4.0, sy - 4.0, sy + 4.0];
    let s = plume::cpu::generate(&PlumeModel::new(&p, 5), |_| {});
    EvalSetup::new(&p, vec![s]).unwrap()
}

fn wrap(a: f32) -> f32 {
    analysis::wrap_pi(a as f64) as f32
}

/// Keeps the wind at `target` rad from the heading (upwind angle), at 0.5 m/s.
struct HoldWindAngle(f32);
impl Controller for HoldWindAngle {
    fn step(&mut self, o: &Obs, dt: f32) -> Act {
        Act {
            v: 0.5,
            psi_dot: -wrap(self.0 - o.upwind_angle()) / dt,
            o4: false,
        }
    }
}

/// Turns in place to face `heading` (rad), then drives at `v`.
struct DriveAt {
    heading: Option<f32>,
    v: f32,
}
impl Controller for DriveAt {
    fn step(&mut self, o: &Obs, dt: f32) -> Act {
        // None: face upwind
        let err = match self.heading {
            Some(h) => wrap(h - o.hy.atan2(o.hx)),
            None => o.upwind_angle(),
        };
        Act {
            v: if err.abs() > 0.01 { 0.0 } else { self.v },
            psi_dot: err / dt,
            o4: true,
        }
    }
}

#[test]
fn probe_runner_equals_batch_backend() {
    let setup = setup_with(|_| {});
    let genomes = random_genomes(3, 11);
    let plan = RunPlan::build(9, 3, &[0], 4, StartMode::Plume, &setup.robot);
    let batch = CpuEvaluator::new(setup.clone())
        .evaluate(&genomes, &plan)
        .unwrap();
    let (rs, cf) = (setup.robot_static(), setup.robot.cf_init);
    let make = |i: usize| {
        Box::new(CtrnnController::new(
            &genomes[plan.runs[i].genome as usize],
            rs,
            cf,
        )) as Box<dyn Controller>
    };
    let probe: Vec<_> = run_all(&setup, &plan.runs, &make, &Env::standard(), true)
        .into_iter()
        .map(|r| r.0)
        .collect();
    assert_eq!(batch, probe);
    // the trace CSV has the documented columns, one row per step
    let (_, steps) = &run_all(&setup, &plan.runs[..1], &make, &Env::standard(), true)[0];
    let csv = trace::csv(steps);
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t,x,y,psi,c,c_f,s1,s2,s3,s4,h1,h2,h3,h4,h5,h6,h7,h8,h9,h10,o1,o2,o3,o4,v,psi_dot,d"
    );
    assert_eq!(lines.clone().count(), 400);
    assert!(lines.all(|l| l.split(',').count() == 27 && !l.contains(",,")));
}

#[test]
fn wind_angle_histogram_peaks_at_the_held_angle() {
    let setup = setup_with(|_| {});
    for target_deg in [-50.0f32, 70.0] {
        let make =
            |_: usize| Box::new(HoldWindAngle(target_deg.to_radians())) as Box<dyn Controller>;
        let r = wind_angle::wind_angle(
            &setup,
            &make,
            &wind_angle::WindAngleOpts {
                runs: 4,
                key: 3,
                t_min: 50.0,
                wind: 1.0,
                bins: 72,
            },
        );
        let mean = r.mean_deg.unwrap();
        assert!(
            (mean - target_deg as f64).abs() < 1.0,
            "mean {mean} for {target_deg}"
        );
        let peak = r
            .counts
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .unwrap()
            .0;
        let lo = -180.0 + 5.0 * peak as f64;
        assert!(
            (lo..lo + 5.0).contains(&(target_deg as f64 - 0.01))
                || (lo..lo + 5.0).contains(&(target_deg as f64 + 0.01))
        );
        assert_eq!(r.samples, 4 * 299);
        assert!(r.std_deg.unwrap() < 2.0);
    }
}

#[test]
fn gradient_angle_of_a_ramp() {
    // concentration falls along +x: up-gradient is -x everywhere
    let setup = setup_with(|s| {
        let (nx, cells) = (s.info.nx as usize, s.cells());
        for (k, v) in s.conc.iter_mut().enumerate() {
            *v = (255 - (k % cells) % nx) as u8;
        }
    });
    for (heading, want) in [
        (std::f32::consts::PI, 0.0),
        (std::f32::consts::FRAC_PI_2, 90.0),
    ] {
        let make = |_: usize| {
            Box::new(DriveAt {
                heading: Some(heading),
                v: 0.05,
            }) as Box<dyn Controller>
        };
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
        let g = &g.in_odor;
        assert!(g.samples > 1000, "{} samples", g.samples);
        assert!((g.mean_deg.unwrap() - want).abs() < 1.0, "{:?}", g.mean_deg);
        let within = if want == 0.0 { 1.0 } else { 0.0 };
        assert_eq!(g.frac_within_45deg, Some(within));
    }
}

#[test]
fn upwind_driver_succeeds_in_a_band_downwind_of_the_source() {
    let setup = setup_with(|_| {});
    let v = 0.1;
    let make = |_: usize| Box::new(DriveAt { heading: None, v }) as Box<dyn Controller>;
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
    assert_eq!(g.cells.len(), 400);
    let src = setup.scenarios[0].info.source;
    // one step turning, 399 driving upwind
    let travel = v * setup.robot.dt * (setup.robot.steps - 1) as f32;
    let mut successes = 0;
    for c in &g.cells {
        let d = ((c.x - travel - src[0]).powi(2) + (c.y - src[1]).powi(2)).sqrt();
        if (d - 6.0).abs() < 0.5 {
            continue;
        }
        assert_eq!(
            c.p_within_6m == 1.0,
            d < 6.0,
            "cell ({}, {}) d {d}",
            c.x,
            c.y
        );
        if c.p_within_6m == 1.0 {
            successes += 1;
            assert!(c.x > src[0] + travel - 6.0 && (c.y - src[1]).abs() < 6.0);
        }
    }
    let ok: Vec<_> = g
        .cells
        .iter()
        .filter(|c| c.p_within_6m > 0.0)
        .map(|c| (c.x, c.y, c.d_t_mean))
        .collect();
    assert!(
        successes >= 4,
        "{successes} successful cells: {ok:?} {:?}",
        &g.cells[..3]
    );
    assert!((g.p_mean - successes as f64 / 400.0).abs() < 0.02);
}

#[test]
fn replacing_an_ignored_input_changes_nothing() {
    let setup = setup_with(|_| {});
    let mut genes = random_genomes(1, 21)[0].genes().to_vec();
    for i in 0..N_HID {
        genes[W_IN + 2 * N_HID + i] = 0.0; // s3 -> every hidden neuron
    }
    let genome = Genome::new(genes).unwrap();
    for with in [replace::With::Constant(0.7), replace::With::Independent] {
        let r = replace::replace(
            &setup,
            &genome,
            &replace::ReplaceOpts {
                runs: 6,
                key: 4,
                start: StartMode::Plume,
                scenarios: vec![0],
                inputs: vec![2, 3],
                with,
                on: ReplaceOn::Driving,
                specs: None,
            },
        );
        assert_eq!(r.rows.len(), 3);
        assert_eq!(r.rows[1].input, "s3");
        assert_eq!(r.d_t[1], r.d_t[0], "s3 has zero weights");
        assert_eq!(r.rows[1].mi_norm_mean, r.rows[0].mi_norm_mean);
        assert_ne!(r.d_t[2], r.d_t[0], "s4 is used: replacing it must show");
    }
}

#[test]
fn analysis_commands_reject_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let out = format!("{d}/out");
    assert_user_error(
        &gpuevo(&["trace", "--run", d, "--out", &out]),
        "has no champion.json",
    );
    assert_user_error(
        &gpuevo(&[
            "trace", "--fsm", "low", "--start", "150,10,0", "--out", &out, "--cache", d,
        ]),
        "outside the world",
    );
    assert_user_error(
        &gpuevo(&["trace", "--fsm", "low", "--start", "1,2", "--out", &out]),
        "three numbers",
    );
    assert_user_error(
        &gpuevo(&[
            "analyze", "replace", "--fsm", "low", "--input", "s5", "--out", &out,
        ]),
        "invalid value 's5'",
    );
    assert_user_error(
        &gpuevo(&["analyze", "grid", "--out", &out]),
        "name a controller",
    );
    for cmd in ["interval-replace", "correlations", "replace"] {
        assert_user_error(
            &gpuevo(&["analyze", cmd, "--fsm", "low", "--out", &out]),
            "needs a CTRNN",
        );
    }
    assert_user_error(
        &gpuevo(&[
            "analyze",
            "interval-replace",
            "--run",
            d,
            "--durations",
            "1,-2",
            "--out",
            &out,
        ]),
        "positive number of seconds",
    );
    let many = (0..17)
        .map(|i| (10 * i).to_string())
        .collect::<Vec<_>>()
        .join(",");
    assert_user_error(
        &gpuevo(&[
            "analyze", "puffs", "--fsm", "high", "--onsets", &many, "--out", &out,
        ]),
        "at most 16",
    );
    assert_user_error(
        &gpuevo(&["trace", "--fsm", "low", "--fps", "0", "--out", &out]),
        "outside 0.5..=50",
    );
    assert_user_error(
        &gpuevo(&[
            "trace",
            "--fsm",
            "low",
            "--typical",
            "--start",
            "1,2,3",
            "--out",
            &out,
        ]),
        "cannot be used with",
    );
}

/// Moves upwind only while it smells something (a puff lasts 5 s).
struct UpwindWhileOdor;
impl Controller for UpwindWhileOdor {
    fn step(&mut self, o: &Obs, dt: f32) -> Act {
        if o.c > 0.0 {
            let err = o.upwind_angle();
            Act {
                v: if err.abs() > 0.01 { 0.0 } else { 0.4 },
                psi_dot: err / dt,
                o4: true,
            }
        } else {
            Act::default()
        }
    }
}

#[test]
fn artificial_puffs_pull_a_puff_follower_toward_the_source() {
    use gpuevo::analysis::puffs;
    let setup = setup_with(|_| {});
    let make = |_: usize| Box::new(UpwindWhileOdor) as Box<dyn Controller>;
    let spec = gpuevo::eval::RunSpec {
        key: 1,
        genome: 0,
        scenario: 0,
        x0: 40.0,
        y0: 40.0,
        psi0: 0.0,
        stream: 0,
    };
    let r = puffs::puffs(
        &setup,
        &make,
        &puffs::PuffOpts {
            levels: vec![30.0, 75.0],
            spec,
            pool: vec![],
            wind: 1.0,
            t_first: 20.0,
            onsets: vec![],
            onset_level: 30.0,
            genome: None,
        },
    );
    for run in &r.runs {
        // placed 4.5 m upwind at the first puff; one 5 s puff at 0.4 m/s
        // (after turning to face upwind) closes 1.5-2 m of it
        let d = run.final_distance.unwrap();
        assert!(run.puffs >= 1, "{run:?}");
        assert!(
            (2.3..=3.2).contains(&d),
            "final distance {d} after {} puffs",
            run.puffs
        );
        assert!(run.loops < 0.6, "it never circles: {}", run.loops);
    }
}

/// `trace --gif` (the animation as OUT/trajectory.gif): one frame per
/// `--gif-every` (`--every`) steps of the run, and the last.
#[test]
fn trace_gif_animates_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t");
    let cache = dir.path().join("c");
    let o = gpuevo(&[
        "trace",
        "--fsm",
        "low",
        "--start-seed",
        "2",
        "--gif",
        "--gif-every",
        "100",
        "--out",
        out.to_str().unwrap(),
        "--cache",
        cache.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let f = std::fs::File::open(out.join("trajectory.gif")).unwrap();
    let mut dec = gif::DecodeOptions::new().read_info(f).unwrap();
    let mut frames = 0;
    while dec.read_next_frame().unwrap().is_some() {
        frames += 1;
    }
    assert_eq!(frames, 25, "2400 steps, a frame every 100, and the last");
    let w = dec.width();
    assert!(
        w == 320 || w == 480,
        "{w}: 4 px per m of the area or of the world"
    );
    assert_eq!(dec.height(), w + 62, "the map and its header");
}

/// The paper's replacement test: on the shadow network the replaced inputs
/// change only the scored o4, never the robot's behaviour, so every
/// trajectory and P stay as evolved while I/H moves; on the driving
/// network the same replacement changes trajectories too.
#[test]
fn replacing_inputs_on_the_shadow_network_keeps_every_trajectory_and_moves_i_h() {
    use gpuevo::analysis::replace::{PaperTest, With};
    use gpuevo::strategies::Replace;
    // starts around the source, so Q takes both values along a run
    let setup = near_source_setup();
    let genomes = random_genomes(4, 23);
    let mut moved = 0;
    for genome in &genomes {
        for with in [
            With::Independent,
            With::Constant(0.9),
            With::Paper(PaperTest::S1Baseline),
            With::Paper(PaperTest::S2Low),
        ] {
            let r = replace::replace(
                &setup,
                genome,
                &replace::ReplaceOpts {
                    runs: 8,
                    key: 4,
                    start: StartMode::Plume,
                    scenarios: vec![0],
                    inputs: vec![0, 1, 2, 3],
                    with,
                    on: ReplaceOn::Shadow,
                    specs: None,
                },
            );
            let base = &r.rows[0];
            for (row, d) in r.rows.iter().zip(&r.d_t).skip(1) {
                assert_eq!(d, &r.d_t[0], "{with:?} {}: a trajectory changed", row.input);
                assert_eq!(row.p_within_6m, base.p_within_6m);
                moved += (row.mi_norm_mean != base.mi_norm_mean) as usize;
            }
        }
    }
    assert!(moved > 0, "I/H never moved: the test would prove nothing");
    // every step of every run, shadow against the network as evolved
    let plan = RunPlan::single(4, 8, StartMode::Plume, &setup.robot);
    let (rs, cf) = (setup.robot_static(), setup.robot.cf_init);
    let g = &genomes[0];
    let s2 = Replace::Const {
        input: 1,
        value: -1.0,
    };
    let run = |on: Option<ReplaceOn>| {
        let make = |_: usize| {
            let c = CtrnnController::new(g, rs, cf);
            Box::new(match on {
                Some(on) => c.replacing(s2.clone(), on),
                None => c,
            }) as Box<dyn Controller>
        };
        run_all(&setup, &plan.runs, &make, &Env::standard(), true)
    };
    let (plain, shadow, driving) = (
        run(None),
        run(Some(ReplaceOn::Shadow)),
        run(Some(ReplaceOn::Driving)),
    );
    let path =
        |r: &[(gpuevo::cost::RunResult, Vec<gpuevo::strategies::Step>)]| -> Vec<Vec<[f32; 5]>> {
            r.iter()
                .map(|(_, st)| {
                    st.iter()
                        .map(|s| [s.x, s.y, s.psi, s.v, s.psi_dot])
                        .collect()
                })
                .collect()
        };
    assert_eq!(
        path(&shadow),
        path(&plain),
        "the shadow network moved the robot"
    );
    let o4 = |r: &[(gpuevo::cost::RunResult, Vec<gpuevo::strategies::Step>)]| -> Vec<bool> {
        r.iter()
            .flat_map(|(_, st)| st.iter().map(|s| s.o4))
            .collect()
    };
    assert_ne!(o4(&shadow), o4(&plain), "s2 = -1 changed no o4");
    assert_ne!(
        path(&driving),
        path(&plain),
        "the driving network must move the robot"
    );
}

/// Shadow copies replayed on a plain run's record (`replay_shadows`, what
/// the interval replacements use) score, bit for bit, the o4 of shadow
/// controllers run through the world again, for every kind of replacement
/// and windows that start, stop or never act within the run.
#[test]
fn replayed_shadows_equal_shadow_controllers() {
    use gpuevo::strategies::ctrnn::{replay_shadows, Recorded};
    use gpuevo::strategies::{run_one, Replace};
    let setup = near_source_setup();
    let (rs, cf) = (setup.robot_static(), setup.robot.cf_init);
    let plan = RunPlan::single(4, 3, StartMode::Plume, &setup.robot);
    let win = |inner: Replace, from_s: f32, to_s: f32| Replace::Window {
        inner: Box::new(inner),
        from_s,
        to_s,
    };
    let kinds = [
        Replace::Const {
            input: 1,
            value: -1.0,
        },
        Replace::Const {
            input: 0,
            value: 2.5,
        },
        Replace::CfZero,
        Replace::Delayed {
            inputs: vec![2, 3],
            after_s: 0.0,
            lag_s: 20.0,
        },
    ];
    let mut jobs = Vec::new();
    for k in &kinds {
        jobs.push((k.clone(), 400));
        jobs.push((win(k.clone(), 60.0, 61.5), 150));
        jobs.push((win(k.clone(), 120.5, 140.0), 400));
        jobs.push((win(k.clone(), 500.0, 510.0), 400));
    }
    let mut differ = 0;
    for g in &random_genomes(3, 41) {
        for spec in &plan.runs {
            let mut plain = CtrnnController::new(g, rs, cf);
            let rec = run_one(&setup, spec, &mut plain, &Env::standard(), true).1;
            let recorded: Vec<Recorded> = rec.iter().map(Recorded::from).collect();
            let replayed = replay_shadows(g, rs, cf, &recorded, &jobs);
            for ((r, to), copy) in jobs.iter().zip(&replayed) {
                let mut c = CtrnnController::new(g, rs, cf).replacing(r.clone(), ReplaceOn::Shadow);
                let run = run_one(&setup, spec, &mut c, &Env::standard(), true).1;
                let want: Vec<u32> = run
                    .iter()
                    .take(*to)
                    .map(|s| s.o4_scored.unwrap().to_bits())
                    .collect();
                let got: Vec<u32> = copy.iter().map(|v| v.to_bits()).collect();
                assert_eq!(got, want, "{r:?} up to step {to}");
                differ += (run
                    .iter()
                    .zip(&rec)
                    .any(|(a, b)| a.o4_scored != b.o4_scored)) as usize;
            }
        }
    }
    assert!(
        differ > 0,
        "no replacement changed an o4: the test would prove nothing"
    );
}

/// The runner's batches of plain CTRNNs (which it hands to the batch fast
/// path) give exactly the results of the same robots stepped one by one by
/// the runner itself (forced with a replacement that never acts), on the
/// random toroid and in the infinite world, several genomes in one batch.
#[test]
fn runner_batches_on_the_fast_path_equal_the_runner() {
    use gpuevo::eval::RunSpec;
    use gpuevo::strategies::Replace;
    let setup = setup_with(|_| {});
    let (rs, cf) = (setup.robot_static(), setup.robot.cf_init);
    let genomes = random_genomes(3, 17);
    let specs: Vec<RunSpec> = (0..40u32)
        .map(|i| RunSpec {
            key: 9,
            genome: 0,
            scenario: 0,
            x0: 4.0 + 1.9 * i as f32,
            y0: 78.0 - 1.7 * i as f32,
            psi0: 0.4 * i as f32 - 3.0,
            stream: i,
        })
        .collect();
    let never = Replace::Window {
        inner: Box::new(Replace::CfZero),
        from_s: 1e9,
        to_s: 2e9,
    };
    let mut per_world = Vec::new();
    for world in [World::Toroid, World::Infinite] {
        let env = Env {
            world,
            ..Env::standard()
        };
        let fast = run_all(
            &setup,
            &specs,
            &|i| Box::new(CtrnnController::new(&genomes[i % 3], rs, cf)) as Box<dyn Controller>,
            &env,
            false,
        );
        let slow = run_all(
            &setup,
            &specs,
            &|i| {
                Box::new(
                    CtrnnController::new(&genomes[i % 3], rs, cf)
                        .replacing(never.clone(), ReplaceOn::Driving),
                ) as Box<dyn Controller>
            },
            &env,
            false,
        );
        for (i, (a, b)) in fast.iter().zip(&slow).enumerate() {
            assert_eq!(
                format!("{:?}", a.0),
                format!("{:?}", b.0),
                "{world:?} run {i}"
            );
        }
        per_world.push(fast.iter().map(|r| r.0.d_t).collect::<Vec<f64>>());
    }
    assert_ne!(
        per_world[0], per_world[1],
        "no run left the world: the worlds were not told apart"
    );
}
