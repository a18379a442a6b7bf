//! Why high evolutions stall in a patrol-and-flag optimum (docs/GA_STUDY.md,
//! "Stalls"): the cost landscape at generation 0, and the cost of scripted
//! controllers beside each other.
//!
//! ```sh
//! cargo run --release --example stall_study -- landscape PRESET N SEED   # N random genomes x 6 runs
//! cargo run --release --example stall_study -- scripted PRESET RUNS      # patrol-and-flag vs follower
//! ```
//!
//! PRESET is `low`, `high` or a preset file (TOML, as configs/high.toml).
//! Scenarios come from the default cache (`$GPUEVO_CACHE`, else
//! ~/.cache/gpuevo), generated when missing.
//!
//! `landscape`: N genomes drawn as generation 0 is (uniform within the
//! genome's bounds), each on the same 6 training runs (common random
//! numbers, as a generation is evaluated), then the same genomes on 60
//! fresh runs each. Prints the share that senses odor in at least one run,
//! that passes within 6 m in at least one run (and in all 6), the spread of
//! the 6-run mean cost between genomes against the noise of a 6-run mean
//! (the std of a genome's per-run costs over 60 runs / sqrt 6), and how
//! well the 6-run cost ranks genomes (Spearman rho against the 60-run cost).
//!
//! `scripted`: the cost components of three hand-written controllers on the
//! training scenarios from random starts: `patrol-and-flag` (cross-wind
//! search that never stops; on odor it turns upwind for a few seconds,
//! then searches on; o4 on for 10 s after each reading), `follower` (FSM-high
//! with its defaults, o4 as `patrol-and-flag`'s), and `follower, o4 off`.

use gpuevo::analysis::correlations::pearson;
use gpuevo::analysis::quantile;
use gpuevo::config::{Preset, PresetKind, ScenarioSet};
use gpuevo::cost::{self, Reading, RunResult};
use gpuevo::ctrnn::{random_genomes, Genome};
use gpuevo::eval::{self, cpu::CpuEvaluator, EvalSetup, Evaluator, RunPlan, StartMode};
use gpuevo::ga::best_index;
use gpuevo::gpu::Backend;
use gpuevo::plume::cache;
use gpuevo::rng;
use gpuevo::strategies::fsm::{FsmHigh, FsmHighParams};
use gpuevo::strategies::{run_all, Act, Controller, Env, Obs};

fn preset(arg: &str) -> anyhow::Result<Preset> {
    Ok(match PresetKind::from_name(arg) {
        Some(k) => Preset::builtin(k)?,
        None => Preset::from_toml(&std::fs::read_to_string(arg)?, arg)?,
    })
}

fn train_setup(p: &Preset) -> anyhow::Result<EvalSetup> {
    Ok(EvalSetup::from_cache(
        p,
        ScenarioSet::Train,
        &cache::default_dir(),
        &Backend::Cpu,
    )?)
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

fn std(v: &[f64]) -> f64 {
    let m = mean(v);
    (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (v.len().max(2) - 1) as f64).sqrt()
}

fn ranks(v: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut r = vec![0.0; v.len()];
    for (k, &i) in idx.iter().enumerate() {
        r[i] = k as f64;
    }
    r
}

fn landscape(p: &Preset, n: usize, seed: u32) -> anyhow::Result<()> {
    let setup = train_setup(p)?;
    let ids: Vec<u32> = (0..3).collect();
    let genomes: Vec<Genome> = random_genomes(n, seed);
    let mut cpu = CpuEvaluator::new(setup.clone());
    let six = RunPlan::common(
        rng::study::landscape_common(seed),
        0..n as u32,
        &ids,
        6,
        StartMode::Random,
        &setup.robot,
    );
    let r6 = cpu.evaluate(&genomes, &six)?;
    let many = 60u32;
    let long = RunPlan::round_robin(
        rng::study::landscape_fresh(seed),
        0..n as u32,
        &ids,
        many,
        StartMode::Random,
        &setup.robot,
    );
    let r60 = cpu.evaluate(&genomes, &long)?;
    let per = |res: &[RunResult], k: usize, g: usize| -> Vec<RunResult> {
        res[g * k..(g + 1) * k].to_vec()
    };
    let (mut c6, mut c60, mut noise) = (Vec::new(), Vec::new(), Vec::new());
    let (mut senses, mut passes_any, mut passes_all, mut ends_any) = (0, 0, 0, 0);
    for g in 0..n {
        let a = per(&r6, 6, g);
        let b = per(&r60, many as usize, g);
        let m6 = mean(&a.iter().map(|r| r.cost).collect::<Vec<_>>());
        let costs60: Vec<f64> = b.iter().map(|r| r.cost).collect();
        c6.push(m6);
        c60.push(mean(&costs60));
        noise.push(std(&costs60) / 6f64.sqrt());
        senses += a.iter().any(|r| r.c_mean > 0.0) as usize;
        passes_any += a.iter().any(|r| r.passed) as usize;
        passes_all += a.iter().all(|r| r.passed) as usize;
        ends_any += a.iter().any(|r| r.ended) as usize;
    }
    let best_g = best_index(&c6);
    let best = c6[best_g];
    let f = |k: usize| k as f64 / n as f64;
    let q = |v: &[f64], at: f64| quantile(v, at).unwrap_or(f64::NAN);
    println!(
        "preset {} ({} genomes x 6 common training runs, then x {many} fresh runs each)",
        p.name, n
    );
    println!("share sensing odor in >= 1 of 6 runs      {:.3}", f(senses));
    println!(
        "share passing within 6 m in >= 1 of 6     {:.3}",
        f(passes_any)
    );
    println!(
        "share passing within 6 m in all 6         {:.3}",
        f(passes_all)
    );
    println!(
        "share ending within 6 m in >= 1 of 6      {:.3}",
        f(ends_any)
    );
    println!(
        "6-run mean cost between genomes: std {:.2} (median {:.2}, 5% {:.2}, best {:.2})",
        std(&c6),
        q(&c6, 0.5),
        q(&c6, 0.05),
        best
    );
    println!(
        "noise of a genome's 6-run mean (median over genomes) {:.2}",
        q(&noise, 0.5)
    );
    println!("60-run mean cost between genomes: std {:.2}", std(&c60));
    println!(
        "Spearman rho (6-run vs 60-run cost) {:.3}",
        pearson(&ranks(&c6), &ranks(&c60)).unwrap_or(f64::NAN)
    );
    let b = per(&r60, many as usize, best_g);
    let s = eval::summarize(&b);
    println!(
        "generation 0's best by its 6 runs, on 60 fresh runs: C {:.1} (6 runs: {:.1}), passed {:.2}, P {:.3}, c {:.2}, I/H {:.3}",
        s.cost_mean, best, s.p_passed, s.p_within_6m, s.c_mean_mean, s.mi_norm_mean
    );
    Ok(())
}

/// Cross-wind search that never stays: on a reading it heads upwind for
/// `surge_s`, then back to the search heading; o4 is on for `flag_s`
/// after every reading.
struct Patrol {
    since_odor: f32,
    flag_s: f32,
    surge_s: f32,
}

impl Controller for Patrol {
    fn step(&mut self, o: &Obs, dt: f32) -> Act {
        self.since_odor = if o.c > 0.0 { 0.0 } else { self.since_odor + dt };
        let a = o.upwind_angle();
        // upwind 80 deg on the right while searching, straight upwind in a surge
        let target = if self.since_odor < self.surge_s {
            0.0
        } else {
            -80f32.to_radians()
        };
        let err = (a - target + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU)
            - std::f32::consts::PI;
        Act {
            v: 0.4,
            psi_dot: err.clamp(-0.5, 0.5),
            o4: self.since_odor < self.flag_s,
        }
    }
}

/// FSM-high whose o4 is on for `flag_s` after every reading (or never).
struct FlaggingFsm {
    fsm: FsmHigh,
    since_odor: f32,
    flag_s: Option<f32>,
}

impl Controller for FlaggingFsm {
    fn step(&mut self, o: &Obs, dt: f32) -> Act {
        self.since_odor = if o.c > 0.0 { 0.0 } else { self.since_odor + dt };
        let a = self.fsm.step(o, dt);
        Act {
            o4: self.flag_s.is_some_and(|f| self.since_odor < f),
            ..a
        }
    }
}

fn scripted(p: &Preset, runs: u32) -> anyhow::Result<()> {
    let setup = train_setup(p)?;
    let ids: Vec<u32> = (0..3).collect();
    let plan = RunPlan::round_robin(
        rng::study::SCRIPTED,
        0..1,
        &ids,
        runs,
        StartMode::Random,
        &setup.robot,
    );
    type Make = Box<dyn Fn() -> Box<dyn Controller> + Sync>;
    let fsm = FsmHighParams::default();
    let rows: Vec<(&str, Make)> = vec![
        (
            "patrol-and-flag",
            Box::new(|| {
                Box::new(Patrol {
                    since_odor: 1e9,
                    flag_s: 10.0,
                    surge_s: 4.0,
                }) as Box<dyn Controller>
            }),
        ),
        (
            "follower (FSM-high), o4 as patrol's",
            Box::new(move || {
                Box::new(FlaggingFsm {
                    fsm: FsmHigh::new(fsm),
                    since_odor: 1e9,
                    flag_s: Some(10.0),
                }) as Box<dyn Controller>
            }),
        ),
        (
            "follower (FSM-high), o4 off",
            Box::new(move || {
                Box::new(FlaggingFsm {
                    fsm: FsmHigh::new(fsm),
                    since_odor: 1e9,
                    flag_s: None,
                }) as Box<dyn Controller>
            }),
        ),
    ];
    println!(
        "controller,runs,C,C_no_bonuses,d_T,c_mean,passed,P,I/H,term_d,term_c,term_B1,term_B2,term_I/H"
    );
    for (name, make) in rows {
        let out = run_all(&setup, &plan.runs, &|_| make(), &Env::standard(), false);
        let res: Vec<RunResult> = out.into_iter().map(|(r, _)| r).collect();
        let s = eval::summarize(&res);
        let b = s.balance(&setup.cost);
        let nb = mean(
            &res.iter()
                .map(|r| r.cost_under(&setup.cost, Reading::NoBonuses))
                .collect::<Vec<_>>(),
        );
        println!(
            "{name},{},{:.1},{:.1},{:.2},{:.2},{:.3},{:.3},{:.3},{:.1},{:.1},{:.1},{:.1},{:.1}",
            s.runs,
            s.cost_mean,
            nb,
            s.d_t_mean,
            s.c_mean_mean,
            s.p_passed,
            s.p_within_6m,
            s.mi_norm_mean,
            b.distance,
            b.concentration,
            b.passed,
            b.ended,
            b.identification
        );
        let _ = cost::mean_std(res.iter().map(|r| r.cost));
    }
    Ok(())
}

fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: stall_study landscape PRESET N SEED | scripted PRESET RUNS";
    match a.first().map(String::as_str) {
        Some("landscape") if a.len() == 4 => {
            landscape(&preset(&a[1])?, a[2].parse()?, a[3].parse()?)
        }
        Some("scripted") if a.len() == 3 => scripted(&preset(&a[1])?, a[2].parse()?),
        _ => anyhow::bail!(usage),
    }
}
