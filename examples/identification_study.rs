//! What the identification output o4 could know (docs/REPRODUCTION.md,
//! "Identification on high"): a champion's recorded runs on the test
//! scenario, the I/H its own o4 reaches, and the I/H that oracle rules
//! computed from the same runs' readings and motion would reach if they
//! drove o4 instead (the robot's path is the champion's; only the scored
//! output changes, as in the paper's shadow-network tests). Also the
//! champion's speed and the variability of its wind inputs s3, s4 inside
//! and outside 6 m (paper 4.2.3: near the source its robot slows down and
//! moves with the wind on its right, so s3/s4 become nearly constant).
//!
//! ```sh
//! cargo run --release --example identification_study -- RUN_DIR [RUNS] [EVOLUTION]
//! ```
//!
//! RUN_DIR is an `evolve` folder (its preset from config.toml, its
//! champion, or `champion_e<EVOLUTION>.json`). Scenarios come from the
//! default cache. Prints Markdown tables.

use std::path::PathBuf;

use gpuevo::config::ScenarioSet;
use gpuevo::cost;
use gpuevo::eval::{RunPlan, StartMode};
use gpuevo::gpu::Backend;
use gpuevo::plume::cache;
use gpuevo::protocol::run_dir;
use gpuevo::rng;
use gpuevo::strategies::{run_all, Controller, CtrnnController, Env, Step};

/// I/H of one run when o4 is `rule(step index)`.
fn mi_of(steps: &[Step], r6: f32, rule: &dyn Fn(usize) -> bool) -> f64 {
    let mut n = [0u32; 4];
    for (k, s) in steps.iter().enumerate() {
        let q = (s.d <= r6) as usize;
        n[q * 2 + rule(k) as usize] += 1;
    }
    cost::mi_normalised(n)
}

/// Steps since the last step with a reading, per step (a large number
/// before the first one).
fn since_odor(steps: &[Step]) -> Vec<f32> {
    let mut out = Vec::with_capacity(steps.len());
    let mut last: Option<usize> = None;
    for (k, s) in steps.iter().enumerate() {
        if s.c > 0.0 {
            last = Some(k);
        }
        out.push(last.map_or(1e9, |l| (k - l) as f32 * 0.5));
    }
    out
}

/// Rolling standard deviation over the `w` steps up to each step.
fn rolling_std(x: &[f32], w: usize) -> Vec<f32> {
    let mut out = Vec::with_capacity(x.len());
    let (mut s, mut s2) = (0f64, 0f64);
    for k in 0..x.len() {
        s += x[k] as f64;
        s2 += (x[k] as f64).powi(2);
        if k >= w {
            s -= x[k - w] as f64;
            s2 -= (x[k - w] as f64).powi(2);
        }
        let n = (k + 1).min(w) as f64;
        out.push(((s2 / n - (s / n).powi(2)).max(0.0)).sqrt() as f32);
    }
    out
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let dir = PathBuf::from(a.first().ok_or_else(|| {
        anyhow::anyhow!("usage: identification_study RUN_DIR [RUNS] [EVOLUTION]")
    })?);
    let runs: u32 = a.get(1).map_or(Ok(500), |s| s.parse())?;
    let (cfg, setup) = run_dir::eval_setup(
        &dir,
        ScenarioSet::Test,
        &cache::default_dir(),
        &Backend::Cpu,
    )?;
    let p = &cfg.preset;
    let evolution: Option<u32> = a.get(2).map(|e| e.parse()).transpose()?;
    let gpath = dir.join(evolution.map_or(run_dir::CHAMPION.into(), run_dir::champion_file));
    let (g, _) = run_dir::champion(&dir, evolution)?;
    let plan = RunPlan::eval(
        rng::study::identification(),
        1,
        1,
        runs,
        StartMode::Random,
        &setup.robot,
        true,
    );
    let rs = setup.robot_static();
    let make = |_: usize| {
        Box::new(CtrnnController::new(&g, rs, setup.robot.cf_init)) as Box<dyn Controller>
    };
    let out = run_all(&setup, &plan.runs, &make, &Env::standard(), true);
    let r6 = setup.robot.near_radius;
    println!(
        "# {} ({}, preset {}, {} test runs from random starts)\n",
        gpath.display(),
        p.name,
        p.name,
        runs
    );
    // the oracle rules, each a function of one run's steps
    type Rule = Box<dyn Fn(&[Step], &[f32], &[f32], &[f32]) -> Vec<bool>>;
    let mut rules: Vec<(String, Rule)> = vec![
        (
            "the champion's own o4".into(),
            Box::new(|st, _, _, _| st.iter().map(|s| s.o4).collect()),
        ),
        (
            "the champion's o4 negated (I/H is blind to the sign)".into(),
            Box::new(|st, _, _, _| st.iter().map(|s| !s.o4).collect()),
        ),
        (
            "latched: on from the first reading to the end".into(),
            Box::new(|_, since, _, _| {
                let mut on = false;
                since
                    .iter()
                    .map(|&t| {
                        on |= t == 0.0;
                        on
                    })
                    .collect()
            }),
        ),
        (
            "a reading now (c > 0)".into(),
            Box::new(|st, _, _, _| st.iter().map(|s| s.c > 0.0).collect()),
        ),
    ];
    for w in [5.0f32, 15.0, 30.0, 60.0] {
        rules.push((
            format!("a reading in the last {w} s"),
            Box::new(move |_, since, _, _| since.iter().map(|&t| t <= w).collect()),
        ));
    }
    for v in [0.05f32, 0.1, 0.2] {
        rules.push((
            format!("speed below {v} m/s"),
            Box::new(move |st, _, _, _| st.iter().map(|s| s.v < v).collect()),
        ));
    }
    for thr in [0.02f32, 0.05, 0.1] {
        rules.push((
            format!("s3 and s4 steady: their 20 s std both below {thr}"),
            Box::new(move |_, _, s3, s4| {
                s3.iter()
                    .zip(s4)
                    .map(|(a, b)| *a < thr && *b < thr)
                    .collect()
            }),
        ));
    }
    for cf in [2.0f32, 5.0, 10.0] {
        rules.push((
            format!("c_f above {cf}"),
            Box::new(move |st, _, _, _| st.iter().map(|s| s.c_f > cf).collect()),
        ));
    }
    rules.push((
        "slow (< 0.1 m/s) and a reading in the last 30 s".into(),
        Box::new(|st, since, _, _| {
            st.iter()
                .zip(since)
                .map(|(s, &t)| s.v < 0.1 && t <= 30.0)
                .collect()
        }),
    ));
    rules.push((
        "Q itself (the perfect identifier)".into(),
        Box::new(|st, _, _, _| st.iter().map(|s| s.d <= 6.0).collect()),
    ));
    let mut mi = vec![Vec::new(); rules.len()];
    let mut mi_ok = vec![Vec::new(); rules.len()];
    let (mut v_in, mut v_out, mut s3_in, mut s3_out, mut s4_in, mut s4_out) =
        (vec![], vec![], vec![], vec![], vec![], vec![]);
    let mut ended = 0;
    for (r, steps) in &out {
        let since = since_odor(steps);
        let w = 40; // 20 s
        let s3: Vec<f32> = steps.iter().map(|s| s.s.map_or(0.0, |x| x[2])).collect();
        let s4: Vec<f32> = steps.iter().map(|s| s.s.map_or(0.0, |x| x[3])).collect();
        let (sd3, sd4) = (rolling_std(&s3, w), rolling_std(&s4, w));
        for (i, (_, rule)) in rules.iter().enumerate() {
            let o = rule(steps, &since, &sd3, &sd4);
            let m = mi_of(steps, r6, &|k| o[k]);
            mi[i].push(m);
            if r.ended {
                mi_ok[i].push(m);
            }
        }
        if r.ended {
            ended += 1;
        }
        for (k, s) in steps.iter().enumerate() {
            let (vs, a3, a4) = if s.d <= r6 {
                (&mut v_in, &mut s3_in, &mut s4_in)
            } else {
                (&mut v_out, &mut s3_out, &mut s4_out)
            };
            vs.push(s.v as f64);
            a3.push(sd3[k] as f64);
            a4.push(sd4[k] as f64);
        }
    }
    println!("P(d_T <= 6 m) {:.3}\n", ended as f64 / out.len() as f64);
    println!("| o4 driven by | I/H (every run) | I/H (runs that end within 6 m) |\n|---|---|---|");
    for (i, (name, _)) in rules.iter().enumerate() {
        println!("| {name} | {:.3} | {:.3} |", mean(&mi[i]), mean(&mi_ok[i]));
    }
    println!("\n| the champion's motion | within 6 m | farther |\n|---|---|---|");
    println!(
        "| speed (m/s), mean over steps | {:.3} | {:.3} |",
        mean(&v_in),
        mean(&v_out)
    );
    println!(
        "| 20 s std of s3, mean over steps | {:.3} | {:.3} |",
        mean(&s3_in),
        mean(&s3_out)
    );
    println!(
        "| 20 s std of s4, mean over steps | {:.3} | {:.3} |",
        mean(&s4_in),
        mean(&s4_out)
    );
    println!(
        "| share of steps | {:.3} | {:.3} |",
        v_in.len() as f64 / (v_in.len() + v_out.len()) as f64,
        v_out.len() as f64 / (v_in.len() + v_out.len()) as f64
    );
    Ok(())
}
