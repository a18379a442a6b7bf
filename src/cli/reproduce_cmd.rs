//! `gpuevo reproduce`: the paper's whole protocol in one command, per preset
//! (each stage is the very command a user would type, run in this process):
//!
//! 1. `evolve` of K evolutions in one batch, with post-evaluation and the
//!    tests from random and plume starts (`DIR/<preset>/evolve`);
//! 2. the silkworm moth optimised by the same GA (`DIR/<preset>/moth.json`);
//! 3. the comparison on the test scenario: the champion against the moth and
//!    the preset's FSM, same starts, single-sided bootstrap; plus the moth
//!    with the paper's own parameters (`DIR/<preset>/compare.json`);
//! 4. the analyses of the champion: trace, wind angle, generalisation map
//!    (`DIR/<preset>/analyses/`).
//!
//! `DIR/report.md` and `DIR/report.json` put every number beside the
//! paper's. A stage whose outputs are there and verify is skipped, so an
//! interrupted reproduction continues where it stopped.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Parser;
use serde::Serialize;
use serde_json::{json, Value};

use super::args::{Cli, ReproduceArgs};
use super::common::scenarios;
use super::optimize_cmd::{optimize_moth, Optimize};
use crate::config::{Preset, PresetKind};
use crate::ctrnn::Genome;
use crate::eval::{self, EvalSetup, RunPlan, StartMode};
use crate::gpu::Backend;
use crate::protocol::compare;
use crate::protocol::optimize::OPTIMIZE_DEFAULTS;
use crate::rng;
use crate::strategies::moth::{Moth, MothParams};
use crate::strategies::params::MothFile;
use crate::strategies::{run_plan, Controller, StrategyKind};

/// The paper's numbers (Tables 1-2, sections 3.2, 4.2; test scenario).
struct Paper {
    cost: f64,
    d_t: (f64, f64),
    p: f64,
    mi: f64,
    plume: (f64, f64, f64),
    moth: (f64, f64, f64),
    fsm: f64,
    moth_params: MothParams,
}

fn paper(k: PresetKind) -> Paper {
    match k {
        PresetKind::Low => Paper {
            cost: -289.0,
            d_t: (2.60, 8.68),
            p: 0.974,
            mi: 0.731,
            plume: (1.5, 2.6, 0.998),
            moth: (6.9, 11.0, 0.794),
            fsm: 0.953,
            moth_params: MothParams {
                t_m: 5.01,
                v: 0.07,
                c_m: 8.66,
                turn_deg_s: 10.94,
            },
        },
        PresetKind::High => Paper {
            cost: -137.0,
            d_t: (7.85, 17.3),
            p: 0.843,
            mi: 0.439,
            plume: (4.3, 12.7, 0.933),
            moth: (13.6, 16.6, 0.574),
            fsm: 0.699,
            moth_params: MothParams {
                t_m: 0.07,
                v: 0.83,
                c_m: 20.0,
                turn_deg_s: 47.4,
            },
        },
    }
}

/// Runs one gpuevo command line in this process.
fn gpuevo(args: &[String]) -> Result<()> {
    eprintln!("$ gpuevo {}", args.join(" "));
    let mut v = vec!["gpuevo".to_string()];
    if super::quiet() {
        v.push("--quiet".into());
    }
    if super::verbose() {
        v.push("--verbose".into());
    }
    v.extend_from_slice(args);
    let cli = Cli::try_parse_from(&v).context("building a stage's command line")?;
    super::run(cli)
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

#[derive(Serialize)]
struct Stage {
    name: String,
    seconds: f64,
    skipped: bool,
}

pub fn run(a: ReproduceArgs) -> Result<()> {
    let t0 = Instant::now();
    let out = a.out.clone();
    crate::io::check_dir_writable(&out)?;
    let _lock = crate::io::lock_dir(&out)?;
    let cache = a
        .cache
        .clone()
        .unwrap_or_else(crate::plume::cache::default_dir);
    let backend_name = match a.backend {
        crate::gpu::BackendChoice::Auto => "auto",
        crate::gpu::BackendChoice::Gpu => "gpu",
        crate::gpu::BackendChoice::Cpu => "cpu",
    };
    let mut presets = serde_json::Map::new();
    let mut stages = Vec::new();
    let mut md = String::from(
        "# gpuevo reproduction of de Croon et al. (2013)\n\nEvery number is on the test scenario; \
         `paper` is the paper's Table 1-2 and sections 3.2/4.2. Produced by `gpuevo reproduce`.\n",
    );
    for (pi, &kind) in a.presets.iter().enumerate() {
        let name = kind.name();
        let pdir = out.join(name);
        std::fs::create_dir_all(&pdir).map_err(|e| crate::error::Error::io(&pdir, e))?;
        let preset = Preset::builtin(kind)?;
        let paper = paper(kind);
        eprintln!(
            "== preset {name} ({} of {}): evolve, moth, comparison, analyses",
            pi + 1,
            a.presets.len()
        );

        // 1. evolve (a finished run is verified and skipped by evolve itself)
        let t = Instant::now();
        let edir = pdir.join("evolve");
        let finished = edir.join("results.json").exists();
        let mut args: Vec<String> = vec!["evolve".into()];
        if edir.join("config.toml").exists() {
            args.extend(["--resume".into(), s(&edir)]);
        } else {
            args.extend(["--out".into(), s(&edir), "--preset".into(), name.into()]);
            args.extend(["--evolutions".into(), a.evolutions.to_string()]);
            args.extend(["--seed".into(), a.seed.to_string()]);
            if let Some(g) = a.generations {
                args.extend(["--generations".into(), g.to_string()]);
            }
            args.extend(["--test-runs".into(), a.test_runs.to_string()]);
        }
        args.extend(["--backend".into(), backend_name.into()]);
        args.extend(["--cache".into(), s(&cache)]);
        gpuevo(&args)?;
        stages.push(Stage {
            name: format!("{name}: evolve"),
            seconds: t.elapsed().as_secs_f64(),
            skipped: finished,
        });
        let results: Value = serde_json::from_str(
            &std::fs::read_to_string(edir.join("results.json")).context("reading results.json")?,
        )?;
        let best = results["best_evolution"].as_u64().unwrap_or(0) as usize;
        let evos = results["evolutions"]
            .as_array()
            .cloned()
            .unwrap_or_default();
        let b = &evos[best];

        // 2. the moth optimised by the same GA
        let t = Instant::now();
        let moth_path = pdir.join("moth.json");
        let skipped = MothFile::load(&moth_path).is_ok();
        if !skipped {
            eprintln!("optimising the moth ({name}) ...");
            let o = Optimize {
                generations: a
                    .generations
                    .map_or(OPTIMIZE_DEFAULTS.generations, |g| g as u32),
                backend: a.backend,
                ..Optimize::from(&OPTIMIZE_DEFAULTS)
            };
            optimize_moth(&preset, &o, Some(&cache))?.save(&moth_path)?;
        }
        let moth = MothFile::load(&moth_path)?;
        stages.push(Stage {
            name: format!("{name}: moth"),
            seconds: t.elapsed().as_secs_f64(),
            skipped,
        });

        // 3. comparison (and the paper-parameter moth on the same starts)
        let t = Instant::now();
        let backend = Backend::resolve(a.backend)?;
        let test = scenarios(&preset, &[preset.test_seed], Some(&cache), &backend)?;
        let setup = EvalSetup::new(&preset, test)?;
        let mut ev = eval::evaluator(&backend, setup.clone())?;
        let champion = Genome::load(&edir.join("champion.json"))?;
        let fsm = StrategyKind::fsm_for(Some(kind));
        let c = compare::compare(
            name,
            fsm,
            &champion,
            moth.body.params,
            ev.as_mut(),
            a.test_runs,
            a.seed,
            None,
        )?;
        let key = rng::key_from_seed(a.seed);
        let plan = RunPlan::round_robin(
            rng::derive_key(key, 0),
            0,
            1,
            &[0],
            a.test_runs,
            StartMode::Plume,
            &setup.robot,
        );
        let pm = paper.moth_params;
        let paper_moth = eval::summarize(&run_plan(&setup, &plan, &|_| {
            Box::new(Moth::new(pm)) as Box<dyn Controller>
        }));
        crate::analysis::write_json(&pdir.join("compare.json"), &c)?;
        crate::io::write_atomic(
            &pdir.join("compare_runs.csv"),
            c.runs_csv(preset.test_seed).as_bytes(),
        )?;
        c.write_cdf_png(&pdir.join("compare_cdf.png"))?;
        stages.push(Stage {
            name: format!("{name}: comparison"),
            seconds: t.elapsed().as_secs_f64(),
            skipped: false,
        });
        let row = |st: StrategyKind, start: StartMode| {
            c.rows
                .iter()
                .find(|r| r.strategy == st && r.start == start)
                .map(|r| json!({"d_T_mean": r.d_t_mean, "d_T_std": r.d_t_std, "p_within_6m": r.p_within_6m, "runs": r.runs}))
                .unwrap_or(Value::Null)
        };

        // 4. analyses of the champion
        let t = Instant::now();
        let adir = pdir.join("analyses");
        for (what, extra) in [
            ("trace", vec!["--start-seed".to_string(), "1".into()]),
            ("wind-angle", vec![]),
            ("grid", vec![]),
        ] {
            let mut args: Vec<String> = if what == "trace" {
                vec!["trace".into()]
            } else {
                vec!["analyze".into(), what.into()]
            };
            args.extend([
                "--run".into(),
                s(&edir),
                "--out".into(),
                s(&adir.join(what)),
            ]);
            args.extend(["--cache".into(), s(&cache)]);
            args.extend(extra);
            gpuevo(&args)?;
        }
        stages.push(Stage {
            name: format!("{name}: analyses"),
            seconds: t.elapsed().as_secs_f64(),
            skipped: false,
        });
        let wind: Value = read_json(&adir.join("wind-angle").join("wind_angle.json"));
        let grid: Value = read_json(&adir.join("grid").join("grid.json"));

        let per_evolution: Vec<Value> = evos
            .iter()
            .map(|e| {
                json!({
                    "evolution": e["evolution"],
                    "p_within_6m": e["test_random"]["p_within_6m"],
                    "mi_norm_mean": e["test_random"]["mi_norm_mean"],
                    "cost_mean": e["test_random"]["cost_mean"],
                    "plume_p_within_6m": e["test_plume"]["p_within_6m"],
                })
            })
            .collect();
        let rep = json!({
            "best": {
                "evolution": best,
                "cost_mean": b["test_random"]["cost_mean"],
                "d_T_mean": b["test_random"]["d_T_mean"],
                "d_T_std": b["test_random"]["d_T_std"],
                "p_within_6m": b["test_random"]["p_within_6m"],
                "mi_norm_mean": b["test_random"]["mi_norm_mean"],
            },
            "best_plume": {
                "d_T_mean": b["test_plume"]["d_T_mean"],
                "d_T_std": b["test_plume"]["d_T_std"],
                "p_within_6m": b["test_plume"]["p_within_6m"],
            },
            "evolutions": per_evolution,
            "moth": row(StrategyKind::Moth, StartMode::Plume),
            "moth_params": moth.body.params,
            "moth_paper_params": {"d_T_mean": paper_moth.d_t_mean, "d_T_std": paper_moth.d_t_std,
                "p_within_6m": paper_moth.p_within_6m, "runs": paper_moth.runs, "params": pm},
            "ctrnn_plume": row(StrategyKind::Ctrnn, StartMode::Plume),
            "fsm": row(fsm, StartMode::Random),
            "fsm_plume": row(fsm, StartMode::Plume),
            "p_value_ctrnn_vs_moth": c.p_value_ctrnn_vs_moth,
            "wind_angle_mean_deg": wind.get("mean_deg").cloned().unwrap_or(Value::Null),
            "grid_p_mean": grid.get("p_mean").cloned().unwrap_or(Value::Null),
            "paper": {
                "cost": paper.cost, "d_T_mean": paper.d_t.0, "d_T_std": paper.d_t.1,
                "p_within_6m": paper.p, "mi_norm_mean": paper.mi,
                "plume": {"d_T_mean": paper.plume.0, "d_T_std": paper.plume.1, "p_within_6m": paper.plume.2},
                "moth": {"d_T_mean": paper.moth.0, "d_T_std": paper.moth.1, "p_within_6m": paper.moth.2},
                "fsm_p_within_6m": paper.fsm,
            },
        });
        md += &preset_markdown(name, &rep);
        presets.insert(name.into(), rep);
    }
    let wall = t0.elapsed().as_secs_f64();
    let prov = crate::provenance::Provenance::now(
        Backend::resolve(a.backend)?.name(),
        &Backend::resolve(a.backend)?.describe(),
    );
    let report = json!({
        "format": "gpuevo-report",
        "version": 1,
        "presets": presets,
        "evolutions": a.evolutions,
        "seed": a.seed,
        "generations": a.generations.unwrap_or(crate::ga::GaParams::default().generations as u64),
        "test_runs": a.test_runs,
        "stages": stages,
        "wall_s": wall,
        "provenance": prov,
    });
    md += &format!(
        "\nWall time {wall:.0} s on {} ({}); gpuevo {} ({}).\n",
        prov.adapter, prov.host_cpu, prov.gpuevo_version, prov.commit
    );
    crate::io::write_atomic(
        &out.join("report.json"),
        serde_json::to_string_pretty(&report)?.as_bytes(),
    )?;
    crate::io::write_atomic(&out.join("report.md"), md.as_bytes())?;
    outln!("{md}");
    eprintln!(
        "reproduction done in {wall:.0} s: {} and {}",
        out.join("report.md").display(),
        out.join("report.json").display()
    );
    Ok(())
}

fn read_json(p: &PathBuf) -> Value {
    std::fs::read_to_string(p)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or(Value::Null)
}

fn f(v: &Value) -> String {
    v.as_f64().map_or("-".into(), |x| format!("{x:.3}"))
}

fn f2(v: &Value) -> String {
    v.as_f64().map_or("-".into(), |x| format!("{x:.2}"))
}

fn preset_markdown(name: &str, r: &Value) -> String {
    let p = &r["paper"];
    let mut s = format!("\n## Preset {name}\n\n");
    s += "| | ours | paper |\n|---|---|---|\n";
    s += &format!(
        "| best evolved robot: C mean | {} | {} |\n",
        f2(&r["best"]["cost_mean"]),
        f2(&p["cost"])
    );
    s += &format!(
        "| d_T (+-std), random starts (m) | {} (+-{}) | {} (+-{}) |\n",
        f2(&r["best"]["d_T_mean"]),
        f2(&r["best"]["d_T_std"]),
        f2(&p["d_T_mean"]),
        f2(&p["d_T_std"])
    );
    s += &format!(
        "| P(d_T <= 6 m), random starts | {} | {} |\n",
        f(&r["best"]["p_within_6m"]),
        f(&p["p_within_6m"])
    );
    s += &format!(
        "| I(Q;O4)/H(Q) | {} | {} |\n",
        f(&r["best"]["mi_norm_mean"]),
        f(&p["mi_norm_mean"])
    );
    s += &format!(
        "| d_T (+-std), plume starts (m) | {} (+-{}) | {} (+-{}) |\n",
        f2(&r["best_plume"]["d_T_mean"]),
        f2(&r["best_plume"]["d_T_std"]),
        f2(&p["plume"]["d_T_mean"]),
        f2(&p["plume"]["d_T_std"])
    );
    s += &format!(
        "| P(d_T <= 6 m), plume starts | {} | {} |\n",
        f(&r["best_plume"]["p_within_6m"]),
        f(&p["plume"]["p_within_6m"])
    );
    s += &format!(
        "| optimised moth, plume starts: d_T, P | {} (+-{}), {} | {} (+-{}), {} |\n",
        f2(&r["moth"]["d_T_mean"]),
        f2(&r["moth"]["d_T_std"]),
        f(&r["moth"]["p_within_6m"]),
        f2(&p["moth"]["d_T_mean"]),
        f2(&p["moth"]["d_T_std"]),
        f(&p["moth"]["p_within_6m"])
    );
    s += &format!(
        "| moth with the paper's parameters: d_T, P | {} (+-{}), {} | {} (+-{}), {} |\n",
        f2(&r["moth_paper_params"]["d_T_mean"]),
        f2(&r["moth_paper_params"]["d_T_std"]),
        f(&r["moth_paper_params"]["p_within_6m"]),
        f2(&p["moth"]["d_T_mean"]),
        f2(&p["moth"]["d_T_std"]),
        f(&p["moth"]["p_within_6m"])
    );
    s += &format!(
        "| FSM, random starts: P | {} | {} |\n",
        f(&r["fsm"]["p_within_6m"]),
        f(&p["fsm_p_within_6m"])
    );
    s += &format!(
        "| bootstrap p (CTRNN closer than moth, plume starts) | {} | < 0.05 |\n",
        r["p_value_ctrnn_vs_moth"]
            .as_f64()
            .map_or("-".into(), |x| format!("{x:.4}"))
    );
    s += &format!(
        "| wind angle while searching (deg, circular mean) | {} | {} |\n",
        f2(&r["wind_angle_mean_deg"]),
        if name == "low" { "-51.9" } else { "-59.0" }
    );
    s += &format!(
        "| generalisation map, toroid: mean P | {} | |\n",
        f(&r["grid_p_mean"])
    );
    s += &format!(
        "\nEvery evolution (random starts; {}):\n\n| evolution | P(d_T <= 6 m) | I/H | C mean | P plume |\n|---|---|---|---|---|\n",
        if name == "low" {
            "the paper's six: 0.889-0.985"
        } else {
            "the paper's best: 0.843"
        }
    );
    for e in r["evolutions"].as_array().into_iter().flatten() {
        s += &format!(
            "| {} | {} | {} | {} | {} |\n",
            e["evolution"],
            f(&e["p_within_6m"]),
            f(&e["mi_norm_mean"]),
            f2(&e["cost_mean"]),
            f(&e["plume_p_within_6m"])
        );
    }
    s += &format!(
        "\nFigures: [trajectory]({name}/analyses/trace/trajectory.png), [activations]({name}/analyses/trace/activations.png), \
         [wind angle]({name}/analyses/wind-angle/wind_angle.png), [generalisation map]({name}/analyses/grid/grid.png), \
         [fitness]({name}/evolve/fitness.png), [d_T of every strategy]({name}/compare_cdf.png).\n"
    );
    s
}
