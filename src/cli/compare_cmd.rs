//! `gpuevo compare`: an evolve run's champion against the optimised moth
//! and the preset's FSM on the test scenario.

use anyhow::Result;

use super::args::CompareArgs;
use super::common::scenarios;
use super::optimize_cmd::{optimize_moth, print_moth, Optimize};
use crate::config::Preset;
use crate::error::Error;
use crate::eval::{self, EvalSetup};
use crate::experiments::compare;
use crate::experiments::optimize::OPTIMIZE_DEFAULTS;
use crate::gpu::Backend;
use crate::plume::cache;
use crate::protocol::run_dir;
use crate::strategies::params::{FsmFile, MothFile};
use crate::strategies::StrategyKind;

pub fn compare(a: CompareArgs) -> Result<()> {
    // the run folder is the unit of work: its champion records the preset,
    // and its files must be what its manifest recorded
    let (champion, recorded) = run_dir::champion(&a.run, None)?;
    let preset = Preset::builtin(super::common::choose_preset(a.preset, recorded))?;
    let fsm_kind = StrategyKind::fsm_for(preset.kind());
    for p in [&a.save_runs, &a.cdf].into_iter().flatten() {
        super::common::check_writable(p)?;
    }
    let fsm_genes = match &a.fsm {
        Some(p) => {
            let f = FsmFile::load(p)?;
            if f.body.strategy != fsm_kind {
                return Err(Error::Input(format!(
                    "{} holds {} parameters but preset {} uses {fsm_kind}",
                    p.display(),
                    f.body.strategy,
                    preset.name
                ))
                .into());
            }
            Some(f.body.genes)
        }
        None => None,
    };
    let moth = match &a.moth {
        Some(p) => MothFile::load(p)?,
        None => {
            let dir = a.cache.clone().unwrap_or_else(cache::default_dir);
            let generations = if a.moth_generations == OPTIMIZE_DEFAULTS.generations {
                String::new()
            } else {
                format!("-g{}", a.moth_generations)
            };
            let path = dir.join(format!(
                "moth-{}-{:08x}{generations}.json",
                preset.name,
                cache::params_hash(&preset.plume)
            ));
            match MothFile::load(&path) {
                Ok(f) => f,
                Err(_) => {
                    eprintln!(
                        "no --moth given: optimising the moth first (cached in {})",
                        path.display()
                    );
                    let f = optimize_moth(
                        &preset,
                        &Optimize {
                            settings: crate::experiments::optimize::OptimizeSettings {
                                generations: a.moth_generations,
                                ..OPTIMIZE_DEFAULTS
                            },
                            backend: crate::gpu::BackendChoice::Auto,
                        },
                        a.cache.as_deref(),
                    )?;
                    std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
                    f.save(&path)?;
                    f
                }
            }
        }
    };
    if moth.preset != preset.name {
        eprintln!(
            "note: the moth parameters were optimised for preset '{}'",
            moth.preset
        );
    }
    print_moth(&moth);
    let backend = Backend::resolve(a.backend.backend)?;
    let test = scenarios(&preset, &[preset.test_seed], a.cache.as_deref(), &backend)?;
    let mut ev = eval::evaluator(&backend, EvalSetup::new(&preset, test)?)?;
    let c = compare::compare(
        &preset.name,
        fsm_kind,
        &champion,
        moth.body.params,
        ev.as_mut(),
        a.runs,
        a.seed,
        fsm_genes,
    )?;
    if let Some(p) = &a.save_runs {
        crate::io::write_atomic(p, c.runs_csv(preset.test_seed).as_bytes())?;
        eprintln!("wrote {}", p.display());
    }
    if let Some(p) = &a.cdf {
        c.write_cdf_png(p)?;
        eprintln!("wrote {}", p.display());
    }
    if a.json {
        // the same document as `reproduce`'s compare.json
        let v = c.json(backend.name(), &ev.describe());
        outln!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        super::output::out(&c.text(preset.test_seed, a.runs));
    }
    Ok(())
}
