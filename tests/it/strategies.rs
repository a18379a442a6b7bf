//! The controller abstraction and the benchmark commands.

use gpuevo::config::Preset;
use gpuevo::ctrnn::random_genomes;
use gpuevo::eval::{cpu::CpuEvaluator, EvalSetup, Evaluator, RunPlan, StartMode};
use gpuevo::plume::{self, PlumeModel};
use gpuevo::strategies::{run_plan, Controller, CtrnnController};

use crate::common::{assert_user_error, gpuevo};

fn short_setup() -> EvalSetup {
    short_setup_of("low")
}

/// Two full-length (1200 s) scenarios of a preset.
fn full_setup_of(preset: &str) -> EvalSetup {
    let p =
        Preset::builtin(gpuevo::config::PresetKind::from_name(preset).expect("a built-in preset"))
            .unwrap();
    let s: Vec<_> = [5u64, 6]
        .iter()
        .map(|&seed| plume::cpu::generate(&PlumeModel::new(&p, seed), |_| {}))
        .collect();
    EvalSetup::new(&p, s).unwrap()
}

fn short_setup_of(preset: &str) -> EvalSetup {
    let mut p =
        Preset::builtin(gpuevo::config::PresetKind::from_name(preset).expect("a built-in preset"))
            .unwrap();
    p.plume.frames = 400;
    p.robot.steps = 400;
    let s: Vec<_> = [5u64, 6]
        .iter()
        .map(|&seed| plume::cpu::generate(&PlumeModel::new(&p, seed), |_| {}))
        .collect();
    EvalSetup::new(&p, s).unwrap()
}

/// The CTRNN run through the generic controller runner gives exactly the
/// batch CPU backend's results: one world, one network, two drivers.
#[test]
fn ctrnn_controller_equals_batch_backend() {
    let setup = short_setup();
    let genomes = random_genomes(12, 8);
    let plan = RunPlan::build(4, 12, &[0, 1], 3, StartMode::Plume, &setup.robot);
    let batch = CpuEvaluator::new(setup.clone())
        .evaluate(&genomes, &plan)
        .unwrap();
    let rs = setup.robot_static();
    let cf = setup.robot.cf_init;
    let gen = &genomes;
    let generic = run_plan(&setup, &plan, &|spec| {
        Box::new(CtrnnController::new(&gen[spec.genome as usize], rs, cf)) as Box<dyn Controller>
    });
    assert_eq!(batch, generic);
    assert!(batch.iter().any(|r| r.c_mean > 0.0));
    // and the scalar single-thread baseline computes the same, bit for bit
    let scalar = gpuevo::eval::scalar::ScalarEvaluator::new(setup.clone())
        .evaluate(&genomes, &plan)
        .unwrap();
    assert_eq!(batch, scalar);
}

/// The moth in SIMD lanes (`strategies::moth_lanes`, what `run_all` runs
/// for a batch of fresh moths) gives exactly the scalar runner's moth
/// (`run_one`), run by run, bit for bit: both presets, random and plume
/// starts, 64 parameter sets across the bounds (a turn rate of 0 and a
/// threshold of 0 among them), the portable lanes and the AVX2 ones.
#[test]
fn moth_lanes_equal_the_scalar_moth() {
    use gpuevo::strategies::moth::{Moth, MothParams, BOUNDS};
    use gpuevo::strategies::{run_all, run_one, Env};
    for preset in ["low", "high"] {
        let setup = short_setup_of(preset);
        let mut plan = RunPlan::build(21, 1, &[0, 1], 40, StartMode::Random, &setup.robot);
        plan.extend(RunPlan::build(
            22,
            1,
            &[0, 1],
            40,
            StartMode::Plume,
            &setup.robot,
        ));
        let params: Vec<MothParams> = (0..plan.len())
            .map(|i| {
                let u = |j: u32| gpuevo::rng::uniform(99, i as u32, j, 7);
                let g: Vec<f32> = BOUNDS
                    .iter()
                    .enumerate()
                    .map(|(j, (lo, hi))| lo + (hi - lo) * u(j as u32))
                    .collect();
                let mut p = MothParams::from_genes(&g);
                match i % 16 {
                    0 => p.turn_deg_s = 0.0,
                    1 => p.c_m = 0.0,
                    2 => p.t_m = 0.0,
                    _ => {}
                }
                p
            })
            .collect();
        let env = Env::standard();
        let lanes = run_all(
            &setup,
            &plan.runs,
            &|i| Box::new(Moth::new(params[i])) as Box<dyn Controller>,
            &env,
            false,
        );
        let mut detected = 0;
        for (i, spec) in plan.runs.iter().enumerate() {
            let mut m = Moth::new(params[i]);
            let (one, _) = run_one(&setup, spec, &mut m, &env, false);
            assert_eq!(lanes[i].0, one, "{preset}: run {i} ({:?})", params[i]);
            detected += usize::from(one.c_mean > 0.0);
        }
        assert!(
            detected > plan.len() / 4,
            "{preset}: only {detected} runs met the plume"
        );
        // the portable lanes compute the same bits as the AVX2 ones
        let rs = setup.robot_static();
        let tiled = setup.tiled();
        let mut st: Vec<Vec<_>> = vec![setup.initial_states(&plan)[..16].to_vec()];
        let mut st2 = st.clone();
        let ps = vec![params[..16].to_vec()];
        let src = setup.scenarios[plan.runs[0].scenario as usize].info.source;
        let si = plan.runs[0].scenario as usize;
        type Port = gpuevo::eval::simd::Pair<gpuevo::eval::simd::Portable>;
        gpuevo::strategies::moth_lanes::run_block_v::<Port>(
            &rs,
            src,
            &tiled[si],
            &mut st,
            &ps,
            setup.robot.steps,
        );
        gpuevo::strategies::moth_lanes::run_block(
            &rs,
            src,
            &tiled[si],
            &mut st2,
            &ps,
            setup.robot.steps,
        );
        assert_eq!(st, st2);
    }
}

/// The moth (briefly optimised, as the product optimises it) and the FSMs do
/// what they are for: over full 1200 s runs from inside the plume they end
/// up clearly closer to the source than a robot that drives straight.
#[test]
fn hand_coded_strategies_follow_the_plume() {
    use gpuevo::strategies::fsm::{FsmHigh, FsmHighParams, FsmLow, FsmLowParams};
    use gpuevo::strategies::moth::Moth;
    use gpuevo::strategies::{Act, Obs};
    struct Straight;
    impl Controller for Straight {
        fn step(&mut self, _: &Obs, _: f32) -> Act {
            Act {
                v: 0.4,
                psi_dot: 0.0,
                o4: false,
            }
        }
    }
    let mean = |setup: &EvalSetup, make: &(dyn Fn() -> Box<dyn Controller> + Sync)| {
        let plan = RunPlan::build(11, 1, &[0, 1], 60, StartMode::Plume, &setup.robot);
        let r = run_plan(setup, &plan, &|_| make());
        r.iter().map(|x| x.d_t).sum::<f64>() / r.len() as f64
    };
    for preset in ["low", "high"] {
        let setup = full_setup_of(preset);
        let straight = mean(&setup, &|| Box::new(Straight));
        // the moth as the product uses it: parameters optimised by the GA (briefly here)
        let gp = gpuevo::ga::GaParams {
            pop: 16,
            generations: 8,
            ..Default::default()
        };
        let (mp, _) =
            gpuevo::experiments::optimize::optimize_moth(&setup, &gp, 4, 6, 3, &mut |_, _| {});
        let moth = mean(&setup, &|| Box::new(Moth::new(mp)));
        let (name, fsm) = if preset == "low" {
            (
                "fsm-low",
                mean(&setup, &|| Box::new(FsmLow::new(FsmLowParams::default()))),
            )
        } else {
            (
                "fsm-high",
                mean(&setup, &|| Box::new(FsmHigh::new(FsmHighParams::default()))),
            )
        };
        eprintln!("{preset}: mean d_T after 1200 s from plume starts: straight {straight:.1}, moth {moth:.1}, {name} {fsm:.1}");
        // Measured after the moth got its wind sensor and the plumes were
        // recalibrated: the moth at about 0.12 of the straight-line distance
        // (low and high), FSM-low 0.21, FSM-high 0.82 (it is the weakest
        // strategy in this plume model), hence its looser bound.
        for (n, d, bound) in [
            ("moth", moth, 0.5),
            (name, fsm, if preset == "low" { 0.8 } else { 0.9 }),
        ] {
            assert!(d < straight * bound, "{preset}: {n} ({d:.1} m) not clearly better than driving straight ({straight:.1} m)");
        }
    }
}

#[test]
fn moth_optimize_and_compare_commands() {
    let cache = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("scenario-cache");
    let c = cache.to_str().unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let moth = tmp.path().join("moth.json");
    let out = gpuevo(&[
        "moth",
        "optimize",
        "--preset",
        "low",
        "--generations",
        "2",
        "--runs",
        "3",
        "--post-runs",
        "3",
        "--out",
        moth.to_str().unwrap(),
        "--cache",
        c,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let f: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&moth).unwrap()).unwrap();
    assert_eq!(f["format"], "gpuevo-moth");
    let v = f["params"]["v"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&v));
    // a run folder with a champion (here: a fixed genome)
    let run = tmp.path().join("run");
    std::fs::create_dir(&run).unwrap();
    let g = random_genomes(1, 3).remove(0);
    std::fs::write(
        run.join("champion.json"),
        g.to_json(serde_json::json!({})).to_string(),
    )
    .unwrap();
    let out = gpuevo(&[
        "compare",
        "--preset",
        "low",
        "--run",
        run.to_str().unwrap(),
        "--moth",
        moth.to_str().unwrap(),
        "--runs",
        "40",
        "--json",
        "--cache",
        c,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = j["rows"].as_array().unwrap();
    let names: Vec<(String, String)> = rows
        .iter()
        .map(|r| {
            (
                r["strategy"].as_str().unwrap().into(),
                r["start"].as_str().unwrap().into(),
            )
        })
        .collect();
    for want in [
        ("ctrnn", "plume"),
        ("moth", "plume"),
        ("fsm-low", "plume"),
        ("ctrnn", "random"),
        ("fsm-low", "random"),
    ] {
        assert!(
            names.contains(&(want.0.to_string(), want.1.to_string())),
            "missing row {want:?}: {names:?}"
        );
    }
    for r in rows {
        for k in ["d_T_mean", "d_T_std", "p_within_6m", "runs"] {
            assert!(r.get(k).is_some(), "row lacks {k}");
        }
        assert_eq!(r["runs"], 40);
    }
    let p = j["p_value_ctrnn_vs_moth"].as_f64().unwrap();
    assert!(p > 0.0 && p <= 1.0);

    // GA-tuned FSM parameters can be passed to compare
    let fsm = tmp.path().join("fsm.json");
    let out = gpuevo(&[
        "fsm",
        "optimize",
        "--preset",
        "low",
        "--generations",
        "2",
        "--runs",
        "3",
        "--post-runs",
        "3",
        "--out",
        fsm.to_str().unwrap(),
        "--cache",
        c,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let ff: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&fsm).unwrap()).unwrap();
    assert_eq!(ff["strategy"], "fsm-low");
    assert_eq!(ff["genes"].as_array().unwrap().len(), 9);
    let args = [
        "compare",
        "--preset",
        "low",
        "--run",
        run.to_str().unwrap(),
        "--moth",
        moth.to_str().unwrap(),
        "--fsm",
        fsm.to_str().unwrap(),
        "--runs",
        "20",
        "--json",
        "--cache",
        c,
    ];
    let out = gpuevo(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // per-run rows and the CDF figure
    let runs_csv = tmp.path().join("cmp.csv");
    let cdf = tmp.path().join("cdf.png");
    let mut with_files = args.to_vec();
    with_files.extend([
        "--save-runs",
        runs_csv.to_str().unwrap(),
        "--cdf",
        cdf.to_str().unwrap(),
    ]);
    let o = gpuevo(&with_files);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(&runs_csv).unwrap();
    let n = |s: &str| {
        csv.lines()
            .filter(|l| l.starts_with(&format!("{s},")))
            .count()
    };
    // plume: ctrnn, moth, fsm; random: ctrnn, fsm; 20 runs each
    assert_eq!((n("ctrnn"), n("moth"), n("fsm-low")), (40, 20, 40), "{csv}");
    assert_eq!(&std::fs::read(&cdf).unwrap()[1..4], b"PNG");
    let mut args_high = args.to_vec();
    args_high[2] = "high";
    assert_user_error(&gpuevo(&args_high), "uses fsm-high");

    // bad input
    let rs = run.to_str().unwrap();
    assert_user_error(
        &gpuevo(&["compare", "--preset", "medium", "--run", rs]),
        "invalid value",
    );
    assert_user_error(
        &gpuevo(&[
            "compare",
            "--run",
            tmp.path().to_str().unwrap(),
            "--moth",
            moth.to_str().unwrap(),
        ]),
        "no champion.json",
    );
    assert_user_error(
        &gpuevo(&["compare", "--run", rs, "--moth", "/nonexistent-moth.json"]),
        "no such file",
    );
    let bad = tmp.path().join("bad.json");
    std::fs::write(&bad, "{\"format\": \"gpuevo-moth\"").unwrap();
    assert_user_error(
        &gpuevo(&["compare", "--run", rs, "--moth", bad.to_str().unwrap()]),
        "not a moth parameter file",
    );
    assert_eq!(
        f["checksum"].as_str().unwrap().len(),
        8,
        "moth file carries a checksum"
    );
    let mut edited = f.clone();
    edited["params"]["t_m"] = serde_json::json!(f["params"]["t_m"].as_f64().unwrap() * 0.5);
    std::fs::write(&bad, edited.to_string()).unwrap();
    assert_user_error(
        &gpuevo(&["compare", "--run", rs, "--moth", bad.to_str().unwrap()]),
        "checksum mismatch",
    );
    let mut edited = ff.clone();
    edited["genes"][0] = serde_json::json!(0.2);
    std::fs::write(&bad, edited.to_string()).unwrap();
    assert_user_error(
        &gpuevo(&[
            "compare",
            "--run",
            rs,
            "--moth",
            moth.to_str().unwrap(),
            "--fsm",
            bad.to_str().unwrap(),
        ]),
        "checksum mismatch",
    );
    let mut wrong = f.clone();
    wrong["params"]["v"] = serde_json::json!(3.0);
    std::fs::write(&bad, wrong.to_string()).unwrap();
    assert_user_error(
        &gpuevo(&["compare", "--run", rs, "--moth", bad.to_str().unwrap()]),
        "outside",
    );
    assert_user_error(
        &gpuevo(&["moth", "optimize", "--preset", "x"]),
        "invalid value",
    );
}

#[test]
fn moth_and_fsm_eval_commands() {
    let cache = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("scenario-cache");
    let c = cache.to_str().unwrap();
    let paper_low = [
        "--t-m", "5.01", "--v", "0.07", "--c-m", "8.66", "--turn", "10.94",
    ];
    let mut args = vec!["moth", "eval", "--preset", "low", "--runs", "30", "--json"];
    args.extend(paper_low);
    args.extend(["--cache", c]);
    let out = gpuevo(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for k in ["d_T_mean", "d_T_std", "p_within_6m", "runs"] {
        assert!(j.get(k).is_some(), "moth eval lacks {k}: {j}");
    }
    assert_eq!(j["runs"], 30);
    assert_eq!(j["start"], "plume");
    assert_eq!(j["scenario"], "test");
    let p = j["p_within_6m"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&p));

    let out = gpuevo(&[
        "fsm", "eval", "--preset", "low", "--runs", "12", "--json", "--cache", c,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["strategy"], "fsm-low");
    assert_eq!(j["start"], "random");
    assert_eq!(j["runs"], 12);

    // bad input: exit 2 with a clear message
    assert_user_error(
        &gpuevo(&[
            "moth", "eval", "--t-m", "5", "--v", "1.5", "--c-m", "8", "--turn", "10",
        ]),
        "v = 1.5 is outside [0, 1]",
    );
    assert_user_error(
        &gpuevo(&[
            "moth", "eval", "--t-m", "11", "--v", "0.5", "--c-m", "8", "--turn", "10",
        ]),
        "t_m = 11 is outside [0, 10]",
    );
    assert_user_error(
        &gpuevo(&[
            "moth", "eval", "--t-m", "5", "--v", "0.5", "--c-m", "8", "--turn", "80",
        ]),
        "outside [0, 72]",
    );
    assert_user_error(&gpuevo(&["moth", "eval", "--t-m", "5"]), "required");
    assert_user_error(&gpuevo(&["moth", "eval"]), "required");
    assert_user_error(
        &gpuevo(&["moth", "eval", "--params", "/nonexistent-moth.json"]),
        "no such file",
    );
    assert_user_error(
        &gpuevo(&["fsm", "eval", "--preset", "low", "--side", "right"]),
        "fsm-high",
    );
}

/// A static scripted plume in a uniform wind toward +x: c = a(x)
/// exp(-(y - 40)^2 / 2 s(x)^2) downwind of the source (12, 40), widening and
/// weakening downwind, nothing upwind of it; every frame the same.
fn static_plume_setup(steps: u32) -> EvalSetup {
    let mut p = Preset::builtin(gpuevo::config::PresetKind::Low).unwrap();
    p.plume.frames = steps;
    p.robot.steps = steps;
    let m = PlumeModel::new(&p, 1);
    let info = m.info("scripted");
    let (nx, ny) = (info.nx as usize, info.ny as usize);
    let mut frame = vec![0u8; nx * ny];
    for j in 0..ny {
        for i in 0..nx {
            let (x, y) = ((i as f32 + 0.5) * info.cell, (j as f32 + 0.5) * info.cell);
            if x < 12.0 {
                continue;
            }
            let s = 1.0 + 0.25 * (x - 12.0);
            let a = 200.0 / (1.0 + 0.03 * (x - 12.0));
            frame[j * nx + i] = (a * (-(y - 40.0).powi(2) / (2.0 * s * s)).exp())
                .round()
                .min(255.0) as u8;
        }
    }
    let nodes = (info.wnx * info.wny) as usize;
    let scen = gpuevo::plume::Scenario {
        conc: frame.repeat(steps as usize),
        wind: vec![[1.0, 0.0]; nodes * steps as usize],
        info,
    };
    EvalSetup::new(&p, vec![scen]).unwrap()
}

/// FSM-low, searching on the paper's side (upwind 52 deg to its right, so
/// toward the bottom left), meets the static plume from the top and follows
/// its top isoline up to the source: after the first contact it stays on the
/// top half of the plume, the readings stay low and steady (an isoline, not
/// the centre line), and so it reaches the source.
#[test]
fn fsm_low_follows_a_static_isoline_from_the_top() {
    use gpuevo::strategies::fsm::{FsmLow, FsmLowParams};
    let setup = static_plume_setup(1600);
    let p = FsmLowParams {
        v: 0.3,
        search_deg: -52.0,
        turn_right: 0.15,
        turn_left: 0.45,
        turn_max: 0.5,
        downwind_deg: 135.0,
        upwind_deg: 30.0,
        lost_s: 60.0,
        source_c: 250.0,
        cf_alpha: 0.9,
        margin: 0.0,
    };
    for (x0, y0) in [(45.0f32, 78.0f32), (70.0, 79.0), (60.0, 79.0)] {
        let spec = gpuevo::eval::RunSpec {
            key: 1,
            genome: 0,
            scenario: 0,
            x0,
            y0,
            psi0: -2.0,
            stream: 0,
        };
        let mut c = FsmLow::new(p);
        let env = gpuevo::strategies::runner::Env::standard();
        let (r, tr) = gpuevo::strategies::run_one(&setup, &spec, &mut c, &env, true);
        let first = tr.iter().position(|s| s.c > 0.0).expect("the plume is met");
        // from the top: the first contact is above the centre line
        assert!(tr[first].y > 40.0, "met at y = {}", tr[first].y);
        // following: until within 8 m of the source, on the top half and on a low isoline
        let follow: Vec<_> = tr[first..]
            .iter()
            .take_while(|s| ((s.x - 12.0).powi(2) + (s.y - 40.0).powi(2)).sqrt() > 8.0)
            .collect();
        assert!(follow.len() > 50, "{} following steps", follow.len());
        let top = follow.iter().filter(|s| s.y >= 40.0).count() as f64 / follow.len() as f64;
        assert!(
            top > 0.9,
            "({x0}, {y0}): {top} of the following on the top half"
        );
        let mean_c = follow.iter().map(|s| s.c as f64).sum::<f64>() / follow.len() as f64;
        assert!(
            mean_c < 60.0,
            "({x0}, {y0}): mean reading {mean_c}: not an isoline on the flank"
        );
        // progress toward the source while following
        let (a, b) = (follow.first().unwrap(), follow.last().unwrap());
        assert!(b.x < a.x - 10.0, "({x0}, {y0}): x {} -> {}", a.x, b.x);
        assert!(r.passed, "({x0}, {y0}): never within 6 m of the source");
    }
}

/// `trace --moth` runs the moth `moth eval` runs: it turns before it moves
/// (a surge turns up to 180 degrees in one step, exactly), so the same
/// start ends at the same final distance, to the bit. (The trace's runner
/// once moved the moth first and turned it with the small-angle rotation,
/// valid for |a| <= 0.5 rad: another moth.)
#[test]
fn trace_of_the_moth_ends_where_moth_eval_ends() {
    let dir = tempfile::tempdir().unwrap();
    let moth = dir.path().join("moth.json");
    crate::common::write_moth_file(&moth, "low");
    let cache = dir.path().join("cache");
    let (m, c) = (moth.to_str().unwrap(), cache.to_str().unwrap());
    for seed in ["7", "11"] {
        let e = gpuevo(&[
            "moth", "eval", "--params", m, "--runs", "1", "--seed", seed, "--start", "plume",
            "--json", "--cache", c,
        ]);
        assert!(e.status.success(), "{}", String::from_utf8_lossy(&e.stderr));
        let eval: serde_json::Value = serde_json::from_slice(&e.stdout).unwrap();
        let out = dir.path().join(format!("trace{seed}"));
        let t = gpuevo(&[
            "trace",
            "--moth",
            m,
            "--start-seed",
            seed,
            "--start-mode",
            "plume",
            "--out",
            out.to_str().unwrap(),
            "--cache",
            c,
        ]);
        assert!(t.status.success(), "{}", String::from_utf8_lossy(&t.stderr));
        let tr: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("trace.json")).unwrap())
                .unwrap();
        assert_eq!(
            tr["result"]["d_t"].as_f64().unwrap(),
            eval["d_T_mean"].as_f64().unwrap(),
            "seed {seed}"
        );
        // and the moth did surge: some step turned by more than the
        // small-angle rotation's 0.5 rad
        let csv = std::fs::read_to_string(out.join("trace.csv")).unwrap();
        let big = csv.lines().skip(1).any(|l| {
            let psi_dot: f64 = l.split(',').nth(25).unwrap().parse().unwrap();
            psi_dot.abs() * 0.5 > 0.5
        });
        assert!(
            big,
            "seed {seed}: no surge turn, the test would prove little"
        );
    }
}

/// Toroid streams are data of the plan: a plan evaluated in chunks of any
/// size gives the results of one batch (a run with its own draws once took
/// its stream from its position in the evaluated chunk), and the stream is
/// what the toroid draws from (another numbering, other results).
#[test]
fn results_do_not_depend_on_how_a_plan_is_chunked() {
    use gpuevo::eval::evaluate_in_chunks;
    // starts within 4 m of the world's right edge: robots cross the toroid
    let mut p = Preset::builtin(gpuevo::config::PresetKind::Low).unwrap();
    p.plume.frames = 200;
    p.robot.steps = 200;
    p.robot.random_box = [96.0, 100.0, 0.0, 80.0];
    let s: Vec<_> = [5u64, 6]
        .iter()
        .map(|&seed| plume::cpu::generate(&PlumeModel::new(&p, seed), |_| {}))
        .collect();
    let setup = EvalSetup::new(&p, s).unwrap();
    let genomes = random_genomes(5, 2);
    // numbered from 8180: the numbering wraps inside the plan
    let plan = RunPlan::round_robin(9, 0..5, &[0, 1], 7, StartMode::Random, &setup.robot)
        .with_streams_from(8180);
    let mut ev = CpuEvaluator::new(setup.clone());
    let one = ev.evaluate(&genomes, &plan).unwrap();
    for chunk in [1, 6, 13] {
        let got = evaluate_in_chunks(&mut ev, &genomes, &plan, chunk, &mut |_, _| true)
            .unwrap()
            .unwrap();
        assert_eq!(got, one, "chunks of {chunk}");
    }
    let renumbered = ev
        .evaluate(&genomes, &plan.clone().with_streams_from(0))
        .unwrap();
    assert_ne!(
        renumbered, one,
        "no run crossed the toroid: the test would prove little"
    );
}
