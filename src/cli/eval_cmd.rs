//! `gpuevo eval GENOME.json`: evaluates one genome on a preset's test or
//! training scenarios and prints each cost component's mean and std.

use anyhow::Result;

use super::args::EvalArgs;
use super::common::scenarios;
use crate::ctrnn::Genome;
use crate::eval::{self, EvalSetup, RunPlan};
use crate::gpu::Backend;

pub fn run(a: EvalArgs) -> Result<()> {
    let preset = super::common::load_preset_for(
        &a.preset,
        crate::protocol::run_dir::recorded_preset(&a.genome),
    )?;
    // a genome inside a run folder must be what its manifest recorded
    if let Some(dir) = a.genome.parent() {
        let name = a
            .genome
            .file_name()
            .map(|n| n.to_string_lossy().to_string());
        crate::protocol::run_dir::verify_manifest(dir, &|n, _| Some(n) != name.as_deref())?;
    }
    let genome = Genome::load(&a.genome)?;
    crate::resources::check(
        "this evaluation",
        a.runs as u64 * crate::resources::PER_RUN_BYTES
            + 3 * crate::resources::scenario_bytes(&preset.plume),
    )?;
    let backend = Backend::resolve(a.backend.backend)?;
    let seeds: Vec<u64> = preset.seeds(a.scenario);
    let scen = scenarios(&preset, &seeds, a.cache.as_deref(), &backend)?;
    let setup = EvalSetup::new(&preset, scen)?;
    let mut ev = eval::evaluator(&backend, setup.clone())?;
    eprintln!(
        "evaluating on {} ({} scenario{}, {} runs)",
        ev.describe(),
        seeds.len(),
        if seeds.len() > 1 { "s" } else { "" },
        a.runs
    );
    let plan = RunPlan::eval(
        crate::rng::key_from_seed(a.seed),
        1,
        seeds.len() as u32,
        a.runs,
        a.start,
        &setup.robot,
        true,
    );
    if let Some(p) = &a.save_runs {
        super::common::check_writable(p)?;
    }
    let results = ev.evaluate(std::slice::from_ref(&genome), &plan)?;
    if let Some(p) = &a.save_runs {
        let mut csv = String::from(eval::RUNS_CSV_HEADER);
        for (r, s) in results.iter().zip(&plan.runs) {
            csv += &eval::runs_csv_line("ctrnn", seeds[s.scenario as usize], s, r);
        }
        crate::io::write_atomic(p, csv.as_bytes())?;
    }
    let s = eval::summarize(&results);
    if a.json {
        let mut v = serde_json::to_value(&s)?;
        let o = v.as_object_mut().expect("object");
        o.insert("preset".into(), preset.name.clone().into());
        o.insert("scenario".into(), serde_json::to_value(a.scenario)?);
        o.insert("start".into(), serde_json::to_value(a.start)?);
        o.insert("backend".into(), backend.name().into());
        o.insert("adapter".into(), ev.describe().into());
        o.insert("seed".into(), a.seed.into());
        let prov = crate::provenance::Provenance::now(backend.name(), &ev.describe());
        if let serde_json::Value::Object(p) = serde_json::to_value(prov)? {
            o.extend(p);
        }
        outln!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        super::output::out(&s.to_text());
    }
    Ok(())
}
