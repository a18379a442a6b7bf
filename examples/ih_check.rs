//! The I/H check: along an evolved champion's own trajectories on
//! the test scenario, how much identification would the best threshold rule
//! "o4 < 0 when c_f >= T" reach, against what the champion's o4 reaches?
//!
//! cargo run --release --example ih_check -- RUN_DIR [CHAMPION_JSON] [RUNS]
//!
//! Prints one JSON line: the champion's I/H from the traces and from the
//! evaluator (they must agree), the best T (0, 2, .., 254) with its I/H, and
//! the same for the rule on a 120-step running mean of the reading c.

use std::path::PathBuf;

use gpuevo::config::ScenarioSet;
use gpuevo::cost::mi_normalised;
use gpuevo::ctrnn::Genome;
use gpuevo::eval::{self, RunPlan, StartMode};
use gpuevo::ga::best_index;
use gpuevo::gpu::Backend;
use gpuevo::plume::cache;
use gpuevo::protocol::run_dir;
use gpuevo::rng;
use gpuevo::strategies::{run_one, CtrnnController, Env};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let dir = PathBuf::from(&args[1]);
    let runs: u32 = args.get(3).map(|s| s.parse().unwrap()).unwrap_or(200);
    let (_, setup) = run_dir::eval_setup(
        &dir,
        ScenarioSet::Test,
        &cache::default_dir(),
        &Backend::Cpu,
    )?;
    let g = match args.get(2) {
        Some(path) => Genome::load(&PathBuf::from(path))?,
        None => run_dir::champion(&dir, None)?.0,
    };
    let genomes = vec![g];
    let plan = RunPlan::single(rng::study::IH_CHECK, runs, StartMode::Random, &setup.robot);
    let mut ev = eval::cpu::CpuEvaluator::new(setup.clone());
    let res = eval::Evaluator::evaluate(&mut ev, &genomes, &plan)?;
    let ih_eval = res.iter().map(|r| r.mi_norm).sum::<f64>() / runs as f64;
    let c_max = setup.robot.c_max;
    let r2 = setup.robot.near_radius * setup.robot.near_radius;
    let src = setup.scenarios[0].info.source;
    // thresholds on c_f (0..=255 in steps of 2); counts per run per threshold
    let ts: Vec<f32> = (0..128).map(|i| 2.0 * i as f32).collect();
    let mut sum_rule = vec![0f64; ts.len()];
    let mut sum_champ = 0f64;
    let mut near_frac = 0f64;
    let mut p_within = 0f64;
    let mut sum_mean = vec![0f64; ts.len()];
    for (i, r) in res.iter().enumerate() {
        let mut ctrl = CtrnnController::new(&genomes[0], setup.robot_static(), setup.robot.cf_init);
        let tr = run_one(&setup, &plan.runs[i], &mut ctrl, &Env::standard(), true).1;
        let mut n = [0u32; 4];
        let mut nr = vec![[0u32; 4]; ts.len()];
        let mut nm = vec![[0u32; 4]; ts.len()];
        let mut near = 0u32;
        let mut window = std::collections::VecDeque::new();
        let mut wsum = 0f64;
        for s in &tr {
            // running mean of the reading c over the last 120 steps (60 s)
            window.push_back(s.c as f64);
            wsum += s.c as f64;
            if window.len() > 120 {
                wsum -= window.pop_front().unwrap();
            }
            let m = wsum / window.len() as f64;
            let (dx, dy) = (s.x - src[0], s.y - src[1]);
            let q = (dx * dx + dy * dy <= r2) as usize;
            near += q as u32;
            n[q * 2 + s.o4 as usize] += 1;
            let cf = (s.s.expect("a CTRNN")[1] + 1.0) * c_max / 2.0;
            for (k, &t) in ts.iter().enumerate() {
                nr[k][q * 2 + (cf < t) as usize] += 1;
                nm[k][q * 2 + (m < t as f64) as usize] += 1;
            }
        }
        sum_champ += mi_normalised(n);
        for (k, c) in nr.iter().enumerate() {
            sum_rule[k] += mi_normalised(*c);
            sum_mean[k] += mi_normalised(nm[k]);
        }
        near_frac += near as f64 / tr.len() as f64;
        p_within += r.ended as u8 as f64;
    }
    let nf = runs as f64;
    // the highest I/H (first on ties): the lowest of the negated sums
    let highest = |v: &[f64]| best_index(&v.iter().map(|x| -x).collect::<Vec<_>>());
    let (kb, km) = (highest(&sum_rule), highest(&sum_mean));
    let (best, best_m) = (sum_rule[kb], sum_mean[km]);
    let at = |t: f32| sum_rule[ts.iter().position(|&x| x == t).unwrap()] / nf;
    println!(
        "{}",
        serde_json::json!({
            "run_dir": dir, "runs": runs,
            "p_within_6m": p_within / nf,
            "time_within_6m": near_frac / nf,
            "champion_ih_trace": sum_champ / nf,
            "champion_ih_eval": ih_eval,
            "best_threshold": ts[kb],
            "best_threshold_ih": best / nf,
            "threshold_60_ih": at(60.0),
            "best_mean120_threshold": ts[km],
            "best_mean120_ih": best_m / nf,
        })
    );
    Ok(())
}
