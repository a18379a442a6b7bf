//! Which champion does post-evaluation pick, and how well does its cost
//! predict the test? For each evolution of a finished run folder, every
//! generation's best (`best_per_generation.jsonl`) is post-evaluated on the
//! training scenarios under several rules, and each rule's champion is then
//! run on fresh training starts (an unbiased training cost), on the test
//! scenario from random starts and from plume starts.
//!
//! cargo run --release --example selection_study -- RUN_DIR [RUN_DIR ...]
//!
//! Rules (`post` runs are shared by all candidates, 1/3 per training scenario):
//! * `paper-r30`: lowest mean cost over 30 runs (the paper's rule; fresh
//!   runs, not the run's own post-evaluation draws);
//! * `r90`, `r300`: the same with 90 / 300 runs;
//! * `top10-r300`: the 10 lowest of `paper-r30` re-evaluated on 300 fresh runs;
//! * `last`: the last generation's best, no post-evaluation.
//!
//! Prints one CSV row per run folder, evolution and rule: the champion's
//! generation, its selection cost, its cost on 999 fresh training runs,
//! its test cost, P(d_T <= 6 m) from random and plume starts.

use std::collections::HashMap;
use std::path::PathBuf;

use gpuevo::config::ScenarioSet;
use gpuevo::ctrnn::Genome;
use gpuevo::eval::{self, EvalSetup, Evaluator, RunPlan, StartMode};
use gpuevo::ga::best_index;
use gpuevo::gpu::Backend;
use gpuevo::plume::cache;
use gpuevo::protocol::run_dir;
use gpuevo::rng;

/// Mean cost per genome of `runs` common runs (run r: scenario r mod 3).
fn costs(
    ev: &mut dyn Evaluator,
    genomes: &[Genome],
    key: u32,
    runs: u32,
    mode: StartMode,
) -> anyhow::Result<Vec<eval::Summary>> {
    let scen: Vec<u32> = (0..ev.setup().scenarios.len() as u32).collect();
    let plan = RunPlan::common(
        key,
        0..genomes.len() as u32,
        &scen,
        runs,
        mode,
        &ev.setup().robot,
    );
    let res = ev.evaluate(genomes, &plan)?;
    Ok(res.chunks(runs as usize).map(eval::summarize).collect())
}

fn main() -> anyhow::Result<()> {
    println!("run,evolution,rule,generation,selection_cost,train_fresh_cost,test_cost,test_p,test_plume_p,train_fresh_p");
    for dir in std::env::args().skip(1).map(PathBuf::from) {
        let cache_dir = cache::default_dir();
        let (cfg, train_setup) =
            run_dir::eval_setup(&dir, ScenarioSet::Train, &cache_dir, &Backend::Cpu)?;
        let test_setup =
            EvalSetup::from_cache(&cfg.preset, ScenarioSet::Test, &cache_dir, &Backend::Cpu)?;
        let mut train = eval::cpu::CpuEvaluator::new(train_setup);
        let mut test = eval::cpu::CpuEvaluator::new(test_setup);
        // every generation's best, per evolution
        let text = std::fs::read_to_string(dir.join("best_per_generation.jsonl"))?;
        let mut per: HashMap<u64, Vec<(u32, Genome)>> = HashMap::new();
        for line in text.lines() {
            let v: serde_json::Value = serde_json::from_str(line)?;
            let genes: Vec<f32> = serde_json::from_value(v["genes"].clone())?;
            per.entry(v["evolution"].as_u64().unwrap())
                .or_default()
                .push((
                    v["generation"].as_u64().unwrap() as u32,
                    Genome::new(genes).map_err(anyhow::Error::msg)?,
                ));
        }
        let mut evos: Vec<u64> = per.keys().copied().collect();
        evos.sort_unstable();
        for e in evos {
            let cands = &per[&e];
            let genomes: Vec<Genome> = cands.iter().map(|c| c.1.clone()).collect();
            let k = |plan: u32| rng::study::selection(e as u32, plan);
            let r30: Vec<f64> = costs(&mut train, &genomes, k(0), 30, StartMode::Random)?
                .iter()
                .map(|s| s.cost_mean)
                .collect();
            let r90: Vec<f64> = costs(&mut train, &genomes, k(1), 90, StartMode::Random)?
                .iter()
                .map(|s| s.cost_mean)
                .collect();
            let r300: Vec<f64> = costs(&mut train, &genomes, k(2), 300, StartMode::Random)?
                .iter()
                .map(|s| s.cost_mean)
                .collect();
            let mut order: Vec<usize> = (0..genomes.len()).collect();
            order.sort_by(|&a, &b| r30[a].total_cmp(&r30[b]));
            let top: Vec<usize> = order.iter().take(10).copied().collect();
            let top_g: Vec<Genome> = top.iter().map(|&i| genomes[i].clone()).collect();
            let top300: Vec<f64> = costs(&mut train, &top_g, k(3), 300, StartMode::Random)?
                .iter()
                .map(|s| s.cost_mean)
                .collect();
            let rules: Vec<(&str, usize, f64)> = vec![
                ("paper-r30", best_index(&r30), r30[best_index(&r30)]),
                ("r90", best_index(&r90), r90[best_index(&r90)]),
                ("r300", best_index(&r300), r300[best_index(&r300)]),
                (
                    "top10-r300",
                    top[best_index(&top300)],
                    top300[best_index(&top300)],
                ),
                ("last", genomes.len() - 1, f64::NAN),
            ];
            for (name, i, sel) in rules {
                let g = std::slice::from_ref(&genomes[i]);
                let fresh = &costs(&mut train, g, k(4), 999, StartMode::Random)?[0];
                let tr = &costs(&mut test, g, k(5), 1000, StartMode::Random)?[0];
                let tp = &costs(&mut test, g, k(6), 1000, StartMode::Plume)?[0];
                println!(
                    "{},{e},{name},{},{sel:.2},{:.2},{:.2},{:.3},{:.3},{:.3}",
                    dir.display(),
                    cands[i].0,
                    fresh.cost_mean,
                    tr.cost_mean,
                    tr.p_within_6m,
                    tp.p_within_6m,
                    fresh.p_within_6m
                );
            }
        }
    }
    Ok(())
}
